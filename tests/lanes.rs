//! The lane types' element access and row moves against their documented meaning, written
//! out as plain indexing: `f64` (one sample, the scalar reference path) and `F` (a block of
//! `LANES` samples), over every count of valid rows, offsets within a row and row lengths.

use jointload::lanes::{Lane, F, LANES, V};

/// A distinct value for every index, so a value read from or written to the wrong place shows.
fn values(len: usize) -> Vec<f64> {
    (0..len).map(|i| 1.0 + i as f64 * 0.25).collect()
}

/// A lane vector whose lane `l` of value `k` is `100 k + l + 0.5`.
fn lanes<L: Lane>(k: usize) -> L {
    L::from_fn(|l| 100.0 * k as f64 + l as f64 + 0.5)
}

fn get_set_and_any_nan<L: Lane>() {
    for i in 0..L::WIDTH {
        let mut x = L::from_fn(|l| l as f64);
        x.set(i, -7.0);
        for l in 0..L::WIDTH {
            assert_eq!(x.get(l), if l == i { -7.0 } else { l as f64 }, "lane {l} after set({i})");
        }
        assert!(!x.any_nan(), "no lane is NaN");
        x.set(i, f64::NAN);
        assert!(x.any_nan(), "lane {i} is NaN");
        x.set(i, f64::INFINITY);
        assert!(!x.any_nan(), "an infinite lane is not NaN");
    }
}

#[test]
fn get_set_and_any_nan_of_both_lane_types() {
    get_set_and_any_nan::<f64>();
    get_set_and_any_nan::<F>();
}

fn load_rows<L: Lane>() {
    for per in 1..6 {
        for offset in 0..per {
            for w in 0..=per - offset {
                for s0 in 0..3 {
                    for valid in 1..=L::WIDTH {
                        let rows = s0 + L::WIDTH;
                        let mut v = values(rows * per);
                        let mut dst = vec![L::splat(-1.0); w];
                        let bad = L::load_rows(&mut dst, &v, s0, valid, per, offset);
                        for (j, d) in dst.iter().enumerate() {
                            for l in 0..L::WIDTH {
                                let row = s0 + l.min(valid - 1);
                                assert_eq!(d.get(l), v[row * per + offset + j], "value {j}, lane {l}");
                            }
                        }
                        for l in 0..L::WIDTH {
                            assert_eq!(bad.get(l), 0.0, "finite rows give 0 in lane {l}");
                        }
                        // A non-finite value in the window of valid row r makes its lane NaN
                        // and leaves the others 0; outside the window it is not read.
                        if w > 0 {
                            for (r, poison) in
                                (0..valid).zip([f64::NAN, f64::INFINITY, f64::NEG_INFINITY].iter().cycle())
                            {
                                let at = (s0 + r) * per + offset + w - 1;
                                let keep = v[at];
                                v[at] = *poison;
                                let bad = L::load_rows(&mut dst, &v, s0, valid, per, offset);
                                for l in 0..L::WIDTH {
                                    let hit = l.min(valid - 1) == r;
                                    assert_eq!(bad.get(l).is_nan(), hit, "row {r} poisoned: lane {l}");
                                    if !hit {
                                        assert_eq!(bad.get(l), 0.0);
                                    }
                                }
                                v[at] = keep;
                            }
                        }
                        if offset > 0 {
                            v[s0 * per + offset - 1] = f64::NAN;
                            let bad = L::load_rows(&mut dst, &v, s0, valid, per, offset);
                            assert!(!bad.any_nan(), "a value before the window is not read");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn load_rows_reads_the_window_of_each_valid_row_and_flags_non_finite_values() {
    load_rows::<f64>();
    load_rows::<F>();
}

/// The rows `b` should hold after writing `value(k)` (`width` values of `stride` numbers each,
/// number `c` of value `k` taken from `pick(k, c, lane)`) at `offset` of rows `o0..o0 + valid`.
#[allow(clippy::too_many_arguments)] // the arguments of the stores it mirrors, and the picker
fn expected(
    len: usize,
    o0: usize,
    valid: usize,
    per: usize,
    offset: usize,
    width: usize,
    stride: usize,
    pick: impl Fn(usize, usize, usize) -> f64,
) -> Vec<f64> {
    let mut b = vec![-9.0; len];
    for lane in 0..valid {
        for k in 0..width {
            for c in 0..stride {
                b[(o0 + lane) * per + offset + stride * k + c] = pick(k, c, lane);
            }
        }
    }
    b
}

fn store_rows<L: Lane>() {
    for per in 1..7 {
        for offset in 0..per {
            for width in 0..=per - offset {
                for o0 in 0..3 {
                    for valid in 1..=L::WIDTH {
                        let len = (o0 + L::WIDTH + 1) * per;
                        let mut b = vec![-9.0; len];
                        L::store_rows(&mut b, o0, valid, per, offset, width, lanes::<L>);
                        let want = expected(len, o0, valid, per, offset, width, 1, |k, _, l| lanes::<L>(k).get(l));
                        assert_eq!(
                            b, want,
                            "store_rows: per {per}, offset {offset}, width {width}, o0 {o0}, valid {valid}"
                        );
                    }
                }
            }
        }
    }
}

fn store_part2<L: Lane>() {
    for per in (2..13).step_by(2) {
        for offset in (0..per).step_by(2) {
            for width in 0..=(per - offset) / 2 {
                for o0 in 0..3 {
                    for valid in 1..=L::WIDTH {
                        let len = (o0 + L::WIDTH + 1) * per;
                        let value = |k: usize| V { x: lanes::<L>(k), y: lanes::<L>(k + 50) };
                        let mut b = vec![-9.0; len];
                        L::store_part2(&mut b, o0, valid, per, offset, width, value);
                        let pick =
                            |k: usize, c: usize, l: usize| if c == 0 { value(k).x.get(l) } else { value(k).y.get(l) };
                        let want = expected(len, o0, valid, per, offset, width, 2, pick);
                        assert_eq!(
                            b, want,
                            "store_part2: per {per}, offset {offset}, width {width}, o0 {o0}, valid {valid}"
                        );
                        if offset == 0 && width == per / 2 {
                            let mut b2 = vec![-9.0; len];
                            L::store_rows2(&mut b2, o0, valid, width, value);
                            assert_eq!(b2, want, "store_rows2: n {width}, o0 {o0}, valid {valid}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn stores_write_the_window_of_each_valid_row_and_nothing_else() {
    store_rows::<f64>();
    store_rows::<F>();
    store_part2::<f64>();
    store_part2::<F>();
}

#[test]
fn both_lane_types_have_the_documented_width() {
    assert_eq!(<f64 as Lane>::WIDTH, 1);
    assert_eq!(<F as Lane>::WIDTH, LANES);
}

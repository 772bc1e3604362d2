//! Lanes: the number types the stages of every algorithm are written for.
//!
//! A stage is written once, generic over a [`Lane`]: `f64` evaluates one sample, [`F`] a
//! block of [`LANES`] samples at once (one SIMD lane per sample). The batched kernels run on
//! [`F`]; `f64` gives the scalar reference path, which uses the C library's sine and cosine.
//!
//! [`sin_cos`] is a branch-free polynomial evaluation that vectorises: within about one unit in
//! the last place of the C library's for |θ| < 8·10⁵ rad (beyond that, lanes fall back to the
//! library). The kernels are compiled for the baseline target and, on x86-64, also with AVX2
//! and with AVX-512 enabled ([`Isa`], [`crate::kernel`]); the widest the CPU
//! supports is chosen at run time. No floating-point contraction happens in any variant, so all
//! three give bit-identical results.
//!
//! Memory movement is the one thing a stage cannot express generically: reading a block of
//! rows into per-value lane vectors and writing them back. [`Lane::load_rows`] and
//! [`Lane::store_rows`] do it, with a tight loop per lane type.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// Samples per block.
pub const LANES: usize = 4;
// The row transposes of `impl Lane for F` are written out for four rows.
const _: () = assert!(LANES == 4, "F's load_rows and store_* are written for 4 lanes");

/// One value per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F(pub [f64; LANES]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: F) -> F {
                F(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
        impl $tr<f64> for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: f64) -> F {
                F(std::array::from_fn(|i| self.0[i] $op o))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F {
    type Output = F;
    #[inline(always)]
    fn neg(self) -> F {
        F(std::array::from_fn(|i| -self.0[i]))
    }
}
impl AddAssign for F {
    #[inline(always)]
    fn add_assign(&mut self, o: F) {
        *self = *self + o;
    }
}
impl SubAssign for F {
    #[inline(always)]
    fn sub_assign(&mut self, o: F) {
        *self = *self - o;
    }
}

/// The evaluation behind [`sin_cos`]: the sine and cosine of each lane, and whether any lane
/// has |x| ≥ [`LARGE`] (whose results must then be replaced).
// The constants are written with every digit of their published form.
#[allow(clippy::excessive_precision)]
#[inline(always)]
fn sin_cos_lanes(x: &[f64; LANES]) -> ([f64; LANES], [f64; LANES], bool) {
    // π/2 = PIO2_1 + PIO2_2 + PIO2_3 + …, each with 33 significant bits (fdlibm's split).
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: adding it rounds to an integer
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;

    // The constants, one full vector each, read through a reference the compiler cannot see
    // through: it then uses each straight from memory as an operand, instead of
    // re-broadcasting it from a scalar into a register before every use (there are not
    // enough vector registers to keep them all), which costs an instruction per use.
    #[repr(C, align(32))]
    struct Table([[f64; LANES]; 18]);
    static TABLE: Table = Table([
        [TWO_OVER_PI; LANES],
        [ROUND; LANES],
        [PIO2_1; LANES],
        [PIO2_2; LANES],
        [PIO2_3; LANES],
        [S1; LANES],
        [S2; LANES],
        [S3; LANES],
        [S4; LANES],
        [S5; LANES],
        [S6; LANES],
        [C1; LANES],
        [C2; LANES],
        [C3; LANES],
        [C4; LANES],
        [C5; LANES],
        [C6; LANES],
        [0.5; LANES],
    ]);
    let t = &std::hint::black_box(&TABLE).0;
    let mut s = [0.0; LANES];
    let mut c = [0.0; LANES];
    let mut large = false;
    for i in 0..LANES {
        let k = |j: usize| t[j][i];
        let (two_over_pi, round, pio2_1, pio2_2, pio2_3) = (k(0), k(1), k(2), k(3), k(4));
        let (s1, s2, s3, s4, s5, s6) = (k(5), k(6), k(7), k(8), k(9), k(10));
        let (c1, c2, c3, c4, c5, c6) = (k(11), k(12), k(13), k(14), k(15), k(16));
        let half = k(17);
        let xi = x[i];
        let shifted = xi * two_over_pi + round;
        let q = shifted.to_bits();
        let fnum = shifted - round;
        let y = ((xi - fnum * pio2_1) - fnum * pio2_2) - fnum * pio2_3;
        // The polynomials in z = y² by Estrin's scheme (pairs of terms, then powers z², z⁴),
        // whose chain of dependent operations is half as long as Horner's.
        let z = y * y;
        let z2 = z * z;
        let z4 = z2 * z2;
        let ps = ((s1 + s2 * z) + z2 * (s3 + s4 * z)) + z4 * (s5 + s6 * z);
        let sy = y + (z * y) * ps;
        let pc = ((c1 + c2 * z) + z2 * (c3 + c4 * z)) + z4 * (c5 + c6 * z);
        let hz = half * z;
        let w = 1.0 - hz;
        let cy = w + (((1.0 - w) - hz) + z2 * pc);
        // Quadrant q mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
        let swap = q & 1 == 1;
        let (a, b) = if swap { (cy, sy) } else { (sy, cy) };
        let sin_neg = q & 2 == 2;
        let cos_neg = (q.wrapping_add(1)) & 2 == 2;
        s[i] = if sin_neg { -a } else { a };
        c[i] = if cos_neg { -b } else { b };
        large |= xi.abs() >= LARGE;
    }
    (s, c, large)
}

/// |x| from which a lane's sine and cosine come from the C library.
const LARGE: f64 = 8.0e5;

/// Sine and cosine of every lane.
///
/// Range reduction by multiples of π/2 in three parts (each exact in its product for
/// |x| < 2²⁰·π/2), then the classic minimax polynomials on [−π/4, π/4] (the coefficients of
/// the fdlibm kernels `__kernel_sin` and `__kernel_cos`, Sun Microsystems 1993) evaluated by
/// Estrin's scheme, then the quadrant's swap and signs, all branch-free. NaN and ±∞ give NaN.
/// Lanes with |x| ≥ 8·10⁵ are recomputed with the C library.
#[inline(always)]
pub fn sin_cos(x: F) -> (F, F) {
    let (s, c, large) = sin_cos_lanes(&x.0);
    if large {
        return large_lanes(x, F(s), F(c), LARGE);
    }
    (F(s), F(c))
}

/// Recompute the lanes with |x| ≥ `large` with the C library. Out of line and cold: inlined,
/// the compiler may evaluate the library's sine and cosine of every lane on every call
/// (they have no side effects) and only then select, which makes the kernel several times
/// slower.
#[cold]
#[inline(never)]
fn large_lanes(x: F, mut s: F, mut c: F, large: f64) -> (F, F) {
    for i in 0..LANES {
        if x.0[i].abs() >= large {
            (s.0[i], c.0[i]) = x.0[i].sin_cos();
        }
    }
    (s, c)
}

/// The number type of a stage: one sample (`f64`) or a block of samples ([`F`]).
pub trait Lane:
    Copy
    + Send
    + Sync
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Mul<f64, Output = Self>
    + 'static
{
    /// Samples per value.
    const WIDTH: usize;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Zero in every lane.
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    /// Lane `i`.
    fn get(self, i: usize) -> f64;
    /// Set lane `i`.
    fn set(&mut self, i: usize, v: f64);
    /// Square root of every lane.
    fn sqrt(self) -> Self;
    /// Sine and cosine of every lane.
    fn sin_cos(self) -> (Self, Self);
    /// One value per lane: `f(lane)`.
    fn from_fn(f: impl Fn(usize) -> f64) -> Self;
    /// Whether any lane is NaN.
    #[inline(always)]
    fn any_nan(self) -> bool {
        (0..Self::WIDTH).any(|i| self.get(i).is_nan())
    }
    /// Read `dst.len()` values starting at `offset` of each of the rows `s0..s0 + valid`
    /// (`per` values a row) of `v` into one lane vector per value (lanes beyond `valid` repeat
    /// the last row), and return the sum of `x − x` over them: 0 in a lane whose values are
    /// all finite, NaN otherwise.
    fn load_rows(dst: &mut [Self], v: &[f64], s0: usize, valid: usize, per: usize, offset: usize) -> Self;
    /// Write `value(k)` for `k < width` into the rows `o0..o0 + valid` (of `per` values, at
    /// `offset` within the row) of `b`, lane by lane.
    fn store_rows(
        b: &mut [f64],
        o0: usize,
        valid: usize,
        per: usize,
        offset: usize,
        width: usize,
        value: impl Fn(usize) -> Self,
    );
    /// Write the 2-vector `value(k)` for `k < n` into the rows `o0..o0 + valid` of a
    /// row-major `· × n × 2` output `b`, lane by lane.
    #[inline(always)]
    fn store_rows2(b: &mut [f64], o0: usize, valid: usize, n: usize, value: impl Fn(usize) -> V<Self>) {
        Self::store_part2(b, o0, valid, 2 * n, 0, n, value)
    }
    /// [`Lane::store_rows`] for 2-vectors: `width` vectors (2 · `width` values) at `offset`.
    #[inline(always)]
    fn store_part2(
        b: &mut [f64],
        o0: usize,
        valid: usize,
        per: usize,
        offset: usize,
        width: usize,
        value: impl Fn(usize) -> V<Self>,
    ) {
        for lane in 0..valid {
            let row = &mut b[(o0 + lane) * per + offset..][..2 * width];
            for (k, x) in row.chunks_exact_mut(2).enumerate() {
                let v = value(k);
                (x[0], x[1]) = (v.x.get(lane), v.y.get(lane));
            }
        }
    }
}

impl Lane for f64 {
    const WIDTH: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn get(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set(&mut self, _: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    /// The C library's: the scalar path is the reference the polynomial is held to.
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn from_fn(f: impl Fn(usize) -> f64) -> f64 {
        f(0)
    }
    #[allow(clippy::eq_op)] // x − x is the point: it is NaN exactly when x is not finite
    #[inline(always)]
    fn load_rows(dst: &mut [f64], v: &[f64], s0: usize, _valid: usize, per: usize, offset: usize) -> f64 {
        let row = &v[s0 * per + offset..][..dst.len()];
        let mut acc = 0.0;
        for (d, &x) in dst.iter_mut().zip(row) {
            acc += x - x;
            *d = x;
        }
        acc
    }
    #[inline(always)]
    fn store_rows(
        b: &mut [f64],
        o0: usize,
        _valid: usize,
        per: usize,
        offset: usize,
        width: usize,
        value: impl Fn(usize) -> f64,
    ) {
        for (k, x) in b[o0 * per + offset..][..width].iter_mut().enumerate() {
            *x = value(k);
        }
    }
}

impl Lane for F {
    const WIDTH: usize = LANES;
    #[inline(always)]
    fn splat(v: f64) -> F {
        F([v; LANES])
    }
    #[inline(always)]
    fn get(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
    #[inline(always)]
    fn sqrt(self) -> F {
        F(std::array::from_fn(|i| self.0[i].sqrt()))
    }
    #[inline(always)]
    fn sin_cos(self) -> (F, F) {
        sin_cos(self)
    }
    #[inline(always)]
    fn from_fn(f: impl Fn(usize) -> f64) -> F {
        F(std::array::from_fn(f))
    }
    #[allow(clippy::eq_op)]
    #[inline(always)]
    fn load_rows(dst: &mut [F], v: &[f64], s0: usize, valid: usize, per: usize, offset: usize) -> F {
        let w = dst.len();
        let row = |l: usize| &v[(s0 + l.min(valid - 1)) * per + offset..][..w];
        let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
        let mut acc = F::zero();
        for ((((d, &a), &b), &c), &e) in dst.iter_mut().zip(r0).zip(r1).zip(r2).zip(r3) {
            let x = F([a, b, c, e]);
            acc += x - x;
            *d = x;
        }
        acc
    }
    #[inline(always)]
    fn store_rows(
        b: &mut [f64],
        o0: usize,
        valid: usize,
        per: usize,
        offset: usize,
        width: usize,
        value: impl Fn(usize) -> F,
    ) {
        if width == 0 {
            return;
        }
        let rows = &mut b[o0 * per..][..valid * per];
        if valid == LANES {
            let (r0, rest) = rows.split_at_mut(per);
            let (r1, rest) = rest.split_at_mut(per);
            let (r2, r3) = rest.split_at_mut(per);
            let (r0, r1, r2, r3) = (
                &mut r0[offset..][..width],
                &mut r1[offset..][..width],
                &mut r2[offset..][..width],
                &mut r3[offset..][..width],
            );
            for k in 0..width {
                let v = value(k).0;
                (r0[k], r1[k], r2[k], r3[k]) = (v[0], v[1], v[2], v[3]);
            }
        } else {
            for (lane, row) in rows.chunks_exact_mut(per).enumerate() {
                for (k, x) in row[offset..][..width].iter_mut().enumerate() {
                    *x = value(k).0[lane];
                }
            }
        }
    }
    #[inline(always)]
    fn store_part2(
        b: &mut [f64],
        o0: usize,
        valid: usize,
        per: usize,
        offset: usize,
        width: usize,
        value: impl Fn(usize) -> V<F>,
    ) {
        if valid < LANES || width == 0 {
            for lane in 0..valid {
                let row = &mut b[(o0 + lane) * per + offset..][..2 * width];
                for (k, x) in row.chunks_exact_mut(2).enumerate() {
                    let v = value(k);
                    (x[0], x[1]) = (v.x.0[lane], v.y.0[lane]);
                }
            }
            return;
        }
        let rows = &mut b[o0 * per..][..LANES * per];
        let (r0, rest) = rows.split_at_mut(per);
        let (r1, rest) = rest.split_at_mut(per);
        let (r2, r3) = rest.split_at_mut(per);
        let w = 2 * width;
        let (r0, r1, r2, r3) =
            (&mut r0[offset..][..w], &mut r1[offset..][..w], &mut r2[offset..][..w], &mut r3[offset..][..w]);
        for k in 0..width {
            let v = value(k);
            let (x, y) = (v.x.0, v.y.0);
            (r0[2 * k], r0[2 * k + 1]) = (x[0], y[0]);
            (r1[2 * k], r1[2 * k + 1]) = (x[1], y[1]);
            (r2[2 * k], r2[2 * k + 1]) = (x[2], y[2]);
            (r3[2 * k], r3[2 * k + 1]) = (x[3], y[3]);
        }
    }
}

/// A 2-vector of lanes: a point or a force of the plane, per sample.
#[derive(Clone, Copy, Debug)]
pub struct V<L> {
    /// X component.
    pub x: L,
    /// Y component.
    pub y: L,
}

// Named methods rather than operator traits keep the stages' chained expressions in the
// order they are evaluated, which the bit-identity between lane types relies on.
#[allow(clippy::should_implement_trait)]
impl<L: Lane> V<L> {
    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        V { x: L::zero(), y: L::zero() }
    }
    /// The same vector in every lane.
    #[inline(always)]
    pub fn splat(p: [f64; 2]) -> Self {
        V { x: L::splat(p[0]), y: L::splat(p[1]) }
    }
    /// `self + o`.
    #[inline(always)]
    pub fn add(self, o: Self) -> Self {
        V { x: self.x + o.x, y: self.y + o.y }
    }
    /// `self − o`.
    #[inline(always)]
    pub fn sub(self, o: Self) -> Self {
        V { x: self.x - o.x, y: self.y - o.y }
    }
    /// `−self`.
    #[inline(always)]
    pub fn neg(self) -> Self {
        V { x: -self.x, y: -self.y }
    }
    /// `self · s`, one factor per lane.
    #[inline(always)]
    pub fn scale(self, s: L) -> Self {
        V { x: self.x * s, y: self.y * s }
    }
    /// `self · s`, one factor for every lane.
    #[inline(always)]
    pub fn scale1(self, s: f64) -> Self {
        V { x: self.x * s, y: self.y * s }
    }
    /// `k̂ × self`.
    #[inline(always)]
    pub fn perp(self) -> Self {
        V { x: -self.y, y: self.x }
    }
    /// `(self × o) · k̂`.
    #[inline(always)]
    pub fn cross(self, o: Self) -> L {
        self.x * o.y - self.y * o.x
    }
    /// `self · o`.
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        self.x * o.x + self.y * o.y
    }
}

/// Which instruction set the kernel runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// The compilation target's baseline.
    Baseline,
    /// x86-64 with AVX2.
    Avx2,
    /// x86-64 with AVX-512F.
    Avx512,
}

impl Isa {
    /// The widest instruction set this CPU supports.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }
}

impl Isa {
    /// This instruction set if the CPU supports it, else the baseline.
    pub fn supported_or_baseline(self) -> Isa {
        let ok = match self {
            Isa::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        };
        if ok {
            self
        } else {
            Isa::Baseline
        }
    }
}

//! Contribution tables: each row's parts add up to its "total"; the total is the output
//! itself at the table's joint; compression and shear are the resolved joint force; the
//! columns are the source (or muscle) labels; and the core's rule of which joint a name means.

use jointload::frames::{resolve_joint_forces, Side};
use jointload::outputs::Output;
use jointload::table::{contribution_row, contributions_table, Arrays, Component, Table, Totals};
use jointload::{
    contributions, inverse_dynamics, source_labels, Base, Chain, ChainSpec, Contributions, Formulation, Link, Options,
    Outputs, Parallelism,
};
use jointload_suite::{arb_case, seeded_case, Case};
use proptest::prelude::*;

fn opts(formulation: Formulation) -> Options {
    Options { formulation, parallelism: Parallelism::Sequential }
}

/// The joint rows of the tests: every joint, last first, so a row is not its joint's index.
fn reversed(n: usize) -> Vec<usize> {
    (1..=n).rev().collect()
}

fn evaluate(case: &Case, f: Formulation, joints: &[usize]) -> (Outputs, Contributions) {
    let o = opts(f);
    (
        inverse_dynamics(&case.chain, &case.inputs(), &o).unwrap(),
        contributions(&case.chain, &case.inputs(), &o, Some(joints)).unwrap(),
    )
}

/// The contribution array and the total output a component reads, from the evaluation.
fn arrays_of<'a>(
    case: &'a Case,
    tot: &'a Outputs,
    con: &'a Contributions,
    component: Component,
    with_total: bool,
) -> Arrays<'a> {
    let (parts, total) = match component {
        Component::Torque => (&con.joint_torque, &tot.joint_torque),
        Component::MuscleTorque => (&con.muscle_torque, &tot.muscle_torque),
        _ => (&con.joint_force, &tot.joint_force),
    };
    Arrays {
        theta: &case.theta,
        joints: &con.joints,
        sources: &con.sources,
        contributions: parts,
        total: with_total.then_some(total.as_slice()),
        totals: Totals::AllJoints,
    }
}

#[allow(clippy::too_many_arguments)] // the table's inputs, each varied by the tests
fn table(
    case: &Case,
    tot: &Outputs,
    con: &Contributions,
    component: Component,
    row: usize,
    with_total: bool,
    side: Side,
    angle: Option<f64>,
) -> Table {
    contributions_table(&case.chain, component, &arrays_of(case, tot, con, component, with_total), row, side, angle)
        .unwrap()
}

/// The sides and frame angles every link-frame table is checked with.
const FRAMES: [(Side, Option<f64>); 3] = [(Side::Distal, None), (Side::Proximal, None), (Side::Distal, Some(0.37))];

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Every row's parts add up to its "total": exactly (it is their sum) when the output was
    /// not computed, to 1e-12 of the magnitudes summed when the total is the output itself.
    #[test]
    fn each_rows_parts_sum_to_its_total(case in arb_case(6, 3)) {
        let n = case.chain.n_links();
        let joints = reversed(n);
        for f in [Formulation::Distal, Formulation::Proximal] {
            let (tot, con) = evaluate(&case, f, &joints);
            for component in Component::ALL {
                let frames: &[(Side, Option<f64>)] = if component.in_link_frame() { &FRAMES } else { &FRAMES[..1] };
                for &(side, angle) in frames {
                    for (row, &k) in joints.iter().enumerate() {
                        for with_total in [false, true] {
                            let t = table(&case, &tot, &con, component, row, with_total, side, angle);
                            let width = t.columns.len();
                            prop_assert_eq!(t.values.len(), case.n_samples * width);
                            for (s, r) in t.values.chunks(width).enumerate() {
                                let (parts, total) = (&r[..width - 1], r[width - 1]);
                                let sum: f64 = parts.iter().sum();
                                let mag = total.abs() + parts.iter().map(|p| p.abs()).sum::<f64>();
                                if with_total {
                                    prop_assert!((sum - total).abs() <= 1e-12 * mag.max(1e-300),
                                        "{:?} {:?} {:?} joint {} sample {}: {} vs {}", f, component, side, k, s, sum, total);
                                } else {
                                    prop_assert_eq!(sum, total, "{:?} {:?} joint {} sample {}", f, component, k, s);
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// "total" is the inverse-dynamics output at the table's joint, bit for bit, and the world
    /// frame parts are the contributions at that joint's row.
    #[test]
    fn total_is_the_output_and_parts_the_contributions(case in arb_case(6, 3)) {
        let n = case.chain.n_links();
        let (ns, nm) = (source_labels(&case.chain).len(), case.chain.n_muscles());
        let joints = reversed(n);
        for f in [Formulation::Distal, Formulation::Proximal] {
            let (tot, con) = evaluate(&case, f, &joints);
            for (row, &k) in joints.iter().enumerate() {
                for component in [Component::Torque, Component::ForceX, Component::ForceY, Component::MuscleTorque] {
                    let t = table(&case, &tot, &con, component, row, true, Side::Distal, None);
                    let width = t.columns.len();
                    for (s, r) in t.values.chunks(width).enumerate() {
                        let at = s * n + k - 1;
                        let (total, part): (f64, Box<dyn Fn(usize) -> f64>) = match component {
                            Component::Torque => (tot.joint_torque[at], Box::new(|v| con.joint_torque[(s * n + row) * ns + v])),
                            Component::ForceX => (tot.joint_force[2 * at], Box::new(|v| con.joint_force[2 * ((s * n + row) * ns + v)])),
                            Component::ForceY => (tot.joint_force[2 * at + 1], Box::new(|v| con.joint_force[2 * ((s * n + row) * ns + v) + 1])),
                            _ => (tot.muscle_torque[at], Box::new(|v| con.muscle_torque[(s * n + row) * nm + v])),
                        };
                        prop_assert_eq!(r[width - 1].to_bits(), total.to_bits(), "{:?} joint {} sample {}", component, k, s);
                        for (v, &cell) in r[..width - 1].iter().enumerate() {
                            prop_assert_eq!(cell.to_bits(), part(v).to_bits(), "{:?} joint {} sample {} column {}", component, k, s, v);
                        }
                    }
                }
            }
        }
    }

    /// The compression and shear columns are `resolve_joint_forces` of the joint force
    /// contributions at the joint, and "total" of the joint force itself, on either side and
    /// with or without a frame angle.
    #[test]
    fn compression_and_shear_are_the_resolved_joint_force(case in arb_case(6, 3)) {
        let (ch, big_n) = (&case.chain, case.n_samples);
        let n = ch.n_links();
        let ns = source_labels(ch).len();
        let joints = reversed(n);
        for f in [Formulation::Distal, Formulation::Proximal] {
            let (tot, con) = evaluate(&case, f, &joints);
            for (side, angle) in FRAMES {
                let parts_angles = angle.map(|a| vec![a; n]);
                let mut parts = vec![0.0; con.joint_force.len()];
                resolve_joint_forces(ch, &case.theta, &joints, ns, &con.joint_force, side, parts_angles.as_deref(), &mut parts).unwrap();
                let all: Vec<usize> = (1..=n).collect();
                let mut total = vec![0.0; tot.joint_force.len()];
                resolve_joint_forces(ch, &case.theta, &all, 1, &tot.joint_force, side, parts_angles.as_deref(), &mut total).unwrap();
                for (ci, component) in [Component::Compression, Component::Shear].into_iter().enumerate() {
                    for (row, &k) in joints.iter().enumerate() {
                        let t = table(&case, &tot, &con, component, row, true, side, angle);
                        prop_assert_eq!(t.values.len(), big_n * (ns + 1));
                        for (s, r) in t.values.chunks(ns + 1).enumerate() {
                            for v in 0..ns {
                                prop_assert_eq!(r[v].to_bits(), parts[2 * ((s * n + row) * ns + v) + ci].to_bits(),
                                    "{:?} {:?} {:?} joint {} sample {} source {}", f, component, side, k, s, v);
                            }
                            prop_assert_eq!(r[ns].to_bits(), total[2 * (s * n + k - 1) + ci].to_bits(),
                                "{:?} {:?} {:?} joint {} sample {}", f, component, side, k, s);
                        }
                    }
                }
            }
        }
    }
}

/// The muscle torque table has one column per muscle, `muscle:<name>`, then "total"; every
/// other component has the source labels, then "total".
#[test]
fn columns_are_the_source_or_muscle_labels() {
    let case = seeded_case(4, 5, true, 7);
    let ch = &case.chain;
    assert!(ch.n_muscles() >= 2);
    let joints = [3, 1];
    let (tot, con) = evaluate(&case, Formulation::Distal, &joints);
    for component in Component::ALL {
        for with_total in [false, true] {
            let t = table(&case, &tot, &con, component, 1, with_total, Side::Distal, None);
            let expected: Vec<String> = match component {
                Component::MuscleTorque => ch.muscle_names().iter().map(|m| format!("muscle:{m}")).collect(),
                _ => source_labels(ch),
            };
            let expected: Vec<String> = expected.into_iter().chain(["total".to_owned()]).collect();
            assert_eq!(t.columns, expected, "{component:?}");
            assert_eq!(t.values.len(), case.n_samples * expected.len());
        }
    }
    // A chain without muscles: the muscle torque table has the total alone, and it is 0.
    let bare = seeded_case(3, 4, false, 1);
    let (tot, con) = evaluate(&bare, Formulation::Proximal, &[2]);
    let t = table(&bare, &tot, &con, Component::MuscleTorque, 0, false, Side::Distal, None);
    assert_eq!(t.columns, ["total"]);
    assert_eq!(t.values, vec![0.0; 4]);
}

#[test]
fn components_parse_by_name() {
    for c in Component::ALL {
        assert_eq!(Component::parse(c.name()), Ok(c));
        assert_eq!(c.in_link_frame(), matches!(c, Component::Compression | Component::Shear));
    }
    assert_eq!(
        Component::parse("force").unwrap_err().to_string(),
        r#"component: expected "torque", "force_x", "force_y", "compression", "shear" or "muscle_torque", found "force""#
    );
    assert_eq!(Component::parse("force").unwrap_err().kind(), jointload::ErrorKind::Input);
}

#[test]
fn table_errors() {
    assert_eq!(contribution_row(&[2, 3], 3), Ok(1));
    assert_eq!(
        contribution_row(&[2, 3], 1).unwrap_err().to_string(),
        "joint: expected one of the joints the contributions were computed for, (2, 3) (joints=), found 1"
    );
    let case = seeded_case(3, 4, true, 3);
    let (tot, con) = evaluate(&case, Formulation::Distal, &[1, 2]);
    let good = arrays_of(&case, &tot, &con, Component::Torque, true);
    let run = |c: Component, a: &Arrays<'_>, row: usize| {
        contributions_table(&case.chain, c, a, row, Side::Distal, None).unwrap_err().to_string()
    };
    assert_eq!(run(Component::Torque, &good, 2), "row: expected a contribution row in 0..2, found 2");
    let short = Arrays { contributions: &con.joint_torque[1..], ..good };
    assert!(
        run(Component::Torque, &short, 0).starts_with("joint_torque_contributions: expected "),
        "{}",
        run(Component::Torque, &short, 0)
    );
    let short = Arrays { total: Some(&tot.joint_torque[1..]), ..good };
    assert!(run(Component::Torque, &short, 0).starts_with("joint_torque: expected "));
    let odd = Arrays { theta: &case.theta[1..], ..good };
    assert!(run(Component::Torque, &odd, 0).starts_with("theta: expected a multiple of 3 values"));
    // The joint force contributions read as torque contributions have the wrong size.
    let wrong = arrays_of(&case, &tot, &con, Component::ForceX, true);
    assert!(run(Component::Torque, &wrong, 0).starts_with("joint_torque_contributions: expected "));
    // Joint numbers outside the chain's 1..=3, at either end.
    for bad in [0, 4] {
        let joints = [bad, 2];
        let outside = Arrays { joints: &joints, ..good };
        assert_eq!(
            run(Component::Torque, &outside, 0),
            format!("joints: expected joint numbers in 1..=3, found {bad}")
        );
    }
    // A short total is named as the output each component's total is read from.
    for (c, total) in [
        (Component::Torque, Output::JointTorque),
        (Component::MuscleTorque, Output::MuscleTorque),
        (Component::ForceX, Output::JointForce),
        (Component::Shear, Output::JointForce),
    ] {
        assert_eq!(c.total(), total, "{c:?}");
        let a = arrays_of(&case, &tot, &con, c, true);
        let short = Arrays { total: Some(&a.total.unwrap()[1..]), ..a };
        let e = run(c, &short, 0);
        // N = 4 samples, n = 3 links, J = 2 selected joints; a joint force has 2 values a joint.
        let (v, xy) = if total == Output::JointForce { (2, " x 2") } else { (1, "") };
        let found = short.total.unwrap().len();
        let name = total.name();
        assert_eq!(e, format!("{name}: expected {} values (samples x links{xy}), found {found} values", 4 * 3 * v));
        let selected = Arrays { totals: Totals::SelectedJoints, ..short };
        let e = run(c, &selected, 0);
        assert_eq!(e, format!("{name}: expected {} values (samples x joints{xy}), found {found} values", 4 * 2 * v));
    }
}

/// Which joint a name means: link k's name is joint k; the base's name and unknown names are
/// rejected, as are numbers outside 1..=n, with the messages the Python package shows.
#[test]
fn a_link_name_means_the_joint_at_its_proximal_end() {
    let chain = Chain::new(ChainSpec {
        links: vec![
            Link::new("thigh", 0.4, 7.0, [0.2, 0.0], 0.1),
            Link::new("shank", 0.4, 3.0, [0.2, 0.0], 0.04),
            Link::new("foot", 0.2, 1.0, [0.1, 0.0], 0.01),
        ],
        base: Base::new("pelvis", 10.0, [0.0, 0.0]),
        ..Default::default()
    })
    .unwrap();
    for (k, name) in ["thigh", "shank", "foot"].into_iter().enumerate() {
        assert_eq!(chain.joint_index("joint", name), Ok(k + 1));
        assert_eq!(chain.joint_number("joint", k as i64 + 1), Ok(k + 1));
    }
    let expected = r#"expected a joint number in 1..=3 or a link name in ["thigh", "shank", "foot"] (link k: joint k)"#;
    let message = |e: jointload::Error| {
        assert_eq!(e.kind(), jointload::ErrorKind::Input);
        e.to_string()
    };
    assert_eq!(
        message(chain.joint_index("joint", "pelvis").unwrap_err()),
        format!(r#"joint: {expected}, found "pelvis" (the base: no joint is proximal to it)"#)
    );
    assert_eq!(
        message(chain.joint_index("joints", "tibia").unwrap_err()),
        format!(r#"joints: {expected}, found "tibia""#)
    );
    for k in [0, 4, -1, i64::MAX, i64::MIN] {
        assert_eq!(message(chain.joint_number("joints", k).unwrap_err()), format!("joints: {expected}, found {k}"));
    }
}

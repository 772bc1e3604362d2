//! Unique contributions: they add up to the totals, each one equals the whole evaluation with
//! only its source switched on, and the sources that cannot act on an output are exact zeros.

// Loops over body and joint numbers read like the paper's sums.
#![allow(clippy::needless_range_loop)]

use jointload::{
    contributions, inverse_dynamics, Chain, Contact, Contributions, Formulation, Options, Outputs, Parallelism, Source,
};
use jointload_suite::{arb_case, Case};
use proptest::prelude::*;

fn opts(formulation: Formulation) -> Options {
    Options { formulation, parallelism: Parallelism::Sequential }
}

fn both(case: &Case, f: Formulation) -> (Outputs, Contributions) {
    let o = opts(f);
    (
        inverse_dynamics(&case.chain, &case.inputs(), &o).unwrap(),
        contributions(&case.chain, &case.inputs(), &o, None).unwrap(),
    )
}

/// `case` with only `source` switched on, evaluated by the totals engine.
fn alone(case: &Case, source: Source, f: Formulation) -> Outputs {
    let x = only(case, source);
    inverse_dynamics(&x.chain, &x.inputs(), &opts(f)).unwrap()
}

/// `case` with only `source` switched on. A weight is replaced by the same force applied as
/// a contact at the centre of mass under zero gravity, so every source can be isolated.
fn only(case: &Case, source: Source) -> Case {
    let ch = &case.chain;
    let (n, m, c) = (ch.n_links(), ch.n_muscles(), ch.n_contacts());
    let mut spec = ch.spec().clone();
    spec.gravity = [0.0, 0.0];
    spec.contacts.push(Contact::new("__weight", 0, [0.0, 0.0]));
    let mut x = case.clone();
    let big_n = case.n_samples;
    x.theta_dot.iter_mut().for_each(|v| *v = 0.0);
    x.theta_ddot.iter_mut().for_each(|v| *v = 0.0);
    x.muscle_forces.iter_mut().for_each(|v| *v = 0.0);
    let mut forces = vec![0.0; big_n * (c + 1) * 2];
    let mut moments = vec![0.0; big_n * (c + 1)];
    let mut points: Vec<f64> = (0..big_n)
        .flat_map(|s| {
            (0..c)
                .flat_map(move |ci| match &case.contact_points {
                    Some(p) => [p[2 * (s * c + ci)], p[2 * (s * c + ci) + 1]],
                    None => ch.contact_points()[ci],
                })
                .chain([0.0, 0.0])
        })
        .collect();
    x.base_acceleration = None;
    match source {
        Source::Gravity(b) => {
            spec.contacts[c].link = b.into();
            let g = ch.gravity();
            for s in 0..big_n {
                forces[2 * (s * (c + 1) + c)] = ch.masses()[b] * g[0];
                forces[2 * (s * (c + 1) + c) + 1] = ch.masses()[b] * g[1];
                points[2 * (s * (c + 1) + c)] = ch.coms()[b][0];
                points[2 * (s * (c + 1) + c) + 1] = ch.coms()[b][1];
            }
        }
        Source::Contact(ci) => {
            for s in 0..big_n {
                for d in 0..2 {
                    forces[2 * (s * (c + 1) + ci) + d] = case.contact_forces[2 * (s * c + ci) + d];
                }
                moments[s * (c + 1) + ci] = case.contact_moments[s * c + ci];
            }
        }
        Source::Muscle(mi) => {
            for s in 0..big_n {
                x.muscle_forces[s * m + mi] = case.muscle_forces[s * m + mi];
            }
        }
        Source::AngularAcceleration(i) => {
            for s in 0..big_n {
                x.theta_ddot[s * n + i - 1] = case.theta_ddot[s * n + i - 1];
            }
        }
        Source::AngularVelocity(i) => {
            for s in 0..big_n {
                x.theta_dot[s * n + i - 1] = case.theta_dot[s * n + i - 1];
            }
        }
        Source::BaseAcceleration => x.base_acceleration = case.base_acceleration.clone(),
        Source::JointTorque(_) => unreachable!("inverse dynamics has no applied-torque source"),
    }
    x.chain = Chain::new(spec).unwrap();
    x.contact_forces = forces;
    x.contact_moments = moments;
    x.contact_points = Some(points);
    x
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Σ over sources = total, for joint torque, joint force and muscle torque, to 1e-12 of the
    /// magnitudes summed.
    #[test]
    fn contributions_sum_to_the_totals(case in arb_case(10, 2)) {
        let n = case.chain.n_links();
        let m = case.chain.n_muscles();
        for f in [Formulation::Distal, Formulation::Proximal] {
            let (tot, con) = both(&case, f);
            let s_count = con.sources.len();
            for s in 0..case.n_samples {
                for k in 0..n {
                    let row = |j: usize| (s * n + k) * s_count + j;
                    let check = |parts: &mut dyn Iterator<Item = f64>, total: f64| -> Result<(), TestCaseError> {
                        let (mut sum, mut mag) = (0.0, total.abs());
                        for p in parts { sum += p; mag += p.abs(); }
                        prop_assert!((sum - total).abs() <= 1e-12 * mag.max(1e-300), "{} vs {} (mag {}, {:?}, joint {})", sum, total, mag, f, k + 1);
                        Ok(())
                    };
                    check(&mut (0..s_count).map(|j| con.joint_torque[row(j)]), tot.joint_torque[s * n + k])?;
                    for d in 0..2 {
                        check(&mut (0..s_count).map(|j| con.joint_force[2 * row(j) + d]), tot.joint_force[2 * (s * n + k) + d])?;
                    }
                    check(&mut (0..m).map(|j| con.muscle_torque[(s * n + k) * m + j]), tot.muscle_torque[s * n + k])?;
                }
            }
        }
    }

    /// Each contribution equals the whole evaluation with only that source switched on.
    #[test]
    fn each_contribution_is_the_evaluation_with_only_its_source(case in arb_case(6, 1)) {
        let n = case.chain.n_links();
        for f in [Formulation::Distal, Formulation::Proximal] {
            let (_, con) = both(&case, f);
            let s_count = con.sources.len();
            for (j, &src) in con.sources.iter().enumerate() {
                let one = alone(&case, src, f);
                for k in 0..n {
                    let scale = 1e-10 * (1.0 + one.joint_torque.iter().chain(&one.joint_force).fold(0.0f64, |a, b| a.max(b.abs())));
                    let t = con.joint_torque[k * s_count + j];
                    prop_assert!((t - one.joint_torque[k]).abs() <= scale, "{:?} joint {}: {} vs {}", src, k + 1, t, one.joint_torque[k]);
                    for d in 0..2 {
                        let v = con.joint_force[2 * (k * s_count + j) + d];
                        prop_assert!((v - one.joint_force[2 * k + d]).abs() <= scale, "{:?} joint {}: {} vs {}", src, k + 1, v, one.joint_force[2 * k + d]);
                    }
                    if let Source::Muscle(mi) = src {
                        let v = con.muscle_torque[k * case.chain.n_muscles() + mi];
                        prop_assert!((v - one.muscle_torque[k]).abs() <= scale);
                    }
                }
            }
        }
    }

    /// Each contribution equals the literal equations of the paper (Eqs. 9 and 23 distal,
    /// 10 and 24 proximal, 22 for the muscle torque) with only that source switched on.
    #[test]
    fn each_contribution_is_the_paper_equation_with_only_its_source(case in arb_case(5, 1)) {
        use jointload::paper::{eq09, eq10, eq22, eq23, eq24, Sample, State};
        let n = case.chain.n_links();
        for f in [Formulation::Distal, Formulation::Proximal] {
            let (_, con) = both(&case, f);
            let s_count = con.sources.len();
            for (j, &src) in con.sources.iter().enumerate() {
                let x = only(&case, src);
                let inputs = x.inputs();
                let st = State::new(&x.chain, &Sample::from_batch(&x.chain, &inputs, 0).unwrap()).unwrap();
                for k in 1..=n {
                    let (tau, phi) = match f {
                        Formulation::Distal => (eq23(&st, k), eq09(&st, k - 1)),
                        Formulation::Proximal => (eq24(&st, k), eq10(&st, k - 1)),
                    };
                    let scale = 1e-10 * (1.0 + tau.abs() + phi.norm());
                    let t = con.joint_torque[(k - 1) * s_count + j];
                    prop_assert!((t - tau).abs() <= scale, "{:?} joint {}: {} vs {}", src, k, t, tau);
                    for d in 0..2 {
                        let v = con.joint_force[2 * ((k - 1) * s_count + j) + d];
                        prop_assert!((v - phi[d]).abs() <= scale, "{:?} joint {}: {} vs {}", src, k, v, phi[d]);
                    }
                    if let Source::Muscle(mi) = src {
                        let v = con.muscle_torque[(k - 1) * case.chain.n_muscles() + mi];
                        let e = eq22(&st, k);
                        prop_assert!((v - e).abs() <= 1e-10 * (1.0 + e.abs()), "muscle {} joint {}: {} vs {}", mi, k, v, e);
                    }
                }
            }
        }
    }

    /// Sources that cannot act on an output are exactly 0.0.
    #[test]
    fn sources_that_cannot_act_are_exact_zeros(case in arb_case(10, 2)) {
        let ch = &case.chain;
        let n = ch.n_links();
        let m = ch.n_muscles();
        for f in [Formulation::Distal, Formulation::Proximal] {
            let (_, con) = both(&case, f);
            let s_count = con.sources.len();
            for s in 0..case.n_samples {
                for k in 1..=n {
                    for (j, src) in con.sources.iter().enumerate() {
                        let at = (s * n + k - 1) * s_count + j;
                        let (tau, fx, fy) = (con.joint_torque[at], con.joint_force[2 * at], con.joint_force[2 * at + 1]);
                        // The body a weight or contact acts on.
                        let body = match *src {
                            Source::Gravity(b) => Some(b),
                            Source::Contact(c) => Some(ch.contact_bodies()[c]),
                            _ => None,
                        };
                        match (*src, f) {
                            (Source::Muscle(mi), _) => {
                                prop_assert_eq!(tau, 0.0);
                                if !ch.muscles()[mi].spans(k) {
                                    prop_assert_eq!((fx, fy), (0.0, 0.0));
                                    prop_assert_eq!(con.muscle_torque[(s * n + k - 1) * m + mi], 0.0);
                                }
                            }
                            (_, Formulation::Distal) if body.is_some_and(|b| b < k) => {
                                prop_assert_eq!((tau, fx, fy), (0.0, 0.0, 0.0));
                            }
                            (_, Formulation::Proximal) if body.is_some_and(|b| b >= k) => {
                                prop_assert_eq!((fx, fy), (0.0, 0.0));
                            }
                            (Source::AngularAcceleration(i) | Source::AngularVelocity(i), Formulation::Proximal) if i >= k => {
                                prop_assert_eq!((fx, fy), (0.0, 0.0));
                            }
                            _ => {}
                        }
                    }
                }
            }
        }
    }

    /// A subset of joints gives exactly the rows of the full evaluation; threads change nothing.
    #[test]
    fn joint_subsets_and_threads_give_the_same_entries(case in arb_case(8, 300), pick in any::<prop::sample::Index>()) {
        let n = case.chain.n_links();
        let k = pick.index(n) + 1;
        let o = opts(Formulation::Distal);
        let full = contributions(&case.chain, &case.inputs(), &o, None).unwrap();
        let sub = contributions(&case.chain, &case.inputs(), &o, Some(&[k])).unwrap();
        let s_count = full.sources.len();
        for s in 0..case.n_samples {
            prop_assert_eq!(&sub.joint_torque[s * s_count..(s + 1) * s_count], &full.joint_torque[(s * n + k - 1) * s_count..(s * n + k) * s_count]);
        }
        let par = contributions(&case.chain, &case.inputs(), &Options { parallelism: Parallelism::Threads(2), ..o }, None).unwrap();
        prop_assert_eq!(par, full);
    }
}

#[test]
fn source_labels_follow_the_documented_order() {
    let case = jointload_suite::seeded_case(2, 1, true, 3);
    let labels = jointload::source_labels(&case.chain);
    assert_eq!(
        labels,
        [
            "gravity:base",
            "gravity:link1",
            "gravity:link2",
            "contact:c1",
            "contact:c2",
            "muscle:m0",
            "muscle:m1",
            "angular_acceleration:link1",
            "angular_acceleration:link2",
            "angular_velocity:link1",
            "angular_velocity:link2",
            "base_acceleration"
        ]
    );
    let e = contributions(&case.chain, &case.inputs(), &Options::default(), Some(&[3])).unwrap_err();
    assert_eq!(e.to_string(), "joints: expected joint numbers in 1..=2, found 3");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// Resolved in a link frame, the sources' (compression, shear) still add up to the
    /// resolved total; the resolution keeps the force's length, and on a link lying along +X
    /// (distal side) compression is the force on it along X.
    #[test]
    fn link_frame_contributions_sum_to_link_frame_totals(case in arb_case(8, 2), alpha in -0.5f64..0.5) {
        use jointload::frames::{resolve_joint_forces, Side};
        let ch = &case.chain;
        let n = ch.n_links();
        let (tot, con) = both(&case, Formulation::Distal);
        let s_count = con.sources.len();
        let joints: Vec<usize> = (1..=n).collect();
        let angles = vec![alpha; n];
        for side in [Side::Distal, Side::Proximal] {
            let mut t = vec![0.0; tot.joint_force.len()];
            resolve_joint_forces(ch, &case.theta, &joints, 1, &tot.joint_force, side, Some(&angles), &mut t).unwrap();
            let mut c = vec![0.0; con.joint_force.len()];
            resolve_joint_forces(ch, &case.theta, &joints, s_count, &con.joint_force, side, Some(&angles), &mut c).unwrap();
            for row in 0..case.n_samples * n {
                for d in 0..2 {
                    let parts = (0..s_count).map(|j| c[2 * (row * s_count + j) + d]);
                    let mag: f64 = parts.clone().map(f64::abs).sum::<f64>() + t[2 * row + d].abs();
                    let sum: f64 = parts.sum();
                    prop_assert!((sum - t[2 * row + d]).abs() <= 1e-12 * mag.max(1e-300));
                }
                let (fx, fy) = (tot.joint_force[2 * row], tot.joint_force[2 * row + 1]);
                prop_assert!((t[2 * row].hypot(t[2 * row + 1]) - fx.hypot(fy)).abs() <= 1e-12 * fx.hypot(fy).max(1.0));
            }
        }
        // A frame along +X: link angle + frame angle = 0.
        let theta0: Vec<f64> = (0..case.n_samples * n).map(|_| -alpha).collect();
        let mut t = vec![0.0; tot.joint_force.len()];
        resolve_joint_forces(ch, &theta0, &joints, 1, &tot.joint_force, Side::Distal, Some(&angles), &mut t).unwrap();
        for row in 0..case.n_samples * n {
            // On the distal link the force is −Φ; its x component pushes along the link.
            prop_assert!((t[2 * row] + tot.joint_force[2 * row]).abs() <= 1e-12 * tot.joint_force[2 * row].abs().max(1.0));
            prop_assert!((t[2 * row + 1] + tot.joint_force[2 * row + 1]).abs() <= 1e-12 * tot.joint_force[2 * row + 1].abs().max(1.0));
        }
    }
}

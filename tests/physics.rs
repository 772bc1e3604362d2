//! The engine's outputs against the physics, with oracles that do not use the paper's
//! closed forms: Newton's laws for every distal (and proximal) sub-chain with accelerations
//! obtained by differentiating positions numerically, the virtual-work moment of each
//! muscle, and the equivalence of a base acceleration with a change of gravity.

// Loops over body and joint numbers read like the paper's sums.
#![allow(clippy::needless_range_loop)]

use jointload::{inverse_dynamics, Chain, ChainSpec, Formulation, Inputs, Link, Options, Outputs, Parallelism};
use jointload_suite::{arb_case, Case};
use proptest::prelude::*;

type P = [f64; 2];

fn add(a: P, b: P) -> P {
    [a[0] + b[0], a[1] + b[1]]
}
fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}
fn scale(a: P, s: f64) -> P {
    [a[0] * s, a[1] * s]
}
fn cross(a: P, b: P) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Joint positions `J_1..=J_{n+1}` (index 0 unused, `J_1` at the origin) for absolute angles.
fn joints(chain: &Chain, theta: &[f64]) -> Vec<P> {
    let n = chain.n_links();
    let mut j = vec![[0.0; 2]; n + 2];
    for i in 1..=n {
        let u = [theta[i - 1].cos(), theta[i - 1].sin()];
        j[i + 1] = add(j[i], scale(u, chain.lengths()[i]));
    }
    j
}

/// World position of point `p` of body `b`.
fn world(chain: &Chain, theta: &[f64], b: usize, p: P) -> P {
    if b == 0 {
        return p;
    }
    let j = joints(chain, theta);
    let (s, c) = theta[b - 1].sin_cos();
    add(j[b], [c * p[0] - s * p[1], s * p[0] + c * p[1]])
}

/// Second time derivative at t = 0 of `f(θ + θ̇ t + θ̈ t²/2)`, by central differences with one
/// Richardson step (error O(h⁴)).
fn second_derivative(f: impl Fn(&[f64]) -> P, th: &[f64], thd: &[f64], thdd: &[f64]) -> P {
    let at = |t: f64| -> P {
        let q: Vec<f64> = (0..th.len()).map(|i| th[i] + thd[i] * t + 0.5 * thdd[i] * t * t).collect();
        f(&q)
    };
    let d2 = |h: f64| -> P {
        let (a, b, c) = (at(h), at(0.0), at(-h));
        [(a[0] - 2.0 * b[0] + c[0]) / (h * h), (a[1] - 2.0 * b[1] + c[1]) / (h * h)]
    };
    let (h1, h2) = (2e-3, 1e-3);
    let (a1, a2) = (d2(h1), d2(h2));
    [(4.0 * a2[0] - a1[0]) / 3.0, (4.0 * a2[1] - a1[1]) / 3.0]
}

/// Per-sample views into a case.
struct Sample<'a> {
    th: &'a [f64],
    thd: &'a [f64],
    thdd: &'a [f64],
    tension: &'a [f64],
    force: &'a [f64],
    moment: &'a [f64],
    point: Option<&'a [f64]>,
    base_acc: P,
}

fn sample(case: &Case, s: usize) -> Sample<'_> {
    let ch = &case.chain;
    let (n, m, c) = (ch.n_links(), ch.n_muscles(), ch.n_contacts());
    Sample {
        th: &case.theta[s * n..(s + 1) * n],
        thd: &case.theta_dot[s * n..(s + 1) * n],
        thdd: &case.theta_ddot[s * n..(s + 1) * n],
        tension: &case.muscle_forces[s * m..(s + 1) * m],
        force: &case.contact_forces[s * 2 * c..(s + 1) * 2 * c],
        moment: &case.contact_moments[s * c..(s + 1) * c],
        point: case.contact_points.as_ref().map(|p| &p[s * 2 * c..(s + 1) * 2 * c]),
        base_acc: case.base_acceleration.as_ref().map_or([0.0, 0.0], |a| [a[2 * s], a[2 * s + 1]]),
    }
}

/// Every external force on the bodies, as (body, world point, force, free moment), with the
/// muscles as equal and opposite pairs along their lines. Gravity is the chain's own (the
/// inertial frame is used with the base acceleration added to every acceleration).
fn loads(chain: &Chain, x: &Sample<'_>, with_muscles: bool) -> Vec<(usize, P, P, f64)> {
    let mut out = Vec::new();
    let n = chain.n_links();
    let g = chain.gravity();
    for b in 1..=n {
        out.push((b, world(chain, x.th, b, chain.coms()[b]), scale(g, chain.masses()[b]), 0.0));
    }
    for c in 0..chain.n_contacts() {
        let b = chain.contact_bodies()[c];
        let p = x.point.map_or(chain.contact_points()[c], |p| [p[2 * c], p[2 * c + 1]]);
        out.push((b, world(chain, x.th, b, p), [x.force[2 * c], x.force[2 * c + 1]], x.moment[c]));
    }
    if with_muscles {
        for (mi, mu) in chain.muscles().iter().enumerate() {
            let a = world(chain, x.th, mu.proximal, mu.proximal_point);
            let b = world(chain, x.th, mu.distal, mu.distal_point);
            let d = sub(a, b);
            let len = d[0].hypot(d[1]);
            let f = scale(d, x.tension[mi] / len);
            out.push((mu.distal, b, f, 0.0));
            out.push((mu.proximal, a, scale(f, -1.0), 0.0));
        }
    }
    out
}

/// Inertial acceleration of the centre of mass of link `i`.
fn com_acc(chain: &Chain, x: &Sample<'_>, i: usize) -> P {
    let c = chain.coms()[i];
    add(second_derivative(|q| world(chain, q, i, c), x.th, x.thd, x.thdd), x.base_acc)
}

fn close(a: f64, b: f64, scale: f64, what: &str) -> Result<(), TestCaseError> {
    prop_assert!((a - b).abs() <= 1e-6 * scale, "{what}: {a} vs {b} (scale {scale})");
    Ok(())
}

fn run(case: &Case, formulation: Formulation) -> Outputs {
    inverse_dynamics(&case.chain, &case.inputs(), &Options { formulation, parallelism: Parallelism::Sequential })
        .unwrap()
}

/// A typical magnitude of the loads and inertial forces in a case, for tolerances.
fn magnitude(case: &Case) -> f64 {
    let m: f64 = case.chain.masses().iter().sum();
    let f = case.contact_forces.iter().chain(&case.muscle_forces).fold(0.0f64, |a, b| a.max(b.abs()));
    let c = case.contact_moments.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    (m * 100.0 + f * (case.chain.n_contacts() + case.chain.n_muscles()) as f64) * case.chain.n_links() as f64
        + c * case.chain.n_contacts() as f64
        + 1.0
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Links k..n, cut free at J_k: the external forces plus the force of body k−1 on link k
    /// (−Φ_{k−1,k}) equal Σ m a_C, and the external moments about J_k plus the required
    /// torque τ_k equal the rate of change of angular momentum about J_k.
    #[test]
    fn newton_holds_for_every_distal_sub_chain(case in arb_case(8, 2)) {
        let ch = &case.chain;
        let n = ch.n_links();
        let out = run(&case, Formulation::Distal);
        let tol = magnitude(&case);
        for s in 0..case.n_samples {
            let x = sample(&case, s);
            let j = joints(ch, x.th);
            let acc: Vec<P> = (0..=n).map(|i| if i == 0 { x.base_acc } else { com_acc(ch, &x, i) }).collect();
            for k in 1..=n {
                // Inertial side.
                let mut ma = [0.0; 2];
                let mut dl = 0.0;
                for i in k..=n {
                    let c = world(ch, x.th, i, ch.coms()[i]);
                    let f = scale(acc[i], ch.masses()[i]);
                    ma = add(ma, f);
                    dl += ch.inertias()[i] * x.thdd[i - 1] + cross(sub(c, j[k]), f);
                }
                for with_muscles in [false, true] {
                    let mut f = [0.0; 2];
                    let mut mo = 0.0;
                    for (b, p, force, free) in loads(ch, &x, with_muscles) {
                        if b >= k {
                            f = add(f, force);
                            mo += cross(sub(p, j[k]), force) + free;
                        }
                    }
                    let t = s * n + k - 1;
                    // With every muscle force applied, the joint carries the full joint force
                    // and the actuators only the residual torque; without them, the
                    // intersegmental force and the full required torque.
                    let (phi, tau) = if with_muscles {
                        ([out.joint_force[2 * t], out.joint_force[2 * t + 1]], out.residual_torque[t])
                    } else {
                        ([out.intersegmental_force[2 * t], out.intersegmental_force[2 * t + 1]], out.joint_torque[t])
                    };
                    close(f[0] - phi[0], ma[0], tol, "force x")?;
                    close(f[1] - phi[1], ma[1], tol, "force y")?;
                    close(mo + tau, dl, tol, "moment about J_k")?;
                }
            }
        }
    }

    /// Bodies 0..k−1, cut free at J_k: their external forces plus Φ_{k−1,k} (proximal form)
    /// equal Σ m a_C, the base moving with the base acceleration.
    #[test]
    fn newton_holds_for_every_proximal_sub_chain(case in arb_case(8, 2)) {
        let ch = &case.chain;
        let n = ch.n_links();
        let out = run(&case, Formulation::Proximal);
        let tol = magnitude(&case);
        for s in 0..case.n_samples {
            let x = sample(&case, s);
            let mut lds = loads(ch, &x, true);
            lds.push((0, ch.coms()[0], scale(ch.gravity(), ch.masses()[0]), 0.0));
            for k in 1..=n {
                let mut ma = [0.0; 2];
                for i in 0..k {
                    let a = if i == 0 { x.base_acc } else { com_acc(ch, &x, i) };
                    ma = add(ma, scale(a, ch.masses()[i]));
                }
                let mut f = [0.0; 2];
                for (b, _, force, _) in &lds {
                    if *b < k {
                        f = add(f, *force);
                    }
                }
                let t = s * n + k - 1;
                close(f[0] + out.joint_force[2 * t], ma[0], tol, "force x")?;
                close(f[1] + out.joint_force[2 * t + 1], ma[1], tol, "force y")?;
            }
        }
    }

    /// Eq. (22) is the moment a muscle's tension does on the links distal to joint k:
    /// τ_k = −T ∂L/∂α_k, with α_k the relative angle at joint k (turning links k..n together).
    #[test]
    fn eq22_equals_virtual_work_of_each_muscle(case in arb_case(8, 1)) {
        let ch = &case.chain;
        let n = ch.n_links();
        let x = sample(&case, 0);
        for (mi, mu) in ch.muscles().iter().enumerate() {
            let mut t = vec![0.0; ch.n_muscles()];
            t[mi] = 100.0;
            let inputs = Inputs::new(x.th, x.thd, x.thdd).muscle_forces(&t);
            let out = inverse_dynamics(ch, &inputs, &Options::default()).unwrap();
            let length = |q: &[f64]| {
                let d = sub(world(ch, q, mu.proximal, mu.proximal_point), world(ch, q, mu.distal, mu.distal_point));
                d[0].hypot(d[1])
            };
            for k in 1..=n {
                let turned = |h: f64| {
                    let q: Vec<f64> = (0..n).map(|i| if i + 1 >= k { x.th[i] + h } else { x.th[i] }).collect();
                    length(&q)
                };
                let d1 = |h: f64| (turned(h) - turned(-h)) / (2.0 * h);
                // Steps of 1e-4 and 2e-4 rad left a truncation error of 1.8e-5 m on one random
                // case (kept in the regressions file); these leave under 1e-6 m.
                let dl = (4.0 * d1(2e-5) - d1(4e-5)) / 3.0;
                close(out.muscle_torque[k - 1], -100.0 * dl, 100.0, "virtual work")?;
                if !mu.spans(k) {
                    prop_assert!(out.muscle_torque[k - 1].abs() < 1e-9);
                }
            }
        }
    }

    /// Adding a muscle that does not span joint k changes neither the joint force nor the
    /// muscle torque at joint k (the paper's static-case remark), nor any required torque.
    #[test]
    fn a_muscle_not_spanning_a_joint_leaves_its_loads_unchanged(case in arb_case(8, 2)) {
        let ch = &case.chain;
        let n = ch.n_links();
        let m = ch.n_muscles();
        let base = run(&case, Formulation::Distal);
        for mi in 0..m {
            let mut alone = case.clone();
            for s in 0..case.n_samples {
                alone.muscle_forces[s * m + mi] = 0.0;
            }
            let without = run(&alone, Formulation::Distal);
            let mu = &ch.muscles()[mi];
            for s in 0..case.n_samples {
                for k in 1..=n {
                    let t = s * n + k - 1;
                    prop_assert_eq!(base.joint_torque[t], without.joint_torque[t]);
                    if !mu.spans(k) {
                        // Unchanged to the last bit: the muscle never touches the joint.
                        prop_assert_eq!(&base.joint_force[2 * t..2 * t + 2], &without.joint_force[2 * t..2 * t + 2]);
                        prop_assert_eq!(base.muscle_torque[t], without.muscle_torque[t]);
                    }
                }
            }
        }
    }

    /// A base acceleration a is the same as gravity g − a with a fixed base.
    #[test]
    fn base_acceleration_equals_gravity_minus_acceleration(case in arb_case(8, 3), a in (-8.0f64..8.0, -8.0f64..8.0)) {
        let mut moving = case.clone();
        moving.base_acceleration = Some((0..case.n_samples).flat_map(|_| [a.0, a.1]).collect());
        let mut spec = case.chain.spec().clone();
        spec.gravity = [spec.gravity[0] - a.0, spec.gravity[1] - a.1];
        let mut fixed = case.clone();
        fixed.chain = Chain::new(spec).unwrap();
        fixed.base_acceleration = None;
        for f in [Formulation::Distal, Formulation::Proximal] {
            let x = run(&moving, f);
            let y = run(&fixed, f);
            let tol = 1e-12 * magnitude(&case);
            for (u, v) in x.joint_torque.iter().zip(&y.joint_torque).chain(x.joint_force.iter().zip(&y.joint_force)) {
                prop_assert!((u - v).abs() <= tol, "{} vs {}", u, v);
            }
        }
    }

    /// Threads change nothing: every output is bit-identical to the sequential run.
    #[test]
    fn threads_give_bit_identical_results(case in arb_case(6, 1100)) {
        let seq = run(&case, Formulation::Distal);
        for p in [Parallelism::Threads(2), Parallelism::Threads(3), Parallelism::AllCores] {
            let par = inverse_dynamics(&case.chain, &case.inputs(), &Options { formulation: Formulation::Distal, parallelism: p }).unwrap();
            prop_assert_eq!(&par, &seq);
        }
    }
}

/// NaN in one sample's kinematics or loads makes that sample's outputs NaN and leaves every
/// other sample bit-identical.
#[test]
fn nan_in_one_sample_stays_in_that_sample() {
    let case = jointload_suite::seeded_case(5, 1500, true, 7);
    let clean = run(&case, Formulation::Distal);
    let n = case.chain.n_links();
    for (which, s) in [(0, 3usize), (1, 700), (2, 1499), (3, 1000), (4, 5), (5, 6)] {
        let mut bad = case.clone();
        match which {
            0 => bad.theta[s * n + 2] = f64::NAN,
            1 => bad.theta_dot[s * n] = f64::INFINITY,
            2 => bad.contact_forces[s * 2 * n + 1] = f64::NAN,
            3 => bad.muscle_forces[s * bad.chain.n_muscles()] = f64::NAN,
            4 => bad.theta_ddot[s * n + 1] = f64::NEG_INFINITY,
            _ => bad.contact_moments[s * n] = f64::INFINITY,
        }
        for p in [Parallelism::Sequential, Parallelism::Threads(2)] {
            let out = inverse_dynamics(
                &bad.chain,
                &bad.inputs(),
                &Options { formulation: Formulation::Distal, parallelism: p },
            )
            .unwrap();
            let o = Options { formulation: Formulation::Distal, parallelism: p };
            let mut scalar = Outputs::zeros(case.n_samples, n);
            jointload::inverse_dynamics_scalar_into(&bad.chain, &bad.inputs(), &o, scalar.as_mut()).unwrap();
            let con = jointload::contributions(&bad.chain, &bad.inputs(), &o, None).unwrap();
            let clean_con = jointload::contributions(&case.chain, &case.inputs(), &o, None).unwrap();
            let per = n * con.sources.len();
            for t in 0..case.n_samples {
                let r = |c: &jointload::Contributions| c.joint_torque[t * per..(t + 1) * per].to_vec();
                if t == s {
                    assert!(r(&con).iter().all(|x| x.is_nan()), "contributions of sample {s} should be NaN");
                    assert!(scalar.joint_force[2 * t * n..2 * (t + 1) * n].iter().all(|x| x.is_nan()));
                } else {
                    assert_eq!(r(&con), r(&clean_con), "contributions of sample {t} changed");
                }
            }
            for t in 0..case.n_samples {
                let row = |o: &Outputs| o.joint_force[2 * t * n..2 * (t + 1) * n].to_vec();
                if t == s {
                    // Every output of that sample is NaN (an infinity does not come out as ±∞).
                    let every = [
                        &out.joint_torque[t * n..(t + 1) * n],
                        &out.joint_force[2 * t * n..2 * (t + 1) * n],
                        &out.spanning_muscle_force[2 * t * n..2 * (t + 1) * n],
                        &out.intersegmental_force[2 * t * n..2 * (t + 1) * n],
                        &out.muscle_torque[t * n..(t + 1) * n],
                        &out.residual_torque[t * n..(t + 1) * n],
                        &out.force_residual[2 * t..2 * t + 2],
                        &out.com_acceleration[2 * t * n..2 * (t + 1) * n],
                    ];
                    assert!(every.iter().all(|r| r.iter().all(|x| x.is_nan())), "sample {s} should be NaN: {every:?}");
                } else {
                    assert_eq!(row(&out), row(&clean), "sample {t} changed");
                    assert_eq!(out.joint_torque[t * n..(t + 1) * n], clean.joint_torque[t * n..(t + 1) * n]);
                }
            }
        }
    }
}

/// `Options::with_formulation` selects that formulation with the default threads: its
/// proximal joint forces are the distal ones minus the force residual (Eq. 10 − Eq. 9 = −E,
/// a chain not in force balance), where the distal options give the distal ones.
#[test]
fn with_formulation_selects_the_formulation() {
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("a", 0.5, 2.0, [0.25, 0.0], 0.04), Link::new("b", 0.4, 1.0, [0.2, 0.01], 0.02)],
        ..Default::default()
    })
    .unwrap();
    let (th, thd, thdd) = ([0.1, 0.9], [0.5, 1.0], [1.0, -2.0]);
    let inputs = Inputs::new(&th, &thd, &thdd);
    for f in [Formulation::Distal, Formulation::Proximal] {
        assert_eq!(Options::with_formulation(f), Options { formulation: f, parallelism: Parallelism::default() });
    }
    let distal = inverse_dynamics(&chain, &inputs, &Options::with_formulation(Formulation::Distal)).unwrap();
    let proximal = inverse_dynamics(&chain, &inputs, &Options::with_formulation(Formulation::Proximal)).unwrap();
    let e = &distal.force_residual;
    assert!(e[0].abs() + e[1].abs() > 1.0, "the chain is out of balance: {e:?}");
    for k in 0..2 {
        for c in 0..2 {
            let (p, d) = (proximal.joint_force[k * 2 + c], distal.joint_force[k * 2 + c]);
            assert!((p - (d - e[c])).abs() <= 1e-12 * d.abs().max(1.0), "joint {}: {p} vs {d} - {}", k + 1, e[c]);
        }
    }
}

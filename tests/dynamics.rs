//! The mass matrix, moment arms and forward dynamics against oracles that do not share their
//! code: the kinetic energy summed from centre-of-mass velocities obtained by differentiating
//! positions numerically, inverse dynamics (a different composition of the stages: suffix
//! sums of body loads), the literal product Tᵀ M T, the virtual work of each muscle, and the
//! round trip inverse → forward dynamics.

#![allow(clippy::needless_range_loop)]

use jointload::dynamics::{forward_dynamics, mass_matrix, moment_arms, Coordinates};
use jointload::{inverse_dynamics, Chain, ChainSpec, Error, ErrorKind, Inputs, Link, Muscle, Options, Parallelism};
use jointload_suite::{arb_case, Case};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// The link positions of a workspace's angles, as the dynamics stages leave them: each link's
/// unit vector and its centre of mass's offset from the joint.
fn place<L: jointload::lanes::Lane>(ws: &mut jointload::stages::Workspace<L>, ch: &Chain) {
    jointload::stages::body_loads::positions(ws, ch);
    for i in 1..=ch.n_links() {
        ws.r[i] = jointload::stages::kinematics::offset(ws.u[i], ch.coms()[i]);
    }
}

type P = [f64; 2];

/// World position of point `p` of body `b` for absolute angles `theta` (body 0: the world).
fn world(chain: &Chain, theta: &[f64], b: usize, p: P) -> P {
    let mut j = [0.0, 0.0];
    for i in 1..b {
        j[0] += chain.lengths()[i] * theta[i - 1].cos();
        j[1] += chain.lengths()[i] * theta[i - 1].sin();
    }
    if b == 0 {
        return p;
    }
    let (s, c) = theta[b - 1].sin_cos();
    [j[0] + c * p[0] - s * p[1], j[1] + s * p[0] + c * p[1]]
}

fn matrix(m: &[f64], s: usize, n: usize) -> DMatrix<f64> {
    DMatrix::from_row_slice(n, n, &m[s * n * n..(s + 1) * n * n])
}

/// ½ Σ m_i |v_Ci|² + ½ Σ I_i θ̇_i², the velocities by central differences of the positions
/// along θ + θ̇ t (error O(h⁴) with a Richardson step).
fn kinetic_energy(chain: &Chain, th: &[f64], thd: &[f64]) -> f64 {
    let n = chain.n_links();
    let mut t = 0.0;
    for i in 1..=n {
        let c = |h: f64| {
            let q: Vec<f64> = (0..n).map(|k| th[k] + thd[k] * h).collect();
            world(chain, &q, i, chain.coms()[i])
        };
        let d1 = |h: f64, k: usize| (c(h)[k] - c(-h)[k]) / (2.0 * h);
        let v = [0, 1].map(|k| (4.0 * d1(1e-4, k) - d1(2e-4, k)) / 3.0);
        t += 0.5 * chain.masses()[i] * (v[0] * v[0] + v[1] * v[1]) + 0.5 * chain.inertias()[i] * thd[i - 1].powi(2);
    }
    t
}

/// Q_k = τ_k − τ_{k+1} (τ_{n+1} = 0).
fn generalised(tau: &[f64]) -> Vec<f64> {
    (0..tau.len()).map(|k| tau[k] - tau.get(k + 1).copied().unwrap_or(0.0)).collect()
}

/// The largest |x| of a slice, at least 1.
fn scale(v: &[f64]) -> f64 {
    v.iter().fold(1.0f64, |a, x| a.max(x.abs()))
}

/// Whether every link of the chain has rotational inertia about its joint of at least
/// `floor` (kg·m²): the chains whose mass matrix is well enough conditioned to compare
/// accelerations to 1e-10.
fn well_conditioned(chain: &Chain, floor: f64) -> bool {
    (1..=chain.n_links()).all(|i| {
        let [x, y] = chain.coms()[i];
        chain.inertias()[i] + chain.masses()[i] * (x * x + y * y) >= floor
    })
}

fn seq() -> Parallelism {
    Parallelism::Sequential
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// M is symmetric positive definite, and ½ θ̇ᵀ M θ̇ is the kinetic energy summed from
    /// every link's centre-of-mass velocity and spin.
    #[test]
    fn mass_matrix_is_the_matrix_of_the_kinetic_energy(case in arb_case(8, 3)) {
        let ch = &case.chain;
        let n = ch.n_links();
        prop_assume!(well_conditioned(ch, 1e-6));
        let m = mass_matrix(ch, &case.theta, Coordinates::Absolute, seq()).unwrap();
        for s in 0..case.n_samples {
            let a = matrix(&m, s, n);
            for j in 0..n {
                for k in 0..n {
                    prop_assert_eq!(a[(j, k)], a[(k, j)]);
                }
            }
            prop_assert!(a.clone().cholesky().is_some(), "not positive definite: {}", a);
            let (th, thd) = (&case.theta[s * n..(s + 1) * n], &case.theta_dot[s * n..(s + 1) * n]);
            let v = nalgebra::DVector::from_column_slice(thd);
            let energy = 0.5 * (v.transpose() * &a * &v)[(0, 0)];
            let oracle = kinetic_energy(ch, th, thd);
            prop_assert!((energy - oracle).abs() <= 1e-7 * (1.0 + oracle.abs()), "{} vs {}", energy, oracle);
        }
    }

    /// Column j of M is the change of the generalised forces Q_k = τ_k − τ_{k+1} of the
    /// inverse-dynamics joint torques per unit θ̈_j (τ is affine in θ̈).
    #[test]
    fn mass_matrix_columns_are_the_joint_torques_per_unit_acceleration(case in arb_case(8, 1)) {
        let ch = &case.chain;
        let n = ch.n_links();
        let (th, thd) = (&case.theta[..n], &case.theta_dot[..n]);
        let m = mass_matrix(ch, th, Coordinates::Absolute, seq()).unwrap();
        let q_at = |thdd: &[f64]| {
            let out = inverse_dynamics(ch, &Inputs::new(th, thd, thdd), &Options::default()).unwrap();
            generalised(&out.joint_torque)
        };
        let q0 = q_at(&vec![0.0; n]);
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            let qj = q_at(&e);
            let tol = 1e-11 * (scale(&q0) + scale(&m));
            for k in 0..n {
                prop_assert!((qj[k] - q0[k] - m[k * n + j]).abs() <= tol, "M[{},{}] = {} vs {}", k, j, m[k * n + j], qj[k] - q0[k]);
            }
        }
    }

    /// In relative joint angles the mass matrix is Tᵀ M T (θ = T q, T lower-triangular ones).
    #[test]
    fn relative_mass_matrix_is_the_congruent_transform(case in arb_case(8, 2)) {
        let ch = &case.chain;
        let n = ch.n_links();
        let m = mass_matrix(ch, &case.theta, Coordinates::Absolute, seq()).unwrap();
        let r = mass_matrix(ch, &case.theta, Coordinates::Relative, seq()).unwrap();
        let t = DMatrix::from_fn(n, n, |i, j| if j <= i { 1.0 } else { 0.0 });
        for s in 0..case.n_samples {
            let oracle = t.transpose() * matrix(&m, s, n) * &t;
            let got = matrix(&r, s, n);
            prop_assert!((&got - &oracle).abs().max() <= 1e-12 * oracle.abs().max(), "{} vs {}", got, oracle);
        }
    }

    /// R_km = −∂L_m/∂α_k (virtual work of a unit tension), exactly 0 where m does not span k,
    /// and the moment arms times the tensions are inverse dynamics' muscle torque.
    #[test]
    fn moment_arms_are_virtual_work_moment_arms(case in arb_case(8, 1)) {
        let ch = &case.chain;
        let (n, nm) = (ch.n_links(), ch.n_muscles());
        let th = &case.theta[..n];
        let r = moment_arms(ch, th, seq()).unwrap();
        for (mi, mu) in ch.muscles().iter().enumerate() {
            let length = |q: &[f64]| {
                let (a, b) = (world(ch, q, mu.proximal, mu.proximal_point), world(ch, q, mu.distal, mu.distal_point));
                (a[0] - b[0]).hypot(a[1] - b[1])
            };
            for k in 1..=n {
                let turned = |h: f64| {
                    let q: Vec<f64> = (0..n).map(|i| if i + 1 >= k { th[i] + h } else { th[i] }).collect();
                    length(&q)
                };
                let d1 = |h: f64| (turned(h) - turned(-h)) / (2.0 * h);
                let dl = (4.0 * d1(2e-5) - d1(4e-5)) / 3.0;
                let got = r[(k - 1) * nm + mi];
                prop_assert!((got + dl).abs() <= 1e-7, "R[{},{}] = {} vs {}", k, mi, got, -dl);
                if !mu.spans(k) {
                    prop_assert_eq!(got, 0.0);
                }
            }
        }
        let t = &case.muscle_forces[..nm];
        let out = inverse_dynamics(ch, &Inputs::new(th, &case.theta_dot[..n], &case.theta_ddot[..n]).muscle_forces(t), &Options::default()).unwrap();
        for k in 0..n {
            let sum: f64 = (0..nm).map(|m| r[k * nm + m] * t[m]).sum();
            prop_assert!((sum - out.muscle_torque[k]).abs() <= 1e-11 * scale(&out.muscle_torque));
        }
    }

    /// Forward dynamics inverts inverse dynamics: with the required joint torques applied
    /// (and no tensions), or with the residual torques applied and the same tensions, it
    /// returns the θ̈ inverse dynamics was given — over chains with muscles, contacts, free
    /// moments and base accelerations. The defining identity (inverse dynamics at the θ̈
    /// returned has residual torque = the applied torque) holds to rounding on every chain.
    #[test]
    fn forward_dynamics_inverts_inverse_dynamics(case in arb_case(8, 6)) {
        let ch = &case.chain;
        let id = inverse_dynamics(ch, &case.inputs(), &Options::default()).unwrap();
        fn loads<'a>(case: &'a Case, i: Inputs<'a>) -> Inputs<'a> {
            let mut i = i.contact_forces(&case.contact_forces).contact_moments(&case.contact_moments);
            if let Some(p) = &case.contact_points {
                i = i.contact_points(p, jointload::PointFrame::Link);
            }
            if let Some(a) = &case.base_acceleration {
                i = i.base_acceleration(a);
            }
            i
        }
        let with_loads = |i| loads(&case, i);
        let without_muscles = with_loads(Inputs::state(&case.theta, &case.theta_dot).joint_torque(&id.joint_torque));
        let no_muscle_id = inverse_dynamics(ch, &with_loads(Inputs::new(&case.theta, &case.theta_dot, &case.theta_ddot)), &Options::default()).unwrap();
        prop_assert_eq!(&no_muscle_id.joint_torque, &id.joint_torque);
        let with_muscles = with_loads(Inputs::state(&case.theta, &case.theta_dot).joint_torque(&id.residual_torque)).muscle_forces(&case.muscle_forces);
        for inputs in [without_muscles, with_muscles] {
            let a = forward_dynamics(ch, &inputs, seq()).unwrap();
            if well_conditioned(ch, 1e-3) {
                for (x, y) in a.iter().zip(&case.theta_ddot) {
                    prop_assert!((x - y).abs() <= 1e-10 * scale(&case.theta_ddot), "{} vs {}", x, y);
                }
            }
            let back = inverse_dynamics(ch, &Inputs { theta_ddot: Some(&a), joint_torque: None, ..inputs }, &Options::default()).unwrap();
            let applied = inputs.joint_torque.unwrap();
            for (x, y) in back.residual_torque.iter().zip(applied) {
                prop_assert!((x - y).abs() <= 1e-9 * scale(applied), "{} vs {}", x, y);
            }
        }
    }

    /// The O(n) solve of the chain's mass matrix (its rank-2 semiseparable Cholesky factor)
    /// equals the dense Cholesky solve of the assembled matrix, and both solve M x = b.
    #[test]
    fn the_linear_time_solve_equals_the_dense_cholesky_solve(case in arb_case(12, 1), seed in 0u64..1000) {
        use jointload::stages::{mass_matrix as mm, Workspace};
        let ch = &case.chain;
        let n = ch.n_links();
        prop_assume!(well_conditioned(ch, 1e-4));
        let mut ws = Workspace::<f64>::new(ch);
        ws.th[..n].copy_from_slice(&case.theta[..n]);
        place(&mut ws, ch);
        let mu = mm::suffix_masses(ch);
        mm::assemble(&mut ws, ch, &mu);
        let m = DMatrix::from_row_slice(n, n, &ws.mm);
        let b: Vec<f64> = (0..n).map(|k| ((k as u64 + 1) * (seed + 3)) as f64 % 7.0 - 3.0).collect();
        ws.rhs[..n].copy_from_slice(&b);
        let mut dense = Workspace::<f64>::new(ch);
        dense.mm = ws.mm.clone();
        dense.rhs[..n].copy_from_slice(&b);
        mm::factor_and_solve(&mut dense, ch, 0, 1).unwrap();
        mm::solve_chain(&mut ws, ch, &mu, 0, 1).unwrap();
        let x = nalgebra::DVector::from_column_slice(&ws.rhs[..n]);
        let residual = &m * &x - nalgebra::DVector::from_column_slice(&b);
        prop_assert!(residual.amax() <= 1e-10 * (1.0 + m.amax() * x.amax()), "residual {}", residual);
        for k in 0..n {
            prop_assert!((ws.rhs[k] - dense.rhs[k]).abs() <= 1e-9 * (1.0 + x.amax()), "{} vs {}", ws.rhs[k], dense.rhs[k]);
        }
    }

    /// Forward dynamics against the paper's literal equations alone: τ(θ̈) from Eq. (23) is
    /// affine in θ̈, so its columns τ(e_j) − τ(0) and τ(0) give the accelerations for the
    /// applied torques by a dense solve (nalgebra's LU), with contacts, free moments, muscles
    /// and a base acceleration — no stage of the engine involved.
    #[test]
    fn forward_dynamics_solves_the_paper_s_equations(case in arb_case(5, 1)) {
        use jointload::paper::{self, Sample, State};
        let ch = &case.chain;
        let n = ch.n_links();
        prop_assume!(well_conditioned(ch, 1e-3));
        let (th, thd) = (&case.theta[..n], &case.theta_dot[..n]);
        let tensions = &case.muscle_forces[..ch.n_muscles()];
        let base = case.base_acceleration.as_ref().map(|a| &a[..2]);
        let tau_at = |thdd: &[f64]| -> Vec<f64> {
            let sample = Sample {
                contact_forces: Some(&case.contact_forces[..2 * ch.n_contacts()]),
                contact_moments: Some(&case.contact_moments[..ch.n_contacts()]),
                muscle_forces: Some(tensions),
                base_acceleration: base,
                ..Sample::new(th, thd, thdd)
            };
            let st = State::new(ch, &sample).unwrap();
            // Required torque minus what the muscles produce: what ideal actuators add.
            (1..=n).map(|k| paper::eq23(&st, k) - paper::eq22(&st, k)).collect()
        };
        let t0 = tau_at(&vec![0.0; n]);
        let a = DMatrix::from_fn(n, n, |k, j| {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            tau_at(&e)[k] - t0[k]
        });
        let applied: Vec<f64> = (0..n).map(|k| 3.0 * (k as f64 - 1.0)).collect();
        let rhs = nalgebra::DVector::from_iterator(n, (0..n).map(|k| applied[k] - t0[k]));
        let oracle = a.lu().solve(&rhs).unwrap();
        let mut inputs = Inputs::state(th, thd)
            .joint_torque(&applied)
            .muscle_forces(tensions)
            .contact_forces(&case.contact_forces[..2 * ch.n_contacts()])
            .contact_moments(&case.contact_moments[..ch.n_contacts()]);
        if let Some(b) = base {
            inputs = inputs.base_acceleration(b);
        }
        let got = forward_dynamics(ch, &inputs, seq()).unwrap();
        for k in 0..n {
            prop_assert!((got[k] - oracle[k]).abs() <= 1e-8 * (1.0 + oracle.amax()), "θ̈_{}: {} vs {}", k + 1, got[k], oracle[k]);
        }
    }

    /// On SIMD lanes, with a partial block (fewer than four real samples), the O(n) solve
    /// agrees lane by lane with the dense solve of the assembled matrix.
    #[test]
    fn the_lane_wise_solves_agree_on_partial_blocks(case in arb_case(8, 4), valid in 1usize..=4) {
        use jointload::lanes::{Lane, F, LANES};
        use jointload::stages::{mass_matrix as mm, Workspace};
        let ch = &case.chain;
        let n = ch.n_links();
        prop_assume!(well_conditioned(ch, 1e-4));
        let mut ws = Workspace::<F>::new(ch);
        for i in 0..n {
            ws.th[i] = F::from_fn(|l| case.theta[l * n + i]);
        }
        place(&mut ws, ch);
        let mu = mm::suffix_masses(ch);
        let mut dense = Workspace::<F>::new(ch);
        mm::assemble(&mut ws, ch, &mu);
        dense.mm = ws.mm.clone();
        for k in 0..n {
            ws.rhs[k] = F::from_fn(|l| (k + 2 * l) as f64 - 1.5);
            dense.rhs[k] = ws.rhs[k];
        }
        prop_assert!(mm::solve_chain(&mut ws, ch, &mu, 100, valid).is_ok());
        prop_assert!(mm::factor_and_solve(&mut dense, ch, 100, valid).is_ok());
        for l in 0..LANES {
            for k in 0..n {
                let (a, b) = (ws.rhs[k].get(l), dense.rhs[k].get(l));
                prop_assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "lane {} θ̈_{}: {} vs {}", l, k + 1, a, b);
            }
        }
    }

    /// Threads and batch positions do not change a bit of the mass matrix or θ̈.
    #[test]
    fn threads_give_bit_identical_dynamics(case in arb_case(5, 1100)) {
        let ch = &case.chain;
        let inputs = Inputs::state(&case.theta, &case.theta_dot).muscle_forces(&case.muscle_forces);
        let one = forward_dynamics(ch, &inputs, seq());
        let two = forward_dynamics(ch, &inputs, Parallelism::Threads(2));
        prop_assert_eq!(one, two);
        let m1 = mass_matrix(ch, &case.theta, Coordinates::Relative, seq()).unwrap();
        let m2 = mass_matrix(ch, &case.theta, Coordinates::Relative, Parallelism::Threads(2)).unwrap();
        prop_assert_eq!(m1, m2);
    }
}

fn leg() -> ChainSpec {
    ChainSpec {
        links: vec![Link::new("thigh", 0.45, 7.0, [0.2, 0.0], 0.15), Link::new("shank", 0.4, 3.0, [0.17, 0.0], 0.05)],
        muscles: vec![Muscle::new("rf", (0, [0.03, 0.05]), ("shank", [0.06, 0.03]))],
        ..Default::default()
    }
}

#[test]
fn a_link_without_rotational_inertia_is_a_singular_model() {
    let mut spec = leg();
    spec.links.push(Link::new("point", 0.1, 1.0, [0.0, 0.0], 0.0));
    let chain = Chain::new(spec).unwrap();
    let th = [0.1, 0.2, 0.3];
    for e in [
        mass_matrix(&chain, &th, Coordinates::Absolute, seq()).unwrap_err(),
        forward_dynamics(&chain, &Inputs::state(&th, &th), seq()).unwrap_err(),
    ] {
        assert_eq!(e.kind(), ErrorKind::Model);
        assert!(matches!(e, Error::SingularMassMatrix { index: 2, sample: None, .. }), "{e}");
        assert!(e.to_string().starts_with("links[2] (\"point\"): the mass matrix is singular: "), "{e}");
    }
    // Inverse dynamics does not need the mass matrix.
    assert!(inverse_dynamics(&chain, &Inputs::new(&th, &th, &th), &Options::default()).is_ok());
}

/// A link without inertia of its own, its mass on the joint and length 0 turns without
/// moving the links distal to it either: singular, and the message says which of the two
/// cases it is (length 0 with mass beyond, or nothing distal).
#[test]
fn the_singular_model_message_names_the_missing_length_or_the_missing_distal_mass() {
    let mut spec = leg();
    spec.links.insert(1, Link::new("pivot", 0.0, 1.0, [0.0, 0.0], 0.0));
    let chain = Chain::new(spec).unwrap();
    let e = forward_dynamics(&chain, &Inputs::state(&[0.1, 0.2, 0.3], &[0.0; 3]), seq()).unwrap_err();
    assert!(matches!(e, Error::SingularMassMatrix { index: 1, sample: None, .. }), "{e}");
    assert!(e.to_string().ends_with("(inertia 0, centre of mass on the joint, length 0)"), "{e}");

    let mut spec = leg();
    spec.links.push(Link::new("point", 0.1, 1.0, [0.0, 0.0], 0.0));
    let chain = Chain::new(spec).unwrap();
    let e = forward_dynamics(&chain, &Inputs::state(&[0.1, 0.2, 0.3], &[0.0; 3]), seq()).unwrap_err();
    assert!(e.to_string().ends_with("(inertia 0, centre of mass on the joint and nothing distal to it)"), "{e}");
}

/// The O(n) factorisation judges each pivot against its diagonal entry. A pivot of 0 against
/// a diagonal entry of 0 (a link that moves no mass: the model check rejects it before any
/// batch, so the stage is called directly here) is singular. A light chain (1 g, 1 cm links:
/// diagonal entries of M from 3e-8 to 2.3e-7 kg·m²) is not: its forward dynamics is solved,
/// and inverse dynamics of the accelerations found gives back the applied torques (to 1e-9
/// of the largest).
#[test]
fn the_linear_time_factor_judges_each_pivot_against_its_diagonal_entry() {
    use jointload::stages::{mass_matrix as mm, Workspace};
    let mut spec = leg();
    spec.links.push(Link::new("point", 0.1, 1.0, [0.0, 0.0], 0.0));
    let chain = Chain::new(spec).unwrap();
    let mut ws = Workspace::<f64>::new(&chain);
    ws.th[..3].copy_from_slice(&[0.1, 0.2, 0.3]);
    place(&mut ws, &chain);
    let r = mm::solve_chain(&mut ws, &chain, &mm::suffix_masses(&chain), 7, 1);
    assert!(matches!(&r, Err(Error::SingularMassMatrix { index: 2, sample: Some(7), .. })), "{r:?}");

    let (l, m) = (0.01, 1e-3);
    let links = (0..3).map(|i| Link::new(format!("phalanx{i}"), l, m, [l / 2.0, 0.0], m * l * l / 12.0)).collect();
    let chain = Chain::new(ChainSpec { links, ..Default::default() }).unwrap();
    let n_samples = 9;
    let wave = |k: usize, a: f64| (0..n_samples * 3).map(|i| a * ((i * 7 + k) as f64 * 0.37).sin()).collect::<Vec<_>>();
    let (th, thd, tau) = (wave(0, 1.5), wave(1, 3.0), wave(2, 2e-5));
    let a = forward_dynamics(&chain, &Inputs::state(&th, &thd).joint_torque(&tau), seq()).unwrap();
    let back = inverse_dynamics(&chain, &Inputs::new(&th, &thd, &a), &Options::default()).unwrap();
    let largest = tau.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for (x, y) in back.joint_torque.iter().zip(&tau) {
        assert!((x - y).abs() <= 1e-9 * largest, "{x} vs {y}");
    }
}

/// Two links without rotational inertia: link 1's mass sits on joint 1, link 2's is a point
/// mass 0.5 m along it. With link 2 in line with link 1 (θ_2 = θ_1), turning joint 1 and
/// turning joint 2 move that mass along the same direction, and link 1's mass not at all:
/// M is singular in that posture only.
#[test]
fn a_posture_with_a_singular_mass_matrix_is_reported_with_its_sample() {
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("a", 1.0, 1.0, [0.0, 0.0], 0.0), Link::new("b", 0.5, 1.0, [0.5, 0.0], 0.0)],
        ..Default::default()
    })
    .unwrap();
    // Aligned (θ_2 = θ_1): C_2 = J_1 + 1.5 û; both rotations move it along ŵ.
    let th = [0.3, 1.2, 0.3, 0.3, -0.4, 0.7];
    let e = forward_dynamics(&chain, &Inputs::state(&th, &[0.0; 6]), Parallelism::Sequential).unwrap_err();
    assert!(matches!(e, Error::SingularMassMatrix { sample: Some(1), index: 1, .. }), "{e}");
    assert_eq!(e.kind(), ErrorKind::Model);
}

/// In a block of four, a lane in a singular posture is NaN and the others are solved as
/// usual; it is reported only when it is a real sample of the batch (not padding of a
/// partial block) whose inputs are finite (a non-finite one is NaN for that reason, which
/// the caller reports). The same holds for the O(n) solve and the dense one.
#[test]
fn a_singular_lane_is_nan_and_reported_only_if_real() {
    use jointload::lanes::{Lane, F, LANES};
    use jointload::stages::{mass_matrix as mm, Workspace};
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("a", 1.0, 1.0, [0.0, 0.0], 0.0), Link::new("b", 0.5, 1.0, [0.5, 0.0], 0.0)],
        ..Default::default()
    })
    .unwrap();
    // Lane 2 aligned (θ_2 = θ_1): singular; the others not.
    let th = [[0.3, 1.2], [0.1, -0.9], [0.4, 0.4], [-0.5, 0.7]];
    let mu = mm::suffix_masses(&chain);
    for dense in [false, true] {
        for (valid, bad_lane) in [(2, None), (3, None), (4, None), (4, Some(2))] {
            let mut ws = Workspace::<F>::new(&chain);
            for i in 0..2 {
                ws.th[i] = F::from_fn(|l| th[l][i]);
            }
            if let Some(b) = bad_lane {
                ws.bad.set(b, f64::NAN);
            }
            place(&mut ws, &chain);
            ws.rhs[0] = F::splat(1.0);
            ws.rhs[1] = F::splat(-2.0);
            let r = if dense {
                mm::assemble(&mut ws, &chain, &mu);
                mm::factor_and_solve(&mut ws, &chain, 40, valid)
            } else {
                mm::solve_chain(&mut ws, &chain, &mu, 40, valid)
            };
            let case = format!("dense {dense}, valid {valid}, bad lane {bad_lane:?}");
            if valid > 2 && bad_lane.is_none() {
                // Aligned, the second link's acceleration is the one no load determines.
                assert!(
                    matches!(&r, Err(Error::SingularMassMatrix { sample: Some(42), index: 1, link, .. }) if link == "b"),
                    "{case}: {r:?}"
                );
            } else {
                assert!(r.is_ok(), "{case}: {r:?}");
            }
            for l in 0..LANES {
                let x = [ws.rhs[0].get(l), ws.rhs[1].get(l)];
                assert_eq!(x.iter().all(|v| v.is_nan()), l == 2, "{case}, lane {l}: {x:?}");
            }
        }
    }
}

/// The dense factorisation of a block of four 3 × 3 matrices, one per lane, that only read
/// their lower triangle (the upper one holds −5, which must neither be read nor changed):
///
/// - lane 0: well conditioned but of size 1e-9 (a light link): factored, not reported;
/// - lane 1: pivot 1 is 1e-14 of its diagonal entry 1 + 1e-14 (rows 0 and 1 nearly equal):
///   singular at 1, and only reported there although pivot 2 is then NaN too;
/// - lane 2: a zero first entry: singular at 0 (a pivot equal to the tolerance, here 0, is
///   not positive), reported once although every later pivot is NaN;
/// - lane 3: well conditioned of size 1: factored.
///
/// The oracle: L Lᵀ equals the lower triangle in lanes 0 and 3, and the reports are the
/// first pivot at or below 1e-12 of its diagonal entry in each lane, which the matrices
/// above have by construction.
#[test]
fn cholesky_factors_each_lane_and_reports_only_its_first_singular_pivot() {
    use jointload::lanes::{Lane, F, LANES};
    use jointload::stages::mass_matrix as mm;
    let n = 3;
    let spd = [[4.0, 0.0, 0.0], [1.0, 3.0, 0.0], [0.5, -1.0, 2.0]];
    let lower: [[[f64; 3]; 3]; LANES] = [
        spd.map(|row| row.map(|v| v * 1e-9)),
        [[1.0, 0.0, 0.0], [1.0, 1.0 + 1e-14, 0.0], [0.0, 0.0, 1.0]],
        [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.5, 1.0]],
        spd,
    ];
    let mut a: Vec<F> =
        (0..n * n).map(|e| F::from_fn(|l| if e % n <= e / n { lower[l][e / n][e % n] } else { -5.0 })).collect();
    let mut reports = vec![];
    mm::cholesky(&mut a, n, |k, lane| reports.push((k, lane)));
    assert_eq!(reports, [(0, 2), (1, 1)], "(pivot, lane) of each report");
    for l in 0..LANES {
        for i in 0..n {
            for j in i + 1..n {
                assert_eq!(a[i * n + j].get(l), -5.0, "lane {l}: upper entry ({i}, {j}) changed");
            }
        }
    }
    for l in [0, 3] {
        for i in 0..n {
            for j in 0..=i {
                let llt: f64 = (0..=j).map(|p| a[i * n + p].get(l) * a[j * n + p].get(l)).sum();
                let want = lower[l][i][j];
                assert!((llt - want).abs() <= 1e-14 * lower[l][0][0], "lane {l} ({i}, {j}): L Lᵀ {llt} against {want}");
            }
        }
    }
    assert!(a[n + 1].get(1).is_nan() && a[0].get(2).is_nan(), "the singular pivots are NaN");
}

#[test]
fn nan_in_one_sample_stays_in_that_sample() {
    let case: Case = jointload_suite::seeded_case(4, 9, true, 3);
    let ch = &case.chain;
    let n = ch.n_links();
    let clean = forward_dynamics(ch, &Inputs::state(&case.theta, &case.theta_dot), seq()).unwrap();
    let clean_m = mass_matrix(ch, &case.theta, Coordinates::Absolute, seq()).unwrap();
    let clean_r = moment_arms(ch, &case.theta, seq()).unwrap();
    let mut th = case.theta.clone();
    th[5 * n + 2] = f64::NAN;
    let a = forward_dynamics(ch, &Inputs::state(&th, &case.theta_dot), seq()).unwrap();
    let m = mass_matrix(ch, &th, Coordinates::Absolute, seq()).unwrap();
    let r = moment_arms(ch, &th, seq()).unwrap();
    let nm = ch.n_muscles();
    for s in 0..case.n_samples {
        let rows = [(&a, &clean, n), (&m, &clean_m, n * n), (&r, &clean_r, n * nm)];
        for (got, want, per) in rows {
            let (g, w) = (&got[s * per..(s + 1) * per], &want[s * per..(s + 1) * per]);
            if s == 5 {
                assert!(g.iter().all(|x| x.is_nan()), "sample 5: {g:?}");
            } else {
                assert_eq!(g, w, "sample {s}");
            }
        }
    }
    // A NaN torque too.
    let mut tau = vec![0.0; case.theta.len()];
    tau[2 * n] = f64::INFINITY;
    let a = forward_dynamics(ch, &Inputs::state(&case.theta, &case.theta_dot).joint_torque(&tau), seq()).unwrap();
    assert!(a[2 * n..3 * n].iter().all(|x| x.is_nan()));
    assert_eq!(a[..2 * n], clean[..2 * n]);
}

#[test]
fn bad_inputs_are_typed_errors_naming_the_argument() {
    let chain = Chain::new(leg()).unwrap();
    let th = [0.1, 0.2, 0.3, 0.4];
    let e = mass_matrix(&chain, &th[..3], Coordinates::Absolute, seq()).unwrap_err();
    assert_eq!(e.to_string(), "theta: expected a multiple of 2 values (samples x 2 links), found 3 values");
    let e = forward_dynamics(&chain, &Inputs::state(&th, &th[..2]), seq()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Shape);
    let e = forward_dynamics(&chain, &Inputs::state(&th, &th).joint_torque(&th[..3]), seq()).unwrap_err();
    assert!(e.to_string().starts_with("joint_torque: expected 4 values (2 samples x 2 joints)"), "{e}");
    // θ̈ is what forward dynamics computes: giving it is a mistake, not silently ignored.
    let e = forward_dynamics(&chain, &Inputs::new(&th, &th, &th), seq()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
    assert!(e.to_string().starts_with("theta_ddot: expected none for forward dynamics"), "{e}");
    // Inverse dynamics needs θ̈.
    let e = inverse_dynamics(&chain, &Inputs::state(&th, &th), &Options::default()).unwrap_err();
    assert_eq!(e.to_string(), "theta_ddot: inverse dynamics needs it, found none");
    let e =
        jointload::dynamics::mass_matrix_into(&chain, &th, Coordinates::Absolute, seq(), &mut [0.0; 7]).unwrap_err();
    assert_eq!(e.to_string(), "mass_matrix: expected 8 values (samples x links x links), found 7 values");
}

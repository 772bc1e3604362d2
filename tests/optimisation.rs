//! Static optimisation against oracles that do not share its solver: for p = 2 an exhaustive
//! active-set enumeration (every muscle at its lower bound, free, or at its upper bound; the
//! equality-constrained QP of the free ones solved with nalgebra; the KKT signs checked), the
//! closed form of one joint with no bound active, the KKT conditions with multipliers
//! recovered from the free muscles for other exponents, and the geometric moment arms given
//! back as data.

#![allow(clippy::needless_range_loop)]

use jointload::dynamics::moment_arms;
use jointload::optimisation::{
    exact_active_set, exact_line_step, linear_active_set, linear_gap_closed, solve, solve_linear, static_optimization,
    MaxForces, Qp, Settings, Settled, Status, Work, MAX_ITERATIONS, PROXIMAL_STEPS, STATUS,
};
use jointload::{Chain, ChainSpec, Error, Inputs, Link, Muscle, Parallelism};
use jointload_suite::{arb_case, Case, Stream};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// One sample's problem as plain matrices: A (J × V), b, per variable (weight, scale, upper
/// bound or ∞).
struct Plain {
    a: DMatrix<f64>,
    b: DVector<f64>,
    h: Vec<f64>,
    upper: Vec<f64>,
    muscles: usize,
}

/// The p = 2 optimum by enumeration of the active sets; None if no assignment satisfies the
/// KKT conditions (infeasible).
fn enumerate(p: &Plain) -> Option<DVector<f64>> {
    let (j, v) = (p.a.nrows(), p.a.ncols());
    let m = p.muscles;
    let mut best: Option<(f64, DVector<f64>)> = None;
    for code in 0..3usize.pow(m as u32) {
        // 0: at 0, 1: free, 2: at the upper bound; reserves are always free.
        let state: Vec<usize> = (0..v).map(|i| if i < m { code / 3usize.pow(i as u32) % 3 } else { 1 }).collect();
        let mut x = DVector::zeros(v);
        for i in 0..m {
            if state[i] == 2 {
                x[i] = p.upper[i];
            }
        }
        let free: Vec<usize> = (0..v).filter(|&i| state[i] == 1).collect();
        let rhs = &p.b - &p.a * &x;
        // x_F = H_F⁻¹ A_Fᵀ λ with (A_F H_F⁻¹ A_Fᵀ) λ = rhs.
        let af = DMatrix::from_fn(j, free.len(), |r, c| p.a[(r, free[c])]);
        let hinv = DMatrix::from_diagonal(&DVector::from_iterator(free.len(), free.iter().map(|&i| 1.0 / p.h[i])));
        let k = &af * &hinv * af.transpose();
        // Cholesky where K is definite (nalgebra's SVD was seen to return an inaccurate
        // pseudo-inverse of a definite 3 × 3 K spanning six orders of magnitude), the
        // pseudo-inverse where it is singular.
        let lambda = match k.clone().cholesky() {
            Some(c) => c.solve(&rhs),
            None => {
                let Ok(pinv) = k.clone().pseudo_inverse(1e-12 * k.norm().max(1e-300)) else { continue };
                pinv * &rhs
            }
        };
        let xf = &hinv * af.transpose() * &lambda;
        for (c, &i) in free.iter().enumerate() {
            x[i] = xf[c];
        }
        let scale = 1.0 + p.b.amax();
        if (&p.a * &x - &p.b).amax() > 1e-9 * scale {
            continue;
        }
        let s = p.a.transpose() * &lambda;
        let tol = 1e-9 * (1.0 + s.amax());
        let ok = (0..m).all(|i| match state[i] {
            0 => s[i] <= tol,
            2 => s[i] >= p.h[i] * p.upper[i] - tol,
            // To the same 1e-9 as the signs: a muscle at its kink (zero force and zero
            // multiplier) is free with a force of rounding size, of either sign. Rounding
            // size is that of the largest variable, when the forces are far below F_max.
            _ => x[i] >= -1e-9 * p.upper[i].min(x.amax()) && x[i] <= p.upper[i] * (1.0 + 1e-9),
        });
        if ok {
            let cost: f64 = (0..v).map(|i| 0.5 * p.h[i] * x[i] * x[i]).sum();
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                best = Some((cost, x));
            }
        }
    }
    best.map(|(_, x)| x)
}

fn seq() -> Parallelism {
    Parallelism::Sequential
}

/// The muscle set of a case with upper bounds, and the joints its muscles span.
/// The case's velocities and accelerations scaled down (0.2 and 0.05), so that its torques
/// are of a size the muscles can mostly meet.
fn slowed(case: &Case) -> (Vec<f64>, Vec<f64>) {
    (case.theta_dot.iter().map(|x| x * 0.2).collect(), case.theta_ddot.iter().map(|x| x * 0.05).collect())
}

fn setup(case: &Case, seed: u64) -> (Vec<f64>, Vec<usize>) {
    let ch = &case.chain;
    let fmax: Vec<f64> = (0..ch.n_muscles()).map(|i| 200.0 + ((i as u64 * 7919 + seed) % 1800) as f64).collect();
    let joints: Vec<usize> = (1..=ch.n_links()).filter(|&k| ch.muscles().iter().any(|m| m.spans(k))).collect();
    (fmax, joints)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// p = 2: every sample's status and estimate are those of the exhaustive active-set
    /// enumeration (optimal where it finds the optimum, infeasible where nothing satisfies the
    /// KKT conditions), with and without reserves, with weights of 1 or between 0.5 and 2
    /// (the cost w (F / F_max)² has curvature h = 2 w / F_max²), including degenerate sets
    /// (muscles with the same moment arms, bounds active).
    #[test]
    fn quadratic_cost_is_the_enumerated_optimum(case in arb_case(4, 3), seed in 0u64..1000, with_reserves in any::<bool>()) {
        let ch = &case.chain;
        let (n, m) = (ch.n_links(), ch.n_muscles());
        prop_assume!((1..=6).contains(&m));
        let (fmax, joints) = setup(&case, seed);
        prop_assume!(!joints.is_empty());
        // Torques of a size the muscles can mostly meet: scale the motion down.
        let (thd, thdd) = slowed(&case);
        let inputs = Inputs::new(&case.theta, &thd, &thdd);
        let reserves = vec![5.0 + (seed % 20) as f64; n];
        // Degenerate on purpose: the last muscle's moment arms are the first one's.
        let mut arms = moment_arms(ch, &case.theta, seq()).unwrap();
        if m >= 2 && seed % 3 == 0 {
            for s in 0..case.n_samples {
                for k in 0..n {
                    arms[(s * n + k) * m + m - 1] = arms[(s * n + k) * m];
                }
            }
        }
        let weights: Vec<f64> = (0..m).map(|i| if seed % 2 == 0 { 1.0 } else { 0.5 + ((i as u64 * 31 + seed) % 7) as f64 * 0.25 }).collect();
        let settings = Settings {
            max_forces: MaxForces::PerMuscle(&fmax),
            weights: Some(&weights),
            reserves: with_reserves.then_some(reserves.as_slice()),
            moment_arms: Some(&arms),
            joints: Some(&joints),
            parallelism: seq(),
            ..Default::default()
        };
        let so = static_optimization(ch, &inputs, &settings).unwrap();
        for s in 0..case.n_samples {
            let nj = joints.len();
            let v = m + if with_reserves { nj } else { 0 };
            let a = DMatrix::from_fn(nj, v, |r, c| {
                if c < m { arms[(s * n + joints[r] - 1) * m + c] } else if c - m == r { 1.0 } else { 0.0 }
            });
            let b = DVector::from_iterator(nj, joints.iter().map(|&k| so.joint_torque[s * n + k - 1]));
            let h: Vec<f64> = (0..v).map(|i| if i < m { 2.0 * weights[i] / (fmax[i] * fmax[i]) } else { 2.0 / (reserves[0] * reserves[0]) }).collect();
            let upper: Vec<f64> = (0..v).map(|i| if i < m { fmax[i] } else { f64::INFINITY }).collect();
            let plain = Plain { a, b, h, upper, muscles: m };
            let status = so.status[s];
            match enumerate(&plain) {
                Some(x) => {
                    prop_assert_eq!(status, Status::Optimal as u8 as f64, "sample {}: not optimal", s);
                    for i in 0..m {
                        let got = so.muscle_forces[s * m + i];
                        // 1e-7 of F_max (0.1 mN on a 1000 N muscle): at 1e-8 one random run in
                        // 40 failed, on a muscle the solver left at 1.3e-5 N of a 759 N bound
                        // where the enumeration has it at 0, with the cost and the torques
                        // still met to the checks below.
                        prop_assert!((got - x[i]).abs() <= 1e-7 * fmax[i], "F_{} = {} vs {}", i, got, x[i]);
                        prop_assert!((0.0..=fmax[i]).contains(&got));
                    }
                    let want: f64 = (0..v).map(|i| 0.5 * plain.h[i] * x[i] * x[i]).sum();
                    prop_assert!((so.objective[s] - want).abs() <= 1e-9 * want.max(1e-12), "objective {} vs {}", so.objective[s], want);
                    // The equality residual, N·m.
                    for (r, &k) in joints.iter().enumerate() {
                        let f: f64 = (0..m).map(|i| plain.a[(r, i)] * so.muscle_forces[s * m + i]).sum();
                        let res = f + so.reserve_torque[s * n + k - 1] - so.joint_torque[s * n + k - 1];
                        prop_assert!(res.abs() <= 1e-9, "residual {} at joint {}", res, k);
                    }
                }
                None => {
                    prop_assert!(!with_reserves, "no optimum found with reserves; the solver's status {}", status);
                    prop_assert_eq!(status, Status::Infeasible as u8 as f64, "sample {}", s);
                    prop_assert!(so.muscle_forces[s * m..(s + 1) * m].iter().all(|x| x.is_nan()));
                }
            }
        }
    }

    /// Other exponents: at every optimal sample the equality holds, the bounds hold, and the
    /// cost is certified optimal by a duality gap of at most 1e-7 relative, with multipliers
    /// recovered from the muscles inside their bounds.
    #[test]
    fn other_exponents_satisfy_the_kkt_conditions(case in arb_case(4, 2), seed in 0u64..1000, p in 1.2f64..4.0) {
        let ch = &case.chain;
        let (n, m) = (ch.n_links(), ch.n_muscles());
        prop_assume!(m >= 1);
        let (fmax, joints) = setup(&case, seed);
        prop_assume!(!joints.is_empty());
        let (thd, thdd) = slowed(&case);
        let inputs = Inputs::new(&case.theta, &thd, &thdd);
        let weights: Vec<f64> = (0..m).map(|i| 0.5 + (i % 3) as f64).collect();
        let settings = Settings {
            exponent: p,
            weights: Some(&weights),
            max_forces: MaxForces::PerMuscle(&fmax),
            joints: Some(&joints),
            parallelism: seq(),
            ..Default::default()
        };
        let Ok(so) = static_optimization(ch, &inputs, &settings) else {
            // Coincident attachments in a random posture: no line of action, no problem.
            return Err(TestCaseError::reject("coincident attachments"));
        };
        let arms = moment_arms(ch, &case.theta, seq()).unwrap();
        for s in 0..case.n_samples {
            if so.status[s] != Status::Optimal as u8 as f64 {
                // For p ≠ 2 the method converges without the p = 2 finite termination; a sample
                // that does not converge is reported (counted in the test below), never wrong.
                prop_assert!(so.muscle_forces[s * m..(s + 1) * m].iter().all(|x| x.is_nan()));
                continue;
            }
            let f = &so.muscle_forces[s * m..(s + 1) * m];
            for (r, &k) in joints.iter().enumerate() {
                let _ = r;
                let t: f64 = (0..m).map(|i| arms[(s * n + k - 1) * m + i] * f[i]).sum();
                prop_assert!((t - so.joint_torque[s * n + k - 1]).abs() <= 1e-9, "residual at joint {}", k);
            }
            // A certificate of optimality: multipliers λ from the stationarity of the muscles
            // well inside their bounds, and the duality gap between the estimate's cost and the
            // dual function at λ (each muscle's min over [0, F_max] of c(x) − s x, in closed
            // form), which bounds the cost of every feasible point from below.
            let grad = |i: usize| weights[i] * p * f[i].powf(p - 1.0) / fmax[i].powf(p);
            let free: Vec<usize> = (0..m).filter(|&i| f[i] > 1e-3 * fmax[i] && f[i] < fmax[i] * (1.0 - 1e-3)).collect();
            if free.len() < joints.len() {
                continue; // the multipliers are not determined by the free muscles
            }
            let af = DMatrix::from_fn(free.len(), joints.len(), |c, r| arms[(s * n + joints[r] - 1) * m + free[c]]);
            let sv = af.clone().svd(false, false).singular_values;
            if sv.min() < 1e-3 * sv.max() {
                continue;
            }
            let g = DVector::from_iterator(free.len(), free.iter().map(|&i| grad(i)));
            // Least squares by the normal equations (the columns are well conditioned, as
            // checked above): nalgebra's SVD solve was seen off by 1e-6 here.
            let lambda = (af.transpose() * &af).cholesky().unwrap().solve(&(af.transpose() * &g));
            let cost = |i: usize, x: f64| weights[i] * (x / fmax[i]).powf(p);
            let primal: f64 = (0..m).map(|i| cost(i, f[i])).sum();
            let mut dual: f64 = joints.iter().enumerate().map(|(r, &k)| lambda[r] * so.joint_torque[s * n + k - 1]).sum();
            for i in 0..m {
                let si: f64 = (0..joints.len()).map(|r| arms[(s * n + joints[r] - 1) * m + i] * lambda[r]).sum();
                let x = if si <= 0.0 { 0.0 } else { (fmax[i] * (si * fmax[i] / (weights[i] * p)).powf(1.0 / (p - 1.0))).min(fmax[i]) };
                dual += cost(i, x) - si * x;
            }
            prop_assert!((primal - so.objective[s]).abs() <= 1e-12 * primal.max(1e-300), "objective output");
            // |gap|: the dual exceeds the cost only by the rounding of the equality residual.
            prop_assert!((primal - dual).abs() <= 1e-7 * primal.abs().max(1e-12), "duality gap {} for cost {} ", primal - dual, primal);
        }
    }
}

/// The p = 1 optimal cost by enumeration: every muscle at 0, at F_max or free; a free
/// muscle's stationarity is (Aᵀλ)_m = w_m / F_max,m (its cost has no curvature), a reserve's
/// r_k = ρ_k² λ_k / 2; the resulting linear system (free forces and λ) solved and kept
/// when it holds, the free forces are within their bounds and each bound muscle's multiplier
/// has the right sign. Every such point is optimal (the problem is convex); the least cost
/// among them is returned, None if there is none (infeasible).
fn enumerate_linear(p: &Plain, weights: &[f64], rho: Option<&[f64]>) -> Option<f64> {
    let (j, m) = (p.a.nrows(), p.muscles);
    let c: Vec<f64> = (0..m).map(|i| weights[i] / p.upper[i]).collect();
    let mut best: Option<f64> = None;
    for code in 0..3usize.pow(m as u32) {
        let state: Vec<usize> = (0..m).map(|i| code / 3usize.pow(i as u32) % 3).collect();
        let free: Vec<usize> = (0..m).filter(|&i| state[i] == 1).collect();
        let nf = free.len();
        let mut rhs = p.b.clone();
        for i in 0..m {
            if state[i] == 2 {
                for r in 0..j {
                    rhs[r] -= p.a[(r, i)] * p.upper[i];
                }
            }
        }
        // Unknowns (F_free, λ): A_F F_F + D λ = rhs and A_Fᵀ λ = c_F.
        let mut big = DMatrix::zeros(j + nf, nf + j);
        let mut z = DVector::zeros(j + nf);
        for r in 0..j {
            for (col, &i) in free.iter().enumerate() {
                big[(r, col)] = p.a[(r, i)];
                big[(j + col, nf + r)] = p.a[(r, i)];
            }
            if let Some(rho) = rho {
                big[(r, nf + r)] = 0.5 * rho[r] * rho[r];
            }
            z[r] = rhs[r];
        }
        for (col, &i) in free.iter().enumerate() {
            z[j + col] = c[i];
        }
        // LU with full pivoting first: nalgebra's SVD was seen to solve such systems
        // (condition ~10⁶) to 1e-8 only; the SVD where the system is singular.
        let sol = match big.clone().full_piv_lu().solve(&z) {
            Some(sol) => sol,
            None => {
                let Ok(sol) = big.clone().svd(true, true).solve(&z, 1e-13) else { continue };
                sol
            }
        };
        if (&big * &sol - &z).amax() > 1e-9 * (1.0 + z.amax()) {
            continue;
        }
        let lambda = sol.rows(nf, j).clone_owned();
        let s = p.a.transpose() * &lambda;
        let tol = 1e-9 * (1.0 + c.iter().fold(0.0f64, |a, b| a.max(*b)));
        let mut f = vec![0.0; m];
        let mut ok = true;
        for i in 0..m {
            match state[i] {
                0 => ok &= s[i] <= c[i] + tol,
                2 => {
                    ok &= s[i] >= c[i] - tol;
                    f[i] = p.upper[i];
                }
                _ => {}
            }
        }
        for (col, &i) in free.iter().enumerate() {
            f[i] = sol[col];
            ok &= f[i] >= -1e-9 * p.upper[i] && f[i] <= p.upper[i] * (1.0 + 1e-9);
        }
        if !ok {
            continue;
        }
        let mut cost: f64 = (0..m).map(|i| c[i] * f[i]).sum();
        if let Some(rho) = rho {
            cost += (0..j).map(|r| 0.25 * rho[r] * rho[r] * lambda[r] * lambda[r]).sum::<f64>();
        }
        if best.is_none_or(|b| cost < b) {
            best = Some(cost);
        }
    }
    best
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// p = 1 (a linear cost; with reserves, linear plus quadratic): every optimal sample
    /// meets the equalities and the bounds and has the enumerated optimal cost; a sample the
    /// enumeration finds infeasible is reported infeasible.
    #[test]
    fn linear_cost_is_the_enumerated_optimum(case in arb_case(3, 3), seed in 0u64..1000, with_reserves in any::<bool>()) {
        let ch = &case.chain;
        let (n, m) = (ch.n_links(), ch.n_muscles());
        prop_assume!((1..=5).contains(&m));
        let (fmax, joints) = setup(&case, seed);
        prop_assume!(!joints.is_empty());
        let (thd, thdd) = slowed(&case);
        let inputs = Inputs::new(&case.theta, &thd, &thdd);
        let weights: Vec<f64> = (0..m).map(|i| 0.5 + (i % 3) as f64).collect();
        let reserves = vec![5.0 + (seed % 20) as f64; n];
        let arms = moment_arms(ch, &case.theta, seq());
        prop_assume!(arms.is_ok());
        let arms = arms.unwrap();
        let settings = Settings {
            exponent: 1.0,
            weights: Some(&weights),
            max_forces: MaxForces::PerMuscle(&fmax),
            reserves: with_reserves.then_some(reserves.as_slice()),
            moment_arms: Some(&arms),
            joints: Some(&joints),
            parallelism: seq(),
        };
        let so = static_optimization(ch, &inputs, &settings).unwrap();
        // In general position (no optimum at a vertex with no free muscle, as in
        // `a_vertex_with_no_free_muscle_is_optimal`), each optimum is proved by the exact
        // solution of the active set a proximal step reaches.
        let optimal = so.status.iter().filter(|&&x| x == 0.0).count();
        prop_assert_eq!(so.settled, Settled { linear_active_set: optimal, ..Default::default() });
        let nj = joints.len();
        for s in 0..case.n_samples {
            let a = DMatrix::from_fn(nj, m, |r, c| arms[(s * n + joints[r] - 1) * m + c]);
            let b = DVector::from_iterator(nj, joints.iter().map(|&k| so.joint_torque[s * n + k - 1]));
            let plain = Plain { a, b, h: vec![], upper: fmax.clone(), muscles: m };
            let rho: Vec<f64> = joints.iter().map(|&k| reserves[k - 1]).collect();
            let want = enumerate_linear(&plain, &weights, with_reserves.then_some(rho.as_slice()));
            let status = so.status[s];
            match want {
                Some(want) => {
                    prop_assert_eq!(status, Status::Optimal as u8 as f64, "sample {}: not optimal ({} iterations)", s, so.iterations[s]);
                    // The count is the solver's iterations over every proximal step: at least
                    // one per step, and at most the limit per step.
                    let it = so.iterations[s];
                    prop_assert!(it >= 1.0 && it <= (PROXIMAL_STEPS * MAX_ITERATIONS) as f64, "sample {}: {} iterations", s, it);
                    prop_assert!((so.objective[s] - want).abs() <= 1e-9 * want.abs().max(1e-9), "objective {} vs {}", so.objective[s], want);
                    for (r, &k) in joints.iter().enumerate() {
                        let f: f64 = (0..m).map(|i| plain.a[(r, i)] * so.muscle_forces[s * m + i]).sum();
                        let res = f + so.reserve_torque[s * n + k - 1] - so.joint_torque[s * n + k - 1];
                        prop_assert!(res.abs() <= 1e-9, "residual {} at joint {}", res, k);
                    }
                    for i in 0..m {
                        prop_assert!((0.0..=fmax[i]).contains(&so.muscle_forces[s * m + i]));
                    }
                }
                None => {
                    prop_assert!(!with_reserves, "no optimum found with reserves; the solver's status {}", status);
                    prop_assert_eq!(status, Status::Infeasible as u8 as f64, "sample {}", s);
                }
            }
        }
    }
}

/// For p ≠ 2 nearly every sample of random problems converges: at most 2 % end in
/// max_iterations.
#[test]
fn other_exponents_rarely_stop_at_the_iteration_limit() {
    let mut total = 0usize;
    let mut stopped = 0usize;
    for seed in 0..40u64 {
        let case = jointload_suite::seeded_case(1 + (seed as usize) % 4, 200, true, seed);
        let ch = &case.chain;
        let m = ch.n_muscles();
        if m == 0 {
            continue;
        }
        let fmax: Vec<f64> = (0..m).map(|i| 300.0 + 50.0 * i as f64).collect();
        let reserves = vec![30.0; ch.n_links()];
        let (thd, thdd) = slowed(&case);
        for p in [1.5, 3.0] {
            let s = Settings {
                exponent: p,
                max_forces: MaxForces::PerMuscle(&fmax),
                reserves: Some(&reserves),
                parallelism: seq(),
                ..Default::default()
            };
            let so = static_optimization(ch, &Inputs::new(&case.theta, &thd, &thdd), &s).unwrap();
            total += so.status.len();
            stopped += so.status.iter().filter(|&&x| x == Status::MaxIterations as u8 as f64).count();
        }
    }
    assert!(stopped * 50 <= total, "{stopped} of {total} samples stopped at the iteration limit");
}

/// A two-joint leg with five muscles (one of them biarticular).
fn swing() -> Chain {
    Chain::new(ChainSpec {
        links: vec![Link::new("thigh", 0.45, 8.0, [0.2, 0.0], 0.15), Link::new("shank", 0.45, 4.0, [0.2, 0.0], 0.07)],
        muscles: vec![
            Muscle::new("flexor", ("base", [0.0, 0.05]), ("thigh", [0.1, 0.02])).with_max_force(1500.0),
            Muscle::new("extensor", ("base", [0.0, -0.05]), ("thigh", [0.1, -0.02])).with_max_force(1200.0),
            Muscle::new("knee flexor", ("thigh", [0.3, -0.03]), ("shank", [0.05, -0.02])).with_max_force(900.0),
            Muscle::new("knee extensor", ("thigh", [0.3, 0.04]), ("shank", [0.05, 0.03])).with_max_force(1100.0),
            Muscle::new("biarticular", ("base", [0.0, -0.06]), ("shank", [0.04, -0.02])).with_max_force(400.0),
        ],
        gravity: [0.0, -9.81],
        ..Default::default()
    })
    .unwrap()
}

/// `big_n` samples of one period of a swing large and fast enough to saturate the weaker
/// muscles of [`swing`] at times: θ, θ̇, θ̈.
fn swing_motion(big_n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (mut th, mut thd, mut thdd) = (vec![], vec![], vec![]);
    let w = 2.0 * std::f64::consts::PI;
    for s in 0..big_n {
        let t = s as f64 / big_n as f64;
        th.extend([-1.2 + 1.1 * (w * t).sin(), 0.9 * (2.0 * w * t + 0.5).sin()]);
        thd.extend([1.1 * w * (w * t).cos(), 1.8 * w * (2.0 * w * t + 0.5).cos()]);
        thdd.extend([-1.1 * w * w * (w * t).sin(), -3.6 * w * w * (2.0 * w * t + 0.5).sin()]);
    }
    (th, thd, thdd)
}

/// Each chunk of 256 samples (the work item the module docs describe; the constant is
/// private) starts cold: zero multipliers, no active set known. The estimates therefore do
/// not depend on how a batch is split among threads. The samples of a chunk get the same
/// forces, reserve torques and statuses, bit for bit, and the same iteration counts as in a
/// batch of their own, and they are settled by the same paths.
#[test]
fn each_chunk_of_a_batch_gives_what_it_gives_alone() {
    let (chain, m) = (swing(), 5);
    let (th, thd, thdd) = swing_motion(3 * 256);
    let reserves = [30.0, 30.0];
    let settings = Settings { reserves: Some(&reserves), parallelism: seq(), ..Default::default() };
    let whole = static_optimization(&chain, &Inputs::new(&th, &thd, &thdd), &settings).unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut paths = [0; 6];
    for c in 0..3 {
        let (a, b) = (c * 256, (c + 1) * 256);
        let alone = static_optimization(
            &chain,
            &Inputs::new(&th[2 * a..2 * b], &thd[2 * a..2 * b], &thdd[2 * a..2 * b]),
            &settings,
        )
        .unwrap();
        assert_eq!(bits(&whole.muscle_forces[a * m..b * m]), bits(&alone.muscle_forces), "chunk {c}: forces");
        assert_eq!(bits(&whole.reserve_torque[a * 2..b * 2]), bits(&alone.reserve_torque), "chunk {c}: reserves");
        assert_eq!(bits(&whole.status[a..b]), bits(&alone.status), "chunk {c}: status");
        assert_eq!(bits(&whole.iterations[a..b]), bits(&alone.iterations), "chunk {c}: iterations");
        for (p, c) in paths.iter_mut().zip(alone.settled.counts()) {
            *p += c.1;
        }
    }
    assert_eq!(whole.settled.counts().map(|c| c.1), paths);
}

/// A smooth, densely sampled trajectory whose active sets change (bounds reached and left), with the bounds of
/// the model or given per sample (scaled smoothly, as force-length-velocity scaling would):
/// every sample's forces, activations, reserve torques and cost are the exhaustive
/// enumeration's, including where the set changes (where a prediction accepted on a loose
/// test would be off by the overshoot). Most samples here are settled by the previous sample's active set, four at
/// a time, so this checks that path against an independent solver at every sample.
#[test]
fn trajectory_through_changing_active_sets_is_optimal_everywhere() {
    let chain = swing();
    let big_n = 3000;
    let (th, thd, thdd) = swing_motion(big_n);
    let w = 2.0 * std::f64::consts::PI;
    // The max_force of each muscle of `swing`.
    let model_max = [1500.0, 1200.0, 900.0, 1100.0, 400.0];
    let m = model_max.len();
    let scaled: Vec<f64> = (0..big_n * m)
        .map(|e| model_max[e % m] * (0.75 + 0.25 * (3.0 * w * (e / m) as f64 / big_n as f64 + (e % m) as f64).sin()))
        .collect();
    for per_sample in [None, Some(&scaled[..])] {
        optimal_along(&chain, (&th, &thd, &thdd), per_sample, &model_max, None, 1.0);
    }
    // Weights other than 1 (the objective's terms w (F / F_max)², written four samples at a
    // time where the prediction settles them).
    // With bounds per sample too: the four-sample prediction then sets each lane's curvatures
    // F_max² / (2 w) itself.
    for per_sample in [None, Some(&scaled[..])] {
        optimal_along(&chain, (&th, &thd, &thdd), per_sample, &model_max, Some(&[1.5, 0.7, 1.0, 2.0, 0.5]), 1.0);
    }
}

/// The same trajectory slowed down a hundred-millionfold in its accelerations (ten-thousandfold in its
/// velocities), without gravity: joint torques of about 1e-8 N m. Reserves and muscles alike then carry
/// 1e-8 of what they carried, and no upper bound is reached, but muscles still switch off where the torque
/// they serve changes sign. The solver's tests are relative to the sample's terms: the prediction and the
/// Newton loop must settle these samples as they settle torques of newton metres, against the enumeration
/// at every sample, to the same relative precision.
#[test]
fn a_trajectory_of_tiny_torques_is_optimal_everywhere() {
    let mut spec = swing().spec().clone();
    spec.gravity = [0.0, 0.0];
    let chain = Chain::new(spec).unwrap();
    let (th, thd, thdd) = swing_motion(3000);
    let thd: Vec<f64> = thd.iter().map(|x| x * 1e-4).collect();
    let thdd: Vec<f64> = thdd.iter().map(|x| x * 1e-8).collect();
    optimal_along(&chain, (&th, &thd, &thdd), None, &[1500.0, 1200.0, 900.0, 1100.0, 400.0], None, 1e-8);
}

/// Static optimisation of [`swing`]-shaped `chain` along `motion` (θ, θ̇, θ̈), with reserves of 30 N m and
/// the bounds `per_sample` (or the model's, `model_max`) and the muscles' `weights` (or 1), checked against the
/// enumeration at every sample;
/// `unit` is the size of the torques against the swing's (the tolerances scale with it).
fn optimal_along(
    chain: &Chain,
    motion: (&[f64], &[f64], &[f64]),
    per_sample: Option<&[f64]>,
    model_max: &[f64],
    weights: Option<&[f64]>,
    unit: f64,
) {
    let (th, thd, thdd) = motion;
    let (n, m) = (2, model_max.len());
    let big_n = th.len() / n;
    let reserves = [30.0, 30.0];
    let arms = moment_arms(chain, th, seq()).unwrap();
    let max_forces = match per_sample {
        Some(f) => MaxForces::PerSample(f),
        None => MaxForces::Model,
    };
    let settings =
        Settings { reserves: Some(&reserves), max_forces, weights, parallelism: seq(), ..Default::default() };
    let so = static_optimization(chain, &Inputs::new(th, thd, thdd), &settings).unwrap();
    let weight = |i: usize| weights.map_or(1.0, |w| w[i]);
    let mut changes = 0;
    let mut predicted = 0;
    let mut last: Option<Vec<u8>> = None;
    let mut sets = Vec::with_capacity(big_n);
    for s in 0..big_n {
        let fmax: Vec<f64> = match per_sample {
            Some(f) => f[s * m..(s + 1) * m].to_vec(),
            None => model_max.to_vec(),
        };
        let a = DMatrix::from_fn(n, m + n, |r, c| {
            if c < m {
                arms[(s * n + r) * m + c]
            } else if c - m == r {
                1.0
            } else {
                0.0
            }
        });
        let b = DVector::from_iterator(n, (0..n).map(|k| so.joint_torque[s * n + k]));
        let h: Vec<f64> = (0..m + n)
            .map(|i| if i < m { 2.0 * weight(i) / (fmax[i] * fmax[i]) } else { 2.0 / (30.0 * 30.0) })
            .collect();
        let upper: Vec<f64> = (0..m + n).map(|i| if i < m { fmax[i] } else { f64::INFINITY }).collect();
        // The enumeration's tolerances are absolute at the scale of the swing (newton metres): it
        // solves the problem in units of `unit` (forces x / unit, torques b / unit, bounds
        // F_max / unit, curvatures h unit²: the same optimum, scaled).
        let scaled = Plain {
            a,
            b: b / unit,
            h: h.iter().map(|h| h * unit * unit).collect(),
            upper: upper.iter().map(|u| u / unit).collect(),
            muscles: m,
        };
        let x = enumerate(&scaled).expect("feasible with reserves") * unit;
        assert_eq!(so.status[s], 0.0, "sample {s}");
        for i in 0..m {
            let got = so.muscle_forces[s * m + i];
            assert!((got - x[i]).abs() <= 1e-8 * unit * fmax[i], "sample {s}, F_{i} = {got} vs {}", x[i]);
            let act = so.activation[s * m + i];
            assert!((act - x[i] / fmax[i]).abs() <= 1e-8 * unit, "sample {s}, a_{i} = {act} vs {}", x[i] / fmax[i]);
        }
        for k in 0..n {
            let got = so.reserve_torque[s * n + k];
            assert!((got - x[m + k]).abs() <= 1e-8 * unit * 30.0, "sample {s}, r_{k} = {got} vs {}", x[m + k]);
        }
        let cost: f64 = (0..m + n).map(|i| 0.5 * h[i] * x[i] * x[i]).sum();
        assert!(
            (so.objective[s] - cost).abs() <= 1e-9 * cost.max(1e-12 * unit * unit),
            "sample {s}: {} vs {cost}",
            so.objective[s]
        );
        predicted += usize::from(so.iterations[s] == 1.0);
        let set: Vec<u8> = (0..m)
            .map(|i| u8::from(x[i] > 1e-9 * unit * fmax[i]) + u8::from(x[i] >= fmax[i] * (1.0 - 1e-12)))
            .collect();
        changes += usize::from(last.as_ref().is_some_and(|l| *l != set));
        last = Some(set.clone());
        sets.push(set);
    }
    // The motion must cross bounds for the test to test the crossing, and most samples
    // must be settled by the prediction for it to test that.
    assert!(changes >= 6, "the active set changed only {changes} times");
    assert!(predicted >= big_n * 9 / 10, "{predicted} of {big_n} samples predicted");
    let mut got = so.settled;
    (got.newton, got.exact_active_set) = (got.newton + got.exact_active_set, 0);
    assert_eq!(settled_by_schedule(&sets, 256), got, "the paths that settled the samples");
}

/// The paths that settle the samples of a p = 2 batch in one thread, when every sample is optimal, from their
/// optimal active sets `sets` (per muscle: 0 at zero, 1 free, 2 at F_max), by the schedule the module docs
/// describe: each chunk of `chunk` samples starts cold (its first sample is solved by Newton's method); a sample
/// after a solved one tries that one's active set, four samples at once when four are left in the chunk; a
/// prediction is accepted exactly when the sample's optimal active set is the one tried (the active set's
/// equalities then give the optimum, and any other set's solution violates a KKT condition of the sample); a
/// sample refused by the four-sample prediction is solved on its own after the sample before it, and so tries
/// that sample's set. Newton's method here counts its samples with those it ends by the exact solution of their
/// active set (which is not told apart from outside).
fn settled_by_schedule(sets: &[Vec<u8>], chunk: usize) -> Settled {
    let mut e = Settled::default();
    let alone = |e: &mut Settled, t: usize, known: bool| {
        if known && sets[t] == sets[t - 1] {
            e.prediction += 1;
        } else {
            e.newton += 1;
        }
    };
    for c0 in (0..sets.len()).step_by(chunk) {
        let c1 = (c0 + chunk).min(sets.len());
        alone(&mut e, c0, false);
        let mut s = c0 + 1;
        while s < c1 {
            if s + 4 > c1 {
                alone(&mut e, s, true);
                s += 1;
                continue;
            }
            for t in s..s + 4 {
                if sets[t] == sets[s - 1] {
                    e.four_sample_prediction += 1;
                } else {
                    alone(&mut e, t, true);
                }
            }
            s += 4;
        }
    }
    e
}

/// One joint, no bound active, p = 2: F_m = τ r_m F_max,m² / Σ_j r_j² F_max,j² (stationarity
/// 2 F_m / F_max,m² = λ r_m and the torque balance Σ r_m F_m = τ, solved for λ).
#[test]
fn one_joint_closed_form() {
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("forearm", 0.3, 1.5, [0.13, 0.0], 0.01)],
        muscles: vec![
            Muscle::new("a", ("base", [0.0, 0.03]), ("forearm", [0.05, 0.01])).with_max_force(800.0),
            Muscle::new("b", ("base", [0.02, 0.04]), ("forearm", [0.08, 0.01])).with_max_force(400.0),
            Muscle::new("c", ("base", [-0.01, 0.02]), ("forearm", [0.03, 0.02])).with_max_force(1200.0),
        ],
        gravity: [0.0, -9.81],
        ..Default::default()
    })
    .unwrap();
    let theta = [0.4, -0.3, 0.9];
    let zero = [0.0; 3];
    let so = static_optimization(&chain, &Inputs::new(&theta, &zero, &zero), &Settings::default()).unwrap();
    let r = moment_arms(&chain, &theta, Parallelism::Sequential).unwrap();
    let fmax = [800.0, 400.0, 1200.0];
    for s in 0..3 {
        let tau = so.joint_torque[s];
        let den: f64 = (0..3).map(|m| r[s * 3 + m].powi(2) * fmax[m] * fmax[m]).sum();
        for m in 0..3 {
            let want = tau * r[s * 3 + m] * fmax[m] * fmax[m] / den;
            assert!(want > 0.0 && want < fmax[m], "the closed form needs no bound active: {want}");
            let got = so.muscle_forces[s * 3 + m];
            assert!((got - want).abs() <= 1e-10 * want, "sample {s}, muscle {m}: {got} vs {want}");
            assert!((so.activation[s * 3 + m] - want / fmax[m]).abs() <= 1e-12);
        }
        assert_eq!(so.status[s], 0.0);
        // Stopped at the exact optimum: one Newton step from a cold start.
        assert!(so.iterations[s] <= 2.0, "{}", so.iterations[s]);
    }
}

/// A joint the muscles cannot balance: infeasible without reserves (NaN forces, the other
/// samples solved), and with a reserve the muscle saturates and the reserve carries the
/// excess: min (F/100)² + r² s.t. 0.05 F + r = 10 gives F = 192 unbounded, so F = 100 and
/// r = 5.
#[test]
fn infeasible_without_reserves_and_the_reserve_carries_the_excess() {
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("l", 0.3, 1.0, [0.1, 0.0], 0.01)],
        muscles: vec![Muscle::new("m", ("base", [0.0, 0.05]), ("l", [0.05, 0.0])).with_max_force(100.0)],
        gravity: [0.0, 0.0],
        ..Default::default()
    })
    .unwrap();
    // I_J = I + m l_C² = 0.02 kg m²: θ̈ = 500 needs 10 N m; θ̈ = 50 needs 1 N m.
    let theta = [0.0, 0.0];
    let thdd = [500.0, 50.0];
    let zero = [0.0; 2];
    let arms = [0.05, 0.05];
    let inputs = Inputs::new(&theta, &zero, &thdd);
    let base = Settings { moment_arms: Some(&arms), ..Default::default() };
    let so = static_optimization(&chain, &inputs, &base).unwrap();
    assert_eq!(so.status, vec![Status::Infeasible as u8 as f64, 0.0]);
    assert!(so.muscle_forces[0].is_nan() && so.objective[0].is_nan());
    assert!((so.muscle_forces[1] - 20.0).abs() < 1e-10);
    let reserves = [1.0];
    let so = static_optimization(&chain, &inputs, &Settings { reserves: Some(&reserves), ..base }).unwrap();
    assert_eq!(so.status, vec![0.0, 0.0]);
    assert!((so.joint_torque[0] - 10.0).abs() < 1e-12);
    assert!((so.muscle_forces[0] - 100.0).abs() < 1e-12, "{}", so.muscle_forces[0]);
    assert!((so.reserve_torque[0] - 5.0).abs() < 1e-10, "{}", so.reserve_torque[0]);
    assert!((so.objective[0] - (1.0 + 25.0)).abs() < 1e-9);
}

/// The geometric moment arms given as data give the same estimates, bit for bit; a NaN
/// sample is flagged and leaves the others alone; threads change nothing.
#[test]
fn given_moment_arms_nan_samples_and_threads() {
    let case = jointload_suite::seeded_case(4, 700, true, 5);
    let ch = &case.chain;
    let m = ch.n_muscles();
    let fmax: Vec<f64> = (0..m).map(|i| 1500.0 + 100.0 * i as f64).collect();
    let reserves = vec![20.0; ch.n_links()];
    let thdd: Vec<f64> = case.theta_ddot.iter().map(|x| x * 0.1).collect();
    let mut theta = case.theta.clone();
    theta[5 * 4 + 2] = f64::NAN;
    let inputs = Inputs::new(&theta, &case.theta_dot, &thdd).contact_forces(&case.contact_forces);
    let settings = Settings {
        max_forces: MaxForces::PerMuscle(&fmax),
        reserves: Some(&reserves),
        parallelism: Parallelism::Sequential,
        ..Default::default()
    };
    let so = static_optimization(ch, &inputs, &settings).unwrap();
    let arms = moment_arms(ch, &theta, Parallelism::Sequential).unwrap();
    let given = static_optimization(ch, &inputs, &Settings { moment_arms: Some(&arms), ..settings }).unwrap();
    assert_eq!(
        so.muscle_forces.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        given.muscle_forces.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(so.status[5], Status::NonFiniteInput as u8 as f64);
    assert!(so.muscle_forces[5 * m..6 * m].iter().all(|x| x.is_nan()));
    assert!(so.status.iter().enumerate().all(|(s, &x)| s == 5 || x == 0.0));
    let two = static_optimization(ch, &inputs, &Settings { parallelism: Parallelism::Threads(2), ..settings }).unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&so.muscle_forces), bits(&two.muscle_forces), "threads");
    assert_eq!(bits(&so.iterations), bits(&two.iterations), "threads");
    // Every optimal sample is counted once, by the path that settled it, whatever the thread count.
    assert_eq!(so.settled.counts().iter().map(|c| c.1).sum::<usize>(), 699, "{:?}", so.settled);
    assert_eq!(so.settled, two.settled, "threads");
}

#[test]
fn bad_settings_are_typed_errors() {
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("a", 0.3, 1.0, [0.1, 0.0], 0.01), Link::new("b", 0.3, 1.0, [0.1, 0.0], 0.01)],
        muscles: vec![Muscle::new("m", ("base", [0.0, 0.05]), ("a", [0.05, 0.0]))],
        ..Default::default()
    })
    .unwrap();
    let z = [0.0; 2];
    let inputs = Inputs::new(&z, &z, &z);
    let e = static_optimization(&chain, &inputs, &Settings::default()).unwrap_err();
    assert!(e.to_string().starts_with("max_forces: expected the muscles' maximum forces"), "{e}");
    let f = [300.0];
    let s = Settings { max_forces: MaxForces::PerMuscle(&f), ..Default::default() };
    let e = static_optimization(&chain, &inputs, &s).unwrap_err();
    assert!(matches!(e, Error::UnactuatedJoint { joint: 2, .. }), "{e}");
    let only = [1];
    let ok = static_optimization(&chain, &inputs, &Settings { joints: Some(&only), ..s }).unwrap();
    assert_eq!(ok.status, vec![0.0]);
    let e = static_optimization(&chain, &inputs, &Settings { exponent: 0.5, ..s }).unwrap_err();
    assert!(e.to_string().starts_with("exponent: expected a finite number >= 1"), "{e}");
    for bad in [-3.0, 0.0] {
        let bad = [bad];
        let e = static_optimization(&chain, &inputs, &Settings { max_forces: MaxForces::PerMuscle(&bad), ..s })
            .unwrap_err();
        assert!(e.to_string().contains("max_forces: expected finite values > 0"), "{e}");
        let e = static_optimization(&chain, &inputs, &Settings { weights: Some(&bad), ..s }).unwrap_err();
        assert!(e.to_string().contains("weights: expected finite values > 0"), "{e}");
        let reserves = [10.0, bad[0]];
        let e = static_optimization(&chain, &inputs, &Settings { reserves: Some(&reserves), ..s }).unwrap_err();
        assert!(e.to_string().contains("reserves: expected finite values > 0"), "{e}");
    }
    // Joint 2, which no muscle of the model spans, is no error when a reserve can carry its
    // torque or when the moment arms given have a muscle span it.
    let reserves = [10.0, 10.0];
    let ok = static_optimization(&chain, &inputs, &Settings { reserves: Some(&reserves), ..s }).unwrap();
    assert_eq!(ok.status, vec![0.0]);
    // (Then it is one muscle for two joints whose gravity torques, 4.905 and 0.981 N·m with
    // both links level, are not in the ratio 0.05 : 0.02 of its arms: infeasible, a status
    // of the sample and not an error of the model.)
    let arms = [0.05, 0.02];
    let so = static_optimization(&chain, &inputs, &Settings { moment_arms: Some(&arms), ..s }).unwrap();
    assert_eq!(so.status, vec![Status::Infeasible as u8 as f64]);
    let t = [1.0];
    let e = static_optimization(&chain, &inputs.muscle_forces(&t), &s).unwrap_err();
    assert!(matches!(e, Error::UnusedInput { argument: "muscle_forces", .. }), "{e}");
    let e = Chain::new(ChainSpec {
        links: vec![Link::new("a", 0.3, 1.0, [0.1, 0.0], 0.01)],
        muscles: vec![Muscle::new("m", ("base", [0.0, 0.05]), ("a", [0.05, 0.0])).with_max_force(0.0)],
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(e.to_string(), "muscles[0].max_force: expected a value > 0 N, found 0");
}

/// No joint, or a joint twice, is a typed error (a repeated joint would split its torque
/// between two reserves and report one).
#[test]
fn empty_and_repeated_joints_are_typed_errors() {
    let chain = one_link(Muscle::new("m", ("base", [0.0, 0.05]), ("l", [0.05, 0.0])).with_max_force(100.0));
    let (th, z) = ([0.1], [0.0]);
    let inputs = Inputs::new(&th, &z, &z);
    let reserves = [10.0];
    for (joints, found) in [(&[][..], "none"), (&[1, 1][..], "joint 1 twice (at positions 0 and 1)")] {
        let s = Settings { joints: Some(joints), reserves: Some(&reserves), ..Default::default() };
        let e = static_optimization(&chain, &inputs, &s).unwrap_err();
        assert!(matches!(&e, Error::InvalidOption { argument, .. } if argument == "joints"), "{e}");
        assert!(e.to_string().contains(found), "{e}");
    }
}

/// Every value of every output is written, whatever the sample's status, the reserves and the
/// joints chosen (the Python package hands out its output arrays uninitialised, so a value
/// left unwritten would be whatever the memory held). The buffers start filled with a NaN of
/// a payload no computation makes, and none of it may be left.
#[test]
fn every_value_of_every_output_is_written() {
    use jointload::optimisation::static_optimization_into;
    use jointload::outputs::{Buffers, Output, STATIC_OPTIMIZATION};
    let junk = f64::from_bits(0x7ff8_dead_beef_0001);
    let run = |chain: &Chain, inputs: &Inputs<'_>, settings: &Settings<'_>| -> Vec<(Output, usize, Vec<f64>)> {
        let big_n = inputs.theta.len() / chain.n_links();
        let (n, m) = (chain.n_links(), chain.n_muscles());
        let per = |o: Output| match o {
            Output::MuscleForces | Output::Activation => m,
            Output::ReserveTorque | Output::JointTorque => n,
            _ => 1,
        };
        let mut bufs: Vec<Vec<f64>> = STATIC_OPTIMIZATION.iter().map(|&o| vec![junk; big_n * per(o)]).collect();
        let mut out = Buffers::new();
        for (&o, b) in STATIC_OPTIMIZATION.iter().zip(bufs.iter_mut()) {
            out = out.with(o, b);
        }
        static_optimization_into(chain, inputs, settings, out).unwrap();
        STATIC_OPTIMIZATION.iter().zip(bufs).map(|(&o, b)| (o, big_n, b)).collect()
    };
    let unwritten = |got: &[(Output, usize, Vec<f64>)]| -> Vec<String> {
        got.iter()
            .flat_map(|(o, _, b)| {
                b.iter()
                    .enumerate()
                    .filter(|(_, x)| x.to_bits() == junk.to_bits())
                    .map(move |(i, _)| format!("{o:?}[{i}]"))
            })
            .collect()
    };
    // One link and one muscle that cannot hold θ̈ = 500 without a reserve; a NaN sample; 40
    // ordinary samples, settled four at a time after the first.
    let one = Chain::new(ChainSpec {
        links: vec![Link::new("l", 0.3, 1.0, [0.1, 0.0], 0.01)],
        muscles: vec![Muscle::new("m", ("base", [0.0, 0.05]), ("l", [0.05, 0.0])).with_max_force(100.0)],
        gravity: [0.0, -9.81],
        ..Default::default()
    })
    .unwrap();
    let big_n = 43;
    let theta: Vec<f64> = (0..big_n).map(|s| if s == 1 { f64::NAN } else { -1.0 + 0.01 * s as f64 }).collect();
    let thdd: Vec<f64> = (0..big_n).map(|s| if s == 2 { 500.0 } else { 1.0 }).collect();
    let zero = vec![0.0; big_n];
    let inputs = Inputs::new(&theta, &zero, &thdd);
    for exponent in [2.0, 1.5] {
        let got = run(&one, &inputs, &Settings { exponent, parallelism: seq(), ..Default::default() });
        let status = &got.iter().find(|g| g.0 == Output::Status).unwrap().2;
        assert_eq!(status[1], Status::NonFiniteInput as u8 as f64);
        assert_eq!(status[2], Status::Infeasible as u8 as f64);
        assert!(status[3..].iter().all(|&c| c == 0.0), "{status:?}");
        assert_eq!(unwritten(&got), Vec::<String>::new(), "p = {exponent}");
    }
    // Four links, reserves at joints 1 and 3 only (joints 2 and 4 have none); two threads.
    let case = jointload_suite::seeded_case(4, 700, true, 5);
    let ch = &case.chain;
    let thdd: Vec<f64> = case.theta_ddot.iter().map(|x| x * 0.1).collect();
    let inputs = Inputs::new(&case.theta, &case.theta_dot, &thdd).contact_forces(&case.contact_forces);
    let reserves = vec![20.0; 4];
    let fmax: Vec<f64> = (0..ch.n_muscles()).map(|i| 1500.0 + 100.0 * i as f64).collect();
    for joints in [&[1usize, 3][..], &[1, 2, 3, 4][..]] {
        let settings = Settings {
            reserves: Some(&reserves),
            joints: Some(joints),
            max_forces: MaxForces::PerMuscle(&fmax),
            parallelism: Parallelism::Threads(2),
            ..Default::default()
        };
        let got = run(ch, &inputs, &settings);
        assert_eq!(unwritten(&got), Vec::<String>::new(), "joints {joints:?}");
    }
}

/// The joint torques static optimisation balances are inverse dynamics' (distal form) for
/// every load a sample can carry, contacts at points that move from sample to sample
/// included, over several of its chunks of 256 samples (each evaluated on its own window of
/// the inputs), for one contact and for several.
#[test]
fn the_balanced_torques_are_inverse_dynamics_with_every_load() {
    for links in [1, 3] {
        let case = jointload_suite::seeded_case(links, 700, true, 11);
        let ch = &case.chain;
        let c = ch.n_contacts();
        let points: Vec<f64> = (0..700 * c * 2).map(|i| 0.01 * ((i * 7) % 23) as f64).collect();
        let base: Vec<f64> = (0..700 * 2).map(|i| 0.1 * ((i * 5) % 13) as f64 - 0.6).collect();
        let inputs = Inputs::new(&case.theta, &case.theta_dot, &case.theta_ddot)
            .contact_forces(&case.contact_forces)
            .contact_points(&points, jointload::PointFrame::Link)
            .contact_moments(&case.contact_moments)
            .base_acceleration(&base);
        let reserves = vec![1e4; links];
        let fmax = vec![2000.0; ch.n_muscles()];
        let settings =
            Settings { reserves: Some(&reserves), max_forces: MaxForces::PerMuscle(&fmax), ..Default::default() };
        let so = static_optimization(ch, &inputs, &settings).unwrap();
        let id = jointload::inverse_dynamics(ch, &inputs, &jointload::Options::default()).unwrap();
        for (s, (a, b)) in so.joint_torque.iter().zip(&id.joint_torque).enumerate() {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{links} links, value {s}: {a} vs {b}");
        }
    }
}

/// The status names are the ones the results document, in the order of the codes.
#[test]
fn each_status_is_named_by_its_code() {
    let named = [
        (Status::Optimal, "optimal"),
        (Status::Infeasible, "infeasible"),
        (Status::MaxIterations, "max_iterations"),
        (Status::NonFiniteInput, "non_finite_input"),
    ];
    for (code, (status, name)) in named.into_iter().enumerate() {
        assert_eq!(status as usize, code);
        assert_eq!((status.name(), STATUS[code]), (name, name));
    }
}

/// A p = 2 problem without reserves, of `rows` joints, its moment arms by muscle (`at`).
fn quadratic(rows: usize, at: Vec<f64>, b: Vec<f64>, fmax: Vec<f64>) -> Qp {
    let m = fmax.len();
    problem(rows, at, b, fmax, vec![1.0; m], 2.0, vec![0.0; m])
}

/// One sample's problem without reserves in the solver's form, as the library builds it:
/// for p = 1 the proximal subproblem with centres `offset` (a quadratic term per muscle,
/// curvature F_max² / (2w), that of the first step).
fn problem(
    rows: usize,
    at: Vec<f64>,
    b: Vec<f64>,
    fmax: Vec<f64>,
    weight: Vec<f64>,
    exponent: f64,
    offset: Vec<f64>,
) -> Qp {
    let m = fmax.len();
    let mut qp = Qp {
        rows,
        vars: m,
        muscles: m,
        at,
        b,
        weight,
        scale: fmax,
        exponent,
        quadratic: exponent == 2.0 || exponent == 1.0,
        offset,
        prox: exponent == 1.0,
        curv: vec![],
        colmax: vec![],
    };
    qp.curvatures();
    qp.column_sizes();
    qp
}

/// One solver `Work` (the public `solve`'s working vectors, meant to be kept and reused)
/// serves problems of other sizes in turn: each is solved to the multipliers that follow
/// from stationarity, x_m minimising (x / F_m)² − λ·R_m x, so x_m = λ·R_m F_m² / 2.
///
/// - one joint, muscles with arms r_m and no bound active: Σ r_m x_m = b gives
///   λ = 2 b / Σ r_m² F_m²;
/// - k joints, one muscle each (arm r_i): x_i = b_i / r_i, λ_i = 2 x_i / (r_i F_i²). With 10
///   joints the problem is past the row counts the solver has unrolled copies for (1 to 9).
#[test]
fn one_work_serves_problems_of_other_sizes() {
    let one_joint = |r: &[f64], b: f64, f: &[f64]| {
        let lambda = 2.0 * b / r.iter().zip(f).map(|(r, f)| r * r * f * f).sum::<f64>();
        (quadratic(1, r.to_vec(), vec![b], f.to_vec()), vec![lambda])
    };
    let diagonal = |k: usize| {
        let r: Vec<f64> = (0..k).map(|i| 0.03 + 0.01 * i as f64).collect();
        let b: Vec<f64> = (0..k).map(|i| 5.0 + i as f64).collect();
        let f: Vec<f64> = (0..k).map(|i| 800.0 + 50.0 * i as f64).collect();
        let at = (0..k * k).map(|e| if e / k == e % k { r[e / k] } else { 0.0 }).collect();
        let lambda = (0..k).map(|i| 2.0 * (b[i] / r[i]) / (r[i] * f[i] * f[i])).collect();
        (quadratic(k, at, b, f), lambda)
    };
    // Every change of size in turn: rows only, muscles only, both, and back.
    let problems = [
        one_joint(&[0.04, 0.02], 10.0, &[1000.0, 800.0]),
        diagonal(2),
        one_joint(&[0.04, 0.02], 10.0, &[1000.0, 800.0]),
        one_joint(&[0.04, 0.02, 0.05], 10.0, &[1000.0, 800.0, 600.0]),
        diagonal(10),
        diagonal(3),
        one_joint(&[0.04, 0.02], 10.0, &[1000.0, 800.0]),
    ];
    let mut w = Work::default();
    for (p, (qp, want)) in problems.iter().enumerate() {
        w.forget();
        let mut lambda = vec![0.0; qp.rows];
        assert_eq!(solve(qp, &mut lambda, &mut w).0, Status::Optimal, "problem {p}");
        for (got, want) in lambda.iter().zip(want) {
            assert!((got - want).abs() <= 1e-12 * want, "problem {p}: λ {lambda:?} against {want:?}");
        }
    }
}

/// A one-link chain (I_J = I + m l_C² = 0.02 kg m², no gravity: τ = 0.02 θ̈) with `m`
/// muscles, whose geometry is not used (the tests give the moment arms), solved with p = 1
/// for the samples `thdd` (θ̈), moment arms `r` (the same at every sample), weights `w` and
/// F_max per sample `fmax` (M values each).
fn lever_p1(r: &[f64], w: &[f64], thdd: &[f64], fmax: &[f64]) -> jointload::optimisation::StaticOptimization {
    let m = r.len();
    let muscles = (0..m)
        .map(|i| Muscle::new(format!("m{i}"), ("base", [0.0, 0.05]), ("l", [0.05, 0.0])).with_max_force(1.0))
        .collect();
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("l", 0.3, 1.0, [0.1, 0.0], 0.01)],
        muscles,
        gravity: [0.0, 0.0],
        ..Default::default()
    })
    .unwrap();
    let zero = vec![0.0; thdd.len()];
    let arms: Vec<f64> = (0..thdd.len()).flat_map(|_| r.iter().copied()).collect();
    let settings = Settings {
        exponent: 1.0,
        weights: Some(w),
        max_forces: MaxForces::PerSample(fmax),
        moment_arms: Some(&arms),
        parallelism: seq(),
        ..Default::default()
    };
    static_optimization(&chain, &Inputs::new(&zero, &zero, thdd), &settings).unwrap()
}

/// p = 1 with muscles that all cost the same per unit of torque (w_m / (F_max,m r_m) the
/// same, here 1/32 exactly): every force set that meets the torque has the same cost
/// (τ / 32), and the one returned is the first proximal step's. That step, from zero with
/// η_m = F_max,m² / (2 w_m), minimises the cost plus Σ w_m (F_m / F_max,m)², and the cost is
/// the same all over the set: it is the p = 2 optimum, F_m ∝ r_m F_max,m² / w_m, which here
/// puts every muscle at the same activation, τ / Σ r_m F_max,m (a bound is reached by all
/// of them at once, at τ = Σ r_m F_max,m).
#[test]
fn muscles_tied_in_cost_share_the_torque_at_one_activation() {
    let f = [1024.0, 512.0, 256.0];
    let w = [1.0, 2.0, 0.5];
    // r_m = 32 w_m / F_max,m.
    let r = [1.0 / 32.0, 1.0 / 8.0, 1.0 / 16.0];
    let capacity: f64 = r.iter().zip(&f).map(|(r, f)| r * f).sum();
    // θ̈ for τ of 5 N m, 20 N m, 90 % of the capacity, the capacity, and within 1e-10 of it
    // and of 0 (every muscle free, within the finish's bound tolerance of a bound).
    let thdd: Vec<f64> = [5.0, 20.0, 0.9 * capacity, capacity, (1.0 - 1e-10) * capacity, 1e-10 * capacity]
        .iter()
        .map(|t| t / 0.02)
        .collect();
    let fmax: Vec<f64> = thdd.iter().flat_map(|_| f).collect();
    let so = lever_p1(&r, &w, &thdd, &fmax);
    for s in 0..thdd.len() {
        let tau = so.joint_torque[s];
        assert_eq!(so.status[s], 0.0, "sample {s}");
        let want = (tau / capacity).min(1.0);
        let a = &so.activation[s * 3..s * 3 + 3];
        for i in 0..3 {
            assert!((a[i] - want).abs() <= 1e-12, "τ = {tau}: activations {a:?}, not all {want}");
        }
        assert!((so.objective[s] - tau / 32.0).abs() <= 1e-12 * tau, "τ = {tau}: {}", so.objective[s]);
        if want < 1.0 {
            // The first step's active set (one muscle's column spans the row, the others are
            // tied to it) is proved optimal at once: the sample, solved alone, takes the
            // iterations of that step's problem only, min Σ (w_m / F_m) x_m + w_m (x_m / F_m)²
            // (the p = 1 subproblem: curvature η_m = F_m² / (2 w_m), centre −η_m w_m / F_m).
            let one = lever_p1(&r, &w, &thdd[s..s + 1], &f);
            // The centres −η_m w_m / F_m = −F_m / 2 of the first step (from zero).
            let first =
                problem(1, r.to_vec(), vec![tau], f.to_vec(), w.to_vec(), 1.0, f.iter().map(|f| -f / 2.0).collect());
            let (status, iterations) = solve(&first, &mut [0.0], &mut Work::default());
            assert_eq!(status, Status::Optimal);
            assert_eq!(one.iterations[0], iterations as f64, "τ = {tau}: more than the first proximal step");
        }
    }
}

/// p = 1 on two joints, where the cheap two-joint muscle (arms 0.03 and 0.03, F_max 10⁴ N)
/// carries joint 1 and works against joint 2's extension, which the cheap extensor (arm
/// −0.04, 10⁴ N) makes up; the one-joint flexor of joint 1 (0.05, 10³ N) stays at 0. Joint 2's
/// multiplier is then negative and the two-joint muscle's stationarity sums terms of
/// opposite signs. The first proximal step (from zero) already reaches that vertex, so the
/// exact solution of its active set must be proved optimal at once: the iterations are those
/// of the first step's problem alone, and the multipliers are the linear programme's, from
/// the free muscles' stationarity: −0.04 λ₂ = 10⁻⁴, 0.03 (λ₁ + λ₂) = 10⁻⁴ (whatever the
/// torques, while that vertex is the optimum).
#[test]
fn a_two_joint_muscle_opposed_at_one_joint_is_proved_optimal_at_the_first_step() {
    let at = vec![0.05, 0.0, 0.0, -0.04, 0.03, 0.03];
    let fmax = vec![1000.0, 1e4, 1e4];
    let lambda2 = -1e-4 / 0.04;
    let want = [1e-4 / 0.03 - lambda2, lambda2];
    // The last with the two-joint muscle within 1e-10 of its bound (free, 300 N m / 0.03).
    for b in [[10.0, -1.0], [5.0, -0.5], [300.0 * (1.0 - 1e-10), -1.0]] {
        let mk = |offset: Vec<f64>| problem(2, at.clone(), b.to_vec(), fmax.clone(), vec![1.0; 3], 1.0, offset);
        // The first step: centres −F_max / 2 (η w / F_max from zero).
        let first = mk(fmax.iter().map(|f| -f / 2.0).collect());
        let (status, steps_first) = solve(&first, &mut [0.0; 2], &mut Work::default());
        assert_eq!(status, Status::Optimal);
        let mut qp = mk(vec![0.0; 3]);
        let mut lambda = [0.0; 2];
        let (status, iterations) = solve_linear(&mut qp, &mut lambda, &mut Work::default());
        assert_eq!(status, Status::Optimal, "b = {b:?}");
        for r in 0..2 {
            assert!((lambda[r] - want[r]).abs() <= 1e-12 * want[r].abs(), "b = {b:?}: λ {lambda:?}, want {want:?}");
        }
        assert_eq!(iterations, steps_first, "b = {b:?}: more than the first proximal step");
    }
}

/// p = 1 with two muscles whose cost per unit of torque differs by a small part δ (arms r
/// and (1 − δ) r, F_max = F, weights 1): the cheaper one carries the whole torque, the
/// linear programme's only optimum. The proximal steps tell them apart:
///
/// - the first, from zero, is the p = 2 optimum plus the linear cost:
///   x_i = F² (λ r_i − 1/F) / 2 for both, λ from the torque;
/// - each later one, from the step before with η = θ F² / 2 (θ = 10, 100, … up to 10⁶), moves
///   along the torque's level line u = (1 − δ, −1) by t = η δ / (F (1 + (1 − δ)²)) (the cost
///   falls by δ / F per unit of t, the proximal term rises by t² |u|² / (2η)), until the
///   dearer muscle's force reaches 0.
///
/// So the steps are counted in closed form, and the solver takes one iteration for each
/// (every step from the second on is solved by the active set of the one before). At the
/// cap the subproblems' centres are about θ F / 2, up to 5·10⁸ N against forces of 400 N:
/// their residuals are at the rounding of the centres, which the stopping test must allow
/// for, or steps take more iterations.
#[test]
fn muscles_nearly_tied_in_cost_are_told_apart() {
    for (f, delta, thdd) in [
        (1000.0, 1e-3, 1000.0),
        (1000.0, 1e-5, 1000.0),
        (1000.0, 1e-6, 1000.0),
        (100.0, 1e-7, 100.0),
        (100.0, 3e-8, 100.0),
    ] {
        // Alone, and beside a third muscle ten times cheaper (arm 0.05, F_max F / 10, weight
        // 0.01) that stays at its bound from the first step on: the pair then shares what it
        // leaves, τ − 0.005 F, and each step's active set (the pair free, the third at its
        // bound) is again the one before's.
        for capped in [false, true] {
            for cheaper in [0, 1] {
                let mut r = vec![0.05; 2];
                r[1 - cheaper] *= 1.0 - delta;
                let (mut w, mut fmax) = (vec![1.0, 1.0], vec![f, f]);
                if capped {
                    r.push(0.05);
                    w.push(0.01);
                    fmax.push(f / 10.0);
                }
                let so = lever_p1(&r, &w, &[thdd], &fmax);
                let what = format!("δ = {delta}, F = {f}, capped: {capped}");
                let tau = so.joint_torque[0] - if capped { 0.05 * f / 10.0 } else { 0.0 };
                assert_eq!(so.status[0], 0.0, "{what}");
                let want = tau / r[cheaper];
                let x = &so.muscle_forces;
                assert!((x[cheaper] - want).abs() <= 1e-9 * want, "{what}: {x:?}, want {want} on muscle {cheaper}");
                assert_eq!(x[1 - cheaper], 0.0, "{what}");
                if capped {
                    assert_eq!(x[2], f / 10.0, "{what}");
                }
                // The torque met as tightly as by any estimate (the subproblems far into the
                // steps meet it only to the rounding of their centres).
                let given: f64 = r.iter().zip(x).map(|(r, x)| r * x).sum();
                let scale = r.iter().zip(x).fold(so.joint_torque[0].abs(), |a, (r, x)| a.max((r * x).abs()));
                assert!((given - so.joint_torque[0]).abs() <= 1e-12 * scale, "{what}: torque {given}");
                // The steps, in closed form.
                let lambda = (tau + (r[0] + r[1]) * f / 2.0) / ((r[0] * r[0] + r[1] * r[1]) * f * f / 2.0);
                let dearer = f * f * (lambda * r[1 - cheaper] - 1.0 / f) / 2.0;
                let rho = 1.0 - delta;
                let (mut moved, mut theta, mut steps) = (0.0, 1.0, 1);
                while moved < dearer {
                    theta = (theta * 10.0f64).min(1e6);
                    moved += theta * f * f / 2.0 * delta / (f * (1.0 + rho * rho));
                    steps += 1;
                }
                assert!(moved - dearer > 1e-3 * dearer / steps as f64, "the count is not at a margin");
                assert_eq!(so.iterations[0], steps as f64, "{what}: one iteration per proximal step");
            }
        }
    }
}

/// p = 1 at a vertex with no free muscle: the torque is exactly what the cheaper muscle
/// gives at its bound (arm 0.5, F_max = 2 τ). The active set's system then has nothing to
/// solve for (it is singular), and the optimum is recognised by the duality gap alone.
#[test]
fn a_vertex_with_no_free_muscle_is_optimal() {
    let thdd = [1000.0, 2000.0];
    let tau: Vec<f64> = thdd.iter().map(|a| lever_p1(&[0.5], &[1.0], &[*a], &[1.0]).joint_torque[0]).collect();
    let fmax: Vec<f64> = tau.iter().flat_map(|t| [2.0 * t, 1000.0]).collect();
    let so = lever_p1(&[0.5, 0.01], &[1.0, 1.0], &thdd, &fmax);
    for s in 0..2 {
        assert_eq!(so.status[s], 0.0, "sample {s}");
        assert_eq!(&so.muscle_forces[2 * s..2 * s + 2], &[2.0 * tau[s], 0.0], "sample {s}");
    }
    assert_eq!(so.settled, Settled { duality_gap: 2, ..Default::default() });
}

/// The infeasibility certificate's margin: a sample is proved infeasible when dᵀτ exceeds
/// the largest dᵀR F within the bounds by more than 1e-9 of the size of the terms compared
/// (|dᵀτ| and Σ F_max,m |(Rᵀd)_m|), and not otherwise. One joint, whose muscles can give at
/// most S = Σ r_m F_max,m: at τ = S (1 + ε) the margin is ε S against 1e-9 (2 + ε) S, so the
/// line is at ε = 2e-9; a sample infeasible by less than it is not proved so (max_iterations).
#[test]
fn infeasibility_is_proved_beyond_its_margin_only() {
    let (r, fmax) = (vec![0.05, 0.03], vec![1000.0, 800.0]);
    let capacity = 0.05 * 1000.0 + 0.03 * 800.0;
    let mut w = Work::default();
    for (eps, want) in [(1e-3, Status::Infeasible), (3e-9, Status::Infeasible), (1.5e-9, Status::MaxIterations)] {
        let qp = quadratic(1, r.clone(), vec![capacity * (1.0 + eps)], fmax.clone());
        let mut lambda = vec![0.0];
        w.forget();
        let (status, _) = solve(&qp, &mut lambda, &mut w);
        assert_eq!(status, want, "ε = {eps}");
    }
}

/// Two joints, each with its own two muscles: the first asked for twice what its muscles
/// can give, the second for nothing. The certificate is then zero on the second joint's row
/// (its multiplier and residual stay exactly 0), which must not stop it proving the first.
#[test]
fn an_infeasible_joint_beside_an_unloaded_one_is_proved_infeasible() {
    let at = vec![0.05, 0.0, 0.03, 0.0, 0.0, 0.04, 0.0, 0.02];
    let fmax = vec![1000.0, 800.0, 900.0, 700.0];
    let qp = quadratic(2, at, vec![2.0 * (0.05 * 1000.0 + 0.03 * 800.0), 0.0], fmax);
    let (mut lambda, mut w) = (vec![0.0; 2], Work::default());
    let (status, _) = solve(&qp, &mut lambda, &mut w);
    assert_eq!(status, Status::Infeasible);
}

/// A p = 2 problem whose optimum is known by construction, with that optimum: x and λ.
struct Constructed {
    qp: Qp,
    x: Vec<f64>,
    /// Whether the variables strictly inside their bounds at x span the rows with an
    /// A C Aᵀ of condition ≤ 1e6: the optimum then moves with the torques by at most that
    /// factor, and its multipliers are bounded (the solver must find it).
    well_posed: bool,
    /// Per muscle: made degenerate (at a bound with a zero bound multiplier).
    degenerate: Vec<bool>,
}

/// The multipliers λ* are drawn first; each variable is then the minimiser of its term of
/// the Lagrangian at λ*: a muscle x_m = clip(s_m F_m² / (2 w_m), 0, F_m) with s = Aᵀλ*, a
/// reserve r_k = λ*_k ρ_k² / 2; and the torques are b = A x. This x minimises the Lagrangian
/// at λ* and meets the equalities, so it is the optimum (the only one: the objective is
/// strictly convex). The draws favour what makes the solver's work hard:
///
/// - degenerate muscles, at a bound with a zero bound multiplier: F_m = 2 w_m / s_m puts the
///   unclipped minimiser exactly at F_m, and a moment arm made orthogonal to λ* (s_m = 0)
///   puts it exactly at 0;
/// - nearly parallel moment arms (a muscle's column copied with a relative change of 1e-9
///   to 1e-3);
/// - F_max over four decades (curvatures over eight);
/// - reserves.
fn constructed(rng: &mut Stream) -> Constructed {
    let j = 1 + rng.below(3);
    let m = j + 1 + rng.below(5);
    let mut at: Vec<f64> = (0..j * m).map(|_| rng.range(-0.06, 0.06)).collect();
    let wide = rng.unit() < 0.3;
    let mut f: Vec<f64> =
        (0..m).map(|_| if wide { 10f64.powf(rng.range(1.0, 5.0)) } else { 10f64.powf(rng.range(2.0, 3.5)) }).collect();
    let weight: Vec<f64> = (0..m).map(|_| if rng.unit() < 0.5 { 1.0 } else { rng.range(0.5, 2.0) }).collect();
    if rng.unit() < 0.3 {
        let from = rng.below(m);
        for i in 0..m {
            if i == from || rng.unit() >= 0.5 {
                continue;
            }
            let e = 10f64.powf(rng.range(-9.0, -3.0));
            for r in 0..j {
                at[i * j + r] = at[from * j + r] * (1.0 + e * rng.range(-1.0, 1.0));
            }
        }
    }
    let lambda: Vec<f64> = (0..j).map(|_| rng.range(-1.0, 1.0) * 10f64.powf(rng.range(-3.0, 0.0))).collect();
    let s_of = |at: &[f64], i: usize| (0..j).map(|r| at[i * j + r] * lambda[r]).sum::<f64>();
    let mut degenerate = vec![false; m];
    for i in 0..m {
        let u = rng.unit();
        let s = s_of(&at, i);
        degenerate[i] = (u < 0.25 && s > 0.0) || (u < 0.4 && j > 1);
        if u < 0.25 && s > 0.0 {
            f[i] = 2.0 * weight[i] / s;
        } else if u < 0.4 && j > 1 {
            let ll: f64 = lambda.iter().map(|x| x * x).sum();
            for r in 0..j {
                at[i * j + r] -= s / ll * lambda[r];
            }
        }
    }
    let rho: Option<Vec<f64>> = (rng.unit() < 0.25).then(|| (0..j).map(|_| 10f64.powf(rng.range(0.0, 2.0))).collect());
    let mut x: Vec<f64> = (0..m).map(|i| (s_of(&at, i) * f[i] * f[i] / (2.0 * weight[i])).clamp(0.0, f[i])).collect();
    let mut scale = f.clone();
    let mut weights = weight.clone();
    if let Some(rho) = &rho {
        add_reserves(rho, &lambda, &mut at, &mut x, &mut scale, &mut weights);
    }
    let v = x.len();
    let qp = constructed_qp(j, m, at, &x, weights, scale, 2.0);
    // A C Aᵀ over the variables inside their bounds by more than 1e-6 of F_max.
    let mut k = DMatrix::<f64>::zeros(j, j);
    for i in 0..v {
        if i >= m || (x[i] > 1e-6 * f[i] && x[i] < (1.0 - 1e-6) * f[i]) {
            let col = DVector::from_column_slice(&qp.at[i * j..(i + 1) * j]);
            k += qp.curv[i] * &col * col.transpose();
        }
    }
    let eig = k.symmetric_eigenvalues();
    let well_posed = eig.min() > 0.0 && eig.max() <= 1e6 * eig.min();
    Constructed { qp, x, well_posed, degenerate }
}

/// Reserve k, the unit column of row k, at its minimiser r_k = λ_k ρ_k² / 2 (2 r_k / ρ_k² =
/// λ_k), appended to a constructed problem's columns, forces, scales and weights.
fn add_reserves(
    rho: &[f64],
    lambda: &[f64],
    at: &mut Vec<f64>,
    x: &mut Vec<f64>,
    scale: &mut Vec<f64>,
    weights: &mut Vec<f64>,
) {
    let j = lambda.len();
    for k in 0..j {
        at.extend((0..j).map(|r| if r == k { 1.0 } else { 0.0 }));
        x.push(lambda[k] * rho[k] * rho[k] / 2.0);
        scale.push(rho[k]);
        weights.push(1.0);
    }
}

/// A constructed problem's `Qp` (p = 2, or p = 1 with its proximal centres at 0), its torques
/// b = A x.
fn constructed_qp(j: usize, m: usize, at: Vec<f64>, x: &[f64], weight: Vec<f64>, scale: Vec<f64>, exponent: f64) -> Qp {
    let v = x.len();
    let b: Vec<f64> = (0..j).map(|r| (0..v).map(|i| at[i * j + r] * x[i]).sum()).collect();
    let mut qp = Qp {
        rows: j,
        vars: v,
        muscles: m,
        at,
        b,
        weight,
        scale,
        exponent,
        quadratic: true,
        offset: vec![0.0; v],
        prox: exponent == 1.0,
        curv: vec![],
        colmax: vec![],
    };
    qp.curvatures();
    qp.column_sizes();
    qp
}

/// The constructed problems solved cold (λ = 0) and warm (from the previous problem's
/// multipliers and active set), each checked against the KKT conditions with the solver's
/// own λ, and, where the problem is well posed, against the constructed optimum. A
/// well-posed problem must be solved; one that is not (a feasible set with no point inside
/// every bound, an ill-conditioned active set) may end as max_iterations, but what is called
/// optimal must be.
#[test]
fn constructed_optima_degenerate_and_ill_conditioned_are_found() {
    let mut rng = Stream::new(20261225);
    let mut w = Work::default();
    let mut lambda = Vec::new();
    let (mut solved, mut posed) = (0, 0);
    for case in 0..3000 {
        let c = constructed(&mut rng);
        let qp = &c.qp;
        let (j, v, m) = (qp.rows, qp.vars, qp.muscles);
        posed += c.well_posed as usize;
        for warm in [false, true] {
            if !warm {
                w.forget();
                lambda = vec![0.0; j];
            } else {
                lambda.resize(j, 0.0);
            }
            let (status, _) = solve(qp, &mut lambda, &mut w);
            let at = format!(
                "case {case} ({} warm: {warm}): {status:?}",
                if c.well_posed { "well posed" } else { "not well posed" }
            );
            if c.well_posed {
                assert_eq!(status, Status::Optimal, "{at}");
            }
            if status != Status::Optimal {
                continue;
            }
            solved += 1;
            let x = w.solution()[..v].to_vec();
            let col = |i: usize| &qp.at[i * j..(i + 1) * j];
            let (worst, size) = equalities_miss(qp, &x);
            assert!(worst <= 1e-11 * size, "{at}: residual {worst:e} of {size:e}");
            for i in 0..v {
                let s: f64 = (0..j).map(|r| col(i)[r] * lambda[r]).sum();
                let y = s * qp.curv[i];
                let f = qp.scale[i];
                if i >= m {
                    assert!(
                        (x[i] - y).abs() <= 1e-8 * (x[i].abs() + 1e-3 * f),
                        "{at}: reserve {i}: {} against {y}",
                        x[i]
                    );
                    continue;
                }
                assert!((0.0..=f).contains(&x[i]), "{at}: muscle {i}: {} outside [0, {f}]", x[i]);
                let ok = if x[i] == 0.0 {
                    y <= 1e-8 * f
                } else if x[i] == f {
                    y >= (1.0 - 1e-8) * f
                } else {
                    (x[i] - y).abs() <= 1e-8 * f
                };
                assert!(ok, "{at}: muscle {i}: force {} against its minimiser {y} at λ {lambda:?}", x[i]);
                if c.well_posed {
                    assert!(
                        (x[i] - c.x[i]).abs() <= 1e-8 * f,
                        "{at}: muscle {i}: {} against the optimum {}",
                        x[i],
                        c.x[i]
                    );
                }
            }
        }
    }
    // Most problems are well posed, and most of the others are solved too.
    assert!(posed > 1000 && solved > 5500, "{posed} well posed, {solved} of 6000 solves optimal");
}

/// A non-finite moment arm (given as data) or bound (given per sample) makes its sample
/// "non_finite_input" with NaN forces, though its joint torques are finite, on the path of
/// the samples settled four at a time as on the one-sample path (a sample at either place in
/// a trajectory); the other samples are solved.
#[test]
fn a_non_finite_moment_arm_or_bound_makes_a_non_finite_sample() {
    let chain = swing();
    let (n, m, big_n) = (2, 5, 64);
    let (th, thd, thdd) = swing_motion(big_n);
    let thdd: Vec<f64> = thdd.iter().map(|x| x * 0.2).collect();
    let model_max = [1500.0, 1200.0, 900.0, 1100.0, 400.0];
    let reserves = [30.0, 30.0];
    let clean = moment_arms(&chain, &th, seq()).unwrap();
    let bounds: Vec<f64> = (0..big_n * m).map(|e| model_max[e % m]).collect();
    let cases: [(usize, &str, f64); 6] = [
        (13, "arm", f64::NAN),
        (30, "arm", f64::INFINITY),
        (47, "arm", f64::NEG_INFINITY),
        (22, "bound", f64::NAN),
        (41, "bound", f64::INFINITY),
        (1, "arm", f64::NAN),
    ];
    for (bad, what, value) in cases {
        let mut arms = clean.clone();
        let mut fmax = bounds.clone();
        if what == "arm" {
            arms[(bad * n + 1) * m + 2] = value;
        } else {
            fmax[bad * m + 3] = value;
        }
        let settings = Settings {
            reserves: Some(&reserves),
            moment_arms: Some(&arms),
            max_forces: MaxForces::PerSample(&fmax),
            parallelism: seq(),
            ..Default::default()
        };
        let so = static_optimization(&chain, &Inputs::new(&th, &thd, &thdd), &settings).unwrap();
        for s in 0..big_n {
            let want = if s == bad { Status::NonFiniteInput } else { Status::Optimal };
            assert_eq!(so.status[s], want as u8 as f64, "{what} {value} at sample {bad}: sample {s}");
            assert!(so.joint_torque[s * n..(s + 1) * n].iter().all(|x| x.is_finite()), "sample {s}");
            assert_eq!(
                so.muscle_forces[s * m..(s + 1) * m].iter().all(|x| x.is_nan()),
                s == bad,
                "{what} {value} at sample {bad}: sample {s}"
            );
        }
    }
}

/// Coincident attachments reported for the sample they happen at, also past the first chunk
/// of 256 samples, whose inverse dynamics and moment arms are computed for a window of the
/// batch: a muscle from (0.1, 0) on the base to (0.1, 0) on a link hinged at the origin has no
/// line of action when θ = 0, here at sample 300 only.
#[test]
fn coincident_attachments_are_reported_at_their_sample() {
    let chain = one_link(Muscle::new("m", ("base", [0.1, 0.0]), ("l", [0.1, 0.0])).with_max_force(100.0));
    for at in [300, 3, 511, 512] {
        let mut theta = vec![0.5; 600];
        theta[at] = 0.0;
        let zero = vec![0.0; 600];
        let e = static_optimization(&chain, &Inputs::new(&theta, &zero, &zero), &Settings::default()).unwrap_err();
        assert!(matches!(e, Error::CoincidentAttachments { sample, muscle: 0, .. } if sample == at), "{at}: {e}");
    }
}

/// A one-link chain (link "l": 0.3 m, 1 kg, centre of mass at 0.1 m, 0.01 kg m²) with one
/// muscle, under the default gravity.
fn one_link(muscle: Muscle) -> Chain {
    Chain::new(ChainSpec {
        links: vec![Link::new("l", 0.3, 1.0, [0.1, 0.0], 0.01)],
        muscles: vec![muscle],
        ..Default::default()
    })
    .unwrap()
}

/// Every sample starts from the solution of the sample before it, whichever path settled that one (the
/// four-sample prediction included, whose solutions are held in its lanes): so each sample of the swing
/// takes the iterations it takes when solved right after its predecessor alone, in a batch of the two
/// (there the predecessor is solved cold, to the same optimum). Samples settled in one iteration by a
/// prediction agree either way; the test is about those the Newton loop solves, from the predecessor's
/// multipliers.
#[test]
fn every_sample_starts_from_its_predecessor() {
    let chain = swing();
    let big_n = 3000;
    let (th, thd, thdd) = swing_motion(big_n);
    let reserves = [30.0, 30.0];
    let settings = Settings { reserves: Some(&reserves), parallelism: seq(), ..Default::default() };
    let whole = static_optimization(&chain, &Inputs::new(&th, &thd, &thdd), &settings).unwrap();
    let mut newton = 0;
    for s in (1..big_n).filter(|s| s % 256 != 0) {
        let (a, b) = (2 * (s - 1), 2 * (s + 1));
        let pair = static_optimization(&chain, &Inputs::new(&th[a..b], &thd[a..b], &thdd[a..b]), &settings).unwrap();
        assert_eq!(pair.status[1], whole.status[s], "sample {s}");
        assert_eq!(pair.iterations[1], whole.iterations[s], "sample {s}: iterations");
        newton += usize::from(whole.iterations[s] > 1.0);
    }
    // Enough samples solved by the Newton loop for the warm start to matter.
    assert!(newton >= 10, "{newton} samples took more than one iteration");
}

/// The exact line step of the Newton loop for quadratic terms: along λ + t·step the dual's derivative
/// q'(t) = stepᵀ(b − A x(t)), x_i(t) the clipped minimiser of each term, is piecewise linear and decreasing;
/// the step is its zero (the dual's maximum along the line), or 0 when q'(0) ≤ 0. Against bisection on the
/// sign of q'(t), evaluated from its definition, on 3,000 random problems of 1 to 4 joints and 1 to 6
/// muscles, with and without reserves (without them q' can stay positive: the step is then unbounded), and
/// with proximal centres (p = 1's subproblems) in some, some of them exactly on a bound, from random
/// multipliers or from zero (where a muscle then sits exactly on a kink), with no torque in some. Bisection
/// brackets the zero to a few ulps: the two must agree to 1e-9 of t, except where the slope is exactly 0
/// from the zero on (the dual flat: every muscle clipped and no torque): there any step from the zero on is
/// a maximiser.
#[test]
fn the_exact_line_step_is_the_dual_maximum_along_the_step() {
    let mut rng = Stream::new(202612252);
    let (mut interior, mut beyond, mut unbounded, mut none, mut flat) = (0, 0, 0, 0, 0);
    for _ in 0..3000 {
        let j = 1 + rng.below(4);
        let m = 1 + rng.below(6);
        let reserves = rng.unit() < 0.5;
        let prox = rng.unit() < 0.3;
        let v = m + if reserves { j } else { 0 };
        let mut at = vec![0.0; j * v];
        for i in 0..m {
            for r in 0..j {
                at[i * j + r] = if rng.unit() < 0.2 { 0.0 } else { 0.1 * (rng.unit() - 0.4) };
            }
        }
        for k in 0..v - m {
            at[(m + k) * j + k] = 1.0;
        }
        // No torque in a tenth of the problems: from λ = 0 the slope is then exactly 0.
        let unloaded = rng.unit() < 0.1;
        let b: Vec<f64> = (0..j).map(|_| if unloaded { 0.0 } else { 100.0 * (rng.unit() - 0.5) }).collect();
        let fmax: Vec<f64> = (0..m).map(|_| 10f64.powf(2.0 + 1.5 * rng.unit())).collect();
        let rho: Vec<f64> = (0..v - m).map(|_| 1.0 + 30.0 * rng.unit()).collect();
        let weight: Vec<f64> = (0..v).map(|i| if i < m { 0.5 + 1.5 * rng.unit() } else { 1.0 }).collect();
        // A proximal centre exactly on a bound in half the cases: from λ = 0 (below) the muscle
        // then sits exactly on that kink, at 0 or at F_max.
        let offset: Vec<f64> = (0..v)
            .map(|i| {
                let u = rng.unit();
                match (prox && i < m, u) {
                    (false, _) => 0.0,
                    (true, u) if u < 0.25 => 0.0,
                    (true, u) if u < 0.5 => fmax[i],
                    (true, _) => fmax[i] * (1.2 * rng.unit() - 0.1),
                }
            })
            .collect();
        let mut qp = Qp {
            rows: j,
            vars: v,
            muscles: m,
            at,
            b,
            weight,
            scale: fmax.iter().chain(&rho).copied().collect(),
            exponent: 2.0,
            quadratic: true,
            offset,
            prox,
            curv: vec![],
            colmax: vec![],
        };
        qp.curvatures();
        qp.column_sizes();
        // λ = 0 in a third of the problems: the cold start, where every muscle sits exactly at
        // its centre (y = o, at 0 without a proximal centre), on a kink or not, entering or not
        // as the step moves it.
        let cold = rng.unit() < 0.3;
        let lambda: Vec<f64> = (0..j).map(|_| if cold { 0.0 } else { 0.5 * (rng.unit() - 0.5) }).collect();
        let step: Vec<f64> = (0..j).map(|_| rng.unit() - 0.5).collect();
        // q'(t) from its definition.
        let slope = |t: f64| {
            let mut d: f64 = (0..j).map(|r| step[r] * qp.b[r]).sum();
            for i in 0..v {
                let col = &qp.at[i * j..(i + 1) * j];
                let s: f64 = (0..j).map(|r| col[r] * (lambda[r] + t * step[r])).sum();
                let sigma: f64 = (0..j).map(|r| col[r] * step[r]).sum();
                let y = qp.offset[i] + qp.curv[i] * s;
                let x = if i < m { y.clamp(0.0, qp.scale[i]) } else { y };
                d -= sigma * x;
            }
            d
        };
        let got = exact_line_step(&qp, &lambda, &step);
        if slope(0.0) <= 0.0 {
            assert_eq!(got, 0.0, "no ascent along the step");
            none += 1;
            continue;
        }
        let mut hi = 1e-6;
        while slope(hi) > 0.0 && hi < 1e300 {
            hi *= 2.0;
        }
        if slope(hi) > 0.0 {
            // ∞, or a step far beyond the last breakpoint when the slope's rate, zero past it,
            // is left at rounding size (the line search takes steps below 1 only).
            assert!(got > 1e6, "the dual grows without bound along the step: got {got}");
            unbounded += 1;
            continue;
        }
        let mut lo = 0.0;
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if slope(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let want = 0.5 * (lo + hi);
        // Past `want` the slope is ≤ 0 and falls: where it is exactly 0 at `got` it is 0 all the
        // way from `want` (every muscle clipped, no torque left along the step), and every step
        // from `want` on, ∞ included, is a maximiser.
        if got > want && slope(got.min(1e300)) == 0.0 {
            flat += 1;
            continue;
        }
        assert!((got - want).abs() <= 1e-9 * want, "step {got} vs {want} (slope there {})", slope(got));
        // Where the maximum lies: before or past the last breakpoint (every clipped variable settled).
        let settled = (0..m).all(|i| {
            let col = &qp.at[i * j..(i + 1) * j];
            let sigma: f64 = (0..j).map(|r| col[r] * step[r]).sum();
            let s: f64 = (0..j).map(|r| col[r] * (lambda[r] + want * step[r])).sum();
            let y = qp.offset[i] + qp.curv[i] * s;
            let dy = qp.curv[i] * sigma;
            dy == 0.0 || (y >= qp.scale[i] && dy > 0.0) || (y <= 0.0 && dy < 0.0)
        });
        if settled {
            beyond += 1;
        } else {
            interior += 1;
        }
    }
    // Each case is reached often.
    assert!(
        interior >= 300 && beyond >= 100 && unbounded >= 30 && none >= 300 && flat >= 5,
        "{interior} {beyond} {unbounded} {none} {flat}"
    );
}

/// The exact solution of an active set (what the Newton loop's `polish` computes) on the constructed
/// problems, whose optimum x* is unique:
///
/// - given x* itself (its variables at a bound stay there), it must be found, to 1e-8 of each F_max;
/// - given x* with its degenerate muscles (at a bound with a zero multiplier) moved inside their bounds,
///   the solution lands on the bound to rounding: the muscle is fixed there and the set solved again,
///   and x* must be found the same;
/// - given any other active set (each muscle at 0, free or at F_max at random), the answer, if any, meets
///   the KKT conditions it checks, which only x* does: it must be x* (to the same tolerance).
#[test]
fn the_exact_solution_of_an_active_set_is_the_optimum_or_refused() {
    let mut rng = Stream::new(202612253);
    let (mut optimal, mut degenerate, mut refused, mut found) = (0, 0, 0, 0);
    for case in 0..3000 {
        let c = constructed(&mut rng);
        if !c.well_posed {
            continue;
        }
        let qp = &c.qp;
        let m = qp.muscles;
        let near = |x: &[f64], at: &str| {
            for i in 0..m {
                let f = qp.scale[i];
                assert!(
                    (x[i] - c.x[i]).abs() <= 1e-8 * f,
                    "case {case} ({at}): muscle {i}: {} against {}",
                    x[i],
                    c.x[i]
                );
            }
        };
        // The optimal set must be found where its solution computed with nalgebra meets the
        // equalities to 1e-13 of their terms (the exact solution is checked against 1e-12: an
        // ill-conditioned set, which leaves more, may be refused).
        let none = vec![false; m];
        match exact_active_set(qp, &c.x) {
            Some((x, _)) => {
                near(&x, "the optimal set");
                optimal += 1;
            }
            None => assert!(!clean_solution(qp, &c.x, &none), "case {case}: the optimal set refused"),
        }
        // A degenerate muscle (at a bound, the unclipped minimiser there too) moved inside.
        // It must be found where the freed set's solution (nalgebra's) is as above and lands
        // on that bound to 1e-10 of F_max, well within the 1e-9 by which it is fixed there: an
        // ill-conditioned freed set (nearly parallel columns at large curvatures) may land
        // beyond, and then be refused.
        let inside = |freed: &[bool]| -> Vec<f64> {
            (0..qp.vars)
                .map(|i| match freed.get(i) {
                    Some(true) if c.x[i] == 0.0 => 1e-3 * qp.scale[i],
                    Some(true) => (1.0 - 1e-3) * qp.scale[i],
                    _ => c.x[i],
                })
                .collect()
        };
        if let Some(first) = c.degenerate.iter().position(|&d| d) {
            let freed: Vec<bool> = (0..m).map(|i| i == first).collect();
            let found = exact_active_set(qp, &inside(&freed));
            if clean_solution(qp, &c.x, &freed) {
                degenerate += 1;
                let (x, _) = found.unwrap_or_else(|| panic!("case {case}: a degenerate muscle freed: refused"));
                near(&x, "a degenerate muscle freed");
            } else if let Some((x, _)) = found {
                near(&x, "a degenerate muscle freed, ill-conditioned");
            }
            // All of them freed: each round fixes those that land beyond a bound, and a set that
            // needs more than three rounds is refused; an answer must still be the optimum.
            if let Some((x, _)) = exact_active_set(qp, &inside(&c.degenerate)) {
                near(&x, "every degenerate muscle freed");
            }
        }
        // A random active set.
        let mut other = c.x.clone();
        for i in 0..m {
            let f = qp.scale[i];
            other[i] = [0.0, 0.5 * f, f][rng.below(3)];
        }
        match exact_active_set(qp, &other) {
            Some((x, _)) => {
                near(&x, "a random set");
                found += 1;
            }
            None => refused += 1,
        }
    }
    // Most optimal sets are found; a random set is mostly refused, and found where it is the
    // optimal one (or becomes it in the rounds).
    assert!(
        optimal > 1000 && degenerate > 300 && refused > 1000 && found > 20,
        "{optimal} {degenerate} {refused} {found}"
    );
}

/// Whether the equality-constrained optimum with the muscles strictly inside their bounds at `x` and
/// those marked `freed` free (the others fixed at their bound at `x`, the reserves free), solved with
/// nalgebra, meets the equalities to 1e-13 of their largest term, puts every freed muscle on its
/// bound at `x` to 1e-10 of F_max, and meets the other KKT conditions the exact solution is checked
/// against (to 1e-9 of F_max) with a margin: each other free muscle within its bounds, and each fixed
/// one's unclipped minimiser (curv · (Aᵀλ)) beyond its bound to 1e-10 of F_max; and whether every muscle's
/// minimiser is insensitive to the rounding of λ at the set's condition: curv_i ‖a_i‖ ‖λ‖ κ(K) · 1e-15
/// (ten times the unit roundoff) under 1e-10 of F_max (a large F_max, whose curvature is its square,
/// on an ill-conditioned set moves its minimiser by more than the 1e-9 to which the exact solution's
/// signs are checked).
fn clean_solution(qp: &Qp, x: &[f64], freed: &[bool]) -> bool {
    let (j, v, m) = (qp.rows, qp.vars, qp.muscles);
    let free: Vec<usize> = (0..v).filter(|&i| i >= m || freed[i] || (x[i] > 0.0 && x[i] < qp.scale[i])).collect();
    let mut rhs = DVector::from_column_slice(&qp.b);
    for i in (0..m).filter(|i| !free.contains(i)) {
        for r in 0..j {
            rhs[r] -= qp.at[i * j + r] * x[i];
        }
    }
    let mut k = DMatrix::<f64>::zeros(j, j);
    for &i in &free {
        let col = DVector::from_column_slice(&qp.at[i * j..(i + 1) * j]);
        k += qp.curv[i] * &col * col.transpose();
    }
    let eig = k.clone().symmetric_eigenvalues();
    let Some(lambda) = k.cholesky().map(|c| c.solve(&rhs)) else { return false };
    let kappa = eig.max() / eig.min();
    let sensitive = (0..m).any(|i| {
        let a = (0..j).map(|r| qp.at[i * j + r].powi(2)).sum::<f64>().sqrt();
        qp.curv[i] * a * lambda.norm() * kappa * 1e-15 > 1e-10 * qp.scale[i]
    });
    if sensitive {
        return false;
    }
    let y: Vec<f64> = (0..v).map(|i| qp.curv[i] * (0..j).map(|r| qp.at[i * j + r] * lambda[r]).sum::<f64>()).collect();
    let sol: Vec<f64> = (0..v).map(|i| if free.contains(&i) { y[i] } else { x[i] }).collect();
    let tol = 1e-10;
    let kkt = (0..m).all(|i| {
        let f = qp.scale[i];
        if freed[i] {
            (sol[i] - x[i]).abs() <= tol * f
        } else if free.contains(&i) {
            // Within its bounds, or the exact solution fixes it at the bound it crossed and
            // solves the set again (the case above), which at large curvatures moves the rest.
            sol[i] >= 0.0 && sol[i] <= f
        } else if x[i] == 0.0 {
            y[i] <= tol * f
        } else {
            y[i] >= f * (1.0 - tol)
        }
    });
    let (worst, size) = equalities_miss(qp, &sol);
    kkt && worst <= 1e-13 * size
}

/// The equalities at `x`: the largest |b_r − (A x)_r| (the terms subtracted one by one, as
/// the solver does) and the largest of their terms, |b_r| and |x_i| max_r |a_ri|.
fn equalities_miss(qp: &Qp, x: &[f64]) -> (f64, f64) {
    let (j, v) = (qp.rows, qp.vars);
    let mut size = qp.b.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let mut res = qp.b.clone();
    for i in 0..v {
        for r in 0..j {
            res[r] -= qp.at[i * j + r] * x[i];
        }
        size = size.max(x[i].abs() * qp.colmax[i]);
    }
    (res.iter().fold(0.0f64, |a, g| a.max(g.abs())), size)
}

/// A p = 1 problem whose optimum is known by construction, with that optimum.
struct ConstructedLinear {
    qp: Qp,
    x: Vec<f64>,
    lambda: Vec<f64>,
    /// Per muscle: free at the optimum (strictly inside its bounds).
    free: Vec<bool>,
    /// Whether the optimal set's system (the free muscles' stationarity and the equalities)
    /// is nonsingular with condition ≤ 1e6, so that its exact solution is accurate to
    /// rounding: the finish must then prove the optimum.
    well_posed: bool,
    /// Whether a muscle at a bound has s_m = c_m exactly (degenerate: the optimum may then
    /// not be the only one).
    degenerate: bool,
}

/// The multipliers λ* are drawn first; each muscle's moment arms are then made to give it
/// (Aᵀλ*)_m = c_m (1 − μ) at 0, c_m (1 + μ) at F_max, or exactly c_m when free, with
/// c_m = w_m / F_max,m its cost per unit of force and μ between 1e-6 and 0.5; the free ones
/// (as many as the rows, or, with reserves or in 15 % of the problems, any number up to it) get forces anywhere inside
/// their bounds, down to 1e-12 of F_max from either; a reserve k gets r_k = ρ_k² λ*_k / 2; and
/// the torques are b = A x ("exactly" up to the rounding of the construction, a few ulps).
/// Some problems have degenerate muscles, at a bound with s_m = c_m exactly (μ = 0), and some
/// no load at all (λ* = 0, every muscle at 0, b = 0). The KKT conditions of the linear programme hold at (x, λ*): x
/// minimises the Lagrangian Σ c_m F_m + Σ (r_k / ρ_k)² − λ*ᵀ(A x − b) over the bounds (a
/// muscle's term (c_m − s_m) F_m is smallest at 0 when s_m < c_m, at F_max when s_m > c_m,
/// and the same anywhere when s_m = c_m; a reserve's at 2 r_k / ρ_k² = λ*_k) and meets the
/// equalities. It is the only optimum: every optimum meets the KKT conditions with λ*, which
/// fix the bound muscles and the reserves, and the free muscles' columns, independent, then
/// fix the rest (without degenerate muscles, which that argument does not fix). λ* is the only
/// multiplier where the free columns and the reserves span the rows.
fn constructed_linear(rng: &mut Stream) -> ConstructedLinear {
    let j = 1 + rng.below(3);
    let m = j + 1 + rng.below(5);
    let reserves = rng.unit() < 0.4;
    let unloaded = rng.unit() < 0.04;
    let nf = if unloaded {
        0
    } else if reserves || rng.unit() < 0.15 {
        rng.below(j + 1)
    } else {
        j
    };
    let mut at: Vec<f64> = (0..j * m).map(|_| rng.range(-0.06, 0.06)).collect();
    let f: Vec<f64> = (0..m).map(|_| 10f64.powf(rng.range(2.0, 3.5))).collect();
    let weight: Vec<f64> = (0..m).map(|_| if rng.unit() < 0.5 { 1.0 } else { rng.range(0.5, 2.0) }).collect();
    let lambda: Vec<f64> = loop {
        if unloaded {
            break vec![0.0; j];
        }
        let l: Vec<f64> = (0..j).map(|_| rng.range(-0.1, 0.1)).collect();
        if l.iter().map(|x| x * x).sum::<f64>().sqrt() > 0.01 {
            break l;
        }
    };
    let ll: f64 = lambda.iter().map(|x| x * x).sum();
    let mut free = vec![false; m];
    let mut x = vec![0.0; m];
    let mut degenerate = false;
    for i in 0..m {
        if unloaded {
            // s = 0 < c_m: every muscle at 0.
            continue;
        }
        let c = weight[i] / f[i];
        let mu = if i >= nf && rng.unit() < 0.15 {
            degenerate = true;
            0.0
        } else {
            10f64.powf(rng.range(-6.0, -0.3))
        };
        let target = if i < nf {
            free[i] = true;
            let u = rng.unit();
            x[i] = f[i]
                * if u < 0.15 {
                    10f64.powf(-rng.range(1.0, 12.0))
                } else if u < 0.3 {
                    1.0 - 10f64.powf(-rng.range(1.0, 12.0))
                } else {
                    rng.range(0.05, 0.95)
                };
            c
        } else if rng.unit() < 0.5 {
            c * (1.0 - mu)
        } else {
            x[i] = f[i];
            c * (1.0 + mu)
        };
        let s: f64 = (0..j).map(|r| at[i * j + r] * lambda[r]).sum();
        for r in 0..j {
            at[i * j + r] += (target - s) / ll * lambda[r];
        }
    }
    let mut scale = f.clone();
    let mut weights = weight.clone();
    if reserves {
        let rho: Vec<f64> = (0..j).map(|_| 10f64.powf(rng.range(0.0, 2.0))).collect();
        add_reserves(&rho, &lambda, &mut at, &mut x, &mut scale, &mut weights);
    }
    let v = x.len();
    // The optimal set's system, as the finish solves it: [A_F D; 0 A_Fᵀ] (F_F, λ) =
    // (b − A_U F_U, c_F), D = diag(ρ² / 2) of the reserves.
    let mut sys = DMatrix::<f64>::zeros(j + nf, nf + j);
    for c in 0..nf {
        for r in 0..j {
            sys[(r, c)] = at[c * j + r];
            sys[(j + c, nf + r)] = at[c * j + r];
        }
    }
    for k in m..v {
        sys[(k - m, nf + k - m)] = 0.5 * scale[k] * scale[k];
    }
    let sv = sys.singular_values();
    let well_posed = sv.min() > 0.0 && sv.max() <= 1e6 * sv.min();
    let qp = constructed_qp(j, m, at, &x, weights, scale, 1.0);
    ConstructedLinear { qp, x, lambda, free, well_posed, degenerate }
}

/// The finish of p = 1 (the exact solution of the active set a proximal step reached, kept
/// when it meets the linear programme's KKT conditions) on the constructed problems, whose
/// optimum is unique: the optimal set, reached with any forces strictly inside the free
/// muscles' bounds, must give the optimum (and λ*, where it is the only multiplier) when its
/// system is well posed; any other set (a free muscle put at a bound, a bound muscle freed,
/// a random set) is refused or gives the optimum, the only point meeting them (with a
/// degenerate muscle, an optimum: a point that meets the bounds and the equalities at the
/// optimal cost). A degenerate muscle's multiplier is exactly on its sign's line, which the
/// finish must accept; with no load, every term of the equalities is 0. Where the
/// optimal face is not a single point in λ (fewer free muscles than rows and no reserves) the
/// system is singular and the set is left to the duality gap.
#[test]
fn the_linear_finish_proves_the_optimum_or_refuses() {
    let mut rng = Stream::new(202612254);
    let (mut optimal, mut singular, mut refused, mut found) = (0, 0, 0, 0);
    for case in 0..3000 {
        let c = constructed_linear(&mut rng);
        let qp = &c.qp;
        let (j, v, m) = (qp.rows, qp.vars, qp.muscles);
        // A found point must be the optimum. Where a free muscle is within 1e-8 of F_max of a
        // bound, a set that puts it there is met to the finish's tolerances (1e-9 of F_max at
        // a bound, 1e-9 of c_m in a multiplier's sign), which the set's condition magnifies;
        // and where the optimal set is not well posed, its solution is only as accurate as
        // its condition allows. There the point must meet the bounds and the equalities and
        // cost no more than the optimum's plus what those tolerances allow: it is optimal for
        // costs within 1e-9 of c, so within 2e-9 Σ c_m F_max,m = 2e-9 Σ w_m of the optimum.
        // Twice that, and 1e-12 of the cost, allow for the finish's other tolerances (the free
        // muscles' stationarity to 1e-10 of its terms, the equalities to 1e-12 of theirs).
        let clear = (0..m).all(|i| !c.free[i] || (c.x[i] > 1e-8 * qp.scale[i] && c.x[i] < (1.0 - 1e-8) * qp.scale[i]));
        let best: f64 = (0..v).map(|i| qp.cost(i, c.x[i])).sum();
        let slack = 4e-9 * qp.weight[..m].iter().sum::<f64>() + 1e-12 * best;
        let check = |x: &[f64], at: &str, exact: bool| {
            if exact {
                for i in 0..v {
                    let f = if i < m { qp.scale[i] } else { c.x[i].abs().max(1e-3) };
                    assert!(
                        (x[i] - c.x[i]).abs() <= 1e-9 * f,
                        "case {case} ({at}): variable {i}: {} against {}",
                        x[i],
                        c.x[i]
                    );
                }
                return;
            }
            for i in 0..m {
                assert!(x[i] >= 0.0 && x[i] <= qp.scale[i], "case {case} ({at}): muscle {i} at {}", x[i]);
            }
            let (worst, size) = equalities_miss(qp, x);
            assert!(worst <= 2e-12 * size, "case {case} ({at}): the equalities miss by {worst}");
            let cost: f64 = (0..v).map(|i| qp.cost(i, x[i])).sum();
            assert!(cost <= best + slack, "case {case} ({at}): cost {cost} against the optimum's {best}");
        };
        let near = |x: &[f64], at: &str| check(x, at, c.well_posed && clear && !c.degenerate);
        let nf = c.free.iter().filter(|&&f| f).count();
        let spans = nf == j || v > m;
        // The optimal set, reached with other forces inside the free muscles' bounds (the
        // proximal step's are not the optimum's).
        let mut reached = c.x.clone();
        for i in 0..m {
            if c.free[i] && rng.unit() < 0.5 {
                reached[i] = qp.scale[i] * rng.range(0.01, 0.99);
            }
        }
        for k in m..v {
            reached[k] *= rng.range(0.5, 1.5);
        }
        match linear_active_set(qp, &reached) {
            Some((x, lambda)) => {
                check(&x, "the optimal set", c.well_posed);
                if spans && c.well_posed {
                    let lmax = c.lambda.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                    for r in 0..j {
                        assert!(
                            (lambda[r] - c.lambda[r]).abs() <= 1e-9 * lmax,
                            "case {case}: λ {lambda:?} against {:?}",
                            c.lambda
                        );
                    }
                }
                optimal += 1;
            }
            None if !spans => singular += 1,
            None => assert!(!c.well_posed, "case {case}: the optimal set refused"),
        }
        // A free muscle put at a bound.
        if let Some(i) = (0..m).filter(|&i| c.free[i]).nth(rng.below(nf.max(1))) {
            let mut other = reached.clone();
            other[i] = if rng.unit() < 0.5 { 0.0 } else { qp.scale[i] };
            if let Some((x, _)) = linear_active_set(qp, &other) {
                near(&x, "a free muscle at a bound");
            }
        }
        // A bound muscle freed.
        if let Some(i) = (0..m).filter(|&i| !c.free[i]).nth(rng.below(m - nf)) {
            let mut other = reached.clone();
            other[i] = 0.5 * qp.scale[i];
            if let Some((x, _)) = linear_active_set(qp, &other) {
                near(&x, "a bound muscle freed");
            }
        }
        // A random set.
        let mut other = reached.clone();
        for i in 0..m {
            other[i] = [0.0, 0.5, 1.0][rng.below(3)] * qp.scale[i];
        }
        match linear_active_set(qp, &other) {
            Some((x, _)) => {
                near(&x, "a random set");
                found += 1;
            }
            None => refused += 1,
        }
    }
    assert!(optimal > 2000 && singular > 50 && refused > 2000 && found > 20, "{optimal} {singular} {refused} {found}");
}

/// The duality gap test of p = 1 on the constructed problems, at the optimum and off it: at
/// multipliers moved from λ* (by 1e-15 to 1e-3 of their size) and at forces moved from the
/// optimum within the bounds (by 1e-16 to 1e-8 of F_max), against the gap computed here from
/// the linear programme's dual. The dual function is the Lagrangian's minimum over the
/// bounds, g(λ) = λᵀb + Σ_m min over [0, F_max,m] of (c_m − s_m) F_m + Σ_k min over r of
/// ((r / ρ_k)² − s_k r) = λᵀb − Σ_m F_max,m max(0, s_m − c_m) − Σ_k ρ_k² s_k² / 4, with
/// s = Aᵀλ and c_m = w_m / F_max,m; the gap is the cost less g(λ). The test passes forces
/// that meet the equalities to 1e-12 of their largest term (|b_r| and |x_i| max_r |a_ri|)
/// with a gap of at most 1e-10 of the size of the terms summed (|λ_r b_r|, each variable's
/// cost, its term of the dual and |s_i x_i|): the solver's documented tolerances, transcribed.
/// Cases within 1 % of either line are not judged.
#[test]
fn the_linear_duality_gap_closes_at_the_optimum_only() {
    let mut rng = Stream::new(202612255);
    let (mut closed, mut open, mut off_rows, mut optimum_closed) = (0, 0, 0, 0);
    for case in 0..3000 {
        let c = constructed_linear(&mut rng);
        let qp = &c.qp;
        let (j, v, m) = (qp.rows, qp.vars, qp.muscles);
        // Whether (x, λ) passes, or None within 1 % of a line.
        let judge = |x: &[f64], lambda: &[f64]| -> Option<bool> {
            let (mut cost, mut dual, mut size) = (0.0, 0.0, 0.0);
            for r in 0..j {
                dual += lambda[r] * qp.b[r];
                size += (lambda[r] * qp.b[r]).abs();
            }
            for i in 0..v {
                let s: f64 = (0..j).map(|r| qp.at[i * j + r] * lambda[r]).sum();
                let f = qp.scale[i];
                let (term, conj) = if i < m {
                    (qp.weight[i] * x[i] / f, f * (s - qp.weight[i] / f).max(0.0))
                } else {
                    ((x[i] / f).powi(2), f * f * s * s / 4.0)
                };
                cost += term;
                dual -= conj;
                size += term.abs() + conj + (s * x[i]).abs();
            }
            let (miss, scale) = equalities_miss(qp, x);
            let (gap, gap_line, rows_line) = (cost - dual, 1e-10 * size, 1e-12 * scale);
            let at_line = |a: f64, line: f64| (a - line).abs() <= 0.01 * line && line > 0.0;
            if at_line(gap, gap_line) || at_line(miss, rows_line) {
                return None;
            }
            Some(gap <= gap_line && miss <= rows_line)
        };
        let mut tally = |x: &[f64], lambda: &[f64], what: &str| {
            let Some(want) = judge(x, lambda) else { return };
            assert_eq!(linear_gap_closed(qp, x, lambda), want, "case {case}: {what}");
            if want {
                closed += 1;
            } else {
                open += 1;
            }
        };
        // The gap closes at the optimum but for rounding: a muscle with s_m = c_m (free, or
        // degenerate) adds F_max,m max(0, s_m − c_m), its rounding times F_max,m, which can
        // exceed 1e-10 of the terms of a problem whose forces are all tiny.
        optimum_closed += usize::from(judge(&c.x, &c.lambda) == Some(true));
        tally(&c.x, &c.lambda, "the optimum");
        let lmax = c.lambda.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let e = lmax * 10f64.powf(rng.range(-15.0, -3.0));
        let moved: Vec<f64> = c.lambda.iter().map(|l| l + e * rng.range(-1.0, 1.0)).collect();
        tally(&c.x, &moved, "λ moved");
        let i = rng.below(m);
        let f = qp.scale[i];
        let d = f * 10f64.powf(rng.range(-16.0, -8.0));
        let mut x = c.x.clone();
        x[i] = if x[i] + d <= f { x[i] + d } else { x[i] - d };
        let misses = judge(&x, &c.lambda).is_some_and(|ok| !ok);
        tally(&x, &c.lambda, "a force moved");
        off_rows += misses as usize;
    }
    assert!(
        optimum_closed > 2900 && closed > 3000 && open > 1500 && off_rows > 500,
        "{optimum_closed} {closed} {open} {off_rows}"
    );
}

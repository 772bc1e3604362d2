//! The induced analysis against oracles that do not share its per-source code: forward
//! dynamics run with one source alone switched on (a weight as a contact force at the centre
//! of mass of a weightless copy of the chain), inverse dynamics at the induced accelerations
//! with the constraint forces applied as contact forces, the constrained point's acceleration
//! written from Eq. (5), the two-link pendulum's mass matrix inverted by hand, and the
//! inverse-dynamics contributions (exact zeros where a muscle does not span a joint).

#![allow(clippy::needless_range_loop)]

use jointload::frames::Side;
use jointload::induced::{constraints_by_name, induced, source_labels, Induced};
use jointload::table::{Arrays, Component, Totals};
use jointload::{
    contributions, forward_dynamics, inverse_dynamics, Chain, ChainSpec, Contact, Error, ErrorKind, Inputs, Link,
    Muscle, Options, Parallelism, PointFrame, Source,
};
use jointload_suite::{arb_case, Case};
use proptest::prelude::*;

type P = [f64; 2];

fn seq() -> Parallelism {
    Parallelism::Sequential
}

/// The largest |x| of a slice, at least 1.
fn scale(v: &[f64]) -> f64 {
    v.iter().fold(1.0f64, |a, x| a.max(x.abs()))
}

/// J_b and the world position of point `p` of body `b` (body 0: the world).
fn world(chain: &Chain, theta: &[f64], b: usize, p: P) -> (P, P) {
    let mut j = [0.0, 0.0];
    for i in 1..b {
        j[0] += chain.lengths()[i] * theta[i - 1].cos();
        j[1] += chain.lengths()[i] * theta[i - 1].sin();
    }
    if b == 0 {
        return (j, p);
    }
    let (s, c) = theta[b - 1].sin_cos();
    (j, [j[0] + c * p[0] - s * p[1], j[1] + s * p[0] + c * p[1]])
}

/// The acceleration relative to J_1 of point `p` (body frame) of body `b`, from Eq. (5):
/// J_{i+1} = J_i + l_i û_i differentiated twice, then the point's own rotation about J_b.
fn point_acceleration(chain: &Chain, th: &[f64], thd: &[f64], thdd: &[f64], b: usize, p: P) -> P {
    let mut a = [0.0, 0.0];
    for i in 1..b {
        let (s, c) = th[i - 1].sin_cos();
        let l = chain.lengths()[i];
        a[0] += l * (-s * thdd[i - 1] - c * thd[i - 1].powi(2));
        a[1] += l * (c * thdd[i - 1] - s * thd[i - 1].powi(2));
    }
    let (j, w) = world(chain, th, b, p);
    let r = [w[0] - j[0], w[1] - j[1]];
    let (w1, w2) = (thdd[b - 1], thd[b - 1].powi(2));
    [a[0] - w1 * r[1] - w2 * r[0], a[1] + w1 * r[0] - w2 * r[1]]
}

/// The ratio of the smallest to the largest singular value of the constraint Jacobian G
/// (2K × n: the columns ∂P_c/∂θ_j) at a sample: 0 when the constraints are redundant there.
fn constraint_conditioning(chain: &Chain, x: &Sample, constraints: &[usize]) -> f64 {
    let n = chain.n_links();
    let mut g = nalgebra::DMatrix::<f64>::zeros(2 * constraints.len(), n);
    for (ci, &c) in constraints.iter().enumerate() {
        let b = chain.contact_bodies()[c];
        for j in 1..=b {
            // ∂P/∂θ_j by central differences of the position (exact to O(h²) · |P|).
            let at = |h: f64| {
                let mut th = x.th.clone();
                th[j - 1] += h;
                world(chain, &th, b, x.point(chain, c)).1
            };
            let (p, q) = (at(1e-6), at(-1e-6));
            g[(2 * ci, j - 1)] = (p[0] - q[0]) / 2e-6;
            g[(2 * ci + 1, j - 1)] = (p[1] - q[1]) / 2e-6;
        }
    }
    let sv = g.singular_values();
    sv.min() / sv.max()
}

/// A torque scale for the tolerance of a moment balance: the largest of the joint torques, the
/// moments of the constraint forces and of the link's inertial and centripetal loads about
/// J_1 (each bounded by force × the chain's reach).
fn torque_scale(chain: &Chain, x: &Sample, thdd: &[f64], lambda: &[f64], tau: &[f64]) -> f64 {
    let reach: f64 = chain.lengths().iter().sum::<f64>() + 1.0;
    let mass: f64 = chain.masses().iter().sum();
    let inertia: f64 = chain.inertias().iter().sum();
    let motion = scale(thdd) + scale(&x.thd).powi(2);
    scale(tau).max(scale(lambda) * reach).max(motion * (mass * reach * reach + inertia))
}

/// Owned per-sample inputs of one sample of a case (no θ̈), with ideal torques.
#[derive(Debug, Clone)]
struct Sample {
    th: Vec<f64>,
    thd: Vec<f64>,
    tau: Vec<f64>,
    tension: Vec<f64>,
    force: Vec<f64>,
    points: Option<Vec<f64>>,
    moment: Vec<f64>,
    base: Vec<f64>,
}

impl Sample {
    fn of(case: &Case, s: usize, tau: &[f64]) -> Sample {
        let (n, m, c) = (case.chain.n_links(), case.chain.n_muscles(), case.chain.n_contacts());
        Sample {
            th: case.theta[s * n..(s + 1) * n].to_vec(),
            thd: case.theta_dot[s * n..(s + 1) * n].to_vec(),
            tau: tau[s * n..(s + 1) * n].to_vec(),
            tension: case.muscle_forces[s * m..(s + 1) * m].to_vec(),
            force: case.contact_forces[s * 2 * c..(s + 1) * 2 * c].to_vec(),
            points: case.contact_points.as_ref().map(|p| p[s * 2 * c..(s + 1) * 2 * c].to_vec()),
            moment: case.contact_moments[s * c..(s + 1) * c].to_vec(),
            base: case.base_acceleration.as_ref().map_or(vec![0.0, 0.0], |a| a[2 * s..2 * s + 2].to_vec()),
        }
    }
    fn inputs(&self) -> Inputs<'_> {
        let mut i = Inputs::state(&self.th, &self.thd)
            .joint_torque(&self.tau)
            .muscle_forces(&self.tension)
            .contact_forces(&self.force)
            .contact_moments(&self.moment)
            .base_acceleration(&self.base);
        if let Some(p) = &self.points {
            i = i.contact_points(p, PointFrame::Link);
        }
        i
    }
    /// The contact point of contact c in its body frame.
    fn point(&self, chain: &Chain, c: usize) -> P {
        match &self.points {
            Some(p) => [p[2 * c], p[2 * c + 1]],
            None => chain.contact_points()[c],
        }
    }
}

/// The whole batch of a case with torques `tau`, as inputs of the induced analysis.
fn batch<'a>(case: &'a Case, tau: &'a [f64]) -> Inputs<'a> {
    let mut i = Inputs::state(&case.theta, &case.theta_dot)
        .joint_torque(tau)
        .muscle_forces(&case.muscle_forces)
        .contact_forces(&case.contact_forces)
        .contact_moments(&case.contact_moments);
    if let Some(p) = &case.contact_points {
        i = i.contact_points(p, PointFrame::Link);
    }
    if let Some(a) = &case.base_acceleration {
        i = i.base_acceleration(a);
    }
    i
}

/// One source alone, as a chain and inputs of the ordinary algorithms: the chain without
/// gravity and with one extra contact `weight` at the centre of mass of link `i` (where a
/// weight is applied as a contact force m_i g), and the sample's inputs with every other
/// source switched off (θ̇ = 0 except θ̇_i for `angular_velocity:i`).
fn alone(chain: &Chain, x: &Sample, source: Source) -> (Chain, Sample) {
    let n = chain.n_links();
    let c = chain.n_contacts();
    let mut spec: ChainSpec = chain.spec().clone();
    spec.gravity = [0.0, 0.0];
    let weight_on = match source {
        Source::Gravity(i) => i,
        _ => 1,
    };
    spec.contacts.push(Contact::new("weight", weight_on, chain.coms()[weight_on]));
    let ch = Chain::new(spec).unwrap();
    let mut y = Sample {
        th: x.th.clone(),
        thd: vec![0.0; n],
        tau: vec![0.0; n],
        tension: vec![0.0; chain.n_muscles()],
        force: vec![0.0; 2 * (c + 1)],
        points: x.points.as_ref().map(|p| p.iter().copied().chain(chain.coms()[weight_on]).collect()),
        moment: vec![0.0; c + 1],
        base: vec![0.0, 0.0],
    };
    match source {
        Source::Gravity(i) => {
            let g = chain.gravity();
            y.force[2 * c] = chain.masses()[i] * g[0];
            y.force[2 * c + 1] = chain.masses()[i] * g[1];
        }
        Source::Contact(k) => {
            y.force[2 * k..2 * k + 2].copy_from_slice(&x.force[2 * k..2 * k + 2]);
            y.moment[k] = x.moment[k];
        }
        Source::Muscle(m) => y.tension[m] = x.tension[m],
        Source::JointTorque(k) => y.tau[k - 1] = x.tau[k - 1],
        Source::AngularVelocity(i) => y.thd[i - 1] = x.thd[i - 1],
        Source::BaseAcceleration => y.base = x.base.clone(),
        Source::AngularAcceleration(_) => unreachable!(),
    }
    (ch, y)
}

/// Inverse dynamics of `x` at accelerations `thdd`, with the forces `lambda` (K × 2) on the
/// constrained contacts `constraints`: (joint torque, residual torque, joint force).
fn id_with_reactions(
    chain: &Chain,
    x: &Sample,
    thdd: &[f64],
    constraints: &[usize],
    lambda: &[f64],
) -> jointload::Outputs {
    let mut force = x.force.clone();
    for (ci, &c) in constraints.iter().enumerate() {
        force[2 * c] += lambda[2 * ci];
        force[2 * c + 1] += lambda[2 * ci + 1];
    }
    let mut i = Inputs::new(&x.th, &x.thd, thdd)
        .muscle_forces(&x.tension)
        .contact_forces(&force)
        .contact_moments(&x.moment)
        .base_acceleration(&x.base);
    if let Some(p) = &x.points {
        i = i.contact_points(p, PointFrame::Link);
    }
    inverse_dynamics(chain, &i, &Options::default()).unwrap()
}

/// Sample s, source si of a `… × S` array with `per` rows of `width` values per source.
fn part(v: &[f64], s: usize, row: usize, rows: usize, si: usize, ns: usize, width: usize) -> Vec<f64> {
    let at = ((s * rows + row) * ns + si) * width;
    v[at..at + width].to_vec()
}

/// How much larger than the applied loads (under 1 kN in these cases) the constraint forces
/// `lambda` are, at least 1: the factor by which the rounding of an acceleration obtained
/// through them (M⁻¹ (Q − Gᵀλ), a difference of terms that much larger than itself) grows.
fn cancellation(lambda: &[f64]) -> f64 {
    (lambda.iter().fold(0.0f64, |a, b| a.max(b.abs())) / 1e3).max(1.0)
}

/// Check the parts of one sample sum to its totals. `free` is the batch's θ̈ without the
/// constraints (forward dynamics of the same inputs, `N × n`), for the size of the terms a
/// constrained θ̈ is the difference of.
fn check_sums(r: &Induced, n: usize, s: usize, free: &[f64]) -> Result<(), TestCaseError> {
    let (ns, nj, nk) = (r.sources.len(), r.joints.len(), r.constraints.len());
    let sum = |v: &[f64], rows: usize, width: usize, row: usize, w: usize| -> (f64, f64) {
        let mut total = 0.0;
        let mut size = 0.0f64;
        for si in 0..ns {
            let x = part(v, s, row, rows, si, ns, width)[w];
            total += x;
            size = size.max(x.abs());
        }
        (total, size)
    };
    // A source's θ̈ is M⁻¹ (Q − Gᵀλ): with constraint forces far over the applied loads (a
    // near-singular constraint; the loads here are under 1 kN) it is a difference of terms
    // that much larger than itself, and its rounding grows by as much. (Found by the property
    // test: forces of 2e5 N left a sum 1.2e-10 off a θ̈ of 0.15 rad/s².) A source's joint
    // forces come from that θ̈ and λ, so their rounding grows by the same factor; the
    // constraint forces' own rounding is relative to the largest part, which `size` is. (Found by the property test too: parts with forces of 3.8e6 N left a joint
    // force sum 4.6e-8 N off its total of 6.7 N.) And the constraints take away accelerations
    // M⁻¹ Q as large as the free ones, which can be far larger than every part (small
    // inertias): a θ̈ held near zero is then rounded at their scale. (Found by the property
    // test: free accelerations of 2.1e4 rad/s² left a sum 1.9e-10 off a θ̈ of 4.7e-10, parts of
    // 4.7e-10 at most.)
    let per = nk * ns * 2;
    let cancel = cancellation(&r.constraint_force_contributions[s * per..(s + 1) * per]);
    let free = scale(&free[s * n..(s + 1) * n]);
    for i in 0..n {
        let (t, size) = sum(&r.theta_ddot_contributions, n, 1, i, 0);
        let want = r.theta_ddot[s * n + i];
        prop_assert!(
            (t - want).abs() <= cancel * (1e-10 * size.max(want.abs()).max(1.0) + 1e-12 * free),
            "θ̈_{}: {} vs {} (parts up to {}, free θ̈ up to {})",
            i + 1,
            t,
            want,
            size,
            free
        );
    }
    for jj in 0..nj {
        for w in 0..2 {
            let (t, size) = sum(&r.joint_force_contributions, nj, 2, jj, w);
            let want = r.joint_force[(s * nj + jj) * 2 + w];
            prop_assert!(
                (t - want).abs() <= 1e-10 * cancel * size.max(want.abs()).max(1.0),
                "Φ row {}: {} vs {}",
                jj,
                t,
                want
            );
        }
    }
    for ci in 0..nk {
        for w in 0..2 {
            let (t, size) = sum(&r.constraint_force_contributions, nk, 2, ci, w);
            let want = r.constraint_force[(s * nk + ci) * 2 + w];
            prop_assert!((t - want).abs() <= 1e-10 * size.max(want.abs()).max(1.0), "λ_{}: {} vs {}", ci, t, want);
        }
    }
    Ok(())
}

/// Random ideal torques for a case.
fn torques(case: &Case, seed: u64) -> Vec<f64> {
    let len = case.n_samples * case.chain.n_links();
    (0..len).map(|i| (((i as u64 + 1) * (seed + 7) * 2654435761) % 2001) as f64 / 10.0 - 100.0).collect()
}

/// Whether every link has rotational inertia about its joint of at least `floor`.
fn well_conditioned(chain: &Chain, floor: f64) -> bool {
    (1..=chain.n_links()).all(|i| {
        let [x, y] = chain.coms()[i];
        chain.inertias()[i] + chain.masses()[i] * (x * x + y * y) >= floor
    })
}

/// Constrained contacts for a case: among its contacts, one per body, the i-th from the base
/// on link 2i or beyond, at most (n − 1) / 2 of them, chosen by `seed`; their loads are zeroed
/// in the case.
fn constrain(case: &mut Case, seed: u64) -> Vec<usize> {
    let ch = &case.chain;
    let (n, nc) = (ch.n_links(), ch.n_contacts());
    let mut chosen: Vec<usize> = Vec::new();
    let want = 1 + (seed as usize) % ((n - 1) / 2).max(1);
    for c in (0..nc).map(|i| (i + seed as usize) % nc) {
        let b = ch.contact_bodies()[c];
        if chosen.len() < want && !chosen.iter().any(|&d| ch.contact_bodies()[d] == b) {
            chosen.push(c);
        }
    }
    // Keep an independent set: the j-th body from the base (1-based) is link 2j or beyond,
    // and a run of links b_i..=b_j holding j − i + 1 points has b_j − b_i ≥ 2(j − i) − 1.
    chosen.sort_by_key(|&c| ch.contact_bodies()[c]);
    let mut kept: Vec<usize> = Vec::new();
    for c in chosen {
        let b = ch.contact_bodies()[c] as i64;
        let j = kept.len() as i64;
        let ok = b >= 2 * (j + 1)
            && kept.iter().enumerate().all(|(i, &d)| b - ch.contact_bodies()[d] as i64 >= 2 * (j - i as i64) - 1);
        if ok {
            kept.push(c);
        }
    }
    let chosen = kept;
    for s in 0..case.n_samples {
        for &c in &chosen {
            case.contact_forces[(s * nc + c) * 2] = 0.0;
            case.contact_forces[(s * nc + c) * 2 + 1] = 0.0;
            case.contact_moments[s * nc + c] = 0.0;
        }
    }
    chosen
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Without constraints: the parts add up to the totals; the totals are forward dynamics
    /// and inverse dynamics at those accelerations; and each source's part is forward
    /// dynamics (and then inverse dynamics) of that source alone.
    #[test]
    fn each_source_is_forward_dynamics_of_that_source_alone(case in arb_case(6, 2), seed in 0u64..1000) {
        let ch = &case.chain;
        prop_assume!(well_conditioned(ch, 1e-4));
        let n = ch.n_links();
        let tau = torques(&case, seed);
        let joints: Vec<usize> = (1..=n).filter(|k| !(k + seed as usize).is_multiple_of(3)).collect();
        let r = induced(ch, &batch(&case, &tau), &[], Some(&joints), seq()).unwrap();
        let fd = forward_dynamics(ch, &batch(&case, &tau), seq()).unwrap();
        let ns = r.sources.len();
        prop_assert_eq!(ns, 3 * n + ch.n_contacts() + ch.n_muscles() + 1);
        for s in 0..case.n_samples {
            check_sums(&r, n, s, &fd)?;
            let x = Sample::of(&case, s, &tau);
            let thdd = &r.theta_ddot[s * n..(s + 1) * n];
            let tol = 1e-9 * scale(thdd).max(scale(&fd[s * n..(s + 1) * n]));
            for i in 0..n {
                prop_assert!((thdd[i] - fd[s * n + i]).abs() <= tol, "θ̈ {:?} vs forward dynamics {:?}", thdd, &fd[s * n..(s + 1) * n]);
            }
            let id = id_with_reactions(ch, &x, thdd, &[], &[]);
            let fscale = scale(&id.joint_force);
            for (jj, &k) in joints.iter().enumerate() {
                for w in 0..2 {
                    let got = r.joint_force[(s * joints.len() + jj) * 2 + w];
                    prop_assert!((got - id.joint_force[(k - 1) * 2 + w]).abs() <= 1e-9 * fscale);
                }
            }
            for (si, &source) in r.sources.iter().enumerate() {
                let (ch1, y) = alone(ch, &x, source);
                let want = forward_dynamics(&ch1, &y.inputs(), seq()).unwrap();
                let got: Vec<f64> = (0..n).map(|i| part(&r.theta_ddot_contributions, s, i, n, si, ns, 1)[0]).collect();
                let tol = 1e-9 * scale(&want);
                for i in 0..n {
                    prop_assert!((got[i] - want[i]).abs() <= tol, "{:?}: θ̈ {:?} vs {:?}", source.label(ch), got, want);
                }
                let id = id_with_reactions(&ch1, &y, &got, &[], &[]);
                let fscale = scale(&id.joint_force);
                for (jj, &k) in joints.iter().enumerate() {
                    let f = part(&r.joint_force_contributions, s, jj, joints.len(), si, ns, 2);
                    for w in 0..2 {
                        prop_assert!((f[w] - id.joint_force[(k - 1) * 2 + w]).abs() <= 1e-9 * fscale,
                            "{:?} at joint {}: {:?} vs {:?}", source.label(ch), k, f, &id.joint_force[(k - 1) * 2..k * 2]);
                    }
                }
            }
        }
    }

    /// With contacts held fixed: the constrained points do not accelerate (relative to J_1
    /// they move with minus the base acceleration); inverse dynamics at the accelerations,
    /// with the constraint forces applied, needs exactly the applied torques and gives the
    /// same joint forces; per source the same holds with that source alone; the parts sum.
    #[test]
    fn constraint_forces_hold_the_points_and_reproduce_the_accelerations(
        case in arb_case(7, 2), seed in 0u64..1000
    ) {
        let mut case = case;
        let n = case.chain.n_links();
        prop_assume!(n >= 3 && well_conditioned(&case.chain, 1e-4));
        let constraints = constrain(&mut case, seed);
        prop_assume!(!constraints.is_empty());
        let ch = &case.chain;
        let tau = torques(&case, seed);
        // Postures near a redundant one (joints and points nearly aligned) have arbitrarily
        // large constraint forces: they are left out, as is a posture with no solution.
        for s in 0..case.n_samples {
            prop_assume!(constraint_conditioning(ch, &Sample::of(&case, s, &tau), &constraints) > 1e-3);
        }
        let r = match induced(ch, &batch(&case, &tau), &constraints, None, seq()) {
            Ok(r) => r,
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        let free = forward_dynamics(ch, &batch(&case, &tau), seq()).unwrap();
        let (ns, nk) = (r.sources.len(), constraints.len());
        for s in 0..case.n_samples {
            check_sums(&r, n, s, &free)?;
            let x = Sample::of(&case, s, &tau);
            let thdd = &r.theta_ddot[s * n..(s + 1) * n];
            let lambda = &r.constraint_force[s * nk * 2..(s + 1) * nk * 2];
            // Every term of the point's acceleration, for the scale of the tolerance.
            let size = scale(thdd) * scale(&x.thd).powi(2) * 10.0;
            for &c in &constraints {
                let a = point_acceleration(ch, &x.th, &x.thd, thdd, ch.contact_bodies()[c], x.point(ch, c));
                for w in 0..2 {
                    prop_assert!((a[w] + x.base[w]).abs() <= 1e-10 * size * cancellation(lambda), "a_P + a_base = {:?}", [a[0] + x.base[0], a[1] + x.base[1]]);
                }
            }
            let id = id_with_reactions(ch, &x, thdd, &constraints, lambda);
            let tscale = torque_scale(ch, &x, thdd, lambda, &id.joint_torque);
            for k in 0..n {
                prop_assert!((id.residual_torque[k] - x.tau[k]).abs() <= 1e-9 * tscale, "residual {:?} vs applied {:?}", id.residual_torque, x.tau);
            }
            let fscale = scale(&id.joint_force).max(tscale);
            for k in 0..n {
                for w in 0..2 {
                    prop_assert!((r.joint_force[(s * n + k) * 2 + w] - id.joint_force[k * 2 + w]).abs() <= 1e-9 * fscale);
                }
            }
            for (si, &source) in r.sources.iter().enumerate() {
                let (ch1, y) = alone(ch, &x, source);
                let got: Vec<f64> = (0..n).map(|i| part(&r.theta_ddot_contributions, s, i, n, si, ns, 1)[0]).collect();
                let lam: Vec<f64> = (0..nk).flat_map(|ci| part(&r.constraint_force_contributions, s, ci, nk, si, ns, 2)).collect();
                let size = scale(&got) * scale(&y.thd).powi(2) * 10.0;
                for &c in &constraints {
                    let a = point_acceleration(&ch1, &y.th, &y.thd, &got, ch.contact_bodies()[c], x.point(ch, c));
                    for w in 0..2 {
                        prop_assert!((a[w] + y.base[w]).abs() <= 1e-10 * size * cancellation(&lam), "{:?}: a_P + a_base = {:?}", source.label(ch), a);
                    }
                }
                let id = id_with_reactions(&ch1, &y, &got, &constraints, &lam);
                let tscale = torque_scale(&ch1, &y, &got, &lam, &id.joint_torque);
                for k in 0..n {
                    prop_assert!((id.residual_torque[k] - y.tau[k]).abs() <= 1e-9 * tscale, "{:?}: residual {:?} vs {:?}", source.label(ch), id.residual_torque, y.tau);
                }
                let fscale = scale(&id.joint_force).max(tscale);
                for k in 0..n {
                    let f = part(&r.joint_force_contributions, s, k, n, si, ns, 2);
                    for w in 0..2 {
                        prop_assert!((f[w] - id.joint_force[k * 2 + w]).abs() <= 1e-9 * fscale, "{:?}", source.label(ch));
                    }
                }
            }
        }
    }

    /// Threads, chunking and partial SIMD blocks do not change a single bit.
    #[test]
    fn threads_give_bit_identical_results(case in arb_case(4, 601), seed in 0u64..100) {
        let mut case = case;
        let constraints = if case.chain.n_links() >= 3 { constrain(&mut case, seed) } else { Vec::new() };
        let ch = &case.chain;
        let tau = torques(&case, seed);
        let one = induced(ch, &batch(&case, &tau), &constraints, None, seq());
        let two = induced(ch, &batch(&case, &tau), &constraints, None, Parallelism::Threads(2));
        match (one, two) {
            (Ok(a), Ok(b)) => {
                prop_assert_eq!(a.theta_ddot_contributions.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    b.theta_ddot_contributions.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
                prop_assert_eq!(a.joint_force_contributions.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    b.joint_force_contributions.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
                prop_assert_eq!(a.constraint_force.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    b.constraint_force.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
            }
            (Err(a), Err(b)) => prop_assert_eq!(a, b),
            (a, b) => prop_assert!(false, "{:?} vs {:?}", a.err(), b.err()),
        }
    }
}

/// The two-link pendulum of OpenSim's own induced-acceleration test: two ideal torques, no
/// gravity, at rest. In absolute angles M = [[I_1 + m_1 c_1² + m_2 l_1², m_2 l_1 c_2 cos(θ_2 − θ_1)],
/// [·, I_2 + m_2 c_2²]] and the generalised forces of (τ_1, τ_2) are (τ_1 − τ_2, τ_2); each
/// torque's accelerations are M⁻¹ of its own generalised forces, inverted by hand.
#[test]
fn two_link_pendulum_driven_by_two_torques() {
    let (l1, m1, c1, i1) = (0.6, 3.0, 0.25, 0.09);
    let (l2, m2, c2, i2) = (0.5, 2.0, 0.2, 0.04);
    let chain = Chain::new(ChainSpec {
        links: vec![Link::new("upper", l1, m1, [c1, 0.0], i1), Link::new("lower", l2, m2, [c2, 0.0], i2)],
        gravity: [0.0, 0.0],
        ..Default::default()
    })
    .unwrap();
    let (th, thd, tau) = ([0.4, 1.3], [0.0, 0.0], [3.0, -1.5]);
    let r = induced(&chain, &Inputs::state(&th, &thd).joint_torque(&tau), &[], None, seq()).unwrap();
    let labels = source_labels(&chain, &[]);
    let at = |label: &str| labels.iter().position(|l| l == label).unwrap();
    let m11 = i1 + m1 * c1 * c1 + m2 * l1 * l1;
    let m12 = m2 * l1 * c2 * (th[1] - th[0]).cos();
    let m22 = i2 + m2 * c2 * c2;
    let det = m11 * m22 - m12 * m12;
    let solve = |q: [f64; 2]| [(m22 * q[0] - m12 * q[1]) / det, (m11 * q[1] - m12 * q[0]) / det];
    let ns = labels.len();
    for (label, q) in [("torque:upper", [tau[0], 0.0]), ("torque:lower", [-tau[1], tau[1]])] {
        let want = solve(q);
        for i in 0..2 {
            let got = r.theta_ddot_contributions[i * ns + at(label)];
            assert!(
                (got - want[i]).abs() <= 1e-12 * want[i].abs().max(1.0),
                "{label}: θ̈_{} = {got} vs {}",
                i + 1,
                want[i]
            );
        }
    }
    let want = solve([tau[0] - tau[1], tau[1]]);
    for i in 0..2 {
        assert!((r.theta_ddot[i] - want[i]).abs() <= 1e-12 * want[i].abs());
    }
    // Every other source is exactly 0: no gravity, no velocity, no load.
    for (si, label) in labels.iter().enumerate() {
        if !label.starts_with("torque:") {
            assert_eq!([r.theta_ddot_contributions[si], r.theta_ddot_contributions[ns + si]], [0.0, 0.0], "{label}");
        }
    }
}

/// Only angles, velocities and torques, with gravity: the inputs need no joint positions for
/// the totals, but the weights' and the velocities' parts do. The parts add up to the totals,
/// which are forward dynamics and, for the joint forces, inverse dynamics at those θ̈.
#[test]
fn without_muscles_or_contacts_the_parts_still_add_up_to_forward_dynamics() {
    let chain = Chain::new(ChainSpec {
        links: vec![
            Link::new("a", 0.5, 3.0, [0.2, 0.03], 0.07),
            Link::new("b", 0.4, 2.0, [0.18, -0.02], 0.03),
            Link::new("c", 0.3, 1.0, [0.12, 0.0], 0.01),
        ],
        ..Default::default()
    })
    .unwrap();
    let th = [0.3, 1.1, 1.9, -0.4, 0.2, 1.5];
    let thd = [1.2, -0.5, 2.0, 0.3, 1.7, -1.1];
    let tau = [4.0, -2.0, 1.0, -3.0, 0.5, 2.5];
    let inputs = Inputs::state(&th, &thd).joint_torque(&tau);
    let r = induced(&chain, &inputs, &[], None, seq()).unwrap();
    let fd = forward_dynamics(&chain, &inputs, seq()).unwrap();
    for (i, (&got, &want)) in r.theta_ddot.iter().zip(&fd).enumerate() {
        assert!((got - want).abs() <= 1e-10 * want.abs().max(1.0), "θ̈[{i}]: {got} vs {want}");
    }
    let id = inverse_dynamics(&chain, &Inputs::new(&th, &thd, &fd), &Options::default()).unwrap();
    for (i, (&got, &want)) in r.joint_force.iter().zip(&id.joint_force).enumerate() {
        assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "Φ[{i}]: {got} vs {want}");
    }
    for s in 0..2 {
        check_sums(&r, 3, s, &fd).unwrap();
    }
}

/// A thigh–shank–foot leg on a fixed hip, the foot's ground contact held fixed, with a soleus
/// (shank → foot) and a vastus (thigh → shank).
fn leg() -> Chain {
    Chain::new(ChainSpec {
        links: vec![
            Link::new("thigh", 0.43, 10.0, [0.19, 0.0], 0.15),
            Link::new("shank", 0.43, 3.5, [0.19, 0.0], 0.05),
            Link::new("foot", 0.20, 1.2, [0.05, 0.02], 0.01),
        ],
        muscles: vec![
            Muscle::new("soleus", ("shank", [0.15, -0.02]), ("foot", [-0.05, -0.03])),
            Muscle::new("vastus", ("thigh", [0.25, 0.04]), ("shank", [0.05, 0.05])),
        ],
        contacts: vec![Contact::new("ground", "foot", [0.12, -0.05])],
        ..Default::default()
    })
    .unwrap()
}

/// The soleus does not span the knee: its inverse-dynamics contribution there is an exact 0,
/// and its induced knee force is not, whenever it accelerates the links — with the foot free,
/// and with the foot held on the ground (where it also loads the knee through the ground
/// reaction it induces).
#[test]
fn a_muscle_loads_a_joint_it_does_not_span() {
    let chain = leg();
    let th = [-1.2, -2.0, -0.3];
    let thd = [0.5, -1.0, 2.0];
    let thdd = [0.0; 3];
    let tension = [1500.0, 0.0];
    let ground = constraints_by_name(&chain, &["ground"]).unwrap();
    let contributions =
        contributions(&chain, &Inputs::new(&th, &thd, &thdd).muscle_forces(&tension), &Options::default(), Some(&[2]))
            .unwrap();
    let id_labels = jointload::source_labels(&chain);
    let sol = id_labels.iter().position(|l| l == "muscle:soleus").unwrap();
    assert_eq!(contributions.joint_force[2 * sol..2 * sol + 2], [0.0, 0.0]);
    for constraints in [&[][..], &ground[..]] {
        let r =
            induced(&chain, &Inputs::state(&th, &thd).muscle_forces(&tension), constraints, Some(&[2]), seq()).unwrap();
        let labels = source_labels(&chain, constraints);
        let ns = labels.len();
        let s = labels.iter().position(|l| l == "muscle:soleus").unwrap();
        let acc: Vec<f64> = (0..3).map(|i| r.theta_ddot_contributions[i * ns + s]).collect();
        assert!(acc.iter().any(|a| a.abs() > 1.0), "{acc:?}");
        let knee = [r.joint_force_contributions[2 * s], r.joint_force_contributions[2 * s + 1]];
        assert!(knee[0].hypot(knee[1]) > 10.0, "constraints {constraints:?}: soleus knee force {knee:?}");
    }
}

/// An induced analysis's totals are over its selected joints, whatever `totals` the caller's
/// arrays say: with the knee alone selected (one row), the table's "total" column is the
/// induced knee force and its parts add up to it.
#[test]
fn the_induced_table_reads_its_totals_over_the_selected_joints() {
    let chain = leg();
    let (th, thd, tension) =
        ([-1.2, -2.0, -0.3, -1.1, -1.9, -0.2], [0.5, -1.0, 2.0, 0.4, 0.1, -0.3], [1500.0, 800.0, 200.0, 0.0]);
    let r = induced(&chain, &Inputs::state(&th, &thd).muscle_forces(&tension), &[], Some(&[2]), seq()).unwrap();
    assert_eq!(r.joint_force.len(), 2 * 2, "N x J x 2 with J = 1");
    for (ci, component) in [Component::ForceX, Component::ForceY].into_iter().enumerate() {
        for totals in [Totals::AllJoints, Totals::SelectedJoints] {
            let arrays = Arrays {
                theta: &th,
                joints: &r.joints,
                sources: &r.sources,
                contributions: &r.joint_force_contributions,
                total: Some(&r.joint_force),
                totals,
            };
            let t = jointload::induced::contributions_table(&chain, component, &arrays, 0, Side::Distal, None).unwrap();
            let w = t.columns.len();
            assert_eq!(t.columns[w - 1], "total");
            for s in 0..2 {
                let row = &t.values[s * w..(s + 1) * w];
                assert_eq!(row[w - 1], r.joint_force[2 * s + ci], "sample {s}, {totals:?}");
                let parts: f64 = row[..w - 1].iter().sum();
                assert!(
                    (parts - row[w - 1]).abs() <= 1e-9 * (1.0 + row[w - 1].abs()),
                    "sample {s}: {parts} vs {}",
                    row[w - 1]
                );
            }
        }
    }
}

#[test]
fn constraint_sets_without_freedom_or_with_redundancy_are_model_errors() {
    let mut spec = leg().spec().clone();
    spec.contacts = vec![
        Contact::new("ground", "foot", [0.12, -0.05]),
        Contact::new("heel", "foot", [-0.04, -0.05]),
        Contact::new("knee_pad", "shank", [0.0, 0.05]),
        Contact::new("thigh_pad", "thigh", [0.2, 0.05]),
        Contact::new("seat", "base", [0.0, 0.0]),
    ];
    let chain = Chain::new(spec).unwrap();
    let (th, thd) = ([-1.2, -2.0, -0.3], [0.0; 3]);
    let run = |names: &[&str]| {
        let c = constraints_by_name(&chain, names)?;
        induced(&chain, &Inputs::state(&th, &thd), &c, None, seq())
    };
    for (names, says) in [
        (&["ground", "heel"][..], "same body \"foot\""),
        (&["ground", "ground"][..], "twice"),
        (&["thigh_pad"][..], "on link 1 (\"thigh\"), whose points move only on circles about the fixed joint 1"),
        (&["seat"][..], "on the base"),
        (&["ground", "knee_pad"][..], "at most 1 constrained contacts for 3 links"),
        (&["knee_pad", "ground"][..], "at most 1 constrained contacts for 3 links"),
    ] {
        let e = run(names).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Model, "{names:?}: {e}");
        assert!(e.to_string().contains(says), "{names:?}: {e}");
    }
    // Seven links with points held on links 5, 6 and 7: links 5..=7 (9 coordinates, 4 taken
    // by joints 6 and 7) cannot hold three points (6 more).
    let long = Chain::new(ChainSpec {
        links: (0..7).map(|i| Link::new(format!("l{i}"), 0.3, 1.0, [0.15, 0.0], 0.01)).collect(),
        contacts: (5..=7).map(|b| Contact::new(format!("p{b}"), b, [0.2, 0.05])).collect(),
        ..Default::default()
    })
    .unwrap();
    let e = induced(&long, &Inputs::state(&[0.3; 7], &[0.0; 7]), &[0, 1, 2], None, seq()).unwrap_err();
    assert!(e.kind() == ErrorKind::Model && e.to_string().contains("links 5..=7 cannot hold 3 points"), "{e}");
    // Five links: points on links 2 and 3 need four coordinates from links 1..=3, which
    // have three; on links 2 and 4 they have two and four, and the set is accepted.
    let five = Chain::new(ChainSpec {
        links: (0..5).map(|i| Link::new(format!("l{i}"), 0.3, 1.0, [0.15, 0.0], 0.01)).collect(),
        contacts: (2..=4).map(|b| Contact::new(format!("p{b}"), b, [0.2, 0.05])).collect(),
        ..Default::default()
    })
    .unwrap();
    let state = ([0.3, 0.9, 1.4, 2.2, 2.5], [0.0; 5]);
    let e = induced(&five, &Inputs::state(&state.0, &state.1), &[0, 1], None, seq()).unwrap_err();
    assert!(
        e.kind() == ErrorKind::Model && e.to_string().contains("links 1..=3 have only 3 coordinates for 2 points"),
        "{e}"
    );
    induced(&five, &Inputs::state(&state.0, &state.1), &[0, 2], None, seq()).unwrap();
    let e = run(&["floor"]).unwrap_err();
    assert!(matches!(e, Error::InvalidOption { .. }) && e.to_string().contains("\"ground\", \"heel\""), "{e}");
    // A posture in which the hip, the knee and the ground point are aligned: the point can
    // only move across the line, so the constraint is redundant there (sample 1 of 3).
    let c = constraints_by_name(&chain, &["knee_pad"]).unwrap();
    let mut spec = chain.spec().clone();
    spec.contacts[2].point = [0.3, 0.0];
    let chain = Chain::new(spec).unwrap();
    let th = [-1.2, -2.0, -0.3, -1.0, -1.0, 0.2, -0.9, -0.5, 0.0];
    let e = induced(&chain, &Inputs::state(&th, &[0.0; 9]), &c, None, seq()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Model);
    assert_eq!(e.sample(), Some(1), "{e}");
}

#[test]
fn a_load_given_for_a_constrained_contact_is_an_input_error_and_nan_stays_in_its_sample() {
    let chain = leg();
    let c = constraints_by_name(&chain, &["ground"]).unwrap();
    let th = [-1.2, -2.0, -0.3, -1.1, -1.9, -0.2, -1.0, -1.8, -0.1];
    let thd = [0.0; 9];
    let mut force = [0.0; 6];
    force[3] = 12.5;
    let e = induced(&chain, &Inputs::state(&th, &thd).contact_forces(&force), &c, None, seq()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
    assert_eq!(e.sample(), Some(1));
    assert!(e.to_string().contains("contact_forces") && e.to_string().contains("\"ground\""), "{e}");
    let e = induced(&chain, &Inputs::state(&th, &thd).contact_moments(&[0.0, 0.0, 3.0]), &c, None, seq()).unwrap_err();
    assert!(e.to_string().starts_with("contact_moments") && e.sample() == Some(2), "{e}");
    // Without constraints the same force is an ordinary load.
    assert!(induced(&chain, &Inputs::state(&th, &thd).contact_forces(&force), &[], None, seq()).is_ok());
    // A NaN in one sample (here the constrained contact's force) makes that sample NaN only.
    force[3] = f64::NAN;
    let r = induced(&chain, &Inputs::state(&th, &thd).contact_forces(&force), &c, None, seq()).unwrap();
    let ns = r.sources.len();
    assert!(r.theta_ddot[3..6].iter().all(|x| x.is_nan()));
    assert!(r.theta_ddot_contributions[3 * ns..6 * ns].iter().all(|x| x.is_nan()));
    assert!(r.constraint_force[2..4].iter().all(|x| x.is_nan()));
    assert!(r.theta_ddot[..3].iter().chain(&r.theta_ddot[6..]).all(|x| x.is_finite()));
    assert!(r.joint_force_contributions.len() == 3 * 3 * ns * 2);
    // A NaN angle makes the constraint's matrix NaN in its sample: not a redundant constraint
    // (an error for the batch) but a NaN sample like any other.
    let mut th_nan = th;
    th_nan[4] = f64::NAN;
    let r = induced(&chain, &Inputs::state(&th_nan, &thd), &c, None, seq()).unwrap();
    assert!(r.theta_ddot[3..6].iter().chain(&r.constraint_force[2..4]).all(|x| x.is_nan()));
    assert!(r.theta_ddot[..3].iter().chain(&r.theta_ddot[6..]).all(|x| x.is_finite()));
}

//! The literal transcriptions of `jointload::paper` held to one another, to the identities the
//! paper implies (Eq. 10 − Eq. 9 = −E, Eq. 24 − Eq. 23 = (J_n − J_k) × E · k̂, …), to oracles
//! that share nothing with the closed forms (finite differences of positions, Newton's laws of
//! every distal sub-chain, Lagrange's equations of slender rods), and the engine held to them.
//!
//! Chains are random and non-slender: centres of mass off the link axis, muscles spanning one
//! to all joints (base-attached ones included), several contacts per body with free moments,
//! per-sample contact points in either frame, any gravity vector and base acceleration.

use std::f64::consts::PI;

use jointload::paper::{self, Sample, SlenderLink, State, V2};
use jointload::{
    inverse_dynamics, Base, Chain, ChainSpec, Contact, Formulation, Inputs, Link, Muscle, Options, Outputs,
    Parallelism, PointFrame,
};
use proptest::collection::vec;
use proptest::prelude::*;

/// Samples per case.
const SAMPLES: usize = 3;
/// Relative tolerance of two evaluations of the same closed form (sums of O(n³) terms).
const REL: f64 = 1e-10;
/// Relative tolerance against an oracle with finite-difference accelerations.
const REL_FD: f64 = 1e-6;

#[derive(Debug, Clone)]
struct Case {
    chain: Chain,
    theta: Vec<f64>,
    theta_dot: Vec<f64>,
    theta_ddot: Vec<f64>,
    muscle_forces: Vec<f64>,
    contact_forces: Vec<f64>,
    contact_moments: Vec<f64>,
    contact_points: Option<(Vec<f64>, PointFrame)>,
    base_acceleration: Option<Vec<f64>>,
    /// Inputs left out of the batch (`None`), whose values above are then all zero: bit 0
    /// muscle forces, bit 1 contact forces, bit 2 contact moments.
    omitted: u8,
}

impl Case {
    fn inputs(&self) -> Inputs<'_> {
        let mut i = Inputs::new(&self.theta, &self.theta_dot, &self.theta_ddot);
        if self.omitted & 1 == 0 {
            i = i.muscle_forces(&self.muscle_forces);
        }
        if self.omitted & 2 == 0 {
            i = i.contact_forces(&self.contact_forces);
        }
        if self.omitted & 4 == 0 {
            i = i.contact_moments(&self.contact_moments);
        }
        if let Some((p, frame)) = &self.contact_points {
            i = i.contact_points(p, *frame);
        }
        if let Some(a) = &self.base_acceleration {
            i = i.base_acceleration(a);
        }
        i
    }

    fn state(&self, s: usize) -> State {
        let inputs = self.inputs();
        let sample = Sample::from_batch(&self.chain, &inputs, s).expect("sample in range");
        State::new(&self.chain, &sample).expect("valid sample")
    }

    fn run(&self, formulation: Formulation) -> Outputs {
        let options = Options { formulation, parallelism: Parallelism::Sequential };
        inverse_dynamics(&self.chain, &self.inputs(), &options).expect("valid batch")
    }

    /// Index of the base contact added by `arb_case(.., ground = true)`.
    fn ground(&self) -> usize {
        self.chain.contact_index("ground").expect("case built with a ground contact")
    }
}

/// How the contacts of a random case are laid out.
#[derive(Debug, Clone, Copy)]
enum Contacts {
    /// 0..=8 contacts on random bodies (the base included).
    Random,
    /// Exactly one contact on each link 1..=n, none on the base.
    OnePerLink,
}

fn point() -> impl Strategy<Value = [f64; 2]> {
    (-0.4..1.2f64, -0.3..0.3f64).prop_map(|(x, y)| [x, y])
}

/// A random chain of `n_min..=n_max` links with at most `max_muscles` muscles and random
/// per-sample inputs for `SAMPLES` samples. With `ground`, a last contact named "ground" acts
/// on the base.
fn arb_case(
    n_min: usize,
    n_max: usize,
    max_muscles: usize,
    contacts: Contacts,
    ground: bool,
) -> impl Strategy<Value = Case> {
    (n_min..=n_max, 0..=max_muscles, 0..=8usize)
        .prop_flat_map(move |(n, nm, nc_random)| {
            let nc_bodies = match contacts {
                Contacts::Random => nc_random,
                Contacts::OnePerLink => 0,
            };
            let nc = match contacts {
                Contacts::Random => nc_random,
                Contacts::OnePerLink => n,
            } + usize::from(ground);
            let links = vec((0.05..1.0f64, 0.1..10.0f64, -0.5..1.5f64, -0.3..0.3f64, 0.0..0.5f64), n);
            let base = (prop_oneof![Just(0.0), 0.0..20.0f64], point());
            let gravity = prop_oneof![
                3 => Just([0.0, -9.81]),
                1 => (-12.0..12.0f64, -12.0..12.0f64).prop_map(|(x, y)| [x, y]),
            ];
            let muscles = vec((0..=n, 0..=n, point(), point()), nm);
            let contact_bodies = vec(0..=n, nc_bodies);
            let contact_points = vec(point(), nc);
            let kinematics =
                (vec(-PI..PI, SAMPLES * n), vec(-5.0..5.0f64, SAMPLES * n), vec(-20.0..20.0f64, SAMPLES * n));
            let tensions = vec(prop_oneof![1 => Just(0.0), 4 => 0.0..2000.0f64], SAMPLES * nm);
            let forces = vec(-500.0..500.0f64, SAMPLES * nc * 2);
            let moments = vec(-50.0..50.0f64, SAMPLES * nc);
            let points = (0..3u8, vec(-1.0..1.0f64, SAMPLES * nc * 2));
            let base_acceleration = proptest::option::of(vec(-10.0..10.0f64, SAMPLES * 2));
            // Mostly every input given; sometimes some left out.
            let omitted = prop_oneof![3 => Just(0u8), 1 => 0..8u8];
            (
                Just(n),
                links,
                base,
                gravity,
                muscles,
                contact_bodies,
                contact_points,
                kinematics,
                tensions,
                (forces, moments),
                points,
                (base_acceleration, omitted),
            )
        })
        .prop_map(
            move |(
                n,
                links,
                base,
                gravity,
                muscles,
                contact_bodies,
                contact_points,
                (theta, theta_dot, theta_ddot),
                muscle_forces,
                (contact_forces, contact_moments),
                (frame, points),
                (base_acceleration, omitted),
            )| {
                let links = links
                    .into_iter()
                    .enumerate()
                    .map(|(i, (l, m, fx, y, inertia))| Link::new(format!("link{}", i + 1), l, m, [fx * l, y], inertia))
                    .collect();
                let muscles = muscles
                    .into_iter()
                    .enumerate()
                    .map(|(i, (a, b, pa, pb))| {
                        let b = if a == b { (a + 1) % (n + 1) } else { b };
                        Muscle::new(format!("muscle{i}"), (a, pa), (b, pb))
                    })
                    .collect();
                let mut bodies: Vec<usize> = match contacts {
                    Contacts::Random => contact_bodies,
                    Contacts::OnePerLink => (1..=n).collect(),
                };
                if ground {
                    bodies.push(0);
                }
                let contacts = bodies
                    .iter()
                    .zip(&contact_points)
                    .enumerate()
                    .map(|(c, (&b, &p))| {
                        let name = if ground && c == bodies.len() - 1 { "ground".to_owned() } else { format!("c{c}") };
                        Contact::new(name, b, p)
                    })
                    .collect();
                let spec = ChainSpec {
                    links,
                    base: Base::new("pelvis", base.0, base.1),
                    muscles,
                    contacts,
                    gravity,
                    metadata: Default::default(),
                };
                let contact_points = match frame {
                    0 => None,
                    1 => Some((points, PointFrame::Link)),
                    _ => Some((points, PointFrame::World)),
                };
                let zero_if = |bit: u8, v: Vec<f64>| if omitted & bit != 0 { vec![0.0; v.len()] } else { v };
                Case {
                    chain: Chain::new(spec).expect("valid random chain"),
                    theta,
                    theta_dot,
                    theta_ddot,
                    muscle_forces: zero_if(1, muscle_forces),
                    contact_forces: zero_if(2, contact_forces),
                    contact_moments: zero_if(4, contact_moments),
                    contact_points,
                    base_acceleration,
                    omitted,
                }
            },
        )
}

/// The general random case.
fn any_case() -> impl Strategy<Value = Case> {
    arb_case(1, 12, 6, Contacts::Random, false)
}

// ---------------------------------------------------------------------------------------
// Tolerances: magnitudes of the terms that enter the sums.

/// `Σ_{j<i} l_j (|θ̈_j| + θ̇_j²) + l_{C_i} (|θ̈_i| + θ̇_i²)`, a bound on |a_{C_i}|.
fn acceleration_bound(s: &State, i: usize) -> f64 {
    let mut a = s.l_c[i] * (s.theta_ddot[i].abs() + s.theta_dot[i].powi(2));
    for j in 0..i {
        a += s.l[j] * (s.theta_ddot[j].abs() + s.theta_dot[j].powi(2));
    }
    a
}

/// Sum of the magnitudes of every force term.
fn force_scale(s: &State) -> f64 {
    let mut f = 1.0;
    for i in 0..=s.n {
        f += s.m[i] * (s.g_mag + acceleration_bound(s, i));
        f += s.contacts[i].iter().map(|c| c.r_mag).sum::<f64>();
    }
    f + s.muscles.iter().map(|m| m.tension).sum::<f64>()
}

/// A bound on the distance of any point that enters a moment from the origin `J_1`.
fn reach(s: &State) -> f64 {
    let mut r = 1.0 + s.l.iter().sum::<f64>() + s.l_c.iter().fold(0.0f64, |a, &b| a.max(b));
    for c in s.contacts.iter().flatten() {
        r = r.max(c.point.norm());
    }
    for m in &s.muscles {
        r = r.max(m.p_j1.norm()).max(m.p_j2.norm());
    }
    r
}

/// Sum of the magnitudes of every moment term.
fn torque_scale(s: &State) -> f64 {
    let mut t = force_scale(s) * 2.0 * reach(s);
    for i in 0..=s.n {
        t += s.i_c[i] * s.theta_ddot[i].abs();
        t += s.contacts[i].iter().map(|c| c.free_moment.abs()).sum::<f64>();
    }
    t
}

fn close(a: f64, b: f64, tol: f64, what: impl Fn() -> String) -> Result<(), TestCaseError> {
    prop_assert!((a - b).abs() <= tol, "{}: {a} vs {b} (difference {:e}, tolerance {tol:e})", what(), (a - b).abs());
    Ok(())
}

fn close2(a: V2, b: V2, tol: f64, what: impl Fn() -> String) -> Result<(), TestCaseError> {
    close(a.x, b.x, tol, || format!("{} (x)", what()))?;
    close(a.y, b.y, tol, || format!("{} (y)", what()))
}

fn at2(v: &[f64], i: usize) -> V2 {
    V2::new(v[2 * i], v[2 * i + 1])
}

fn cross(a: V2, b: V2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Set the base ("ground") contact force of every sample to the one Eq. (4) requires:
/// `R⃗_0 = Σ_{i=0}^{n} m_i a⃗_{C_i} − Σ_{i=0}^{n} m_i g⃗ − Σ_{i=1}^{n} R⃗_i − (other base contacts)`.
fn make_base_load_consistent(case: &mut Case) {
    case.omitted &= !2;
    let g = case.ground();
    let nc = case.chain.n_contacts();
    for s in 0..SAMPLES {
        let k = 2 * (s * nc + g);
        case.contact_forces[k] = 0.0;
        case.contact_forces[k + 1] = 0.0;
        let st = case.state(s);
        let mut r0 = V2::zeros();
        for i in 0..=st.n {
            r0 += st.m[i] * paper::eq05(&st, i) - st.m[i] * st.g - st.r(i);
        }
        case.contact_forces[k] = r0.x;
        case.contact_forces[k + 1] = r0.y;
    }
}

// ---------------------------------------------------------------------------------------
// Independent geometry for the oracles: positions straight from the chain and the angles.

struct Geometry<'a> {
    chain: &'a Chain,
}

impl Geometry<'_> {
    /// `J_1..=J_{n+1}` (index 0 is `J_1` too) for absolute angles `theta` (n values).
    fn joints(&self, theta: &[f64]) -> Vec<V2> {
        let n = self.chain.n_links();
        let mut j = vec![V2::zeros(); n + 2];
        for i in 1..=n {
            j[i + 1] = j[i] + self.chain.lengths()[i] * V2::new(theta[i - 1].cos(), theta[i - 1].sin());
        }
        j
    }
    /// World position of point `p` of body `b`.
    fn world(&self, theta: &[f64], b: usize, p: [f64; 2]) -> V2 {
        if b == 0 {
            return V2::new(p[0], p[1]);
        }
        let (sn, cs) = theta[b - 1].sin_cos();
        self.joints(theta)[b] + V2::new(cs * p[0] - sn * p[1], sn * p[0] + cs * p[1])
    }
    /// Second time derivative at t = 0 of `f(θ + θ̇ t + θ̈ t²/2)`, central differences with one
    /// Richardson step.
    fn second_derivative(&self, f: impl Fn(&[f64]) -> V2, th: &[f64], thd: &[f64], thdd: &[f64]) -> V2 {
        let at = |t: f64| -> V2 {
            let q: Vec<f64> = (0..th.len()).map(|i| th[i] + thd[i] * t + 0.5 * thdd[i] * t * t).collect();
            f(&q)
        };
        let d2 = |h: f64| (at(h) - 2.0 * at(0.0) + at(-h)) / (h * h);
        let (a1, a2) = (d2(2e-3), d2(1e-3));
        (4.0 * a2 - a1) / 3.0
    }
}

fn rows(v: &[f64], s: usize, per: usize) -> &[f64] {
    &v[s * per..(s + 1) * per]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    // -----------------------------------------------------------------------------------
    // Identities between the printed equations.

    /// With R⃗_0 built from Eq. (4), E = 0 and the distal and proximal joint forces agree.
    #[test]
    fn eq09_equals_eq10_when_base_load_is_consistent(case in arb_case(1, 12, 6, Contacts::Random, true)) {
        let mut case = case;
        make_base_load_consistent(&mut case);
        for s in 0..SAMPLES {
            let st = case.state(s);
            let tol = REL * force_scale(&st);
            close2(paper::eq04_residual(&st), V2::zeros(), tol, || "E".into())?;
            for k in 0..st.n {
                close2(paper::eq10(&st, k), paper::eq09(&st, k), tol, || format!("Φ_{{{k},{}}}", k + 1))?;
            }
        }
    }

    /// For any base load, Eq. (10) − Eq. (9) = −E at every joint.
    #[test]
    fn eq10_minus_eq09_is_minus_e_for_any_base_load(case in arb_case(1, 12, 6, Contacts::Random, true)) {
        for s in 0..SAMPLES {
            let st = case.state(s);
            let tol = REL * force_scale(&st);
            let e = paper::eq04_residual(&st);
            for k in 0..st.n {
                close2(paper::eq10(&st, k) - paper::eq09(&st, k), -e, tol, || format!("k = {k}"))?;
            }
        }
    }

    /// With R⃗_0 built from Eq. (4), the distal and proximal required torques agree.
    #[test]
    fn eq23_equals_eq24_when_base_load_is_consistent(case in arb_case(1, 12, 6, Contacts::Random, true)) {
        let mut case = case;
        make_base_load_consistent(&mut case);
        for s in 0..SAMPLES {
            let st = case.state(s);
            let tol = REL * torque_scale(&st);
            for k in 1..=st.n {
                close(paper::eq24(&st, k), paper::eq23(&st, k), tol, || format!("τ_{k}"))?;
            }
        }
    }

    /// For any base load, Eq. (24) − Eq. (23) = ((J_n − J_k) × E) · k̂.
    #[test]
    fn eq24_minus_eq23_is_moment_of_e(case in arb_case(1, 12, 6, Contacts::Random, true)) {
        for s in 0..SAMPLES {
            let st = case.state(s);
            let tol = REL * torque_scale(&st);
            let e = paper::eq04_residual(&st);
            for k in 1..=st.n {
                let expected = cross(st.joint(st.n) - st.joint(k), e);
                close(paper::eq24(&st, k) - paper::eq23(&st, k), expected, tol, || format!("k = {k}"))?;
            }
        }
    }

    /// Eq. (23) at k* = n is Eq. (13); so is Eq. (24).
    #[test]
    fn eq13_is_the_last_case_of_eq23(case in any_case()) {
        for s in 0..SAMPLES {
            let st = case.state(s);
            let tol = REL * torque_scale(&st);
            close(paper::eq23(&st, st.n), paper::eq13(&st), tol, || "Eq. 23 at n".into())?;
            close(paper::eq24(&st, st.n), paper::eq13(&st), tol, || "Eq. 24 at n".into())?;
            close(paper::eq22(&st, st.n), paper::eq13_muscle_side(&st), tol, || "muscle side".into())?;
        }
    }

    /// The two lines of Eq. (8) are Eqs. (10) and (9) at k = 0, and the two of Eq. (11) are
    /// Eqs. (9) and (10) at k = n − 1; the base form of Eq. (8) differs from its second line
    /// by −E, like Eq. (10) from Eq. (9).
    #[test]
    fn eq08_and_eq11_are_the_end_cases_of_eq09_and_eq10(case in arb_case(1, 12, 6, Contacts::Random, true)) {
        for s in 0..SAMPLES {
            let st = case.state(s);
            let tol = REL * force_scale(&st);
            let n = st.n;
            close2(paper::eq08(&st), paper::eq09(&st, 0), tol, || "Eq. 8 second line".into())?;
            close2(paper::eq08_base_form(&st), paper::eq10(&st, 0), tol, || "Eq. 8 first line".into())?;
            close2(paper::eq11_distal(&st), paper::eq09(&st, n - 1), tol, || "Eq. 11 first line".into())?;
            close2(paper::eq11_proximal(&st), paper::eq10(&st, n - 1), tol, || "Eq. 11 second line".into())?;
            close2(
                paper::eq08_base_form(&st) - paper::eq08(&st),
                -paper::eq04_residual(&st),
                tol,
                || "Eq. 8 lines".into(),
            )?;
        }
    }

    /// Eqs. (6) and (7) are the sums of Eq. (5) they claim to be, and Eqs. (17)–(19) their
    /// moments; Eqs. (2) and (3), built on Eq. (5), equal the closed forms (9) and (10).
    #[test]
    fn eq02_to_eq07_and_eq17_to_eq19_are_the_sums_of_eq05_they_name(case in any_case()) {
        for s in 0..SAMPLES {
            let st = case.state(s);
            let n = st.n;
            let (ftol, ttol) = (REL * force_scale(&st), REL * torque_scale(&st));
            let ma = |i: usize| st.m[i] * paper::eq05(&st, i);
            for k in 0..=n {
                let distal: V2 = (k + 1..=n).map(ma).sum();
                let proximal: V2 = (0..=k).map(ma).sum();
                if k < n {
                    close2(paper::eq06(&st, k), distal, ftol, || format!("Eq. 6, k = {k}"))?;
                    close2(paper::eq02(&st, k), paper::eq09(&st, k), ftol, || format!("Eq. 2, k = {k}"))?;
                    close2(paper::eq03(&st, k), paper::eq10(&st, k), ftol, || format!("Eq. 3, k = {k}"))?;
                }
                close2(paper::eq07(&st, k), proximal, ftol, || format!("Eq. 7, k = {k}"))?;
                if k >= 1 {
                    let jc = st.com(k) - st.joint(k);
                    let jj = st.joint(k + 1) - st.joint(k);
                    close(paper::eq17(&st, k), cross(jc, ma(k)), ttol, || format!("Eq. 17, k = {k}"))?;
                    close(paper::eq19(&st, k), cross(jj, proximal), ttol, || format!("Eq. 19, k = {k}"))?;
                    if k < n {
                        close(paper::eq18(&st, k), cross(jj, distal), ttol, || format!("Eq. 18, k = {k}"))?;
                    }
                }
            }
        }
    }

    /// Eq. (23) is Eq. (20) summed over k = k*..n−1 plus Eq. (13); Eq. (24) is Eq. (21)
    /// summed likewise plus Eq. (13). Continued to k = n, Eq. (20) is Eq. (13) and Eq. (21)
    /// exceeds it by (J_n J_{n+1} × E) · k̂.
    #[test]
    fn eq23_and_eq24_are_the_sums_of_eq20_and_eq21_plus_eq13(case in arb_case(1, 12, 6, Contacts::Random, true)) {
        for s in 0..SAMPLES {
            let st = case.state(s);
            let n = st.n;
            let tol = REL * torque_scale(&st);
            for k in 1..=n {
                let d20: f64 = (k..n).map(|j| paper::eq20(&st, j)).sum();
                let d21: f64 = (k..n).map(|j| paper::eq21(&st, j)).sum();
                close(paper::eq23(&st, k), d20 + paper::eq13(&st), tol, || format!("Eq. 23, k = {k}"))?;
                close(paper::eq24(&st, k), d21 + paper::eq13(&st), tol, || format!("Eq. 24, k = {k}"))?;
            }
            close(paper::eq20(&st, n), paper::eq13(&st), tol, || "Eq. 20 at n".into())?;
            let e = paper::eq04_residual(&st);
            let lever = cross(st.joint(n + 1) - st.joint(n), e);
            close(paper::eq21(&st, n) - paper::eq13(&st), lever, tol, || "Eq. 21 at n".into())?;
        }
    }

    // -----------------------------------------------------------------------------------
    // The equations against oracles that do not use them.

    /// Eq. (5) is the second time derivative of the centre-of-mass position.
    #[test]
    fn eq05_is_the_second_derivative_of_the_com_position(case in any_case()) {
        let geo = Geometry { chain: &case.chain };
        let n = case.chain.n_links();
        for s in 0..SAMPLES {
            let st = case.state(s);
            let (th, thd, thdd) = (rows(&case.theta, s, n), rows(&case.theta_dot, s, n), rows(&case.theta_ddot, s, n));
            for i in 1..=n {
                let com = case.chain.coms()[i];
                let fd = geo.second_derivative(|q| geo.world(q, i, com), th, thd, thdd);
                let tol = REL_FD * (1.0 + acceleration_bound(&st, i) * (1.0 + thd.iter().map(|x| x * x).sum::<f64>()));
                close2(paper::eq05(&st, i), fd, tol, || format!("a_C{i}"))?;
            }
        }
    }

    /// Eq. (9) and Eq. (23) are Newton's and Euler's laws of every distal sub-chain: for links
    /// k..n cut free at J_k, the external forces (weights, contacts, the muscles that cross the
    /// cut, −Φ_{k−1,k}) equal Σ m a_C, and their moments about J_k plus τ_k plus the free
    /// moments equal the rate of change of angular momentum about J_k. Accelerations by finite
    /// differences.
    #[test]
    fn eq09_and_eq23_are_newtons_laws_of_every_distal_subchain(case in any_case()) {
        let ch = &case.chain;
        let geo = Geometry { chain: ch };
        let (n, nm, nc) = (ch.n_links(), ch.n_muscles(), ch.n_contacts());
        for s in 0..SAMPLES {
            let st = case.state(s);
            let (th, thd, thdd) = (rows(&case.theta, s, n), rows(&case.theta_dot, s, n), rows(&case.theta_ddot, s, n));
            let base_acc = case.base_acceleration.as_ref().map_or(V2::zeros(), |a| at2(a, s));
            let g = V2::new(ch.gravity()[0], ch.gravity()[1]) - base_acc;
            let joints = geo.joints(th);
            let tension = rows(&case.muscle_forces, s, nm);
            let force = rows(&case.contact_forces, s, 2 * nc);
            let moment = rows(&case.contact_moments, s, nc);
            let point = |c: usize| -> V2 {
                let b = ch.contact_bodies()[c];
                match &case.contact_points {
                    None => geo.world(th, b, ch.contact_points()[c]),
                    Some((p, PointFrame::Link)) => geo.world(th, b, [p[2 * (s * nc + c)], p[2 * (s * nc + c) + 1]]),
                    Some((p, PointFrame::World)) => at2(p, s * nc + c),
                }
            };
            let (ftol, ttol) = (REL_FD * force_scale(&st), REL_FD * torque_scale(&st));
            for (k, &jk) in joints.iter().enumerate().skip(1).take(n) {
                let mut external = V2::zeros();
                let mut external_moment = 0.0;
                let mut inertial = V2::zeros();
                let mut angular = 0.0;
                for i in k..=n {
                    let com = ch.coms()[i];
                    let c = geo.world(th, i, com);
                    let a = geo.second_derivative(|q| geo.world(q, i, com), th, thd, thdd);
                    external += ch.masses()[i] * g;
                    external_moment += cross(c - jk, ch.masses()[i] * g);
                    inertial += ch.masses()[i] * a;
                    angular += ch.inertias()[i] * thdd[i - 1] + cross(c - jk, ch.masses()[i] * a);
                }
                for (c, (&b, &free)) in ch.contact_bodies().iter().zip(moment).enumerate() {
                    if b >= k {
                        let r = at2(force, c);
                        external += r;
                        external_moment += cross(point(c) - jk, r) + free;
                    }
                }
                for (mi, mu) in ch.muscles().iter().enumerate() {
                    if mu.proximal < k && k <= mu.distal && tension[mi] > 0.0 {
                        let pp = geo.world(th, mu.proximal, mu.proximal_point);
                        let pd = geo.world(th, mu.distal, mu.distal_point);
                        external += tension[mi] * (pp - pd) / (pp - pd).norm();
                    }
                }
                // −Φ_{k−1,k} acts on link k.
                let phi = paper::eq09(&st, k - 1);
                close2(external - phi, inertial, ftol, || format!("force on links {k}..{n}"))?;
                let tau = paper::eq23(&st, k);
                close(external_moment + tau, angular, ttol, || format!("moment about J_{k}"))?;
            }
        }
    }

    /// Eqs. (12) and (22) take exactly the muscles that span each joint, with the force on
    /// their distal end and its moment about the joint.
    #[test]
    fn eq12_and_eq22_sum_exactly_the_muscles_spanning_each_joint(case in any_case()) {
        let ch = &case.chain;
        let geo = Geometry { chain: ch };
        let (n, nm) = (ch.n_links(), ch.n_muscles());
        for s in 0..SAMPLES {
            let st = case.state(s);
            let th = rows(&case.theta, s, n);
            let tension = rows(&case.muscle_forces, s, nm);
            let joints = geo.joints(th);
            let (ftol, ttol) = (REL * force_scale(&st), REL * torque_scale(&st));
            for (k, &jk) in joints.iter().enumerate().skip(1).take(n) {
                let mut f = V2::zeros();
                let mut t = 0.0;
                for (mi, mu) in ch.muscles().iter().enumerate() {
                    // Joint k joins bodies k − 1 and k: spanned when proximal ≤ k − 1 < k ≤ distal.
                    if mu.proximal < k && k <= mu.distal && tension[mi] > 0.0 {
                        let pp = geo.world(th, mu.proximal, mu.proximal_point);
                        let pd = geo.world(th, mu.distal, mu.distal_point);
                        let fd = tension[mi] * (pp - pd) / (pp - pd).norm();
                        f += fd;
                        t += cross(pd - jk, fd);
                    }
                }
                close2(paper::eq12(&st, k - 1), f, ftol, || format!("F^M_{{{},{k}}}", k - 1))?;
                close(paper::eq22(&st, k), t, ttol, || format!("τ^M_{k}"))?;
            }
        }
    }

    // -----------------------------------------------------------------------------------
    // The engine against the paper.

    /// Every output of the distal formulation is the paper's: Eqs. (9), (12), (22), (23),
    /// (4), (5) and their differences.
    #[test]
    fn engine_matches_paper_for_every_output_distal(case in any_case()) {
        engine_matches_paper(&case, Formulation::Distal)?;
    }

    /// Every output of the proximal formulation is the paper's: Eqs. (10), (12), (22), (24),
    /// (4), (5) and their differences.
    #[test]
    fn engine_matches_paper_for_every_output_proximal(case in arb_case(1, 12, 6, Contacts::Random, true)) {
        engine_matches_paper(&case, Formulation::Proximal)?;
    }

    // -----------------------------------------------------------------------------------
    // Appendix A.

    /// The printed two-link torques are Eqs. (23) and (13) with n = 2 (non-slender links,
    /// one contact per link, no muscles).
    #[test]
    fn appendix_a_two_link_equals_general_equations(case in arb_case(2, 2, 0, Contacts::OnePerLink, false)) {
        for s in 0..SAMPLES {
            let st = case.state(s);
            let tol = REL * torque_scale(&st);
            let [t1, t2] = paper::appendix_a_two_link(&st).expect("two links");
            close(t1, paper::eq23(&st, 1), tol, || "τ_1".into())?;
            close(t2, paper::eq23(&st, 2), tol, || "τ_2".into())?;
            close(t2, paper::eq13(&st), tol, || "τ_2 (Eq. 13)".into())?;
        }
    }

    /// The printed three-link torques are Eqs. (23) and (13) with n = 3.
    #[test]
    fn appendix_a_three_link_equals_general_equations(case in arb_case(3, 3, 0, Contacts::OnePerLink, false)) {
        for s in 0..SAMPLES {
            let st = case.state(s);
            let tol = REL * torque_scale(&st);
            let [t1, t2, t3] = paper::appendix_a_three_link(&st).expect("three links");
            close(t1, paper::eq23(&st, 1), tol, || "τ_1".into())?;
            close(t2, paper::eq23(&st, 2), tol, || "τ_2".into())?;
            close(t3, paper::eq23(&st, 3), tol, || "τ_3".into())?;
            close(t3, paper::eq13(&st), tol, || "τ_3 (Eq. 13)".into())?;
        }
    }

    /// For slender rods (ε_C = 0), no contacts and θ_k = Σ_{i≤k} α_i, the Appendix A torques
    /// are the joint-space equations: Zatsiorsky's two-link form and the Lagrange three-link
    /// form.
    #[test]
    fn appendix_a_reduces_to_textbook_joint_space_for_slender_rods(
        rods in vec((0.05..1.0f64, 0.1..10.0f64, 0.0..1.0f64, 0.0..0.5f64), 3),
        g in 0.0..15.0f64,
        alpha in vec(-PI..PI, 3),
        alpha_dot in vec(-5.0..5.0f64, 3),
        alpha_ddot in vec(-20.0..20.0f64, 3),
    ) {
        let rods: Vec<SlenderLink> = rods
            .iter()
            .map(|&(length, mass, f, inertia)| SlenderLink { length, mass, com: f * length, inertia })
            .collect();
        for n in [2usize, 3] {
            let chain = Chain::new(ChainSpec {
                links: (0..n)
                    .map(|i| Link::new(format!("rod{i}"), rods[i].length, rods[i].mass, [rods[i].com, 0.0], rods[i].inertia))
                    .collect(),
                gravity: [0.0, -g],
                ..Default::default()
            })
            .expect("valid rods");
            let cumsum = |v: &[f64]| -> Vec<f64> { v[..n].iter().scan(0.0, |acc, x| { *acc += x; Some(*acc) }).collect() };
            let (th, thd, thdd) = (cumsum(&alpha), cumsum(&alpha_dot), cumsum(&alpha_ddot));
            let st = State::new(&chain, &Sample::new(&th, &thd, &thdd)).expect("valid sample");
            let tol = REL * torque_scale(&st);
            if n == 2 {
                let paper = paper::appendix_a_two_link(&st).expect("two links");
                let book = paper::textbook_two_link(
                    &[rods[0], rods[1]], g, [alpha[0], alpha[1]], [alpha_dot[0], alpha_dot[1]], [alpha_ddot[0], alpha_ddot[1]],
                );
                for k in 0..2 {
                    close(paper[k], book[k], tol, || format!("two-link τ_{}", k + 1))?;
                }
            } else {
                let paper = paper::appendix_a_three_link(&st).expect("three links");
                let book = paper::textbook_three_link(
                    &[rods[0], rods[1], rods[2]],
                    g,
                    [alpha[0], alpha[1], alpha[2]],
                    [alpha_dot[0], alpha_dot[1], alpha_dot[2]],
                    [alpha_ddot[0], alpha_ddot[1], alpha_ddot[2]],
                );
                for k in 0..3 {
                    close(paper[k], book[k], tol, || format!("three-link τ_{}", k + 1))?;
                }
            }
        }
    }
}

fn engine_matches_paper(case: &Case, formulation: Formulation) -> Result<(), TestCaseError> {
    let out = case.run(formulation);
    let n = case.chain.n_links();
    prop_assert_eq!(out.n_samples, SAMPLES);
    for s in 0..SAMPLES {
        let st = case.state(s);
        let (ftol, ttol) = (REL * force_scale(&st), REL * torque_scale(&st));
        let e = paper::eq04_residual(&st);
        close2(at2(&out.force_residual, s), e, ftol, || format!("sample {s}: force_residual"))?;
        for k in 1..=n {
            let t = s * n + k - 1;
            let (phi, tau) = match formulation {
                Formulation::Distal => (paper::eq09(&st, k - 1), paper::eq23(&st, k)),
                Formulation::Proximal => (paper::eq10(&st, k - 1), paper::eq24(&st, k)),
            };
            let fm = paper::eq12(&st, k - 1);
            let tm = paper::eq22(&st, k);
            let what = |name: &str| format!("sample {s}, joint {k}: {name}");
            close(out.joint_torque[t], tau, ttol, || what("joint_torque"))?;
            close2(at2(&out.joint_force, t), phi, ftol, || what("joint_force"))?;
            close2(at2(&out.spanning_muscle_force, t), fm, ftol, || what("spanning_muscle_force"))?;
            close2(at2(&out.intersegmental_force, t), phi - fm, ftol, || what("intersegmental_force"))?;
            close(out.muscle_torque[t], tm, ttol, || what("muscle_torque"))?;
            close(out.residual_torque[t], tau - tm, ttol, || what("residual_torque"))?;
            close2(at2(&out.com_acceleration, t), paper::eq05(&st, k), ftol, || what("com_acceleration"))?;
        }
    }
    Ok(())
}

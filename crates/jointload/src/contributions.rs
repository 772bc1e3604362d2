//! Unique contributions: the exact share of each source in each joint load.
//!
//! At fixed positions (θ) every output of the paper is linear in each of its sources: each
//! link's weight (and the base's), each contact force with its free moment, each muscle
//! tension, each link's angular acceleration θ̈_i, each link's squared angular velocity θ̇_i²,
//! and the base acceleration. The paper's closed forms (Eqs. 9, 10, 12, 22, 23, 24) are sums
//! of one term per source, so the contribution of a source is the part of the sum that
//! contains it — what the output would be with that source alone switched on.
//!
//! ## Sources
//!
//! In this order ([`Source`], [`source_labels`]): `gravity:<base>`, `gravity:<link>` (one per
//! link), `contact:<contact>`, `muscle:<muscle>`, `angular_acceleration:<link>`,
//! `angular_velocity:<link>`, `base_acceleration`; `S = 3n + C + M + 2` sources.
//!
//! ## How each entry is computed
//!
//! Every source other than a muscle is a set of loads on the bodies. Two shapes cover all of
//! them, and each entry is computed directly, in O(1), from per-sample suffix sums:
//!
//! * a **single-body load** — a force $\vec D$ (in the sense of the engine's
//!   $\vec D_i = m_i \vec a_{C_i} - m_i \vec g - \vec R_i$) and an own moment $M$ about $J_b$ on
//!   body b: a weight, a contact, the own-link part of a θ̈_i or θ̇_i² term, the base's part of
//!   the base acceleration. At joint k (Eqs. 9, 23 and 10, 24 with one load):
//!
//!   $$\vec\Phi^{dist}_{k-1,k} = -\mathbf 1_{k \le b}\\,\vec D,\quad
//!   \tau^{dist}_k = \mathbf 1_{k \le b}\\,\big(M + (J_b - J_k)\times\vec D\big),$$
//!   $$\vec\Phi^{prox}_{k-1,k} = \mathbf 1_{b < k}\\,\vec D,\quad
//!   \tau^{prox}_k = \mathbf 1_{k \le b}\\,M - (J_n - J_{\max(k,b)})\times\vec D;$$
//!
//! * a **uniform acceleration** $\vec A$ of every body $j \ge q$ (load $m_j\vec A$ at $C_j$): what
//!   θ̈_i ($\vec A = \ddot\theta_i l_i \hat w_i$, q = i+1), θ̇_i² ($\vec A = -\dot\theta_i^2 l_i \hat u_i$,
//!   q = i+1) and the base acceleration (q = 1) do to the links distal to them. With
//!   $\mu_p = \sum_{j \ge p} m_j$ and $\vec c_p = \sum_{j\ge p} m_j C_j$, and $p = \max(k, q)$:
//!
//!   $$\vec\Phi^{dist}_{k-1,k} = -\mu_p\vec A,\quad
//!   \tau^{dist}_k = (\vec c_p - \mu_p J_k)\times\vec A,$$
//!   $$\vec\Phi^{prox}_{k-1,k} = \mathbf 1_{k > q}\\,(\mu_q - \mu_k)\vec A,\quad
//!   \tau^{prox}_k = \tau^{dist}_k - (J_n - J_k)\times\mu_q\vec A.$$
//!
//! Muscles act only through Eqs. (12) and (22): a muscle contributes its distal-end force
//! $\vec F$ to $\vec\Phi_{k-1,k}$ and $(P - J_k)\times\vec F$ to $\tau^M_k$ at the joints it spans,
//! and nothing to the required torque τ_k (Eqs. 23, 24 contain no muscle term).
//!
//! ## Structural zeros
//!
//! A source that cannot act on an output gets an exact `0.0` there, written as such rather
//! than computed: every muscle in `joint_torque`; a muscle at a joint it does not span (joint
//! force and muscle torque); in the distal form, the weights and contacts of the bodies
//! proximal to the joint (the base's weight everywhere); in the proximal form's joint force,
//! every source of the links distal to the joint (weights, contacts, θ̈, θ̇²).
//!
//! The contributions of a joint add up to its total to rounding (the order of the additions
//! differs from the engine's). A sample with a NaN or an infinity among its inputs has NaN in
//! every entry.

use nalgebra::Vector2;

use crate::error::{Error, Result};
use crate::inputs::{Formulation, Inputs, Options, PointFrame};
use crate::lanes::{Lane, F, LANES};
use crate::model::Chain;
use crate::outputs::{Buffers, Dims, Output, CONTRIBUTIONS};
use crate::stages::muscles::{coincident, COINCIDENT_TOLERANCE};

type V2 = Vector2<f64>;

/// `(a × b) · k̂`.
#[inline(always)]
fn cross(a: V2, b: V2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `k̂ × a`.
#[inline(always)]
fn perp(a: V2) -> V2 {
    V2::new(-a.y, a.x)
}

/// One source of joint load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Source {
    /// The weight of a body (0 is the base).
    Gravity(usize),
    /// A contact's force and free moment (contact index).
    Contact(usize),
    /// A muscle's tension (muscle index).
    Muscle(usize),
    /// The θ̈_i terms of link i (1-based).
    AngularAcceleration(usize),
    /// The θ̇_i² terms of link i (1-based).
    AngularVelocity(usize),
    /// The base acceleration.
    BaseAcceleration,
}

impl Source {
    /// The label of this source in `chain`, e.g. `muscle:rectus_femoris`, if the chain has
    /// the body, contact or muscle it names.
    pub fn label(&self, chain: &Chain) -> Option<String> {
        Some(match *self {
            Source::Gravity(b) => format!("gravity:{}", chain.body_name(b)?),
            Source::Contact(c) => format!("contact:{}", chain.contact_names().get(c)?),
            Source::Muscle(m) => format!("muscle:{}", chain.muscle_names().get(m)?),
            Source::AngularAcceleration(0) | Source::AngularVelocity(0) => return None,
            Source::AngularAcceleration(i) => format!("angular_acceleration:{}", chain.body_name(i)?),
            Source::AngularVelocity(i) => format!("angular_velocity:{}", chain.body_name(i)?),
            Source::BaseAcceleration => "base_acceleration".to_owned(),
        })
    }
}

/// Every source of a chain, in output order.
pub fn sources(chain: &Chain) -> Vec<Source> {
    let n = chain.n_links();
    let mut s = Vec::with_capacity(3 * n + chain.n_contacts() + chain.n_muscles() + 2);
    s.extend((0..=n).map(Source::Gravity));
    s.extend((0..chain.n_contacts()).map(Source::Contact));
    s.extend((0..chain.n_muscles()).map(Source::Muscle));
    s.extend((1..=n).map(Source::AngularAcceleration));
    s.extend((1..=n).map(Source::AngularVelocity));
    s.push(Source::BaseAcceleration);
    s
}

/// The labels of [`sources`].
pub fn source_labels(chain: &Chain) -> Vec<String> {
    // Every source of `sources(chain)` names a part of `chain`, so each has a label.
    sources(chain).iter().filter_map(|s| s.label(chain)).collect()
}

/// Contributions of every source to the selected joints, row-major over samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Contributions {
    /// Number of samples N.
    pub n_samples: usize,
    /// The selected joints (1-based), in output order; J of them.
    pub joints: Vec<usize>,
    /// The sources, S of them.
    pub sources: Vec<Source>,
    /// `N × J × S`: each source's part of `joint_torque`.
    pub joint_torque: Vec<f64>,
    /// `N × J × S × 2`: each source's part of `joint_force` (world frame).
    pub joint_force: Vec<f64>,
    /// `N × J × M`: each muscle's part of `muscle_torque`.
    pub muscle_torque: Vec<f64>,
}

/// Check a joint selection (1-based joint numbers) and return it, all joints by default.
pub fn select_joints(chain: &Chain, joints: Option<&[usize]>) -> Result<Vec<usize>> {
    let n = chain.n_links();
    match joints {
        None => Ok((1..=n).collect()),
        Some(js) => {
            if let Some(&bad) = js.iter().find(|&&k| k == 0 || k > n) {
                return Err(Error::InvalidOption {
                    argument: "joints".into(),
                    expected: format!("joint numbers in 1..={n}"),
                    found: bad.to_string(),
                });
            }
            Ok(js.to_vec())
        }
    }
}

/// The contributions of every source to the selected joints (all by default).
///
/// # Example
///
/// ```
/// use jointload::{contributions, Chain, ChainSpec, Inputs, Link, Options};
/// let chain = Chain::new(ChainSpec {
///     links: vec![Link::new("a", 0.5, 2.0, [0.25, 0.0], 0.05), Link::new("b", 0.4, 1.0, [0.2, 0.0], 0.02)],
///     ..Default::default()
/// })
/// .unwrap();
/// let (th, thd, thdd) = ([0.3, 0.8], [1.0, -2.0], [5.0, 3.0]);
/// let inputs = Inputs::new(&th, &thd, &thdd);
/// let c = contributions(&chain, &inputs, &Options::default(), None).unwrap();
/// let total = chain.inverse_dynamics(&inputs, &Options::default()).unwrap();
/// let s = c.sources.len();
/// for j in 0..2 {
///     let sum: f64 = c.joint_torque[j * s..(j + 1) * s].iter().sum();
///     assert!((sum - total.joint_torque[j]).abs() < 1e-12 * total.joint_torque[j].abs().max(1.0));
/// }
/// // The base's weight never reaches a joint in the distal form.
/// assert_eq!(c.joint_torque[0], 0.0);
/// ```
pub fn contributions(
    chain: &Chain,
    inputs: &Inputs<'_>,
    options: &Options,
    joints: Option<&[usize]>,
) -> Result<Contributions> {
    let big_n = inputs.validate(chain)?;
    let joints = select_joints(chain, joints)?;
    let srcs = sources(chain);
    let (nj, ns, nm) = (joints.len(), srcs.len(), chain.n_muscles());
    let mut tq = vec![0.0; big_n * nj * ns];
    let mut fc = vec![0.0; big_n * nj * ns * 2];
    let mut mt = vec![0.0; big_n * nj * nm];
    let out = Buffers::new()
        .with(Output::JointTorqueContributions, &mut tq)
        .with(Output::JointForceContributions, &mut fc)
        .with(Output::MuscleTorqueContributions, &mut mt);
    contributions_into(chain, inputs, options, Some(&joints), out)?;
    Ok(Contributions { n_samples: big_n, joints, sources: srcs, joint_torque: tq, joint_force: fc, muscle_torque: mt })
}

/// Samples per work item on several threads.
const CHUNK: usize = 256;

/// The dimensions of the contribution outputs for `joints` selected joints.
pub fn dims(chain: &Chain, joints: usize) -> Dims {
    Dims { selected_joints: joints, sources: sources(chain).len(), ..Dims::of(chain) }
}

/// [`contributions`] into caller-provided buffers (any of the [`CONTRIBUTIONS`] outputs).
pub fn contributions_into(
    chain: &Chain,
    inputs: &Inputs<'_>,
    options: &Options,
    joints: Option<&[usize]>,
    out: Buffers<'_>,
) -> Result<()> {
    let big_n = inputs.validate(chain)?;
    let joints = select_joints(chain, joints)?;
    let dims = dims(chain, joints.len());
    out.check(big_n, &dims, &CONTRIBUTIONS, "the contributions")?;
    let k = Kernel {
        chain,
        inputs: *inputs,
        formulation: options.formulation,
        joints: &joints,
        ns: dims.sources,
        nm: dims.muscles,
    };
    let per = CONTRIBUTIONS.map(|o| o.per_sample(&dims));
    let sample = match k.formulation {
        Formulation::Distal => Kernel::sample::<true>,
        Formulation::Proximal => Kernel::sample::<false>,
    };
    crate::par::run(
        big_n,
        CHUNK,
        options.parallelism,
        &dims,
        out,
        || Scratch::new(chain),
        |sc, start, end, mut o| {
            let [mut a, mut b, mut m] = CONTRIBUTIONS.map(|c| o.take(c));
            let mut first = Ok(());
            for s in start..end {
                let i = s - start;
                let r = sample(
                    &k,
                    sc,
                    s,
                    a.as_deref_mut().map(|x| &mut x[i * per[0]..(i + 1) * per[0]]),
                    b.as_deref_mut().map(|x| &mut x[i * per[1]..(i + 1) * per[1]]),
                    m.as_deref_mut().map(|x| &mut x[i * per[2]..(i + 1) * per[2]]),
                );
                if first.is_ok() {
                    first = r;
                }
            }
            first
        },
    )
}

struct Scratch {
    u: Vec<V2>,
    j: Vec<V2>,
    r: Vec<V2>,
    /// c[p] = Σ_{j ≥ p} m_j C_j (world).
    mc: Vec<V2>,
    /// Suffix masses μ_p = Σ_{j ≥ p} m_j, p = 1..=n+1.
    mu: Vec<f64>,
    /// Per-muscle distal force and distal attachment point.
    mf: Vec<(V2, V2)>,
    /// Per-contact force, own moment about J_b.
    cf: Vec<(V2, f64)>,
    /// Per link i (index i): the single-body load (D, M) of its weight, of its θ̈_i term and of
    /// its θ̇_i² term, and the uniform accelerations of the θ̈_i and θ̇_i² terms on the bodies
    /// distal to it.
    weight: Vec<(V2, f64)>,
    acc: Vec<(V2, f64, V2)>,
    vel: Vec<(V2, V2)>,
}

impl Scratch {
    fn new(chain: &Chain) -> Self {
        let n = chain.n_links();
        let mut mu = vec![0.0; n + 2];
        for p in (1..=n).rev() {
            mu[p] = mu[p + 1] + chain.masses()[p];
        }
        Scratch {
            u: vec![V2::zeros(); n + 2],
            j: vec![V2::zeros(); n + 2],
            r: vec![V2::zeros(); n + 2],
            mc: vec![V2::zeros(); n + 2],
            mu,
            mf: vec![(V2::zeros(), V2::zeros()); chain.n_muscles()],
            cf: vec![(V2::zeros(), 0.0); chain.n_contacts()],
            weight: vec![(V2::zeros(), 0.0); n + 1],
            acc: vec![(V2::zeros(), 0.0, V2::zeros()); n + 1],
            vel: vec![(V2::zeros(), V2::zeros()); n + 1],
        }
    }
}

struct Kernel<'a> {
    chain: &'a Chain,
    inputs: Inputs<'a>,
    formulation: Formulation,
    joints: &'a [usize],
    ns: usize,
    nm: usize,
}

impl Kernel<'_> {
    /// A single-body load (D, M) on body b at joint k: (τ, Φ).
    #[inline(always)]
    fn single<const DISTAL: bool>(&self, sc: &Scratch, k: usize, b: usize, d: V2, m: f64) -> (f64, V2) {
        let n = self.chain.n_links();
        if DISTAL {
            if k <= b {
                (m + cross(sc.j[b] - sc.j[k], d), -d)
            } else {
                (0.0, V2::zeros())
            }
        } else {
            let own = if k <= b { m } else { 0.0 };
            let tau = own - cross(sc.j[n] - sc.j[k.max(b)], d);
            (tau, if b < k { d } else { V2::zeros() })
        }
    }

    /// A uniform acceleration A of bodies q..=n at joint k: (τ, Φ).
    #[inline(always)]
    fn uniform<const DISTAL: bool>(&self, sc: &Scratch, k: usize, q: usize, a: V2) -> (f64, V2) {
        let n = self.chain.n_links();
        if q > n {
            return (0.0, V2::zeros());
        }
        let p = k.max(q);
        let tau_d = cross(sc.mc[p] - sc.j[k] * sc.mu[p], a);
        if DISTAL {
            (tau_d, -a * sc.mu[p])
        } else {
            let phi = if k > q { a * (sc.mu[q] - sc.mu[k]) } else { V2::zeros() };
            (tau_d - cross(sc.j[n] - sc.j[k], a * sc.mu[q]), phi)
        }
    }

    // Loops over body numbers read like the paper's sums.
    #[allow(clippy::needless_range_loop)]
    fn sample<const DISTAL: bool>(
        &self,
        sc: &mut Scratch,
        s: usize,
        tq: Option<&mut [f64]>,
        fc: Option<&mut [f64]>,
        mt: Option<&mut [f64]>,
    ) -> Result<()> {
        let ch = self.chain;
        let inp = &self.inputs;
        let n = ch.n_links();
        let (l, mass, com, ic) = (ch.lengths(), ch.masses(), ch.coms(), ch.inertias());
        let g = V2::new(ch.gravity()[0], ch.gravity()[1]);
        let th = &inp.theta[s * n..(s + 1) * n];
        let thd = &inp.theta_dot[s * n..(s + 1) * n];
        let thdd = &inp.theta_ddot.unwrap_or_default()[s * n..(s + 1) * n];
        // The vectorised kernel's sine and cosine, so that positions (and the contributions
        // built on them) match the totals to the bit; four links at a time, one per lane.
        for (i0, group) in th.chunks(LANES).enumerate() {
            let mut lanes = F::zero();
            lanes.0[..group.len()].copy_from_slice(group);
            let (sn, cs) = lanes.sin_cos();
            for lane in 0..group.len() {
                sc.u[1 + i0 * LANES + lane] = V2::new(cs.0[lane], sn.0[lane]);
            }
        }
        let mut j = V2::zeros();
        for i in 1..=n {
            let u = sc.u[i];
            sc.j[i] = j;
            sc.r[i] = u * com[i][0] + perp(u) * com[i][1];
            j += u * l[i];
        }
        sc.j[n + 1] = j;
        sc.mc[n + 1] = V2::zeros();
        for p in (1..=n).rev() {
            sc.mc[p] = sc.mc[p + 1] + (sc.j[p] + sc.r[p]) * mass[p];
        }
        let world = |sc: &Scratch, b: usize, p: [f64; 2]| -> V2 {
            let p = V2::new(p[0], p[1]);
            if b == 0 {
                p
            } else {
                sc.j[b] + sc.u[b] * p.x + perp(sc.u[b]) * p.y
            }
        };
        let nc = ch.n_contacts();
        for c in 0..nc {
            let b = ch.contact_bodies()[c];
            let r = inp.contact_forces.map_or(V2::zeros(), |f| V2::new(f[2 * (s * nc + c)], f[2 * (s * nc + c) + 1]));
            let free = inp.contact_moments.map_or(0.0, |m| m[s * nc + c]);
            let p = match inp.contact_points {
                Some(p) => {
                    let q = [p[2 * (s * nc + c)], p[2 * (s * nc + c) + 1]];
                    match inp.contact_point_frame {
                        PointFrame::Link => world(sc, b, q),
                        PointFrame::World => V2::new(q[0], q[1]),
                    }
                }
                None => world(sc, b, ch.contact_points()[c]),
            };
            sc.cf[c] = (-r, -(cross(p - sc.j[b], r) + free));
        }
        let mut err = Ok(());
        let nm = self.nm;
        for (mi, m) in ch.muscles().iter().enumerate() {
            let t = inp.muscle_forces.map_or(0.0, |t| t[s * nm + mi]);
            let pd = world(sc, m.distal, m.distal_point);
            if t == 0.0 {
                sc.mf[mi] = (V2::zeros(), pd);
                continue;
            }
            let d = world(sc, m.proximal, m.proximal_point) - pd;
            let len = d.norm();
            if len <= COINCIDENT_TOLERANCE && err.is_ok() {
                err = Err(coincident(ch, s, mi, len));
            }
            sc.mf[mi] = (d * (t / len), pd);
        }
        let a_base = inp.base_acceleration.map_or(V2::zeros(), |a| V2::new(a[2 * s], a[2 * s + 1]));
        // The per-link loads, once per sample (every joint's entries are built from them).
        for i in 1..=n {
            let d = -g * mass[i];
            sc.weight[i] = (d, cross(sc.r[i], d));
            let w1 = thdd[i - 1];
            let d = perp(sc.r[i]) * (mass[i] * w1);
            sc.acc[i] = (d, ic[i] * w1 + cross(sc.r[i], d), perp(sc.u[i]) * (w1 * l[i]));
            let w2 = thd[i - 1] * thd[i - 1];
            // The own-link centripetal force passes through J_i: no own moment.
            sc.vel[i] = (-sc.r[i] * (mass[i] * w2), -sc.u[i] * (w2 * l[i]));
        }

        let ns = self.ns;
        let mut tq = tq;
        let mut fc = fc;
        let mut mt = mt;
        for (jj, &k) in self.joints.iter().enumerate() {
            // This joint's rows: S torques and S 2-vectors, written in order.
            let mut trow = tq.as_deref_mut().map(|t| &mut t[jj * ns..(jj + 1) * ns]);
            let mut frow = fc.as_deref_mut().map(|f| &mut f[2 * jj * ns..2 * (jj + 1) * ns]);
            let mut put = |si: usize, tau: f64, phi: V2| {
                if let Some(t) = trow.as_deref_mut() {
                    t[si] = tau;
                }
                if let Some(f) = frow.as_deref_mut() {
                    f[2 * si] = phi.x;
                    f[2 * si + 1] = phi.y;
                }
            };
            let mut si = 0;
            // gravity:<base>, gravity:<link i>
            let (t0, f0) = self.single::<DISTAL>(sc, k, 0, -g * mass[0], 0.0);
            put(si, t0, f0);
            si += 1;
            for i in 1..=n {
                let (d, m) = sc.weight[i];
                let (t, f) = self.single::<DISTAL>(sc, k, i, d, m);
                put(si, t, f);
                si += 1;
            }
            for c in 0..nc {
                let (d, m) = sc.cf[c];
                let (t, f) = self.single::<DISTAL>(sc, k, ch.contact_bodies()[c], d, m);
                put(si, t, f);
                si += 1;
            }
            for (mi, m) in ch.muscles().iter().enumerate() {
                let f = if m.spans(k) { sc.mf[mi].0 } else { V2::zeros() };
                put(si, 0.0, f);
                si += 1;
            }
            for i in 1..=n {
                let (d, m, a) = sc.acc[i];
                let (t1, f1) = self.single::<DISTAL>(sc, k, i, d, m);
                let (t2, f2) = self.uniform::<DISTAL>(sc, k, i + 1, a);
                put(si, t1 + t2, f1 + f2);
                si += 1;
            }
            for i in 1..=n {
                let (d, a) = sc.vel[i];
                let (t1, f1) = self.single::<DISTAL>(sc, k, i, d, 0.0);
                let (t2, f2) = self.uniform::<DISTAL>(sc, k, i + 1, a);
                put(si, t1 + t2, f1 + f2);
                si += 1;
            }
            let (t1, f1) = self.single::<DISTAL>(sc, k, 0, a_base * mass[0], 0.0);
            let (t2, f2) = self.uniform::<DISTAL>(sc, k, 1, a_base);
            put(si, t1 + t2, f1 + f2);
            debug_assert_eq!(si + 1, ns);
            if let Some(t) = mt.as_deref_mut() {
                for (mi, m) in ch.muscles().iter().enumerate() {
                    t[jj * nm + mi] = if m.spans(k) { cross(sc.mf[mi].1 - sc.j[k], sc.mf[mi].0) } else { 0.0 };
                }
            }
        }
        // A sample with a non-finite input is NaN everywhere, structural zeros included.
        if !inp.sample_is_finite(ch, s) {
            for b in [tq, fc, mt].into_iter().flatten() {
                b.fill(f64::NAN);
            }
        }
        err
    }
}

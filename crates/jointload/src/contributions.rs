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
//! Every source other than a muscle is a set of loads on the bodies: a single-body load or a
//! uniform acceleration of the links distal to a point, each evaluated at a joint in O(1)
//! from per-sample suffix sums ([`crate::stages::sources`], where the formulas are written
//! out). Muscles act only through Eqs. (12) and (22): a muscle contributes its distal-end
//! force $\vec F$ to $\vec\Phi_{k-1,k}$ and $(P - J_k)\times\vec F$ to $\tau^M_k$ at the joints
//! it spans, and nothing to the required torque τ_k (Eqs. 23, 24 contain no muscle term).
//!
//! ## Structural zeros
//!
//! A source that cannot act on an output gets an exact `0.0` there, written as such rather
//! than computed: every muscle in `joint_torque`; a muscle at a joint it does not span (joint
//! force and muscle torque); in the distal form, the weights and contacts of the bodies
//! proximal to the joint (the base's weight everywhere); in the proximal form's joint force,
//! every source of the links distal to the joint (weights, contacts, θ̈, θ̇²).
//!
//! ## Evaluation
//!
//! Like inverse dynamics, the contributions run on the shared stages ([`crate::stages`]:
//! link directions, joint positions, centre-of-mass offsets) one block of
//! [`LANES`](crate::lanes::LANES) samples at a time, one SIMD lane per sample: the per-source
//! loads are computed once per block, then each selected joint's row of every source is
//! staged in lane vectors and written to the block's samples. Each entry costs a few vector
//! operations for four samples; for large batches the cost is that of writing the outputs.
//!
//! The contributions of a joint add up to its total to rounding (the order of the additions
//! differs from inverse dynamics'). A sample with a NaN or an infinity among its inputs has NaN in
//! every entry.

use crate::error::{Error, Result};
use crate::inputs::{Formulation, Inputs, Options};
use crate::kernel::{run_block, BlockKernel, LaneScratch};
use crate::lanes::{Isa, Lane, F, V};
use crate::model::Chain;
use crate::outputs::{Buffers, Dims, Output, CONTRIBUTIONS};
use crate::stages::kinematics::offsets;
use crate::stages::mass_matrix::suffix_masses;
use crate::stages::sources::{single, uniform, SourceLoads};
use crate::stages::{body_loads, Workspace};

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
    /// The ideal actuator torque at joint k (1-based), an input of the induced analysis.
    JointTorque(usize),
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
            Source::AngularAcceleration(0) | Source::AngularVelocity(0) | Source::JointTorque(0) => return None,
            Source::JointTorque(k) => format!("torque:{}", chain.body_name(k)?),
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

/// Samples per work item on several threads (a multiple of the SIMD block).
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
    let kernel = Kernel {
        chain,
        inputs: *inputs,
        formulation: options.formulation,
        joints: &joints,
        dims,
        mu: suffix_masses(chain),
    };
    let isa = Isa::detect();
    crate::par::run(
        big_n,
        CHUNK,
        options.parallelism,
        &dims,
        out,
        || Lanes::<F>::new(chain, dims.sources),
        |sc, a, b, o| run_block(&kernel, isa, sc, a, b, o),
    )
}

/// Per-worker scratch of a block of samples: the stages' workspace, the loads of every source,
/// and the staged rows of one joint.
struct Lanes<L> {
    ws: Workspace<L>,
    loads: SourceLoads<L>,
    /// One joint's row of every source, staged before it is written to the block's samples.
    tau: Vec<L>,
    phi: Vec<V<L>>,
}

impl<L: Lane> Lanes<L> {
    fn new(chain: &Chain, ns: usize) -> Self {
        Lanes {
            ws: Workspace::new(chain),
            loads: SourceLoads::new(chain),
            tau: vec![L::zero(); ns],
            phi: vec![V::zero(); ns],
        }
    }
}

impl<L: Lane> LaneScratch<L> for Lanes<L> {
    #[inline(always)]
    fn bad(&self) -> L {
        self.ws.bad
    }
}

struct Kernel<'a> {
    chain: &'a Chain,
    inputs: Inputs<'a>,
    formulation: Formulation,
    joints: &'a [usize],
    dims: Dims,
    /// Suffix masses μ_p = Σ_{j ≥ p} m_j (p = 1..=n+1 are used).
    mu: Vec<f64>,
}

impl BlockKernel for Kernel<'_> {
    type Scratch<L: Lane> = Lanes<L>;
    fn dims(&self) -> Dims {
        self.dims
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        sc: &mut Lanes<L>,
        s0: usize,
        valid: usize,
        o0: usize,
        out: &mut Buffers<'_>,
    ) -> Result<()> {
        match self.formulation {
            Formulation::Distal => self.rows::<L, true>(sc, s0, valid, o0, out),
            Formulation::Proximal => self.rows::<L, false>(sc, s0, valid, o0, out),
        }
    }
}

impl Kernel<'_> {
    /// A single-body load (D, M) on body b at joint k: (τ, Φ).
    #[inline(always)]
    fn single<L: Lane, const DISTAL: bool>(&self, j: &[V<L>], k: usize, b: usize, d: V<L>, m: L) -> (L, V<L>) {
        single::<L, DISTAL>(self.chain.n_links(), j, k, b, d, m)
    }

    /// A uniform acceleration A of bodies q..=n at joint k: (τ, Φ).
    #[inline(always)]
    fn uniform<L: Lane, const DISTAL: bool>(&self, j: &[V<L>], mc: &[V<L>], k: usize, q: usize, a: V<L>) -> (L, V<L>) {
        uniform::<L, DISTAL>(self.chain.n_links(), &self.mu, j, mc, k, q, a)
    }

    /// The loads of every source for the block, then each selected joint's row of every
    /// source, staged and written to the block's samples.
    // Loops over body numbers read like the paper's sums.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn rows<L: Lane, const DISTAL: bool>(
        &self,
        sc: &mut Lanes<L>,
        s0: usize,
        valid: usize,
        o0: usize,
        out: &mut Buffers<'_>,
    ) -> Result<()> {
        let ch = self.chain;
        let inp = &self.inputs;
        let n = ch.n_links();
        let (mass, com) = (ch.masses(), ch.coms());
        let g = V::<L>::splat(ch.gravity());
        let mut bad = L::zero();
        let err = {
            let Lanes { ws, loads, .. } = &mut *sc;
            bad += L::load_rows(&mut ws.th[..n], inp.theta, s0, valid, n, 0);
            bad += L::load_rows(&mut ws.thd[..n], inp.theta_dot, s0, valid, n, 0);
            bad += L::load_rows(&mut ws.thdd[..n], inp.theta_ddot.unwrap_or_default(), s0, valid, n, 0);
            body_loads::positions(ws, ch);
            offsets(&ws.u, com, &mut ws.r, n);
            loads.prepare(ws, ch, inp, true, s0, valid, &mut bad)
        };
        sc.ws.bad = bad;
        let nc = ch.n_contacts();
        let nm = ch.n_muscles();

        let ns = self.dims.sources;
        let (per_t, per_f, per_m) = (self.joints.len() * ns, 2 * self.joints.len() * ns, self.joints.len() * nm);
        let Lanes { ws, loads, tau, phi } = sc;
        let SourceLoads { mc, mf, cf, weight, acc, vel, a_base } = &*loads;
        let a_base = *a_base;
        let j = &ws.j;
        for (jj, &k) in self.joints.iter().enumerate() {
            let (tau, phi) = (&mut tau[..ns], &mut phi[..ns]);
            let mut si = 0;
            let mut put = |t: L, f: V<L>| {
                tau[si] = t;
                phi[si] = f;
                si += 1;
            };
            // gravity:<base>, gravity:<link i>
            let (t0, f0) = self.single::<L, DISTAL>(j, k, 0, g.neg().scale1(mass[0]), L::zero());
            put(t0, f0);
            for i in 1..=n {
                let (d, m) = weight[i];
                let (t, f) = self.single::<L, DISTAL>(j, k, i, d, m);
                put(t, f);
            }
            for c in 0..nc {
                let (d, m) = cf[c];
                let (t, f) = self.single::<L, DISTAL>(j, k, ch.contact_bodies()[c], d, m);
                put(t, f);
            }
            for (mi, m) in ch.muscles().iter().enumerate() {
                let f = if m.spans(k) { mf[mi].0 } else { V::zero() };
                put(L::zero(), f);
            }
            for i in 1..=n {
                let (d, m, a) = acc[i];
                let (t1, f1) = self.single::<L, DISTAL>(j, k, i, d, m);
                let (t2, f2) = self.uniform::<L, DISTAL>(j, mc, k, i + 1, a);
                put(t1 + t2, f1.add(f2));
            }
            for i in 1..=n {
                let (d, a) = vel[i];
                let (t1, f1) = self.single::<L, DISTAL>(j, k, i, d, L::zero());
                let (t2, f2) = self.uniform::<L, DISTAL>(j, mc, k, i + 1, a);
                put(t1 + t2, f1.add(f2));
            }
            let (t1, f1) = self.single::<L, DISTAL>(j, k, 0, a_base.scale1(mass[0]), L::zero());
            let (t2, f2) = self.uniform::<L, DISTAL>(j, mc, k, 1, a_base);
            put(t1 + t2, f1.add(f2));
            debug_assert_eq!(si, ns);
            if let Some(b) = out.get_mut(Output::JointTorqueContributions) {
                L::store_rows(b, o0, valid, per_t, jj * ns, ns, |s| tau[s]);
            }
            if let Some(b) = out.get_mut(Output::JointForceContributions) {
                L::store_part2(b, o0, valid, per_f, 2 * jj * ns, ns, |s| phi[s]);
            }
            if let Some(b) = out.get_mut(Output::MuscleTorqueContributions) {
                let row = |mi: usize| {
                    let m = &ch.muscles()[mi];
                    if m.spans(k) {
                        mf[mi].1.sub(j[k]).cross(mf[mi].0)
                    } else {
                        L::zero()
                    }
                };
                L::store_rows(b, o0, valid, per_m, jj * nm, nm, row);
            }
        }
        err
    }
}

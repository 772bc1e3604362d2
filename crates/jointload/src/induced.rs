//! Induced accelerations and induced joint loads: how every source loads every joint,
//! whether it spans it or not.
//!
//! The inverse-dynamics contributions ([`mod@crate::contributions`]) split the joint loads of a
//! *given* motion: the accelerations are data, and a muscle loads only the joints it spans
//! (its contribution elsewhere is an exact 0). In motion a muscle also loads the joints it does
//! not span: its torque accelerates the links, and their inertial forces travel along the
//! chain (the paper's Discussion gives the soleus and the knee in single-leg landing). The
//! induced analysis computes this. Each source s alone produces, through the mass matrix, the
//! accelerations
//!
//! $$\ddot\theta_s = M^{-1}\big(Q_s + G^{\mathsf T}\lambda_s\big),$$
//!
//! and the joint force it induces is its direct term in the paper's sums plus the inertial
//! terms of θ̈_s (and of the constraint forces λ_s it induces, below):
//!
//! $$\vec\Phi^{s}_{k-1,k} = \vec\Phi^{s,\text{direct}}_{k-1,k}
//!   - \sum_{i \ge k} m_i\\,\vec a_{C_i}(\ddot\theta_s)
//!   + \sum_{c:\\ k \le b_c}\vec\lambda_{s,c}.$$
//!
//! ## Sources
//!
//! In this order ([`sources`], [`source_labels`]): `gravity:<link>` (one per link; the base's
//! weight loads no joint when the base's motion is prescribed), `contact:<contact>` (the
//! contacts with prescribed loads: force and free moment together), `muscle:<muscle>`,
//! `torque:<link>` (the ideal actuator torque at the joint proximal to that link; the same
//! names `joints=` takes), `angular_velocity:<link>` (the θ̇_i² terms), `base_acceleration`:
//! S = 3n + C' + M + 1 sources, C' the contacts that are not constrained. Each generalised
//! force $Q_s$ is $Q_k = x_k - x_{k+1}$ ($x_{n+1} = 0$) of the joint torque $x$ the source
//! exerts at θ̈ = 0: minus its inverse-dynamics contribution to the required torque for the
//! loads ([`crate::stages::sources`]), the muscle torque of Eq. (22) for a muscle, the applied
//! torque itself for a `torque:` source.
//!
//! ## Constraints
//!
//! A constraint holds the point of a contact fixed in the inertial frame during the samples
//! (a foot flat on the floor, a hand on a handle). With the point $P_c$ on body $b_c$, its
//! acceleration relative to $J_1$ is $G_c\ddot\theta + \vec\beta_c$, with the columns of $G_c$
//! $l_j\hat w_j$ ($j < b_c$), $\hat k\times\vec{J_{b_c}P_c}$ ($j = b_c$), 0 beyond, and the
//! velocity terms $\vec\beta_c = -\sum_{j<b_c}\dot\theta_j^2 l_j\hat u_j - \dot\theta_{b_c}^2\vec{J_{b_c}P_c}$;
//! held fixed, it equals minus the base acceleration. The reaction $\vec\lambda_c$ (the force
//! of the world on body $b_c$ at $P_c$, world frame) is unknown, and solved with the
//! accelerations:
//!
//! $$M\ddot\theta = Q + G^{\mathsf T}\lambda,\qquad G\ddot\theta = \gamma,\qquad
//! \lambda = (G M^{-1} G^{\mathsf T})^{-1}\big(\gamma - G M^{-1}Q\big).$$
//!
//! Everything is linear in the sources, so each source has its own $\gamma_s$ (the
//! `angular_velocity:` terms of $-\vec\beta$, and $-\vec a_{J_1}$ for `base_acceleration`; 0 for
//! the others) and its own share $\lambda_s$ of each reaction (`constraint_force_contributions`),
//! as OpenSim's induced-acceleration analysis splits the ground reaction.
//!
//! What a constraint assumes: the point does not move — no slip and no lift-off — and it
//! transmits any force (no friction cone, no unilateral check: a reaction that pulls the foot
//! down is reported as it is). It cannot represent a foot rolling over its heel or toes, or a
//! centre of pressure that travels within one sample's analysis: a point given per sample
//! (`contact_points`) is held fixed at where it is in that sample. A constraint set must leave
//! the chain some freedom (each point fixes two coordinates: 2K < n) and be independent: a
//! contact on the base or on link 1 (whose point can only move on a circle about the fixed
//! J_1), two on one body, an i-th constrained body (from the base) proximal to link 2i (links
//! 1..=b have b coordinates), or a posture in which the joints and the points are aligned are
//! [`Error::InvalidConstraints`] (a model error). A load given for a constrained contact
//! is an [`Error::ConstrainedContactLoad`].
//!
//! ## Sums
//!
//! The totals (`theta_ddot`, `induced_joint_force`, `constraint_force`) are computed from
//! the summed loads (one forward-dynamics solve and one inverse-dynamics pass, distal form),
//! not as the sum of the parts; over the sources the parts add up to them to rounding, and the
//! totals equal [`crate::dynamics::forward_dynamics`] and then inverse dynamics at those
//! accelerations, with the constraint forces as the constrained contacts' forces.
//!
//! ## Cost
//!
//! Per sample: the O(n) factorisation of M ([`crate::stages::mass_matrix::factor_chain`]),
//! 2K solves for $M^{-1}G^{\mathsf T}$ and a 2K × 2K factorisation, then per source one O(n)
//! solve, an O(K n) constraint correction and an O(n) pass for the inertial joint forces:
//! O(S (n + K n)) in all, on four samples at once (one SIMD lane each).

use crate::contributions::{select_joints, Source};
use crate::error::{earliest, Error, Result};
use crate::frames::Side;
use crate::inputs::{Inputs, Parallelism, Uses};
use crate::kernel::{run_block, BlockKernel, LaneScratch};
use crate::lanes::{Isa, Lane, F, V};
use crate::model::Chain;
use crate::outputs::{Buffers, Dims, Output, INDUCED};
use crate::stages::joint_loads::inertial_joint_forces;
use crate::stages::kinematics::joint_positions;
use crate::stages::mass_matrix::{self as mm, cholesky, cholesky_solve, factor_chain, solve_factored};
use crate::stages::sources::{single, uniform, SourceLoads};
use crate::stages::{body_loads, forward, Workspace};
use crate::table::{Arrays, Component, Table, Totals};

/// Samples per work item on several threads (a multiple of the SIMD block).
const CHUNK: usize = 256;

/// The sources of an induced analysis of `chain` with the contacts `constraints` held fixed,
/// in output order.
pub fn sources(chain: &Chain, constraints: &[usize]) -> Vec<Source> {
    let n = chain.n_links();
    let mut s = Vec::with_capacity(3 * n + chain.n_contacts() + chain.n_muscles() + 1);
    s.extend((1..=n).map(Source::Gravity));
    s.extend((0..chain.n_contacts()).filter(|c| !constraints.contains(c)).map(Source::Contact));
    s.extend((0..chain.n_muscles()).map(Source::Muscle));
    s.extend((1..=n).map(Source::JointTorque));
    s.extend((1..=n).map(Source::AngularVelocity));
    s.push(Source::BaseAcceleration);
    s
}

/// The labels of [`sources`].
pub fn source_labels(chain: &Chain, constraints: &[usize]) -> Vec<String> {
    sources(chain, constraints).iter().filter_map(|s| s.label(chain)).collect()
}

/// The contacts named `names`, as contact indices, in the order given; an
/// [`Error::InvalidOption`] about `constraints` for a name the chain has no contact of.
pub fn constraints_by_name(chain: &Chain, names: &[&str]) -> Result<Vec<usize>> {
    let known = chain.contact_names();
    names
        .iter()
        .map(|name| {
            known.iter().position(|k| k == name).ok_or_else(|| Error::InvalidOption {
                argument: "constraints".into(),
                expected: if known.is_empty() {
                    "no constraints: the chain has no contacts".into()
                } else {
                    format!("names of the chain's contacts ({})", quoted(&known))
                },
                found: format!("{name:?}"),
            })
        })
        .collect()
}

fn quoted(names: &[&str]) -> String {
    names.iter().map(|n| format!("{n:?}")).collect::<Vec<_>>().join(", ")
}

/// Check a constraint set (contact indices): each a contact of the chain, at most one per
/// body, the i-th constrained body from the base link 2i or beyond (so that each point can be
/// held with the coordinates the others leave), and at most (n − 1) / 2 of them.
pub fn check_constraints(chain: &Chain, constraints: &[usize]) -> Result<()> {
    let names = chain.contact_names();
    let nc = names.len();
    if let Some(&c) = constraints.iter().find(|&&c| c >= nc) {
        return Err(Error::InvalidOption {
            argument: "constraints".into(),
            expected: format!("contact indices in 0..{nc}"),
            found: c.to_string(),
        });
    }
    let label = |c: usize| format!("contact {:?}", names[c]);
    let body = |c: usize| chain.contact_bodies()[c];
    let independent = "constrained contacts that each fix two independent coordinates";
    for (i, &c) in constraints.iter().enumerate() {
        if let Some(&d) = constraints[..i].iter().find(|&&d| body(d) == body(c)) {
            let found = if d == c {
                format!("{} twice", label(c))
            } else {
                format!(
                    "{} and {} on the same body {:?}, which has only three degrees of freedom",
                    label(d),
                    label(c),
                    chain.body_name(body(c)).unwrap_or_default()
                )
            };
            return Err(Error::InvalidConstraints { expected: independent.into(), found, sample: None });
        }
        let found = match body(c) {
            0 => format!("{} on the base, which does not move", label(c)),
            1 => format!(
                "{} on link 1 ({:?}), whose points move only on circles about the fixed joint 1 (one coordinate); \
                 constrain a contact on link 2 or beyond",
                label(c),
                chain.body_name(1).unwrap_or_default()
            ),
            _ => continue,
        };
        return Err(Error::InvalidConstraints { expected: independent.into(), found, sample: None });
    }
    let n = chain.n_links();
    let k = constraints.len();
    if 2 * k >= n {
        return Err(Error::InvalidConstraints {
            expected: format!(
                "at most {} constrained contacts for {n} links (each fixes two coordinates, and some freedom must remain)",
                (n - 1) / 2
            ),
            found: format!("{k} ({})", quoted(&constraints.iter().map(|&c| names[c]).collect::<Vec<_>>())),
            sample: None,
        });
    }
    // The count of a body-and-pin framework, over each run of links (the sufficient
    // condition for chains in general position): links 1..=b_j turn about J_1 with b_j
    // coordinates for the j points on them (b_j ≥ 2j), and links b_i..=b_j (3 coordinates
    // each, the joints between them taking 2) hold j − i + 1 points only if
    // b_j − b_i ≥ 2(j − i) − 1.
    let mut by_body: Vec<usize> = constraints.to_vec();
    by_body.sort_by_key(|&c| body(c));
    let rule = "the j-th constrained body from the base is link 2j or beyond, and the i-th and j-th are at least \
                2(j - i) - 1 links apart";
    for (j, &cj) in by_body.iter().enumerate() {
        if body(cj) < 2 * (j + 1) {
            let found = format!(
                "{} on link {} ({:?}) with {} constrained contact(s) proximal to it: links 1..={} have only {} coordinates for {} points",
                label(cj),
                body(cj),
                chain.body_name(body(cj)).unwrap_or_default(),
                j,
                body(cj),
                body(cj),
                j + 1
            );
            return Err(Error::InvalidConstraints { expected: format!("{independent} ({rule})"), found, sample: None });
        }
        for (i, &ci) in by_body[..j].iter().enumerate() {
            if body(cj) - body(ci) + 1 < 2 * (j - i) {
                let found = format!(
                    "{} on link {} and {} on link {}: links {}..={} cannot hold {} points independently",
                    label(ci),
                    body(ci),
                    label(cj),
                    body(cj),
                    body(ci),
                    body(cj),
                    j - i + 1
                );
                return Err(Error::InvalidConstraints {
                    expected: format!("{independent} ({rule})"),
                    found,
                    sample: None,
                });
            }
        }
    }
    Ok(())
}

/// A constrained contact takes no load: its force and free moment must be 0 in every sample
/// (a non-finite value makes its sample NaN, as any non-finite input does).
fn check_constrained_loads(chain: &Chain, inputs: &Inputs<'_>, constraints: &[usize]) -> Result<()> {
    let nc = chain.n_contacts();
    let mut first: Result<()> = Ok(());
    for (argument, values, per) in
        [("contact_forces", inputs.contact_forces, 2), ("contact_moments", inputs.contact_moments, 1)]
    {
        let Some(v) = values else { continue };
        for &c in constraints {
            let hit = v.chunks_exact(nc * per).enumerate().find_map(|(s, row)| {
                row[c * per..(c + 1) * per].iter().find(|x| **x != 0.0 && x.is_finite()).map(|&x| (s, x))
            });
            if let Some((sample, found)) = hit {
                let e = Error::ConstrainedContactLoad {
                    argument,
                    contact: c,
                    name: chain.contact_names()[c].to_owned(),
                    sample,
                    found,
                };
                first = earliest(first, Err(e));
            }
        }
    }
    first
}

/// The dimensions of the induced outputs for `joints` selected joints and `constraints`
/// constrained contacts.
pub fn dims(chain: &Chain, joints: usize, constraints: &[usize]) -> Dims {
    Dims {
        selected_joints: joints,
        sources: sources(chain, constraints).len(),
        constraints: constraints.len(),
        ..Dims::of(chain)
    }
}

/// An induced analysis of a batch, row-major over samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Induced {
    /// Number of samples N.
    pub n_samples: usize,
    /// The selected joints (1-based), in output order; J of them.
    pub joints: Vec<usize>,
    /// The constrained contacts (contact indices), in output order; K of them.
    pub constraints: Vec<usize>,
    /// The sources, S of them.
    pub sources: Vec<Source>,
    /// `N × n`: θ̈.
    pub theta_ddot: Vec<f64>,
    /// `N × J × 2`: Φ_{k−1,k} at the selected joints (world frame).
    pub joint_force: Vec<f64>,
    /// `N × K × 2`: the constraint forces (world frame).
    pub constraint_force: Vec<f64>,
    /// `N × n × S`: each source's part of θ̈.
    pub theta_ddot_contributions: Vec<f64>,
    /// `N × J × S × 2`: each source's part of `joint_force`.
    pub joint_force_contributions: Vec<f64>,
    /// `N × K × S × 2`: each source's part of `constraint_force`.
    pub constraint_force_contributions: Vec<f64>,
}

/// The induced analysis of every sample: each source's accelerations, joint forces at the
/// selected joints (all by default) and share of each constraint force, and their totals.
///
/// `inputs` is built with [`Inputs::state`] (positions, velocities, loads, optional ideal joint
/// torques; no θ̈). `constraints` are contact indices ([`constraints_by_name`]) whose points
/// are held fixed.
///
/// # Example
///
/// ```
/// use jointload::induced::induced;
/// use jointload::{Chain, ChainSpec, Inputs, Link, Parallelism};
/// // A two-link pendulum at rest, without gravity, driven by a shoulder torque of 1 N·m.
/// let chain = Chain::new(ChainSpec {
///     links: vec![Link::new("a", 0.5, 2.0, [0.25, 0.0], 0.05), Link::new("b", 0.4, 1.0, [0.2, 0.0], 0.02)],
///     gravity: [0.0, 0.0],
///     ..Default::default()
/// })
/// .unwrap();
/// let (th, thd, tau) = ([0.3, 0.8], [0.0, 0.0], [1.0, 0.0]);
/// let res = induced(&chain, &Inputs::state(&th, &thd).joint_torque(&tau), &[], None, Parallelism::Sequential).unwrap();
/// // The torque source `torque:a` is the only one that acts.
/// let s = res.sources.len();
/// let a = res.sources.iter().position(|x| x.label(&chain).as_deref() == Some("torque:a")).unwrap();
/// for i in 0..2 {
///     assert!((res.theta_ddot_contributions[i * s + a] - res.theta_ddot[i]).abs() < 1e-12);
/// }
/// ```
pub fn induced(
    chain: &Chain,
    inputs: &Inputs<'_>,
    constraints: &[usize],
    joints: Option<&[usize]>,
    parallelism: Parallelism,
) -> Result<Induced> {
    let big_n = inputs.validate_for(chain, &Uses::INDUCED)?;
    let joints = select_joints(chain, joints)?;
    check_constraints(chain, constraints)?;
    let d = dims(chain, joints.len(), constraints);
    let z = |o: Output| vec![0.0; big_n * o.per_sample(&d)];
    let mut r = Induced {
        n_samples: big_n,
        joints,
        constraints: constraints.to_vec(),
        sources: sources(chain, constraints),
        theta_ddot: z(Output::ThetaDdot),
        joint_force: z(Output::InducedJointForce),
        constraint_force: z(Output::ConstraintForce),
        theta_ddot_contributions: z(Output::ThetaDdotContributions),
        joint_force_contributions: z(Output::JointForceContributions),
        constraint_force_contributions: z(Output::ConstraintForceContributions),
    };
    let out = Buffers::new()
        .with(Output::ThetaDdot, &mut r.theta_ddot)
        .with(Output::InducedJointForce, &mut r.joint_force)
        .with(Output::ConstraintForce, &mut r.constraint_force)
        .with(Output::ThetaDdotContributions, &mut r.theta_ddot_contributions)
        .with(Output::JointForceContributions, &mut r.joint_force_contributions)
        .with(Output::ConstraintForceContributions, &mut r.constraint_force_contributions);
    induced_into(chain, inputs, constraints, Some(&r.joints), parallelism, out)?;
    Ok(r)
}

/// [`induced`] into caller-provided buffers (any of the [`INDUCED`] outputs; those not given
/// are not written).
pub fn induced_into(
    chain: &Chain,
    inputs: &Inputs<'_>,
    constraints: &[usize],
    joints: Option<&[usize]>,
    parallelism: Parallelism,
    out: Buffers<'_>,
) -> Result<()> {
    let big_n = inputs.validate_for(chain, &Uses::INDUCED)?;
    let joints = select_joints(chain, joints)?;
    check_constraints(chain, constraints)?;
    mm::check_model(chain)?;
    check_constrained_loads(chain, inputs, constraints)?;
    let dims = dims(chain, joints.len(), constraints);
    out.check(big_n, &dims, &INDUCED, "the induced analysis")?;
    let kernel = Kernel {
        chain,
        inputs: *inputs,
        constraints,
        joints: &joints,
        sources: sources(chain, constraints),
        dims,
        mu: mm::suffix_masses(chain),
    };
    let isa = Isa::detect();
    crate::par::run(
        big_n,
        CHUNK,
        parallelism,
        &dims,
        out,
        || Scratch::<F>::new(chain, &dims),
        |sc, a, b, o| run_block(&kernel, isa, sc, a, b, o),
    )
}

/// The table of `component` at the joint of contribution row `row` of an induced analysis
/// ([`crate::table::contributions_table`] over its sources, totals over the selected
/// joints): only the joint-force components, "force_x", "force_y", "compression" and
/// "shear" (the induced analysis splits joint forces, not torques).
pub fn contributions_table(
    chain: &Chain,
    component: Component,
    arrays: &Arrays<'_>,
    row: usize,
    side: Side,
    frame_angle: Option<f64>,
) -> Result<Table> {
    if matches!(component, Component::Torque | Component::MuscleTorque) {
        return Err(Error::InvalidOption {
            argument: "component".into(),
            expected:
                "\"force_x\", \"force_y\", \"compression\" or \"shear\" (an induced analysis splits the joint forces)"
                    .into(),
            found: format!("{:?}", component.name()),
        });
    }
    let arrays = Arrays { totals: Totals::SelectedJoints, ..*arrays };
    crate::table::contributions_table(chain, component, &arrays, row, side, frame_angle)
}

/// Per-worker scratch of a block of samples.
struct Scratch<L> {
    ws: Workspace<L>,
    loads: SourceLoads<L>,
    /// Per constraint: its body b and its point relative to J_b (world).
    at: Vec<(usize, V<L>)>,
    /// G: 2K rows of n (row 2c: the x components of constraint c's columns, 2c + 1: y).
    g: Vec<L>,
    /// M⁻¹ Gᵀ, as 2K rows of n.
    y: Vec<L>,
    /// G M⁻¹ Gᵀ (2K × 2K), factored.
    a: Vec<L>,
    /// One source's joint torque x_k (k = 1..=n, x_{n+1} = 0).
    x: Vec<L>,
    /// One source's γ, then its λ (2K).
    lam: Vec<L>,
    /// One source's inertial joint forces (k = 1..=n), then its joint forces at the selected
    /// joints.
    inertial: Vec<V<L>>,
    direct: Vec<V<L>>,
    /// Staged outputs: the totals, then the parts (`n × S`, `J × S`, `K × S`).
    thdd_total: Vec<L>,
    phi_total: Vec<V<L>>,
    lam_total: Vec<V<L>>,
    thdd_parts: Vec<L>,
    phi_parts: Vec<V<L>>,
    lam_parts: Vec<V<L>>,
}

impl<L: Lane> Scratch<L> {
    fn new(chain: &Chain, d: &Dims) -> Self {
        let (n, nj, ns, k) = (d.links, d.selected_joints, d.sources, d.constraints);
        Scratch {
            ws: Workspace::new(chain),
            loads: SourceLoads::new(chain),
            at: vec![(0, V::zero()); k],
            g: vec![L::zero(); 2 * k * n],
            y: vec![L::zero(); 2 * k * n],
            a: vec![L::zero(); 4 * k * k],
            x: vec![L::zero(); n + 2],
            lam: vec![L::zero(); 2 * k],
            inertial: vec![V::zero(); n + 2],
            direct: vec![V::zero(); nj],
            thdd_total: vec![L::zero(); n],
            phi_total: vec![V::zero(); nj],
            lam_total: vec![V::zero(); k],
            thdd_parts: vec![L::zero(); n * ns],
            phi_parts: vec![V::zero(); nj * ns],
            lam_parts: vec![V::zero(); k * ns],
        }
    }
}

impl<L: Lane> LaneScratch<L> for Scratch<L> {
    #[inline(always)]
    fn bad(&self) -> L {
        self.ws.bad
    }
}

struct Kernel<'a> {
    chain: &'a Chain,
    inputs: Inputs<'a>,
    constraints: &'a [usize],
    joints: &'a [usize],
    sources: Vec<Source>,
    dims: Dims,
    /// Suffix masses μ_p = Σ_{j ≥ p} m_j.
    mu: Vec<f64>,
}

impl BlockKernel for Kernel<'_> {
    type Scratch<L: Lane> = Scratch<L>;
    fn dims(&self) -> Dims {
        self.dims
    }
    // Loops over body numbers read like the paper's sums.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        sc: &mut Scratch<L>,
        s0: usize,
        valid: usize,
        o0: usize,
        out: &mut Buffers<'_>,
    ) -> Result<()> {
        let (ch, inp) = (self.chain, &self.inputs);
        let n = ch.n_links();
        let l = ch.lengths();
        let kc = self.constraints.len();

        // The summed loads at θ̈ = 0, as forward dynamics: τ⁰, Φ⁰ − F^M, F^M and τ^M.
        let mut err = forward::loads_at_rest(&mut sc.ws, ch, inp, s0, valid);
        if !body_loads::needs_positions(inp) {
            joint_positions(&sc.ws.u, l, &mut sc.ws.j, n);
        }
        let mut bad = sc.ws.bad;
        // Every source's load.
        err = earliest(err, sc.loads.prepare(&sc.ws, ch, inp, false, s0, valid, &mut bad));
        // Each constrained point: its body, its offset from J_b, and its columns of G.
        for (ci, &c) in self.constraints.iter().enumerate() {
            let ws = &sc.ws;
            let b = ch.contact_bodies()[c];
            let p = body_loads::contact_point(&ws.u, &ws.j, ch, inp, c, s0, valid, &mut bad);
            let rel = p.sub(ws.j[b]);
            sc.at[ci] = (b, rel);
            for jl in 1..=n {
                let col = if jl < b {
                    ws.u[jl].perp().scale1(l[jl])
                } else if jl == b {
                    rel.perp()
                } else {
                    V::zero()
                };
                sc.g[2 * ci * n + jl - 1] = col.x;
                sc.g[(2 * ci + 1) * n + jl - 1] = col.y;
            }
        }
        sc.ws.bad = bad;
        err = earliest(err, factor_chain(&mut sc.ws, ch, &self.mu, s0, valid));
        if kc > 0 {
            let k2 = 2 * kc;
            // Y = M⁻¹ Gᵀ, A = G Y.
            for row in 0..k2 {
                let rhs = &mut sc.ws.rhs[..n];
                rhs.copy_from_slice(&sc.g[row * n..(row + 1) * n]);
                solve_factored(&sc.ws.chol[..=n], rhs);
                sc.y[row * n..(row + 1) * n].copy_from_slice(rhs);
            }
            for r1 in 0..k2 {
                for r2 in 0..k2 {
                    let mut v = L::zero();
                    for jl in 0..n {
                        v += sc.g[r1 * n + jl] * sc.y[r2 * n + jl];
                    }
                    sc.a[r1 * k2 + r2] = v;
                }
            }
            let mut cerr = Ok(());
            cholesky(&mut sc.a, k2, |_, lane| {
                if lane < valid && !bad.get(lane).is_nan() {
                    let e = self.redundant(s0 + lane);
                    cerr = earliest(std::mem::replace(&mut cerr, Ok(())), Err(e));
                }
            });
            err = earliest(err, cerr);
        }

        // The totals, from the summed loads: x = τ^a + τ^M − τ⁰, γ = −β − a_{J_1}.
        {
            forward::unbalanced_torques(&mut sc.ws, n);
            let ws = &sc.ws;
            sc.x[1..=n + 1].copy_from_slice(&ws.tau[1..=n + 1]);
            let a_base = sc.loads.a_base;
            for ci in 0..kc {
                let (b, rel) = sc.at[ci];
                let mut gam = a_base.neg();
                for i in 1..b {
                    gam = gam.add(ws.u[i].scale(ws.thd[i - 1] * ws.thd[i - 1] * L::splat(l[i])));
                }
                gam = gam.add(rel.scale(ws.thd[b - 1] * ws.thd[b - 1]));
                sc.lam[2 * ci] = gam.x;
                sc.lam[2 * ci + 1] = gam.y;
            }
        }
        self.respond(sc);
        {
            let Scratch { ws, thdd_total, phi_total, lam_total, inertial, lam, at, .. } = &mut *sc;
            thdd_total.copy_from_slice(&ws.rhs[..n]);
            for ci in 0..kc {
                lam_total[ci] = V { x: lam[2 * ci], y: lam[2 * ci + 1] };
            }
            for (jj, &k) in self.joints.iter().enumerate() {
                let mut f = ws.phi[k].add(ws.fm[k]).add(inertial[k]);
                for ci in 0..kc {
                    if k <= at[ci].0 {
                        f = f.add(lam_total[ci]);
                    }
                }
                phi_total[jj] = f;
            }
        }

        // Each source alone.
        let (mu, joints) = (&self.mu, self.joints);
        for (si, &source) in self.sources.iter().enumerate() {
            {
                let Scratch { ws, loads, x, lam, direct, at, .. } = &mut *sc;
                let j = &ws.j;
                lam.fill(L::zero());
                // x_k and the direct joint force at the selected joints ([`load_source`]).
                match source {
                    Source::Gravity(i) => {
                        let (d, m) = loads.weight[i];
                        load_source(|k| single::<L, true>(n, j, k, i, d, m), x, direct, joints, n);
                    }
                    Source::Contact(c) => {
                        let (d, m) = loads.cf[c];
                        let b = ch.contact_bodies()[c];
                        load_source(|k| single::<L, true>(n, j, k, b, d, m), x, direct, joints, n);
                    }
                    Source::Muscle(mi) => {
                        let (f, pd) = loads.mf[mi];
                        let muscle = &ch.muscles()[mi];
                        for k in 1..=n {
                            x[k] = if muscle.spans(k) { pd.sub(j[k]).cross(f) } else { L::zero() };
                        }
                        for (jj, &k) in joints.iter().enumerate() {
                            direct[jj] = if muscle.spans(k) { f } else { V::zero() };
                        }
                    }
                    Source::JointTorque(k0) => {
                        for k in 1..=n {
                            x[k] = if k == k0 { ws.tau_in[k0 - 1] } else { L::zero() };
                        }
                        direct.fill(V::zero());
                    }
                    Source::AngularVelocity(i) => {
                        let (d, a) = loads.vel[i];
                        let mc = &loads.mc;
                        let both = |k| {
                            let (t1, f1) = single::<L, true>(n, j, k, i, d, L::zero());
                            let (t2, f2) = uniform::<L, true>(n, mu, j, mc, k, i + 1, a);
                            (t1 + t2, f1.add(f2))
                        };
                        load_source(both, x, direct, joints, n);
                        // −β's θ̇_i² terms: the point's centripetal acceleration, reversed.
                        let w2 = ws.thd[i - 1] * ws.thd[i - 1];
                        for ci in 0..kc {
                            let (b, rel) = at[ci];
                            let gam = if i < b {
                                a.neg()
                            } else if i == b {
                                rel.scale(w2)
                            } else {
                                V::zero()
                            };
                            lam[2 * ci] = gam.x;
                            lam[2 * ci + 1] = gam.y;
                        }
                    }
                    Source::BaseAcceleration => {
                        let a = loads.a_base;
                        let mc = &loads.mc;
                        load_source(|k| uniform::<L, true>(n, mu, j, mc, k, 1, a), x, direct, joints, n);
                        for ci in 0..kc {
                            lam[2 * ci] = -a.x;
                            lam[2 * ci + 1] = -a.y;
                        }
                    }
                    Source::AngularAcceleration(_) => unreachable!("not a source of the induced analysis"),
                }
                x[n + 1] = L::zero();
            }
            self.respond(sc);
            let ns = self.sources.len();
            let Scratch { ws, thdd_parts, phi_parts, lam_parts, inertial, direct, lam, at, .. } = &mut *sc;
            for i in 0..n {
                thdd_parts[i * ns + si] = ws.rhs[i];
            }
            for ci in 0..kc {
                lam_parts[ci * ns + si] = V { x: lam[2 * ci], y: lam[2 * ci + 1] };
            }
            for (jj, &k) in joints.iter().enumerate() {
                let mut f = direct[jj].add(inertial[k]);
                for ci in 0..kc {
                    if k <= at[ci].0 {
                        f = f.add(V { x: lam[2 * ci], y: lam[2 * ci + 1] });
                    }
                }
                phi_parts[jj * ns + si] = f;
            }
        }

        let (nj, ns) = (joints.len(), self.sources.len());
        if let Some(b) = out.get_mut(Output::ThetaDdot) {
            L::store_rows(b, o0, valid, n, 0, n, |i| sc.thdd_total[i]);
        }
        if let Some(b) = out.get_mut(Output::InducedJointForce) {
            L::store_rows2(b, o0, valid, nj, |jj| sc.phi_total[jj]);
        }
        if let Some(b) = out.get_mut(Output::ConstraintForce) {
            L::store_rows2(b, o0, valid, kc, |ci| sc.lam_total[ci]);
        }
        if let Some(b) = out.get_mut(Output::ThetaDdotContributions) {
            L::store_rows(b, o0, valid, n * ns, 0, n * ns, |x| sc.thdd_parts[x]);
        }
        if let Some(b) = out.get_mut(Output::JointForceContributions) {
            L::store_rows2(b, o0, valid, nj * ns, |x| sc.phi_parts[x]);
        }
        if let Some(b) = out.get_mut(Output::ConstraintForceContributions) {
            L::store_rows2(b, o0, valid, kc * ns, |x| sc.lam_parts[x]);
        }
        err
    }
}

/// A load-type source's joint torque x_k = −τ_k (minus its required torque at θ̈ = 0, k =
/// 1..=n) and its direct joint force at the selected joints, from `f(k)` = (τ_k, Φ_{k−1,k}).
#[inline(always)]
fn load_source<L: Lane>(f: impl Fn(usize) -> (L, V<L>), x: &mut [L], direct: &mut [V<L>], joints: &[usize], n: usize) {
    for (k, x) in x[1..=n].iter_mut().enumerate() {
        *x = -f(k + 1).0;
    }
    for (d, &k) in direct.iter_mut().zip(joints) {
        *d = f(k).1;
    }
}

impl Kernel<'_> {
    /// The accelerations and constraint forces of one set of loads: from its joint torque x
    /// (`sc.x`) and constraint right-hand side γ (`sc.lam`), θ̈ into `sc.ws.rhs`, λ into
    /// `sc.lam` and the inertial joint forces of θ̈ into `sc.inertial`.
    #[inline(always)]
    fn respond<L: Lane>(&self, sc: &mut Scratch<L>) {
        let ch = self.chain;
        let n = ch.n_links();
        let k2 = 2 * self.constraints.len();
        let Scratch { ws, x, lam, g, y, a, inertial, .. } = sc;
        let z = &mut ws.rhs[..n];
        forward::generalised_forces(&x[..n + 2], z);
        solve_factored(&ws.chol[..=n], z);
        if k2 > 0 {
            // λ = A⁻¹ (γ − G z), θ̈ = z + Y λ.
            for r in 0..k2 {
                let mut v = lam[r];
                for jl in 0..n {
                    v -= g[r * n + jl] * z[jl];
                }
                lam[r] = v;
            }
            cholesky_solve(a, k2, lam);
            for jl in 0..n {
                let mut v = z[jl];
                for r in 0..k2 {
                    v += y[r * n + jl] * lam[r];
                }
                z[jl] = v;
            }
        }
        inertial_joint_forces(&ws.u, &ws.r, ch.lengths(), ch.masses(), z, inertial);
    }

    /// The error of a sample whose constraints are redundant in its posture.
    fn redundant(&self, sample: usize) -> Error {
        let names = self.chain.contact_names();
        let named: Vec<&str> = self.constraints.iter().map(|&c| names[c]).collect();
        Error::InvalidConstraints {
            expected: "constraints that are independent in every sample".into(),
            found: format!(
                "contacts {} whose points cannot move in two independent directions each in this posture \
                 (e.g. the joints and the point aligned)",
                quoted(&named)
            ),
            sample: Some(sample),
        }
    }
}

//! The steps of the paper, each written once, generic over the [`Lane`] number type.
//!
//! | stage | what it computes | paper |
//! |---|---|---|
//! | [`kinematics`] | link directions û_i, joint positions J_i, centre-of-mass offsets and accelerations, split into their θ̈ and θ̇² parts | Eq. (5) |
//! | [`body_loads`] | each body's load D_i and its own moment M_i about J_i: inertia, weight, contacts (force, point, free moment), base acceleration | Eqs. (2)–(4), (14)–(16) |
//! | [`muscles`] | lines of action, the spanning forces and their moments, moment arms | Eqs. (12), (22) |
//! | [`joint_loads`] | joint forces and joint torques: suffix sums (distal) or prefix sums (proximal) of the body loads | Eqs. (9), (10), (13), (23), (24) |
//! | [`forward`] | the right-hand side of the equations of motion from inverse dynamics at θ̈ = 0 | Eqs. (20), (23) |
//! | [`mass_matrix`] | the θ̈ coefficients of the joint-torque differences: the mass matrix, its Cholesky factor and solve | Eqs. (17)–(21) |
//!
//! Every stage reads and writes one [`Workspace`], the per-worker scratch of a block of
//! `L::WIDTH` samples: O(n + M) lane vectors (O(n²) for the mass matrix), allocated once per
//! worker and reused for every block, small enough to stay in L1 cache. The algorithms
//! (inverse dynamics, contributions, the mass matrix, moment arms, forward dynamics) are
//! compositions of these stages; [`crate::kernel`] runs a block kernel over a range of
//! samples and [`crate::par`] cuts a batch into such ranges over threads.

use crate::lanes::{Lane, V};
use crate::model::Chain;

pub mod body_loads;
pub mod forward;
pub mod joint_loads;
pub mod kinematics;
pub mod mass_matrix;
pub mod muscles;
pub mod sources;

/// Per-worker scratch of a block of samples: lane vectors per body, per joint and per muscle.
/// Per-body vectors are indexed by body (0 is the base, `1..=n` the links) with one spare
/// entry (`n + 1`, e.g. `J_{n+1}`).
pub struct Workspace<L> {
    /// The block's θ, θ̇ and θ̈ per link (index `i − 1`), transposed from the row-major
    /// inputs; `tau_in` the applied joint torques.
    pub th: Vec<L>,
    /// θ̇.
    pub thd: Vec<L>,
    /// θ̈.
    pub thdd: Vec<L>,
    /// Applied (ideal actuator) joint torques, when an algorithm reads them.
    pub tau_in: Vec<L>,
    /// û_i.
    pub u: Vec<V<L>>,
    /// J_i (world frame, origin J_1), filled only when an algorithm needs positions.
    pub j: Vec<V<L>>,
    /// r_i = J_iC_i, world frame.
    pub r: Vec<V<L>>,
    /// a_{C_i}.
    pub ac: Vec<V<L>>,
    /// D_i = m_i a_{C_i} − m_i g − Σ R_c.
    pub d: Vec<V<L>>,
    /// M_i: the moment of body i's own loads about J_i.
    pub m_own: Vec<L>,
    /// P_k = Σ_{i ≤ k} D_i (proximal form).
    pub prefix: Vec<V<L>>,
    /// F^M_{k−1,k} per joint (Eq. 12).
    pub fm: Vec<V<L>>,
    /// τ^M_k per joint (Eq. 22).
    pub tm: Vec<L>,
    /// τ_k per joint, staged for the outputs.
    pub tau: Vec<L>,
    /// Φ_{k−1,k} without the spanning muscles, per joint, staged for the outputs.
    pub phi: Vec<V<L>>,
    /// Whether `fm` and `tm` may hold a previous block's muscle loads.
    pub muscles_dirty: bool,
    /// Per muscle: the unit vector of its line of action at its distal end and that end's
    /// world position (moment arms).
    pub line: Vec<(V<L>, V<L>)>,
    /// The mass matrix, row-major `n × n` (its lower triangle is overwritten by the Cholesky
    /// factor).
    pub mm: Vec<L>,
    /// The right-hand side of a solve, then its solution.
    pub rhs: Vec<L>,
    /// Per link k: the generators q_k, g_k and the pivot L_kk of the mass matrix's O(n)
    /// Cholesky factor ([`mass_matrix::solve_chain`]).
    pub chol: Vec<(V<L>, V<L>, L)>,
    /// 0 in a lane whose inputs are all finite, NaN otherwise: the sum of `x − x` over every
    /// input value read.
    pub bad: L,
    n: usize,
}

impl<L: Lane> Workspace<L> {
    /// Scratch sized for a chain.
    pub fn new(chain: &Chain) -> Self {
        Self::sized(chain.n_links(), chain.n_muscles())
    }

    /// A scratch that fits no chain, allocating nothing (a placeholder).
    pub fn empty() -> Self {
        Self::sized(0, 0)
    }

    fn sized(n: usize, muscles: usize) -> Self {
        let b = if n == 0 { 0 } else { n + 2 };
        Workspace {
            th: vec![L::zero(); b],
            thd: vec![L::zero(); b],
            thdd: vec![L::zero(); b],
            tau_in: vec![L::zero(); b],
            u: vec![V::zero(); b],
            j: vec![V::zero(); b],
            r: vec![V::zero(); b],
            ac: vec![V::zero(); b],
            d: vec![V::zero(); b],
            m_own: vec![L::zero(); b],
            prefix: vec![V::zero(); b],
            fm: vec![V::zero(); b],
            tm: vec![L::zero(); b],
            tau: vec![L::zero(); b],
            phi: vec![V::zero(); b],
            muscles_dirty: false,
            line: vec![(V::zero(), V::zero()); muscles],
            mm: Vec::new(),
            rhs: vec![L::zero(); b],
            chol: Vec::new(),
            bad: L::zero(),
            n,
        }
    }

    /// The number of links of the chains this scratch fits.
    pub fn n_links(&self) -> usize {
        self.n
    }

    /// The `n × n` mass-matrix storage, allocated on first use.
    pub(crate) fn ensure_mass_matrix(&mut self) {
        if self.mm.len() != self.n * self.n {
            self.mm = vec![L::zero(); self.n * self.n];
        }
    }
}

/// Read value `offset` of each row `s0..s0 + valid` (`per` values a row) of `v` into one lane
/// vector (lanes beyond `valid` repeat the last row), adding `x − x` to `bad`.
#[allow(clippy::eq_op)] // x − x is the point: it is NaN exactly when x is not finite
#[inline(always)]
pub fn gather<L: Lane>(bad: &mut L, v: &[f64], s0: usize, valid: usize, per: usize, offset: usize) -> L {
    let x = L::from_fn(|l| v[(s0 + l.min(valid - 1)) * per + offset]);
    *bad += x - x;
    x
}

/// World position of a point given in body `b`'s frame (the world frame for the base).
#[inline(always)]
pub fn world<L: Lane>(u: &[V<L>], j: &[V<L>], b: usize, p: V<L>) -> V<L> {
    if b == 0 {
        p
    } else {
        let u = u[b];
        j[b].add(u.scale(p.x)).add(u.perp().scale(p.y))
    }
}

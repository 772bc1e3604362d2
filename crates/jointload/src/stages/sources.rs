//! The loads of each source of joint load, one at a time: what the per-source algorithms
//! (the contributions of inverse dynamics, the induced analysis) split the joint loads by.
//!
//! At fixed positions every joint load of the paper is linear in each source: each body's
//! weight, each contact force with its free moment, each muscle tension, each link's angular
//! acceleration θ̈_i and squared angular velocity θ̇_i², and the base acceleration. Every source
//! other than a muscle is a set of loads on the bodies, and two shapes cover them all, each
//! evaluated at a joint in O(1) from per-sample suffix sums:
//!
//! * a **single-body load** ([`single`]): a force $\vec D$ (in the sense of the body loads'
//!   $\vec D_i = m_i \vec a_{C_i} - m_i \vec g - \vec R_i$) and an own moment $M$ about $J_b$ on
//!   body b — a weight, a contact, the own-link part of a θ̈_i or θ̇_i² term, the base's part of
//!   the base acceleration. At joint k (Eqs. 9, 23 and 10, 24 with one load):
//!
//!   $$\vec\Phi^{dist}_{k-1,k} = -\mathbf 1_{k \le b}\\,\vec D,\quad
//!   \tau^{dist}_k = \mathbf 1_{k \le b}\\,\big(M + (J_b - J_k)\times\vec D\big),$$
//!   $$\vec\Phi^{prox}_{k-1,k} = \mathbf 1_{b < k}\\,\vec D,\quad
//!   \tau^{prox}_k = \mathbf 1_{k \le b}\\,M - (J_n - J_{\max(k,b)})\times\vec D;$$
//!
//! * a **uniform acceleration** $\vec A$ of every body $j \ge q$ ([`uniform`]; load $m_j\vec A$
//!   at $C_j$): what θ̈_i ($\vec A = \ddot\theta_i l_i \hat w_i$, q = i+1), θ̇_i²
//!   ($\vec A = -\dot\theta_i^2 l_i \hat u_i$, q = i+1) and the base acceleration (q = 1) do to
//!   the links distal to them. With $\mu_p = \sum_{j \ge p} m_j$,
//!   $\vec c_p = \sum_{j\ge p} m_j C_j$ and $p = \max(k, q)$:
//!
//!   $$\vec\Phi^{dist}_{k-1,k} = -\mu_p\vec A,\quad
//!   \tau^{dist}_k = (\vec c_p - \mu_p J_k)\times\vec A,$$
//!   $$\vec\Phi^{prox}_{k-1,k} = \mathbf 1_{k > q}\\,(\mu_q - \mu_k)\vec A,\quad
//!   \tau^{prox}_k = \tau^{dist}_k - (J_n - J_k)\times\mu_q\vec A.$$
//!
//! Muscles act only through Eqs. (12) and (22): a muscle contributes its distal-end force
//! $\vec F$ to $\vec\Phi_{k-1,k}$ and $(P - J_k)\times\vec F$ to $\tau^M_k$ at the joints it
//! spans, and nothing to the torque τ_k that the dynamics requires.
//!
//! [`SourceLoads::prepare`] computes, once per block, every source's load; the algorithms then
//! evaluate [`single`] and [`uniform`] at the joints they need.

use super::{body_loads, gather, Workspace};
use crate::error::{earliest, Result};
use crate::inputs::Inputs;
use crate::lanes::{Lane, V};
use crate::model::Chain;
use crate::stages::muscles::{self, coincident, COINCIDENT_TOLERANCE};

/// A single-body load (D, M) on body b at joint k of an n-link chain, from the joint positions
/// `j`: (τ_k, Φ_{k−1,k}) in the distal (`DISTAL`) or proximal form.
#[inline(always)]
pub fn single<L: Lane, const DISTAL: bool>(n: usize, j: &[V<L>], k: usize, b: usize, d: V<L>, m: L) -> (L, V<L>) {
    if DISTAL {
        if k <= b {
            (m + j[b].sub(j[k]).cross(d), d.neg())
        } else {
            (L::zero(), V::zero())
        }
    } else {
        let own = if k <= b { m } else { L::zero() };
        let tau = own - j[n].sub(j[k.max(b)]).cross(d);
        (tau, if b < k { d } else { V::zero() })
    }
}

/// A uniform acceleration A of bodies q..=n at joint k: (τ_k, Φ_{k−1,k}); `mu` the suffix
/// masses, `mc` the suffix sums $\vec c_p$ of [`SourceLoads`].
#[inline(always)]
pub fn uniform<L: Lane, const DISTAL: bool>(
    n: usize,
    mu: &[f64],
    j: &[V<L>],
    mc: &[V<L>],
    k: usize,
    q: usize,
    a: V<L>,
) -> (L, V<L>) {
    if q > n {
        return (L::zero(), V::zero());
    }
    let p = k.max(q);
    let tau_d = mc[p].sub(j[k].scale1(mu[p])).cross(a);
    if DISTAL {
        (tau_d, a.neg().scale1(mu[p]))
    } else {
        let phi = if k > q { a.scale1(mu[q] - mu[k]) } else { V::zero() };
        (tau_d - j[n].sub(j[k]).cross(a.scale1(mu[q])), phi)
    }
}

/// Every source's load in a block of samples.
pub struct SourceLoads<L> {
    /// Per body p: Σ_{j ≥ p} m_j C_j (world).
    pub mc: Vec<V<L>>,
    /// Per muscle: its force on its distal body (zero without tension) and its distal
    /// attachment point.
    pub mf: Vec<(V<L>, V<L>)>,
    /// Per contact: its load D = −R and own moment about J_b.
    pub cf: Vec<(V<L>, L)>,
    /// Per link i (index i): the single-body load (D, M) of its weight.
    pub weight: Vec<(V<L>, L)>,
    /// Per link i: the single-body load (D, M) of its θ̈_i term and the uniform acceleration of
    /// the bodies distal to it (filled when the block has accelerations).
    pub acc: Vec<(V<L>, L, V<L>)>,
    /// Per link i: the single-body load D of its θ̇_i² term (it has no own moment: the force
    /// passes through J_i) and the uniform acceleration of the bodies distal to it.
    pub vel: Vec<(V<L>, V<L>)>,
    /// The base acceleration.
    pub a_base: V<L>,
}

impl<L: Lane> SourceLoads<L> {
    /// Scratch for a chain.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.n_links();
        SourceLoads {
            mc: vec![V::zero(); n + 2],
            mf: vec![(V::zero(), V::zero()); chain.n_muscles()],
            cf: vec![(V::zero(), L::zero()); chain.n_contacts()],
            weight: vec![(V::zero(), L::zero()); n + 1],
            acc: vec![(V::zero(), L::zero(), V::zero()); n + 1],
            vel: vec![(V::zero(), V::zero()); n + 1],
            a_base: V::zero(),
        }
    }

    /// Every source's load for samples `s0..s0 + valid`, from the workspace's directions `u`,
    /// joint positions `j`, centre-of-mass offsets `r` and θ̇ (and θ̈ when `accelerations`),
    /// reading the tensions, contact loads and base acceleration of `inp` (their non-finite
    /// values into `bad`). A muscle whose attachments coincide in a sample where it has a
    /// tension has no line of action: it gets no force there and the earliest such sample is
    /// reported.
    // The block's geometry, the model, the inputs, which terms, which samples and the
    // non-finite accumulator: each argument is one thing the loads are read from.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn prepare(
        &mut self,
        ws: &Workspace<L>,
        chain: &Chain,
        inp: &Inputs<'_>,
        accelerations: bool,
        s0: usize,
        valid: usize,
        bad: &mut L,
    ) -> Result<()> {
        let n = chain.n_links();
        let (l, mass, ic) = (chain.lengths(), chain.masses(), chain.inertias());
        let g = V::<L>::splat(chain.gravity());
        let (u, j, r) = (&ws.u, &ws.j, &ws.r);
        self.mc[n + 1] = V::zero();
        for p in (1..=n).rev() {
            self.mc[p] = self.mc[p + 1].add(j[p].add(r[p]).scale1(mass[p]));
        }
        for c in 0..chain.n_contacts() {
            let (_, f, moment) = body_loads::contact(u, j, chain, inp, c, s0, valid, bad);
            self.cf[c] = (f.neg(), -moment);
        }
        let mut err = Ok(());
        let nm = chain.n_muscles();
        for (mi, m) in chain.muscles().iter().enumerate() {
            let t = inp.muscle_forces.map_or(L::zero(), |t| gather(bad, t, s0, valid, nm, mi));
            let (d, len, pd) = muscles::line(u, j, m);
            let mut f = d.scale(t / len);
            for lane in 0..L::WIDTH {
                // No tension: no force (an exact zero); coincident attachments: reported, and
                // no force where the line of action is undefined.
                if t.get(lane) == 0.0 || len.get(lane) <= COINCIDENT_TOLERANCE {
                    if t.get(lane) != 0.0 && lane < valid && !bad.get(lane).is_nan() {
                        err = earliest(err, Err(coincident(chain, s0 + lane, mi, len.get(lane))));
                    }
                    f.x.set(lane, 0.0);
                    f.y.set(lane, 0.0);
                }
            }
            self.mf[mi] = (f, pd);
        }
        self.a_base = match inp.base_acceleration {
            Some(a) => V { x: gather(bad, a, s0, valid, 2, 0), y: gather(bad, a, s0, valid, 2, 1) },
            None => V::zero(),
        };
        for i in 1..=n {
            let d = g.neg().scale1(mass[i]);
            self.weight[i] = (d, r[i].cross(d));
            if accelerations {
                let w1 = ws.thdd[i - 1];
                let d = r[i].perp().scale(w1 * mass[i]);
                self.acc[i] = (d, w1 * ic[i] + r[i].cross(d), u[i].perp().scale(w1 * l[i]));
            }
            let w2 = ws.thd[i - 1] * ws.thd[i - 1];
            self.vel[i] = (r[i].neg().scale(w2 * mass[i]), u[i].neg().scale(w2 * l[i]));
        }
        err
    }
}

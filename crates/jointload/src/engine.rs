//! The fast per-sample kernel: the paper's closed forms reordered with prefix and suffix
//! sums, O(n + C + Σ muscle spans) per sample.
//!
//! With the per-body load
//!
//! $$\vec D_i = m_i\\,\vec a_{C_i} - m_i\\,\vec g - \sum_{c \in i} \vec R_c \qquad (i = 0..n,\ \vec a_{C_0} = 0)$$
//!
//! and its suffix and prefix sums $\vec S_k = \sum_{i \ge k} \vec D_i$ and
//! $\vec P_k = \sum_{i \le k} \vec D_i$, the joint forces are
//!
//! $$\vec\Phi_{k-1,k} = -\vec S_k + \vec F^M_{k-1,k} \quad\text{(Eq. 9, distal)},\qquad
//! \vec\Phi_{k-1,k} = \vec P_{k-1} + \vec F^M_{k-1,k} \quad\text{(Eq. 10, proximal)},$$
//!
//! the residual of Eq. (4) is $\vec E = -\vec P_n$, and the joint torques follow from the
//! moment equations of single links, Eq. (20) (distal; Eq. (13) at k = n) and Eq. (21)
//! (proximal, with Eq. (13) for τ_n), summed from the distal end:
//!
//! $$\tau_k = \tau_{k+1} + M_k + (l_k\hat u_k \times \vec S_{k+1})\cdot\hat k \quad\text{(Eq. 23)},\qquad
//! \tau_k = \tau_{k+1} + M_k - (l_k\hat u_k \times \vec P_k)\cdot\hat k \quad\text{(Eq. 24)},$$
//!
//! where link k's own moment about J_k is
//!
//! $$M_k = I_{C_k}\ddot\theta_k + \big(\vec{J_kC_k} \times m_k(\vec a_{C_k} - \vec g)\big)\cdot\hat k
//! - \sum_{c\in k} \big[(\vec{J_kP_c} \times \vec R_c)\cdot\hat k + C_c\big]$$
//!
//! with $C_c$ the contacts' free moments. For Eqs. (12) and (22), each muscle adds, at every
//! joint k it spans, the force $\vec F$ on its distal body and that force's moment about $J_k$
//! (P its distal attachment):
//!
//! $$\vec F^M_{k-1,k} = \sum_{\text{spanning}} \vec F, \qquad
//! \tau^M_k = \sum_{\text{spanning}} \big((P - J_k) \times \vec F\big)\cdot\hat k,$$
//!
//! so a joint a muscle does not span is never touched by it (its loads are unchanged to the
//! last bit). The cost is O(n + C + Σ spans) per sample.
//!
//! A base acceleration $\vec a_{J_1}$ replaces $\vec g$ by $\vec g - \vec a_{J_1}$ everywhere.

use nalgebra::Vector2;

use crate::batch::{Formulation, Inputs, OutputsMut, PointFrame};
use crate::error::{Error, Result};
use crate::model::Chain;

pub(crate) type V2 = Vector2<f64>;

/// Muscles whose attachment points are closer than this (m) have no defined line of action.
pub const COINCIDENT_TOLERANCE: f64 = 1e-12;

#[inline(always)]
fn v(p: [f64; 2]) -> V2 {
    V2::new(p[0], p[1])
}

/// `(a × b) · k̂`.
#[inline(always)]
pub(crate) fn cross(a: V2, b: V2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `k̂ × a`.
#[inline(always)]
pub(crate) fn perp(a: V2) -> V2 {
    V2::new(-a.y, a.x)
}

/// Per-worker scratch: O(n) vectors reused for every sample.
pub struct Scratch {
    u: Vec<V2>,
    j: Vec<V2>,
    ac: Vec<V2>,
    d: Vec<V2>,
    m_own: Vec<f64>,
    prefix: Vec<V2>,
    // Per joint: F^M_{k-1,k} (Eq. 12) and τ^M_k (Eq. 22).
    df: Vec<V2>,
    dpf: Vec<f64>,
}

impl Scratch {
    /// Scratch sized for a chain.
    pub fn new(chain: &Chain) -> Self {
        let b = chain.n_links() + 2;
        Scratch {
            u: vec![V2::zeros(); b],
            j: vec![V2::zeros(); b],
            ac: vec![V2::zeros(); b],
            d: vec![V2::zeros(); b],
            m_own: vec![0.0; b],
            prefix: vec![V2::zeros(); b],
            df: vec![V2::zeros(); b],
            dpf: vec![0.0; b],
        }
    }
}

/// The chain and the batch's input views, ready to evaluate samples.
pub struct Kernel<'c, 'i> {
    chain: &'c Chain,
    inputs: Inputs<'i>,
    formulation: Formulation,
    n_samples: usize,
}

impl<'c, 'i> Kernel<'c, 'i> {
    /// A kernel over a batch, whose shapes and tensions are checked here.
    pub fn new(chain: &'c Chain, inputs: &Inputs<'i>, formulation: Formulation) -> Result<Self> {
        let n_samples = inputs.validate(chain)?;
        Ok(Kernel { chain, inputs: *inputs, formulation, n_samples })
    }

    /// A kernel over inputs the caller has validated.
    pub(crate) fn prepared(chain: &'c Chain, inputs: &Inputs<'i>, formulation: Formulation) -> Self {
        let n_samples = inputs.theta.len() / chain.n_links();
        Kernel { chain, inputs: *inputs, formulation, n_samples }
    }

    /// Evaluate samples `start..end`; `out` holds exactly those samples, `sc` was made for
    /// this chain (both are checked).
    pub fn run(&self, sc: &mut Scratch, start: usize, end: usize, out: OutputsMut<'_>) -> Result<()> {
        let n = self.chain.n_links();
        crate::batch::check_run(self.n_samples, start, end, sc.u.len() - 2, n, &out)?;
        self.run_unchecked(sc, start, end, out)
    }

    /// [`Kernel::run`] on a range and buffers the caller has checked.
    pub(crate) fn run_unchecked(
        &self,
        sc: &mut Scratch,
        start: usize,
        end: usize,
        mut out: OutputsMut<'_>,
    ) -> Result<()> {
        let mut first_err = None;
        for s in start..end {
            if let Err(e) = self.sample(sc, s) {
                if first_err.is_none() {
                    first_err = Some(e);
                }
            }
            self.write(sc, s - start, &mut out);
            if !self.inputs.sample_is_finite(self.chain, s) {
                out.fill_nan(s - start, self.chain.n_links());
            }
        }
        match first_err {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// World position of a point given in body `b`'s frame.
    #[inline(always)]
    fn world(sc: &Scratch, b: usize, p: V2) -> V2 {
        if b == 0 {
            p
        } else {
            sc.j[b] + sc.u[b] * p.x + perp(sc.u[b]) * p.y
        }
    }

    /// Compute one sample into the scratch.
    fn sample(&self, sc: &mut Scratch, s: usize) -> Result<()> {
        let ch = self.chain;
        let inp = &self.inputs;
        let n = ch.n_links();
        let (l, m, com, ic) = (ch.lengths(), ch.masses(), ch.coms(), ch.inertias());
        let mut g = v(ch.gravity());
        if let Some(a) = inp.base_acceleration {
            g -= V2::new(a[2 * s], a[2 * s + 1]);
        }
        let th = &inp.theta[s * n..(s + 1) * n];
        let thd = &inp.theta_dot[s * n..(s + 1) * n];
        let thdd = &inp.theta_ddot[s * n..(s + 1) * n];

        // Kinematics, Eq. (5): J_{i+1} = J_i + l_i û_i, a_{J_{i+1}} = a_{J_i} + θ̈ l ŵ − θ̇² l û.
        sc.d[0] = -g * m[0];
        sc.m_own[0] = 0.0;
        let mut j = V2::zeros();
        let mut aj = V2::zeros();
        for i in 1..=n {
            let (sn, cs) = th[i - 1].sin_cos();
            let u = V2::new(cs, sn);
            let w = perp(u);
            let (w1, w2) = (thdd[i - 1], thd[i - 1] * thd[i - 1]);
            let r = u * com[i][0] + w * com[i][1];
            let ac = aj + perp(r) * w1 - r * w2;
            sc.u[i] = u;
            sc.j[i] = j;
            sc.ac[i] = ac;
            let f = (ac - g) * m[i];
            sc.d[i] = f;
            sc.m_own[i] = ic[i] * w1 + cross(r, f);
            j += u * l[i];
            aj += w * (w1 * l[i]) - u * (w2 * l[i]);
        }
        sc.j[n + 1] = j;

        // Contacts: their forces enter D_b, their moments about J_b enter M_b.
        if inp.contact_forces.is_some() || inp.contact_moments.is_some() {
            let nc = ch.n_contacts();
            for c in 0..nc {
                let b = ch.contact_bodies()[c];
                let r = match inp.contact_forces {
                    Some(f) => V2::new(f[2 * (s * nc + c)], f[2 * (s * nc + c) + 1]),
                    None => V2::zeros(),
                };
                let moment = match inp.contact_moments {
                    Some(mm) => mm[s * nc + c],
                    None => 0.0,
                };
                let p = match inp.contact_points {
                    Some(p) => {
                        let q = V2::new(p[2 * (s * nc + c)], p[2 * (s * nc + c) + 1]);
                        match inp.contact_point_frame {
                            PointFrame::Link => Self::world(sc, b, q),
                            PointFrame::World => q,
                        }
                    }
                    None => Self::world(sc, b, v(ch.contact_points()[c])),
                };
                sc.d[b] -= r;
                if b > 0 {
                    sc.m_own[b] -= cross(p - sc.j[b], r) + moment;
                }
            }
        }

        // Muscles, Eqs. (12) and (22): each muscle adds its distal-end force and that force's
        // moment about J_k to the joints it spans, and touches no other joint.
        for k in 1..=n {
            sc.df[k] = V2::zeros();
            sc.dpf[k] = 0.0;
        }
        let mut err = Ok(());
        if let Some(t) = inp.muscle_forces {
            let nm = ch.n_muscles();
            for (mi, mu) in ch.muscles().iter().enumerate() {
                let tension = t[s * nm + mi];
                if tension == 0.0 {
                    continue;
                }
                let pp = Self::world(sc, mu.proximal, v(mu.proximal_point));
                let pd = Self::world(sc, mu.distal, v(mu.distal_point));
                let dvec = pp - pd;
                let len = dvec.norm();
                if len <= COINCIDENT_TOLERANCE {
                    if err.is_ok() {
                        err = Err(Error::coincident_attachments(ch, s, mi, len));
                    }
                    continue;
                }
                let f = dvec * (tension / len);
                for k in mu.spanned_joints() {
                    sc.df[k] += f;
                    sc.dpf[k] += cross(pd - sc.j[k], f);
                }
            }
        }
        err
    }

    /// Write sample `s` (local index `o` in `out`) from the scratch.
    fn write(&self, sc: &mut Scratch, o: usize, out: &mut OutputsMut<'_>) {
        let n = self.chain.n_links();
        let l = self.chain.lengths();
        // The distal form sums from the distal end (S_k = Σ_{i≥k} D_i) and the proximal form
        // from the base (P_k = Σ_{i≤k} D_i), so that neither picks up rounding from loads it
        // does not use (the base's, in the distal form).
        let total = match self.formulation {
            Formulation::Distal => {
                let mut tau = 0.0;
                let mut s_next = V2::zeros();
                for k in (1..=n).rev() {
                    tau += sc.m_own[k] + l[k] * cross(sc.u[k], s_next);
                    let s_k = s_next + sc.d[k];
                    put(sc, out, n, o, k, tau, -s_k);
                    s_next = s_k;
                }
                s_next + sc.d[0]
            }
            Formulation::Proximal => {
                let mut p = V2::zeros();
                for k in 0..=n {
                    p += sc.d[k];
                    sc.prefix[k] = p;
                }
                let mut tau = sc.m_own[n];
                put(sc, out, n, o, n, tau, sc.prefix[n - 1]);
                for k in (1..n).rev() {
                    tau += sc.m_own[k] - l[k] * cross(sc.u[k], sc.prefix[k]);
                    put(sc, out, n, o, k, tau, sc.prefix[k - 1]);
                }
                p
            }
        };
        if let Some(b) = out.force_residual.as_deref_mut() {
            b[2 * o] = -total.x;
            b[2 * o + 1] = -total.y;
        }
        if let Some(b) = out.com_acceleration.as_deref_mut() {
            for i in 1..=n {
                b[2 * (o * n + i - 1)] = sc.ac[i].x;
                b[2 * (o * n + i - 1) + 1] = sc.ac[i].y;
            }
        }
    }
}

/// Store joint k's outputs for local sample `o`: the required torque `tau` and the
/// muscle-free part `phi0` of its force (F^M_{k-1,k} is added here).
#[inline(always)]
fn put(sc: &Scratch, out: &mut OutputsMut<'_>, n: usize, o: usize, k: usize, tau: f64, phi0: V2) {
    let t = o * n + k - 1;
    let fm = sc.df[k];
    let tm = sc.dpf[k];
    if let Some(b) = out.joint_torque.as_deref_mut() {
        b[t] = tau;
    }
    if let Some(b) = out.muscle_torque.as_deref_mut() {
        b[t] = tm;
    }
    if let Some(b) = out.residual_torque.as_deref_mut() {
        b[t] = tau - tm;
    }
    if let Some(b) = out.joint_force.as_deref_mut() {
        b[2 * t] = phi0.x + fm.x;
        b[2 * t + 1] = phi0.y + fm.y;
    }
    if let Some(b) = out.spanning_muscle_force.as_deref_mut() {
        b[2 * t] = fm.x;
        b[2 * t + 1] = fm.y;
    }
    if let Some(b) = out.intersegmental_force.as_deref_mut() {
        b[2 * t] = phi0.x;
        b[2 * t + 1] = phi0.y;
    }
}

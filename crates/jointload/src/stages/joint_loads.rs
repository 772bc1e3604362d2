//! Joint forces and joint torques from the body loads: Eqs. (9), (10), (13), (23), (24).
//!
//! With the suffix and prefix sums of the body loads $\vec S_k = \sum_{i \ge k}\vec D_i$ and
//! $\vec P_k = \sum_{i \le k}\vec D_i$, the joint forces without the spanning muscles are
//!
//! $$\vec\Phi_{k-1,k} - \vec F^M_{k-1,k} = -\vec S_k \quad\text{(Eq. 9, distal)},\qquad
//! \vec\Phi_{k-1,k} - \vec F^M_{k-1,k} = \vec P_{k-1} \quad\text{(Eq. 10, proximal)},$$
//!
//! the residual of Eq. (4) is $\vec E = -\vec P_n$, and the joint torques follow from the
//! moment equations of single links, Eq. (20) (distal; Eq. (13) at k = n) and Eq. (21)
//! (proximal, with Eq. (13) for τ_n), summed from the distal end:
//!
//! $$\tau_k = \tau_{k+1} + M_k + (l_k\hat u_k \times \vec S_{k+1})\cdot\hat k \quad\text{(Eq. 23)},\qquad
//! \tau_k = \tau_{k+1} + M_k - (l_k\hat u_k \times \vec P_k)\cdot\hat k \quad\text{(Eq. 24)}.$$
//!
//! The distal form sums from the distal end and the proximal form from the base, so that
//! neither picks up rounding from loads it does not use (the base's, in the distal form).
//! The cost is O(n) per sample.

use super::kinematics::{com_acceleration, next_joint_acceleration};
use super::Workspace;
use crate::inputs::Formulation;
use crate::lanes::{Lane, V};

/// τ_k into `tau[k]` and Φ_{k−1,k} − F^M_{k−1,k} into `phi[k]` for k = 1..=n; returns
/// $\sum_{i=0}^{n}\vec D_i = -\vec E$.
#[inline(always)]
pub fn joint_loads<L: Lane>(ws: &mut Workspace<L>, l: &[f64], n: usize, formulation: Formulation) -> V<L> {
    let Workspace { u, d, m_own, prefix, tau, phi, .. } = ws;
    let (l, u, d, m_own, prefix, tau, phi) =
        (&l[..=n], &u[..=n], &d[..=n], &m_own[..=n], &mut prefix[..=n], &mut tau[..=n], &mut phi[..=n]);
    match formulation {
        Formulation::Distal => {
            let mut t = L::zero();
            let mut s_next = V::zero();
            for k in (1..=n).rev() {
                t += m_own[k] + u[k].cross(s_next) * l[k];
                let s_k = s_next.add(d[k]);
                tau[k] = t;
                phi[k] = s_k.neg();
                s_next = s_k;
            }
            s_next.add(d[0])
        }
        Formulation::Proximal => {
            let mut p = V::zero();
            for k in 0..=n {
                p = p.add(d[k]);
                prefix[k] = p;
            }
            let mut t = m_own[n];
            tau[n] = t;
            phi[n] = prefix[n - 1];
            for k in (1..n).rev() {
                t += m_own[k] - u[k].cross(prefix[k]) * l[k];
                tau[k] = t;
                phi[k] = prefix[k - 1];
            }
            p
        }
    }
}

/// The joint forces that accelerations θ̈ alone require (no velocity, no gravity, no other
/// load), distal form: $\vec\Phi_{k-1,k} = -\sum_{i \ge k} m_i\,\vec a_{C_i}$ with the θ̈ part
/// of the centre-of-mass accelerations (Eq. 5), into `phi[k]` for k = 1..=n. Needs the link
/// directions `u` and centre-of-mass offsets `r`; O(n).
#[inline(always)]
pub fn inertial_joint_forces<L: Lane>(
    u: &[V<L>],
    r: &[V<L>],
    lengths: &[f64],
    masses: &[f64],
    thdd: &[L],
    phi: &mut [V<L>],
) {
    let n = thdd.len();
    let (u, r, l, m, phi) = (&u[1..=n], &r[1..=n], &lengths[1..=n], &masses[1..=n], &mut phi[1..=n]);
    // The forward pass stores m_i a_Ci; the backward pass sums them from the distal end.
    let mut aj = V::zero();
    for i in 0..n {
        let w1 = thdd[i];
        phi[i] = com_acceleration(aj, r[i], w1, L::zero()).scale1(m[i]);
        aj = next_joint_acceleration(aj, u[i], u[i].perp(), l[i], w1, L::zero());
    }
    let mut s = V::zero();
    for p in phi.iter_mut().rev() {
        s = s.add(*p);
        *p = s.neg();
    }
}

//! Kinematics, Eq. (5): link directions, joint positions, centre-of-mass offsets and
//! accelerations.
//!
//! With $\hat u_i = (\cos\theta_i, \sin\theta_i)$, $\hat w_i = \hat k\times\hat u_i$ and the
//! centre-of-mass offset $\vec r_i = \vec{J_iC_i} = x_i\hat u_i + y_i\hat w_i$ (the model's
//! `com`), the joints and centres of mass move as
//!
//! $$J_{i+1} = J_i + l_i\hat u_i,\qquad
//! \vec a_{J_{i+1}} = \vec a_{J_i} + \ddot\theta_i l_i\hat w_i - \dot\theta_i^2 l_i\hat u_i,\qquad
//! \vec a_{C_i} = \vec a_{J_i} + \ddot\theta_i\\,\hat k\times\vec r_i - \dot\theta_i^2\vec r_i,$$
//!
//! relative to the base frame ($\vec a_{J_1} = 0$). The acceleration is affine in θ̈ and in
//! the θ̇²: its θ̈_j part, $\partial\vec a_{C_i}/\partial\ddot\theta_j$, is $l_j\hat w_j$ for
//! $j < i$ and $\hat k\times\vec r_i$ for $j = i$ — the columns of the centre-of-mass velocity
//! Jacobian, from which [`super::mass_matrix`] builds the mass matrix — and its θ̇_j² part is
//! $-l_j\hat u_j$ for $j < i$ and $-\vec r_i$ for $j = i$.

use crate::lanes::{Lane, V};

/// $\hat u_i$ for every link, in a pass of their own: each sine and cosine is a long chain of
/// dependent operations, and independent links let the processor overlap them.
#[inline(always)]
pub fn directions<L: Lane>(th: &[L], u: &mut [V<L>]) {
    for (u, &t) in u.iter_mut().zip(th) {
        let (sn, cs) = t.sin_cos();
        *u = V { x: cs, y: sn };
    }
}

/// $\vec r_i = x\hat u_i + y\hat w_i$ for a point `(x, y)` of link i's frame.
#[inline(always)]
pub fn offset<L: Lane>(u: V<L>, p: [f64; 2]) -> V<L> {
    offset_in(u, u.perp(), p)
}

/// [`offset`] with $\hat w_i$ = `w` given.
#[inline(always)]
pub fn offset_in<L: Lane>(u: V<L>, w: V<L>, p: [f64; 2]) -> V<L> {
    u.scale1(p[0]).add(w.scale1(p[1]))
}

/// $\vec a_{C_i} = \vec a_{J_i} + \ddot\theta_i\\,\hat k\times\vec r_i - \dot\theta_i^2\vec r_i$,
/// with `w1` = θ̈_i and `w2` = θ̇_i².
#[inline(always)]
pub fn com_acceleration<L: Lane>(aj: V<L>, r: V<L>, w1: L, w2: L) -> V<L> {
    aj.add(r.perp().scale(w1)).sub(r.scale(w2))
}

/// $\vec a_{J_{i+1}} = \vec a_{J_i} + \ddot\theta_i l_i\hat w_i - \dot\theta_i^2 l_i\hat u_i$
/// (`w` = $\hat w_i$).
#[inline(always)]
pub fn next_joint_acceleration<L: Lane>(aj: V<L>, u: V<L>, w: V<L>, l: f64, w1: L, w2: L) -> V<L> {
    aj.add(w.scale(w1 * l).sub(u.scale(w2 * l)))
}

/// $J_1 = 0$, $J_{i+1} = J_i + l_i\hat u_i$ for every link (`j[1..=n+1]`).
#[inline(always)]
pub fn joint_positions<L: Lane>(u: &[V<L>], l: &[f64], j: &mut [V<L>], n: usize) {
    let mut p = V::zero();
    for i in 1..=n {
        j[i] = p;
        p = p.add(u[i].scale1(l[i]));
    }
    j[n + 1] = p;
}

/// $\vec r_i$ for every link (`r[1..=n]`) from the directions `u`.
#[inline(always)]
pub fn offsets<L: Lane>(u: &[V<L>], com: &[[f64; 2]], r: &mut [V<L>], n: usize) {
    for i in 1..=n {
        r[i] = offset(u[i], com[i]);
    }
}

//! The mass matrix: the θ̈ coefficients of the paper's moment equations, Eqs. (17)–(21), and
//! its Cholesky factorisation and solve.
//!
//! In absolute angles the kinetic energy is $T = \tfrac12\dot\theta^{\mathsf T} M\dot\theta$
//! with (see [`super::kinematics`] for the velocity Jacobian of the centres of mass)
//!
//! $$M_{kk} = I_{C_k} + m_k|\vec r_k|^2 + \mu_{k+1} l_k^2,\qquad
//! M_{jk} = M_{kj} = l_j\hat u_j\cdot\vec h_k \quad (j < k),\qquad
//! \vec h_k = \mu_{k+1} l_k\hat u_k + m_k\vec r_k,$$
//!
//! where $\mu_p = \sum_{i \ge p} m_i$ is the mass distal to joint p. The generalised forces of
//! the joint torques are $Q_k = \tau_k - \tau_{k+1}$ ($\tau_{n+1} = 0$), and Eq. (20) shows
//! that the θ̈ part of $\tau_k - \tau_{k+1}$ is row k of $M\ddot\theta$: the equations of
//! motion read $M\ddot\theta + \vec h(\theta, \dot\theta, \text{loads}) = Q$. Assembly costs
//! O(n²) per sample.
//!
//! ## Solving M x = b in O(n)
//!
//! Below the diagonal, $M_{kj} = \vec q_k\cdot\vec p_j$ ($k > j$) with $\vec p_j = l_j\hat u_j$
//! and $\vec q_k = \vec h_k$: M is a diagonal plus a semiseparable matrix of rank 2, and so is
//! its Cholesky factor. With $L_{kj} = \vec q_k\cdot\vec g_j$ ($k > j$) and the 2 × 2 matrices
//! $S_j = \sum_{i<j}\vec g_i\vec g_i^{\mathsf T}$, the factorisation M = L Lᵀ reads
//!
//! $$L_{jj}^2 = M_{jj} - \vec q_j^{\mathsf T} S_j\,\vec q_j,\qquad
//! \vec g_j = (\vec p_j - S_j\vec q_j)/L_{jj},$$
//!
//! (substitute into $L_{kj} = (M_{kj} - \sum_{i<j}L_{ki}L_{ji})/L_{jj}$), and the two
//! triangular solves carry one running 2-vector each:
//! $y_k = (b_k - \vec q_k\cdot\sum_{j<k}\vec g_j y_j)/L_{kk}$ and
//! $x_j = (y_j - \vec g_j\cdot\sum_{k>j}\vec q_k x_k)/L_{jj}$. [`solve_chain`] does this in
//! O(n) per sample without forming M; it is the same factorisation as the dense
//! [`factor_and_solve`], with the sums taken in another order.
//!
//! M is symmetric positive semi-definite, and definite unless some motion moves no mass: a
//! link with no rotational inertia about its joint ($I_C = 0$, centre of mass on the joint and
//! nothing distal, or $l = 0$) makes it singular in every posture ([`check_model`]); chains of
//! point masses can also be singular in particular postures, which the factorisation reports
//! by its pivots.

use super::Workspace;
use crate::error::{earliest, Error, Result};
use crate::lanes::{Lane, V};
use crate::model::Chain;

/// Relative size of a Cholesky pivot (against its diagonal entry) below which the mass
/// matrix of a sample counts as singular.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

/// $\mu_p = \sum_{i \ge p} m_i$ for p = 0..=n+1 (entry n + 1 is 0).
pub fn suffix_masses(chain: &Chain) -> Vec<f64> {
    let n = chain.n_links();
    let mut mu = vec![0.0; n + 2];
    for p in (0..=n).rev() {
        mu[p] = mu[p + 1] + chain.masses()[p];
    }
    mu
}

/// The model-level singularity: a link whose diagonal entry
/// $I_{C_k} + m_k|\vec r_k|^2 + \mu_{k+1} l_k^2$ is zero turns without moving any mass.
pub fn check_model(chain: &Chain) -> Result<()> {
    let mu = suffix_masses(chain);
    for k in 1..=chain.n_links() {
        let [x, y] = chain.coms()[k];
        let l = chain.lengths()[k];
        let diag = chain.inertias()[k] + chain.masses()[k] * (x * x + y * y) + mu[k + 1] * l * l;
        if diag <= 0.0 {
            let reason = if mu[k + 1] > 0.0 {
                "it has no rotational inertia about its joint (inertia 0, centre of mass on the joint, length 0)"
            } else {
                "it has no rotational inertia about its joint (inertia 0, centre of mass on the joint and nothing distal to it)"
            };
            return Err(Error::SingularMassMatrix {
                index: k - 1,
                link: chain.body_name(k).unwrap_or_default().to_owned(),
                sample: None,
                reason: reason.to_owned(),
            });
        }
    }
    Ok(())
}

/// M into `mm` (row-major n × n, both triangles) from `u` and `r`; `mu` from
/// [`suffix_masses`].
#[inline(always)]
pub fn assemble<L: Lane>(ws: &mut Workspace<L>, chain: &Chain, mu: &[f64]) {
    let n = chain.n_links();
    ws.ensure_mass_matrix();
    let (l, m, ic) = (chain.lengths(), chain.masses(), chain.inertias());
    let Workspace { u, r, mm, prefix: lu, .. } = ws;
    // l_j û_j, reused for every k > j.
    for j in 1..=n {
        lu[j] = u[j].scale1(l[j]);
    }
    for k in 1..=n {
        let h = u[k].scale1(mu[k + 1] * l[k]).add(r[k].scale1(m[k]));
        mm[(k - 1) * n + k - 1] = L::splat(ic[k]) + r[k].dot(r[k]) * m[k] + L::splat(mu[k + 1] * l[k] * l[k]);
        for j in 1..k {
            let x = lu[j].dot(h);
            mm[(j - 1) * n + k - 1] = x;
            mm[(k - 1) * n + j - 1] = x;
        }
    }
}

/// Factor the symmetric positive definite `n × n` matrix `a` (row-major, lower triangle
/// read) = L Lᵀ in place: L in the lower triangle, the upper one left as it was. A lane
/// whose pivot k falls to [`PIVOT_TOLERANCE`] of its diagonal entry (or is NaN) has no
/// factor: its pivot is set to NaN (so that every solve in that lane is NaN) and
/// `singular(k, lane)` is called, for the first such pivot of each lane.
#[inline(always)]
pub fn cholesky<L: Lane>(a: &mut [L], n: usize, mut singular: impl FnMut(usize, usize)) {
    // One bit per lane: whether it has failed already.
    let mut failed = 0u64;
    for k in 0..n {
        let row_k = k * n;
        let mut s = a[row_k + k];
        for p in 0..k {
            s -= a[row_k + p] * a[row_k + p];
        }
        let diag = a[row_k + k];
        for lane in 0..L::WIDTH {
            // NaN compares false: a NaN pivot is singular too.
            let positive = s.get(lane) > PIVOT_TOLERANCE * diag.get(lane);
            if !positive {
                if failed >> lane & 1 == 0 {
                    failed |= 1 << lane;
                    singular(k, lane);
                }
                s.set(lane, f64::NAN);
            }
        }
        let lkk = s.sqrt();
        a[row_k + k] = lkk;
        let inv = L::splat(1.0) / lkk;
        for i in k + 1..n {
            let row_i = i * n;
            let mut x = a[row_i + k];
            for p in 0..k {
                x -= a[row_i + p] * a[row_k + p];
            }
            a[row_i + k] = x * inv;
        }
    }
}

/// Solve L Lᵀ x = `rhs` in place with the factor of [`cholesky`].
#[inline(always)]
pub fn cholesky_solve<L: Lane>(a: &[L], n: usize, rhs: &mut [L]) {
    let rhs = &mut rhs[..n];
    for i in 0..n {
        let mut x = rhs[i];
        for p in 0..i {
            x -= a[i * n + p] * rhs[p];
        }
        rhs[i] = x / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut x = rhs[i];
        for p in i + 1..n {
            x -= a[p * n + i] * rhs[p];
        }
        rhs[i] = x / a[i * n + i];
    }
}

/// Factor the assembled `mm` ([`cholesky`]) and solve M x = `rhs` in place: the dense
/// reference of [`solve_chain`]. A singular lane among the `valid` ones whose inputs are
/// finite is reported (the first such sample).
#[inline(always)]
pub fn factor_and_solve<L: Lane>(ws: &mut Workspace<L>, chain: &Chain, s0: usize, valid: usize) -> Result<()> {
    let n = chain.n_links();
    let Workspace { mm, rhs, bad, .. } = ws;
    let mut err = Ok(());
    let bad = *bad;
    cholesky(mm, n, |k, lane| {
        if lane < valid && !bad.get(lane).is_nan() {
            err = earliest(std::mem::replace(&mut err, Ok(())), Err(singular_at(chain, k, s0 + lane)));
        }
    });
    cholesky_solve(mm, n, rhs);
    err
}

/// Factor M in O(n), without forming it (see the module docs): the generators q_k, g_k and
/// pivots L_kk into `chol`. Needs `u` and `r`; `mu` from [`suffix_masses`]. A lane whose
/// pivot falls to [`PIVOT_TOLERANCE`] of its diagonal entry gets a NaN pivot (every solve in
/// it is NaN), and the first such lane among the `valid` ones whose inputs are finite is
/// reported.
#[inline(always)]
pub fn factor_chain<L: Lane>(ws: &mut Workspace<L>, chain: &Chain, mu: &[f64], s0: usize, valid: usize) -> Result<()> {
    let n = chain.n_links();
    let (l, m, ic) = (&chain.lengths()[..=n], &chain.masses()[..=n], &chain.inertias()[..=n]);
    let Workspace { u, r, bad, chol, .. } = ws;
    let (u, r) = (&u[..=n], &r[..=n]);
    chol.resize(n + 1, (V::zero(), V::zero(), L::zero()));
    let mut err = Ok(());
    // S = Σ g gᵀ (symmetric 2 × 2) over the links done.
    let (mut sxx, mut sxy, mut syy) = (L::zero(), L::zero(), L::zero());
    for k in 1..=n {
        let p = u[k].scale1(l[k]);
        let q = u[k].scale1(mu[k + 1] * l[k]).add(r[k].scale1(m[k]));
        let diag = L::splat(ic[k]) + r[k].dot(r[k]) * m[k] + L::splat(mu[k + 1] * l[k] * l[k]);
        let sq = V { x: sxx * q.x + sxy * q.y, y: sxy * q.x + syy * q.y };
        let mut s = diag - q.dot(sq);
        for lane in 0..L::WIDTH {
            // NaN compares false: a NaN pivot is singular too.
            let positive = s.get(lane) > PIVOT_TOLERANCE * diag.get(lane);
            if !positive {
                if lane < valid && !bad.get(lane).is_nan() {
                    err = earliest(err, Err(singular_at(chain, k - 1, s0 + lane)));
                }
                s.set(lane, f64::NAN);
            }
        }
        let lkk = s.sqrt();
        let g = p.sub(sq).scale(L::splat(1.0) / lkk);
        sxx += g.x * g.x;
        sxy += g.x * g.y;
        syy += g.y * g.y;
        chol[k] = (q, g, lkk);
    }
    err
}

/// Solve M x = `rhs` (n values) in place with the factor of [`factor_chain`]: two O(n)
/// passes, each carrying one running 2-vector.
#[inline(always)]
pub fn solve_factored<L: Lane>(chol: &[(V<L>, V<L>, L)], rhs: &mut [L]) {
    let n = chol.len() - 1;
    let (chol, rhs) = (&chol[1..=n], &mut rhs[..n]);
    let mut t = V::zero();
    for (y, &(q, g, lkk)) in rhs.iter_mut().zip(chol) {
        let v = (*y - q.dot(t)) / lkk;
        *y = v;
        t = t.add(g.scale(v));
    }
    let mut w = V::zero();
    for (x, &(q, g, ljj)) in rhs.iter_mut().zip(chol).rev() {
        let v = (*x - g.dot(w)) / ljj;
        *x = v;
        w = w.add(q.scale(v));
    }
}

/// Solve M x = `rhs` in place in O(n), without forming M: [`factor_chain`], then
/// [`solve_factored`].
#[inline(always)]
pub fn solve_chain<L: Lane>(ws: &mut Workspace<L>, chain: &Chain, mu: &[f64], s0: usize, valid: usize) -> Result<()> {
    let err = factor_chain(ws, chain, mu, s0, valid);
    let n = chain.n_links();
    solve_factored(&ws.chol[..=n], &mut ws.rhs[..n]);
    err
}

fn singular_at(chain: &Chain, index: usize, sample: usize) -> Error {
    Error::SingularMassMatrix {
        index,
        link: chain.body_name(index + 1).unwrap_or_default().to_owned(),
        sample: Some(sample),
        reason: "no acceleration of this link follows from the loads in this posture".to_owned(),
    }
}

/// The mass matrix in relative joint angles, $M_q = T^{\mathsf T} M T$ with θ = T q
/// ($q_k = \theta_k - \theta_{k-1}$): $(M_q)_{ab} = \sum_{j \ge a}\sum_{k \ge b} M_{jk}$,
/// in place, O(n²).
#[inline(always)]
pub fn to_relative<L: Lane>(mm: &mut [L], n: usize) {
    for j in 0..n {
        for b in (0..n.saturating_sub(1)).rev() {
            let x = mm[j * n + b] + mm[j * n + b + 1];
            mm[j * n + b] = x;
        }
    }
    for a in (0..n.saturating_sub(1)).rev() {
        for b in 0..n {
            let x = mm[a * n + b] + mm[(a + 1) * n + b];
            mm[a * n + b] = x;
        }
    }
}

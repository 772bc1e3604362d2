//! The paper's numbered equations, transcribed literally, one function per equation.
//!
//! This module is the *reference*. Each function evaluates one printed equation of
//! Biscarini (2021) for one sample, with the printed index ranges and the printed sums in
//! the printed order: nothing is regrouped, cached or shared between equations, and every
//! torque costs Θ(n³). That makes it slow and easy to check line by line against the paper;
//! the tests hold the O(n) engine ([`crate::stages`]) to it, and hold the equations to one
//! another through the identities the paper implies. It is not meant for batches.
//!
//! # Index conventions
//!
//! * Bodies are numbered as in the paper: 0 is the base ("link 0"), `1..=n` the links.
//!   Every per-body vector of [`State`] has index 0 for the base; the base has
//!   `θ_0 = θ̇_0 = θ̈_0 = 0` and `l_0 = 0`, so `J_0 = J_1` (the paper's `J_0` is an arbitrary
//!   base point and never enters a result, because every base inertial term carries `θ̇_0` or
//!   `θ̈_0`).
//! * Functions take the paper's indices, not storage indices: `eq09(state, k)` is
//!   `Φ_{k,k+1}` for `k = 0..n−1`, `eq23(state, k)` is `τ_k` for `k = 1..n`. (The batched
//!   outputs store joint `k` at index `k − 1`: `joint_force[k−1]` is `eq09(k−1)` and
//!   `joint_torque[k−1]` is `eq23(k)`.)
//! * A printed sum `Σ_{i=a}^{b}` is the inclusive range `a..=b`, empty when `b < a`.
//! * `n_s` (the longest muscle span) is taken as `n`: any bound between the longest span and
//!   `n` gives the same result. The guards `(j ≥ 0)` and `(j ≤ n)` under some sums are
//!   implemented as clipping of the range.
//! * `(a × b) · k̂` of two plane vectors is `a_x b_y − a_y b_x`; `k̂ × a = (−a_y, a_x)`.
//!
//! # Geometry of a sample
//!
//! $$\hat u_i = (\cos\theta_i, \sin\theta_i), \quad \hat w_i = \hat k \times \hat u_i, \quad
//! J_1 = 0, \quad J_{i+1} = J_i + l_i \hat u_i .$$
//! A point `(x, y)` of link `i` is at `J_i + x û_i + y ŵ_i`; base points are world points.
//! The centre of mass is held in the paper's polar form,
//! `l_{C_i} = |J_i C_i|`, `ε_{C_i}` its angle from `û_i`, so that
//! $\hat u_{C_i} = (\cos(\theta_i + \varepsilon_{C_i}), \sin(\theta_i + \varepsilon_{C_i}))$, and
//! $I_{J_i} = I_{C_i} + m_i l_{C_i}^2$. A contact force $\vec R$ on link `i` applied at `P` has
//! `l_R = |J_i P|`, `ε_R` the angle of `J_i P` from `û_i` and `γ_R` the angle of $\vec R$
//! from `û_i`; its moment about `J_i` is $R\\, l_R \sin(\gamma_R - \varepsilon_R)$. A muscle
//! `m` joining bodies `j_1 < j_2` with tension `T` pulls each end toward the other:
//! $\vec F^m_{j_2 j_1} = T\\,\widehat{P^m_{j_2 j_1} P^m_{j_1 j_2}}$ on `j_2`, and
//! $\vec F^m_{j_1 j_2} = -\vec F^m_{j_2 j_1}$ on `j_1`.
//!
//! # How the printed equations are read (generalisations and slips)
//!
//! * **Gravity as a vector.** The effective gravity is $\vec g = \vec g_{\text{chain}} -
//!   \vec a_{J_1}$ (a translating base is the same as a change of gravity). Force equations
//!   use $m_i\vec g$ as printed. The moment equations print the weight terms as
//!   `m g l cos φ`, which assumes $\vec g = (0, -g)$; with $\vec g = |\vec g|(\cos\gamma_g,
//!   \sin\gamma_g)$ each `g cos φ` is written here as
//!   $$g\cos\varphi \\;\to\\; -|\vec g|\\,\sin(\gamma_g - \varphi)$$
//!   ([`State::g_cos`]): minus $(\hat e_\varphi \times \vec g)\cdot\hat k$, the moment of the
//!   weight per unit mass and unit lever along $\hat e_\varphi = (\cos\varphi, \sin\varphi)$.
//!   It reduces to `g cos φ` for $\gamma_g = -\pi/2$.
//! * **Several contacts per body.** Every contact term (`R_i`, `R_k l_{R_k} sin(γ_{R_k} −
//!   ε_{R_k})`, `R_i l_k sin(γ_{R_i} + θ_i − θ_k)`) is summed over the body's contacts.
//! * **Free moments.** A pure couple `C_k` on link `k` enters link k's moment equation only:
//!   it is subtracted inside the first bracket of Eqs. (13), (20), (21), (23), (24) (so it
//!   lowers `τ_j` for every `j ≤ k`) and enters no force equation. Couples on the base enter
//!   nothing.
//! * **Slips of the printed text.** Eq. (13) lacks the superscript `m` on `F_{nj}`; the
//!   left-hand side of Eqs. (18), (19) reads `J_k J_{k+1}`; in Eqs. (20), (21) the second
//!   term is `−τ_{k+1}`; Eq. (23) adds Eq. (20) for `k = k*..n−1` plus Eq. (13) for `k = n`;
//!   Eqs. (9), (10) also hold at `k = 0`, where they become the two lines of Eq. (8).
//!
//! # The equations
//!
//! Shorthands used below (functions of [`State`]): the step of joint acceleration along link
//! `i`, $\vec a_{J_{i+1}} - \vec a_{J_i} = \ddot\theta_i l_i \hat w_i - \dot\theta_i^2 l_i \hat u_i$
//! ([`State::a_link`]), and the step from `J_i` to `C_i`,
//! $\vec a_{C_i} - \vec a_{J_i} = \ddot\theta_i l_{C_i} \hat w_{C_i} - \dot\theta_i^2 l_{C_i}
//! \hat u_{C_i}$ ([`State::a_com`]).
//!
//! **Eqs. (2), (3)** — joint force from the force equations of the distal links or of the
//! proximal bodies, $k = 0..n-1$ ([`eq02`], [`eq03`]):
//! $$\vec\Phi_{k,k+1} = \sum_{i=k+1}^{n}(m_i\vec g + \vec R_i) - \sum_{i=k+1}^{n} m_i\vec a_{C_i}
//!   {}+ \sum_{\substack{j_2=k+1\\\\(j_2\le n)}}^{k+n_s}\ \sum_{\substack{j_1=j_2-n_s\\\\(j_1\ge 0)}}^{k}
//!   \Big(\sum_m \vec F^m_{j_2 j_1}\Big)$$
//! $$\vec\Phi_{k,k+1} = -\sum_{i=0}^{k}(m_i\vec g + \vec R_i) + \sum_{i=0}^{k} m_i\vec a_{C_i}
//!   {}+ \sum_{\substack{j_2=k+1\\\\(j_2\le n)}}^{k+n_s}\ \sum_{\substack{j_1=j_2-n_s\\\\(j_1\ge 0)}}^{k}
//!   \Big(\sum_m \vec F^m_{j_2 j_1}\Big)$$
//!
//! **Eq. (4)** — whole-system force balance; [`eq04_residual`] returns its residual
//! $$\vec E = \sum_{i=0}^{n}(m_i\vec g + \vec R_i) - \sum_{i=0}^{n} m_i \vec a_{C_i}.$$
//!
//! **Eq. (5)** — centre-of-mass acceleration, $i = 1..n$ ($\vec a_{C_0} = 0$) ([`eq05`]):
//! $$\vec a_{C_i} = \sum_{j=0}^{i-1}\big(\ddot\theta_j l_j\hat w_j - \dot\theta_j^2 l_j\hat u_j\big)
//!   {}+ \big(\ddot\theta_i l_{C_i}\hat w_{C_i} - \dot\theta_i^2 l_{C_i}\hat u_{C_i}\big)$$
//!
//! **Eq. (6)** — distal inertial sum, $k = 0..n-1$ ([`eq06`]):
//! $$\sum_{i=k+1}^{n} m_i\vec a_{C_i} = \Big(\sum_{j=k+1}^{n} m_j\Big)\sum_{i=0}^{k}(\vec a_{J_{i+1}} - \vec a_{J_i})
//!   {}+ (1-\delta_{k,n-1})\sum_{i=k+1}^{n-1}\Big(\sum_{j=i+1}^{n} m_j\Big)(\vec a_{J_{i+1}} - \vec a_{J_i})
//!   {}+ \sum_{i=k+1}^{n} m_i(\vec a_{C_i} - \vec a_{J_i})$$
//!
//! **Eq. (7)** — proximal inertial sum, $k = 1..n$ ([`eq07`]):
//! $$\sum_{i=0}^{k} m_i\vec a_{C_i} = \sum_{i=0}^{k-1}\Big(\sum_{j=i+1}^{k} m_j\Big)(\vec a_{J_{i+1}} - \vec a_{J_i})
//!   {}+ \sum_{i=1}^{k} m_i(\vec a_{C_i} - \vec a_{J_i})$$
//!
//! **Eq. (8)** — force at joint 1, both printed lines ([`eq08_base_form`], [`eq08`]):
//! $$\vec\Phi_{0,1} = -m_0\vec g - \vec R_0 + \sum_{j=1}^{n_s}\Big(\sum_m \vec F^m_{j0}\Big)
//!   = \sum_{i=1}^{n}(m_i\vec g + \vec R_i) + \sum_{j=1}^{n_s}\Big(\sum_m \vec F^m_{j0}\Big)
//!   {}- \sum_{i=1}^{n-1}\Big(\sum_{j=i+1}^{n} m_j\Big)(\vec a_{J_{i+1}} - \vec a_{J_i})
//!   {}- \sum_{i=1}^{n} m_i(\vec a_{C_i} - \vec a_{J_i})$$
//!
//! **Eq. (9)** — distal closed form, $k = 0..n-1$ ([`eq09`]):
//! $$\vec\Phi_{k,k+1} = \sum_{i=k+1}^{n}(m_i\vec g + \vec R_i) + \vec F^M_{k,k+1}
//!   {}- \Big(\sum_{j=k+1}^{n} m_j\Big)\sum_{i=0}^{k}(\vec a_{J_{i+1}} - \vec a_{J_i})
//!   {}- (1-\delta_{k,n-1})\sum_{i=k+1}^{n-1}\Big(\sum_{j=i+1}^{n} m_j\Big)(\vec a_{J_{i+1}} - \vec a_{J_i})
//!   {}- \sum_{i=k+1}^{n} m_i(\vec a_{C_i} - \vec a_{J_i})$$
//! with $\vec F^M_{k,k+1}$ the double muscle sum of Eq. (12), written out in full in the
//! function.
//!
//! **Eq. (10)** — proximal closed form, $k = 0..n-1$ ([`eq10`]):
//! $$\vec\Phi_{k,k+1} = -\sum_{i=0}^{k}(m_i\vec g + \vec R_i) + \vec F^M_{k,k+1}
//!   {}+ \sum_{i=0}^{k-1}\Big(\sum_{j=i+1}^{k} m_j\Big)(\vec a_{J_{i+1}} - \vec a_{J_i})
//!   {}+ \sum_{i=1}^{k} m_i(\vec a_{C_i} - \vec a_{J_i})$$
//!
//! **Eq. (11)** — the last joint, $k = n-1$ ([`eq11_distal`], [`eq11_proximal`]):
//! $$\vec\Phi_{n-1,n} = m_n\vec g + \vec R_n + \sum_{j=n-n_s}^{n-1}\Big(\sum_m\vec F^m_{nj}\Big)
//!   {}- m_n\sum_{i=0}^{n-1}(\vec a_{J_{i+1}} - \vec a_{J_i}) - m_n(\vec a_{C_n} - \vec a_{J_n})$$
//! $$\vec\Phi_{n-1,n} = -\sum_{i=0}^{n-1}(m_i\vec g + \vec R_i) + \sum_{j=n-n_s}^{n-1}\Big(\sum_m\vec F^m_{nj}\Big)
//!   {}+ \sum_{i=0}^{n-2}\Big(\sum_{j=i+1}^{n-1} m_j\Big)(\vec a_{J_{i+1}} - \vec a_{J_i})
//!   {}+ \sum_{i=1}^{n-1} m_i(\vec a_{C_i} - \vec a_{J_i})$$
//!
//! **Eq. (12)** — resultant of the muscles spanning joint `k+1`, on their distal ends,
//! $k = 0..n-1$ ([`eq12`]):
//! $$\vec F^M_{k,k+1} = \sum_{\substack{j_2=k+1\\\\(j_2\le n)}}^{k+n_s}\
//!   \sum_{\substack{j_1=j_2-n_s\\\\(j_1\ge 0)}}^{k}\Big(\sum_m \vec F^m_{j_2 j_1}\Big)$$
//!
//! **Eq. (13)** — moment equation of link `n` about `J_n`, solved for the required `τ_n`
//! ([`eq13`]; its muscle side is [`eq13_muscle_side`]):
//! $$\tau_n = \sum_{j=n-n_s}^{n-1}\Big(\sum_m \vec{J_nP^m_{nj}}\times\vec F^m_{nj}\Big)\cdot\hat k
//!   = m_n g l_{C_n}\cos(\theta_n+\varepsilon_{C_n}) - R_n l_{R_n}\sin(\gamma_{R_n}-\varepsilon_{R_n}) - C_n
//!   {}+ I_{J_n}\ddot\theta_n + m_n l_{C_n}\sum_{i=1}^{n-1} l_i\big[\ddot\theta_i\cos(\theta_n+\varepsilon_{C_n}-\theta_i)
//!   {}+ \dot\theta_i^2\sin(\theta_n+\varepsilon_{C_n}-\theta_i)\big]$$
//!
//! **Eqs. (17)–(19)** — the inertial moments ([`eq17`], `k = 1..n`; [`eq18`], `k = 1..n−1`;
//! [`eq19`], `k = 1..n`):
//! $$\vec{J_kC_k}\times m_k\vec a_{C_k}\cdot\hat k = m_k l_{C_k}\sum_{i=0}^{k-1} l_i\big[\ddot\theta_i\cos(\theta_k+\varepsilon_{C_k}-\theta_i)
//!   {}+ \dot\theta_i^2\sin(\theta_k+\varepsilon_{C_k}-\theta_i)\big] + m_k l_{C_k}^2\ddot\theta_k$$
//! $$\vec{J_kJ_{k+1}}\times\sum_{i=k+1}^{n} m_i\vec a_{C_i}\cdot\hat k
//!   = l_k\Big(\sum_{j=k+1}^{n} m_j\Big)\sum_{i=0}^{k-1} l_i\big[\ddot\theta_i\cos(\theta_k-\theta_i) + \dot\theta_i^2\sin(\theta_k-\theta_i)\big]
//!   {}+ \Big(\sum_{j=k+1}^{n} m_j\Big) l_k^2\ddot\theta_k$$
//! $$\quad + (1-\delta_{k,n-1})\\, l_k\sum_{i=k+1}^{n-1}\Big(\sum_{j=i+1}^{n} m_j\Big) l_i\big[\ddot\theta_i\cos(\theta_i-\theta_k) - \dot\theta_i^2\sin(\theta_i-\theta_k)\big]
//!   {}+ l_k\sum_{i=k+1}^{n} m_i l_{C_i}\big[\ddot\theta_i\cos(\theta_i+\varepsilon_{C_i}-\theta_k) - \dot\theta_i^2\sin(\theta_i+\varepsilon_{C_i}-\theta_k)\big]$$
//! $$\vec{J_kJ_{k+1}}\times\sum_{i=0}^{k} m_i\vec a_{C_i}\cdot\hat k
//!   = l_k\sum_{i=0}^{k-1}\Big(\sum_{j=i+1}^{k} m_j\Big) l_i\big[\ddot\theta_i\cos(\theta_k-\theta_i) + \dot\theta_i^2\sin(\theta_k-\theta_i)\big]
//!   {}+ l_k\sum_{i=1}^{k} m_i l_{C_i}\big[\ddot\theta_i\cos(\theta_k-\theta_i-\varepsilon_{C_i}) + \dot\theta_i^2\sin(\theta_k-\theta_i-\varepsilon_{C_i})\big]$$
//!
//! **Eqs. (20), (21)** — moment equation of link `k` about `J_k` with Φ from Eq. (2) or (3),
//! solved for $\tau_k - \tau_{k+1}$ ([`eq20`], [`eq21`]; printed for `k = 1..n−1`, also
//! evaluated at `k = n`, where Eq. (20) is Eq. (13) and Eq. (21) is not):
//! $$\tau_k - \tau_{k+1} = m_k g l_{C_k}\cos(\theta_k+\varepsilon_{C_k}) - R_k l_{R_k}\sin(\gamma_{R_k}-\varepsilon_{R_k}) - C_k
//!   {}+ \sum_{i=k+1}^{n}\big[m_i g l_k\cos\theta_k - R_i l_k\sin(\gamma_{R_i}+\theta_i-\theta_k)\big]
//!   {}+ \text{RHS}_{20}$$
//! $$\tau_k - \tau_{k+1} = m_k g l_{C_k}\cos(\theta_k+\varepsilon_{C_k}) - R_k l_{R_k}\sin(\gamma_{R_k}-\varepsilon_{R_k}) - C_k
//!   {}- \sum_{i=0}^{k}\big[m_i g l_k\cos\theta_k - R_i l_k\sin(\gamma_{R_i}+\theta_i-\theta_k)\big]
//!   {}+ \text{RHS}_{21}$$
//! with the printed right-hand sides (Eq. (17) plus Eq. (18) plus $I_{C_k}\ddot\theta_k$, and
//! Eq. (17) minus Eq. (19) plus $I_{C_k}\ddot\theta_k$, regrouped as printed).
//!
//! **Eq. (22)** — moment about `J_k` of the muscles spanning joint `k`, on their distal ends,
//! `k = 1..n` ([`eq22`]):
//! $$\tau_k = \sum_{\substack{j_2=k\\\\(j_2\le n)}}^{k+n_s-1}\ \sum_{\substack{j_1=j_2-n_s\\\\(j_1\ge 0)}}^{k-1}
//!   \Big(\sum_m \vec{J_kP^m_{j_2j_1}}\times\vec F^m_{j_2j_1}\Big)\cdot\hat k$$
//!
//! **Eq. (23)** — required torque, distal data, $k^* = 1..n$ ([`eq23`]):
//! $$\begin{aligned}\tau_{k^*} ={}& \sum_{k=k^*}^{n}\big[m_k g l_{C_k}\cos(\theta_k+\varepsilon_{C_k}) - R_k l_{R_k}\sin(\gamma_{R_k}-\varepsilon_{R_k}) - C_k\big]
//!   {}+ \sum_{k=k^*}^{n-1}\sum_{i=k+1}^{n}\big[m_i g l_k\cos\theta_k - R_i l_k\sin(\gamma_{R_i}+\theta_i-\theta_k)\big]\\\\
//!  &+ \sum_{k=k^*}^{n} m_k l_{C_k}\sum_{i=0}^{k-1} l_i\big[\ddot\theta_i\cos(\theta_k+\varepsilon_{C_k}-\theta_i) + \dot\theta_i^2\sin(\theta_k+\varepsilon_{C_k}-\theta_i)\big]
//!   {}+ \sum_{k=k^*}^{n-1} l_k\Big(\sum_{j=k+1}^{n} m_j\Big)\sum_{i=0}^{k-1} l_i\big[\ddot\theta_i\cos(\theta_k-\theta_i) + \dot\theta_i^2\sin(\theta_k-\theta_i)\big]\\\\
//!  &+ \sum_{k=k^*}^{n-1}\Big(I_{J_k} + \sum_{j=k+1}^{n} m_j\\, l_k^2\Big)\ddot\theta_k + I_{J_n}\ddot\theta_n
//!   {}+ \sum_{k=k^*}^{n-1}(1-\delta_{k,n-1})\\, l_k\sum_{i=k+1}^{n-1}\Big(\sum_{j=i+1}^{n} m_j\Big) l_i\big[\ddot\theta_i\cos(\theta_i-\theta_k) - \dot\theta_i^2\sin(\theta_i-\theta_k)\big]\\\\
//!  &+ \sum_{k=k^*}^{n-1} l_k\sum_{i=k+1}^{n} m_i l_{C_i}\big[\ddot\theta_i\cos(\theta_i+\varepsilon_{C_i}-\theta_k) - \dot\theta_i^2\sin(\theta_i+\varepsilon_{C_i}-\theta_k)\big]\end{aligned}$$
//!
//! **Eq. (24)** — required torque, proximal force sums, $k^* = 1..n$ ([`eq24`]):
//! $$\begin{aligned}\tau_{k^*} ={}& \sum_{k=k^*}^{n}\big[m_k g l_{C_k}\cos(\theta_k+\varepsilon_{C_k}) - R_k l_{R_k}\sin(\gamma_{R_k}-\varepsilon_{R_k}) - C_k\big]
//!   {}- \sum_{k=k^*}^{n-1}\sum_{i=0}^{k}\big[m_i g l_k\cos\theta_k - R_i l_k\sin(\gamma_{R_i}+\theta_i-\theta_k)\big]\\\\
//!  &+ \sum_{k=k^*}^{n} m_k l_{C_k}\sum_{i=0}^{k-1} l_i\big[\ddot\theta_i\cos(\theta_k+\varepsilon_{C_k}-\theta_i) + \dot\theta_i^2\sin(\theta_k+\varepsilon_{C_k}-\theta_i)\big]\\\\
//!  &- \sum_{k=k^*}^{n-1} l_k\sum_{i=0}^{k-1}\Big(\sum_{j=i+1}^{k} m_j\Big) l_i\big[\ddot\theta_i\cos(\theta_k-\theta_i) + \dot\theta_i^2\sin(\theta_k-\theta_i)\big]
//!   {}+ \sum_{k=k^*}^{n} I_{J_k}\ddot\theta_k\\\\
//!  &- \sum_{k=k^*}^{n-1} l_k\sum_{i=1}^{k} m_i l_{C_i}\big[\ddot\theta_i\cos(\theta_k-\theta_i-\varepsilon_{C_i}) + \dot\theta_i^2\sin(\theta_k-\theta_i-\varepsilon_{C_i})\big]\end{aligned}$$
//!
//! **Appendix A** — Eqs. (13) and (23) written out for `n = 2` and `n = 3`
//! ([`appendix_a_two_link`], [`appendix_a_three_link`]), e.g.
//! $$\tau_2 = m_2 g l_{C_2}\cos(\theta_2+\varepsilon_{C_2}) - R_2 l_{R_2}\sin(\gamma_{R_2}-\varepsilon_{R_2})
//!   {}+ m_2 l_{C_2} l_1\big[\ddot\theta_1\cos(\theta_2+\varepsilon_{C_2}-\theta_1) + \dot\theta_1^2\sin(\theta_2+\varepsilon_{C_2}-\theta_1)\big]
//!   {}+ I_{J_2}\ddot\theta_2 ,$$
//! and, for slender rods in relative joint angles $\alpha$ ($\theta_k = \sum_{i\le k}\alpha_i$),
//! the joint-space equations they reduce to ([`textbook_two_link`], [`textbook_three_link`]):
//! $$\tau_2 = [I_2 + m_2(c_2^2 + l_1c_2\cos\alpha_2)]\ddot\alpha_1 + (I_2 + m_2c_2^2)\ddot\alpha_2
//!   {}+ m_2 l_1 c_2\sin\alpha_2\\,\dot\alpha_1^2 + m_2 g c_2\cos(\alpha_1+\alpha_2).$$

use nalgebra::Vector2;

use crate::error::{Error, Extent, Result};
use crate::inputs::{Inputs, PointFrame};
use crate::model::{Chain, COINCIDENT_TOLERANCE};

/// A plane vector, world frame.
pub type V2 = Vector2<f64>;

/// `(a × b) · k̂`.
fn cross(a: V2, b: V2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `k̂ × a`.
fn k_cross(a: V2) -> V2 {
    V2::new(-a.y, a.x)
}

fn sq(x: f64) -> f64 {
    x * x
}

/// Kronecker delta `δ_{a,b}` as a number.
fn delta(a: isize, b: isize) -> f64 {
    if a == b {
        1.0
    } else {
        0.0
    }
}

/// The indices `lo..=hi` of a printed sum `Σ_{lo}^{hi}`; empty when `hi < lo`.
fn idx(lo: isize, hi: isize) -> std::ops::Range<usize> {
    if hi < lo {
        return 0..0;
    }
    debug_assert!(lo >= 0, "a printed sum starts at a negative index without its guard");
    lo as usize..hi as usize + 1
}

/// A body index as a signed index, for index arithmetic.
fn z(i: usize) -> isize {
    i as isize
}

/// One sample's inputs, the per-sample slices of [`Inputs`]. Optional inputs default to zero;
/// contact points default to the model's.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Sample number, only used in error messages.
    pub index: usize,
    /// `n` absolute link angles θ_1..θ_n, rad.
    pub theta: &'a [f64],
    /// `n` angular velocities, rad/s.
    pub theta_dot: &'a [f64],
    /// `n` angular accelerations, rad/s².
    pub theta_ddot: &'a [f64],
    /// `M` muscle tensions, N (≥ 0).
    pub muscle_forces: Option<&'a [f64]>,
    /// `C × 2` contact forces, world frame, N.
    pub contact_forces: Option<&'a [f64]>,
    /// `C × 2` contact points, m, in `contact_point_frame`.
    pub contact_points: Option<&'a [f64]>,
    /// Frame of `contact_points`.
    pub contact_point_frame: PointFrame,
    /// `C` free moments, N·m, counter-clockwise positive.
    pub contact_moments: Option<&'a [f64]>,
    /// World-frame acceleration of `J_1` (2 values), m/s².
    pub base_acceleration: Option<&'a [f64]>,
}

impl<'a> Sample<'a> {
    /// Kinematics only; every load zero.
    pub fn new(theta: &'a [f64], theta_dot: &'a [f64], theta_ddot: &'a [f64]) -> Self {
        Sample {
            index: 0,
            theta,
            theta_dot,
            theta_ddot,
            muscle_forces: None,
            contact_forces: None,
            contact_points: None,
            contact_point_frame: PointFrame::Link,
            contact_moments: None,
            base_acceleration: None,
        }
    }

    /// Sample `s` of a batch: the per-sample slices of every input given.
    pub fn from_batch(chain: &Chain, inputs: &Inputs<'a>, s: usize) -> Result<Self> {
        let big_n = inputs.n_samples(chain)?;
        if s >= big_n {
            return Err(Error::InvalidOption {
                argument: "sample".into(),
                expected: format!("a sample index below {big_n}"),
                found: format!("{s}"),
            });
        }
        fn row<'b>(argument: &str, v: &'b [f64], s: usize, per: usize) -> Result<&'b [f64]> {
            v.get(s * per..(s + 1) * per).ok_or_else(|| {
                Error::shape(argument, Extent::Values((s + 1) * per), Extent::Values(v.len()), "at least")
            })
        }
        let (n, m, c) = (chain.n_links(), chain.n_muscles(), chain.n_contacts());
        let opt = |argument: &str, v: Option<&'a [f64]>, per: usize| v.map(|v| row(argument, v, s, per)).transpose();
        Ok(Sample {
            index: s,
            theta: row("theta", inputs.theta, s, n)?,
            theta_dot: row("theta_dot", inputs.theta_dot, s, n)?,
            theta_ddot: row("theta_ddot", inputs.theta_ddot.unwrap_or_default(), s, n)?,
            muscle_forces: opt("muscle_forces", inputs.muscle_forces, m)?,
            contact_forces: opt("contact_forces", inputs.contact_forces, 2 * c)?,
            contact_points: opt("contact_points", inputs.contact_points, 2 * c)?,
            contact_point_frame: inputs.contact_point_frame,
            contact_moments: opt("contact_moments", inputs.contact_moments, c)?,
            base_acceleration: opt("base_acceleration", inputs.base_acceleration, 2)?,
        })
    }
}

/// One contact force in the paper's quantities, relative to its body `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLoad {
    /// Position of the contact in the model.
    pub index: usize,
    /// `R⃗`, world frame, N.
    pub r: V2,
    /// `R = |R⃗|`.
    pub r_mag: f64,
    /// `P_R`, the application point, world frame.
    pub point: V2,
    /// `l_R = |J_i P_R|`.
    pub l_r: f64,
    /// `ε_R`, angle of `J_i P_R` from `û_i`.
    pub eps_r: f64,
    /// `γ_R`, angle of `R⃗` from `û_i`.
    pub gamma_r: f64,
    /// Free moment (pure couple) `C`, N·m.
    pub free_moment: f64,
}

/// One muscle's end forces, ordered proximal body `j1` < distal body `j2`.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleLoad {
    /// Proximal body `j_1`.
    pub j1: usize,
    /// Distal body `j_2`.
    pub j2: usize,
    /// `P^m_{j1 j2}`, attachment on `j1`, world frame.
    pub p_j1: V2,
    /// `P^m_{j2 j1}`, attachment on `j2`, world frame.
    pub p_j2: V2,
    /// Tension `T`, N.
    pub tension: f64,
    /// `F⃗^m_{j2 j1}`, the force on the distal body `j2` (toward `P^m_{j1 j2}`).
    pub f_j2j1: V2,
    /// `F⃗^m_{j1 j2} = −F⃗^m_{j2 j1}`, the force on the proximal body `j1`.
    pub f_j1j2: V2,
}

/// Everything the equations read for one sample, in the paper's symbols. Per-body vectors
/// have `n + 1` entries, index 0 being the base.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Number of links `n`.
    pub n: usize,
    /// `l_i` (`l_0 = 0`).
    pub l: Vec<f64>,
    /// Absolute angles `θ_i` (`θ_0 = 0`).
    pub theta: Vec<f64>,
    /// `θ̇_i` (`θ̇_0 = 0`).
    pub theta_dot: Vec<f64>,
    /// `θ̈_i` (`θ̈_0 = 0`).
    pub theta_ddot: Vec<f64>,
    /// `m_i` (`m_0` the base mass).
    pub m: Vec<f64>,
    /// `l_{C_i} = |J_i C_i|` (the base's from `J_1`; it enters nothing).
    pub l_c: Vec<f64>,
    /// `ε_{C_i}`, angle of `J_i C_i` from `û_i`.
    pub eps_c: Vec<f64>,
    /// `I_{C_i}` (`I_{C_0} = 0`).
    pub i_c: Vec<f64>,
    /// `I_{J_i} = I_{C_i} + m_i l_{C_i}²`.
    pub i_j: Vec<f64>,
    /// Effective gravity `g⃗` = chain gravity − base acceleration.
    pub g: V2,
    /// `|g⃗|`.
    pub g_mag: f64,
    /// `γ_g`, direction angle of `g⃗` from the world X axis (−π/2 for standard gravity).
    pub gamma_g: f64,
    /// Joint centres `J_0..=J_{n+1}`, world frame (`J_0 = J_1 = 0`).
    pub joints: Vec<V2>,
    /// Contact loads grouped by body (`contacts[i]` are those on body `i`).
    pub contacts: Vec<Vec<ContactLoad>>,
    /// Muscle forces, in model order.
    pub muscles: Vec<MuscleLoad>,
}

impl State {
    /// The state of one sample of `chain`.
    ///
    /// Errors: an input slice of the wrong length ([`Error::Shape`]), a negative tension
    /// ([`Error::NegativeTension`]), a muscle with positive tension whose attachment points
    /// coincide ([`Error::CoincidentAttachments`]). Non-finite inputs give non-finite results.
    pub fn new(chain: &Chain, sample: &Sample<'_>) -> Result<State> {
        let n = chain.n_links();
        let (nm, nc) = (chain.n_muscles(), chain.n_contacts());
        let check = |argument: &str, v: Option<&[f64]>, len: usize| -> Result<()> {
            match v {
                Some(v) if v.len() != len => {
                    Err(Error::shape(argument, Extent::Values(len), Extent::Values(v.len()), "one sample"))
                }
                _ => Ok(()),
            }
        };
        check("theta", Some(sample.theta), n)?;
        check("theta_dot", Some(sample.theta_dot), n)?;
        check("theta_ddot", Some(sample.theta_ddot), n)?;
        check("muscle_forces", sample.muscle_forces, nm)?;
        check("contact_forces", sample.contact_forces, 2 * nc)?;
        check("contact_points", sample.contact_points, 2 * nc)?;
        check("contact_moments", sample.contact_moments, nc)?;
        check("base_acceleration", sample.base_acceleration, 2)?;

        let with_base = |v: &[f64]| -> Vec<f64> { std::iter::once(0.0).chain(v.iter().copied()).collect() };
        let theta = with_base(sample.theta);
        let theta_dot = with_base(sample.theta_dot);
        let theta_ddot = with_base(sample.theta_ddot);
        let l = chain.lengths().to_vec();
        let m = chain.masses().to_vec();
        let l_c: Vec<f64> = chain.coms().iter().map(|c| c[0].hypot(c[1])).collect();
        let eps_c: Vec<f64> = chain.coms().iter().map(|c| c[1].atan2(c[0])).collect();
        let i_c = chain.inertias().to_vec();
        let i_j: Vec<f64> = (0..=n).map(|i| i_c[i] + m[i] * sq(l_c[i])).collect();
        let mut g = V2::new(chain.gravity()[0], chain.gravity()[1]);
        if let Some(a) = sample.base_acceleration {
            g -= V2::new(a[0], a[1]);
        }

        // J_1 = 0, J_{i+1} = J_i + l_i û_i; J_0 = J_1 (l_0 = 0).
        let mut joints = vec![V2::zeros(); n + 2];
        for i in 1..=n {
            joints[i + 1] = joints[i] + l[i] * V2::new(theta[i].cos(), theta[i].sin());
        }

        let mut state = State {
            n,
            l,
            theta,
            theta_dot,
            theta_ddot,
            m,
            l_c,
            eps_c,
            i_c,
            i_j,
            g,
            g_mag: g.norm(),
            gamma_g: g.y.atan2(g.x),
            joints,
            contacts: vec![Vec::new(); n + 1],
            muscles: Vec::with_capacity(nm),
        };

        for c in 0..nc {
            let b = chain.contact_bodies()[c];
            let r = sample.contact_forces.map_or(V2::zeros(), |f| V2::new(f[2 * c], f[2 * c + 1]));
            let free_moment = sample.contact_moments.map_or(0.0, |mm| mm[c]);
            let point = match sample.contact_points {
                Some(p) => {
                    let q = [p[2 * c], p[2 * c + 1]];
                    match sample.contact_point_frame {
                        PointFrame::Link => state.world(b, q),
                        PointFrame::World => V2::new(q[0], q[1]),
                    }
                }
                None => state.world(b, chain.contact_points()[c]),
            };
            let (u, w) = (state.u(b), state.w(b));
            let d = point - state.joints[b];
            state.contacts[b].push(ContactLoad {
                index: c,
                r,
                r_mag: r.norm(),
                point,
                l_r: d.norm(),
                eps_r: d.dot(&w).atan2(d.dot(&u)),
                gamma_r: r.dot(&w).atan2(r.dot(&u)),
                free_moment,
            });
        }

        for (mi, mu) in chain.muscles().iter().enumerate() {
            let tension = sample.muscle_forces.map_or(0.0, |t| t[mi]);
            if tension < 0.0 {
                return Err(Error::NegativeTension {
                    sample: sample.index,
                    muscle: mi,
                    name: chain.muscle_names()[mi].to_owned(),
                    found: tension,
                });
            }
            let p_j1 = state.world(mu.proximal, mu.proximal_point);
            let p_j2 = state.world(mu.distal, mu.distal_point);
            let d = p_j1 - p_j2;
            let len = d.norm();
            let f_j2j1 = if tension == 0.0 {
                V2::zeros()
            } else if len <= COINCIDENT_TOLERANCE {
                return Err(Error::CoincidentAttachments {
                    sample: sample.index,
                    muscle: mi,
                    name: chain.muscle_names()[mi].to_owned(),
                    distance: len,
                    tolerance: COINCIDENT_TOLERANCE,
                });
            } else {
                d * (tension / len)
            };
            state.muscles.push(MuscleLoad {
                j1: mu.proximal,
                j2: mu.distal,
                p_j1,
                p_j2,
                tension,
                f_j2j1,
                f_j1j2: -f_j2j1,
            });
        }
        Ok(state)
    }

    /// `n_s`, the bound on the muscle spans used in the sums: `n`.
    pub fn n_s(&self) -> usize {
        self.n
    }
    /// `û_i = (cos θ_i, sin θ_i)` (`û_0` is the world X axis).
    pub fn u(&self, i: usize) -> V2 {
        V2::new(self.theta[i].cos(), self.theta[i].sin())
    }
    /// `ŵ_i = k̂ × û_i`.
    pub fn w(&self, i: usize) -> V2 {
        k_cross(self.u(i))
    }
    /// `û_{C_i} = (cos(θ_i + ε_{C_i}), sin(θ_i + ε_{C_i}))`.
    pub fn u_c(&self, i: usize) -> V2 {
        let a = self.theta[i] + self.eps_c[i];
        V2::new(a.cos(), a.sin())
    }
    /// `ŵ_{C_i} = k̂ × û_{C_i}`.
    pub fn w_c(&self, i: usize) -> V2 {
        k_cross(self.u_c(i))
    }
    /// `J_i`, world frame, `i = 0..=n+1`.
    pub fn joint(&self, i: usize) -> V2 {
        self.joints[i]
    }
    /// World position of the point `p` given in body `b`'s frame (world frame for the base).
    pub fn world(&self, b: usize, p: [f64; 2]) -> V2 {
        if b == 0 {
            V2::new(p[0], p[1])
        } else {
            self.joints[b] + p[0] * self.u(b) + p[1] * self.w(b)
        }
    }
    /// `C_i`, world frame: `J_i + l_{C_i} û_{C_i}` (links only).
    pub fn com(&self, i: usize) -> V2 {
        self.joints[i] + self.l_c[i] * self.u_c(i)
    }
    /// The paper's `g cos φ` for a gravity vector: `−|g⃗| sin(γ_g − φ)`.
    pub fn g_cos(&self, phi: f64) -> f64 {
        -self.g_mag * (self.gamma_g - phi).sin()
    }
    /// `a⃗_{J_{i+1}} − a⃗_{J_i} = θ̈_i l_i ŵ_i − θ̇_i² l_i û_i`.
    pub fn a_link(&self, i: usize) -> V2 {
        self.theta_ddot[i] * self.l[i] * self.w(i) - sq(self.theta_dot[i]) * self.l[i] * self.u(i)
    }
    /// `a⃗_{C_i} − a⃗_{J_i} = θ̈_i l_{C_i} ŵ_{C_i} − θ̇_i² l_{C_i} û_{C_i}`.
    pub fn a_com(&self, i: usize) -> V2 {
        self.theta_ddot[i] * self.l_c[i] * self.w_c(i) - sq(self.theta_dot[i]) * self.l_c[i] * self.u_c(i)
    }
    /// `Σ_{j=lo}^{hi} m_j`.
    pub fn mass_sum(&self, lo: isize, hi: isize) -> f64 {
        idx(lo, hi).map(|j| self.m[j]).sum()
    }
    /// `R⃗_i`: the sum of the contact forces on body `i`.
    pub fn r(&self, i: usize) -> V2 {
        self.contacts[i].iter().map(|c| c.r).sum()
    }
    /// `C_i`: the sum of the free moments on body `i`.
    pub fn free_moment(&self, i: usize) -> f64 {
        self.contacts[i].iter().map(|c| c.free_moment).sum()
    }
    /// `R_k l_{R_k} sin(γ_{R_k} − ε_{R_k})`, summed over the contacts on link `k`: the
    /// moment of its contact forces about `J_k`.
    pub fn r_own_moment(&self, k: usize) -> f64 {
        self.contacts[k].iter().map(|c| c.r_mag * c.l_r * (c.gamma_r - c.eps_r).sin()).sum()
    }
    /// `R_i l_k sin(γ_{R_i} + θ_i − θ_k)`, summed over the contacts on body `i`: the moment
    /// of its contact forces, moved to `J_{k+1}`, about `J_k`.
    pub fn r_lever_moment(&self, i: usize, k: usize) -> f64 {
        self.contacts[i].iter().map(|c| c.r_mag * self.l[k] * (c.gamma_r + self.theta[i] - self.theta[k]).sin()).sum()
    }
    /// `Σ_m F⃗^m_{a b}`: the forces on body `a` of the muscles joining bodies `a` and `b`.
    pub fn pair_force(&self, a: usize, b: usize) -> V2 {
        let mut f = V2::zeros();
        for mu in &self.muscles {
            if (mu.j2, mu.j1) == (a, b) {
                f += mu.f_j2j1;
            } else if (mu.j1, mu.j2) == (a, b) {
                f += mu.f_j1j2;
            }
        }
        f
    }
    /// `Σ_m (Q P^m_{a b} × F⃗^m_{a b}) · k̂`: the moment about the point `q` of the forces on
    /// body `a` of the muscles joining bodies `a` and `b`.
    pub fn pair_moment(&self, a: usize, b: usize, q: V2) -> f64 {
        let mut t = 0.0;
        for mu in &self.muscles {
            if (mu.j2, mu.j1) == (a, b) {
                t += cross(mu.p_j2 - q, mu.f_j2j1);
            } else if (mu.j1, mu.j2) == (a, b) {
                t += cross(mu.p_j1 - q, mu.f_j1j2);
            }
        }
        t
    }
}

/// Eq. (2): `Φ_{k,k+1}` from the force equations of links `k+1..n`, `k = 0..n−1`, with the
/// accelerations of Eq. (5).
pub fn eq02(s: &State, k: usize) -> V2 {
    let (n, ns, k) = (z(s.n), z(s.n_s()), z(k));
    let mut phi = V2::zeros();
    for i in idx(k + 1, n) {
        phi += s.m[i] * s.g + s.r(i);
    }
    for i in idx(k + 1, n) {
        phi -= s.m[i] * eq05(s, i);
    }
    for j2 in idx(k + 1, (k + ns).min(n)) {
        for j1 in idx((z(j2) - ns).max(0), k) {
            phi += s.pair_force(j2, j1);
        }
    }
    phi
}

/// Eq. (3): `Φ_{k,k+1}` from the force equations of bodies `0..k`, `k = 0..n−1`, with the
/// accelerations of Eq. (5).
pub fn eq03(s: &State, k: usize) -> V2 {
    let (n, ns, k) = (z(s.n), z(s.n_s()), z(k));
    let mut phi = V2::zeros();
    for i in idx(0, k) {
        phi -= s.m[i] * s.g + s.r(i);
    }
    for i in idx(0, k) {
        phi += s.m[i] * eq05(s, i);
    }
    for j2 in idx(k + 1, (k + ns).min(n)) {
        for j1 in idx((z(j2) - ns).max(0), k) {
            phi += s.pair_force(j2, j1);
        }
    }
    phi
}

/// Eq. (4), as its residual: `E = Σ_{i=0}^{n} (m_i g⃗ + R⃗_i) − Σ_{i=0}^{n} m_i a⃗_{C_i}`. Zero
/// when the base load is the one the whole system's force balance requires.
pub fn eq04_residual(s: &State) -> V2 {
    let n = z(s.n);
    let mut e = V2::zeros();
    for i in idx(0, n) {
        e += s.m[i] * s.g + s.r(i);
    }
    for i in idx(0, n) {
        e -= s.m[i] * eq05(s, i);
    }
    e
}

/// Eq. (5): `a⃗_{C_i}`, `i = 0..n` (zero for the base), relative to the base frame.
pub fn eq05(s: &State, i: usize) -> V2 {
    let mut a = V2::zeros();
    for j in idx(0, z(i) - 1) {
        a += s.theta_ddot[j] * s.l[j] * s.w(j) - sq(s.theta_dot[j]) * s.l[j] * s.u(j);
    }
    a + (s.theta_ddot[i] * s.l_c[i] * s.w_c(i) - sq(s.theta_dot[i]) * s.l_c[i] * s.u_c(i))
}

/// Eq. (6): `Σ_{i=k+1}^{n} m_i a⃗_{C_i}` in closed form, `k = 0..n−1`.
pub fn eq06(s: &State, k: usize) -> V2 {
    let (n, k) = (z(s.n), z(k));
    let mut first = V2::zeros();
    for i in idx(0, k) {
        first += s.a_link(i);
    }
    let mut second = V2::zeros();
    for i in idx(k + 1, n - 1) {
        second += s.mass_sum(z(i) + 1, n) * s.a_link(i);
    }
    let mut third = V2::zeros();
    for i in idx(k + 1, n) {
        third += s.m[i] * s.a_com(i);
    }
    s.mass_sum(k + 1, n) * first + (1.0 - delta(k, n - 1)) * second + third
}

/// Eq. (7): `Σ_{i=0}^{k} m_i a⃗_{C_i}` in closed form, `k = 1..n` (zero at `k = 0`).
pub fn eq07(s: &State, k: usize) -> V2 {
    let k = z(k);
    let mut first = V2::zeros();
    for i in idx(0, k - 1) {
        first += s.mass_sum(z(i) + 1, k) * s.a_link(i);
    }
    let mut second = V2::zeros();
    for i in idx(1, k) {
        second += s.m[i] * s.a_com(i);
    }
    first + second
}

/// Eq. (8), first line: `Φ_{0,1} = −m_0 g⃗ − R⃗_0 + Σ_{j=1}^{n_s} Σ_m F⃗^m_{j0}`, the force
/// equation of the base.
pub fn eq08_base_form(s: &State) -> V2 {
    let (n, ns) = (z(s.n), z(s.n_s()));
    let mut phi = -s.m[0] * s.g - s.r(0);
    for j in idx(1, ns.min(n)) {
        phi += s.pair_force(j, 0);
    }
    phi
}

/// Eq. (8), second line: `Φ_{0,1}` from the links' loads and motion.
pub fn eq08(s: &State) -> V2 {
    let (n, ns) = (z(s.n), z(s.n_s()));
    let mut phi = V2::zeros();
    for i in idx(1, n) {
        phi += s.m[i] * s.g + s.r(i);
    }
    for j in idx(1, ns.min(n)) {
        phi += s.pair_force(j, 0);
    }
    for i in idx(1, n - 1) {
        phi -= s.mass_sum(z(i) + 1, n) * s.a_link(i);
    }
    for i in idx(1, n) {
        phi -= s.m[i] * s.a_com(i);
    }
    phi
}

/// Eq. (9): `Φ_{k,k+1}`, the force on body `k` exerted by link `k+1` at `J_{k+1}`, from the
/// loads on the distal links `k+1..n`; `k = 0..n−1`.
pub fn eq09(s: &State, k: usize) -> V2 {
    let (n, ns, k) = (z(s.n), z(s.n_s()), z(k));
    let mut phi = V2::zeros();
    for i in idx(k + 1, n) {
        phi += s.m[i] * s.g + s.r(i);
    }
    for j2 in idx(k + 1, (k + ns).min(n)) {
        for j1 in idx((z(j2) - ns).max(0), k) {
            phi += s.pair_force(j2, j1);
        }
    }
    let mut first = V2::zeros();
    for i in idx(0, k) {
        first += s.theta_ddot[i] * s.l[i] * s.w(i) - sq(s.theta_dot[i]) * s.l[i] * s.u(i);
    }
    phi -= s.mass_sum(k + 1, n) * first;
    let mut second = V2::zeros();
    for i in idx(k + 1, n - 1) {
        second += s.mass_sum(z(i) + 1, n) * (s.theta_ddot[i] * s.l[i] * s.w(i) - sq(s.theta_dot[i]) * s.l[i] * s.u(i));
    }
    phi -= (1.0 - delta(k, n - 1)) * second;
    for i in idx(k + 1, n) {
        phi -= s.m[i] * (s.theta_ddot[i] * s.l_c[i] * s.w_c(i) - sq(s.theta_dot[i]) * s.l_c[i] * s.u_c(i));
    }
    phi
}

/// Eq. (10): `Φ_{k,k+1}` from the loads on the proximal bodies `0..k` (the base included);
/// `k = 0..n−1`.
pub fn eq10(s: &State, k: usize) -> V2 {
    let (n, ns, k) = (z(s.n), z(s.n_s()), z(k));
    let mut phi = V2::zeros();
    for i in idx(0, k) {
        phi -= s.m[i] * s.g + s.r(i);
    }
    for j2 in idx(k + 1, (k + ns).min(n)) {
        for j1 in idx((z(j2) - ns).max(0), k) {
            phi += s.pair_force(j2, j1);
        }
    }
    for i in idx(0, k - 1) {
        phi += s.mass_sum(z(i) + 1, k) * (s.theta_ddot[i] * s.l[i] * s.w(i) - sq(s.theta_dot[i]) * s.l[i] * s.u(i));
    }
    for i in idx(1, k) {
        phi += s.m[i] * (s.theta_ddot[i] * s.l_c[i] * s.w_c(i) - sq(s.theta_dot[i]) * s.l_c[i] * s.u_c(i));
    }
    phi
}

/// Eq. (11), first line: `Φ_{n−1,n}` from the loads on link `n`.
pub fn eq11_distal(s: &State) -> V2 {
    let (n, ns) = (z(s.n), z(s.n_s()));
    let nn = s.n;
    let mut phi = s.m[nn] * s.g + s.r(nn);
    for j in idx((n - ns).max(0), n - 1) {
        phi += s.pair_force(nn, j);
    }
    let mut sum = V2::zeros();
    for i in idx(0, n - 1) {
        sum += s.a_link(i);
    }
    phi -= s.m[nn] * sum;
    phi -= s.m[nn] * s.a_com(nn);
    phi
}

/// Eq. (11), second line: `Φ_{n−1,n}` from the loads on bodies `0..n−1`.
pub fn eq11_proximal(s: &State) -> V2 {
    let (n, ns) = (z(s.n), z(s.n_s()));
    let nn = s.n;
    let mut phi = V2::zeros();
    for i in idx(0, n - 1) {
        phi -= s.m[i] * s.g + s.r(i);
    }
    for j in idx((n - ns).max(0), n - 1) {
        phi += s.pair_force(nn, j);
    }
    for i in idx(0, n - 2) {
        phi += s.mass_sum(z(i) + 1, n - 1) * s.a_link(i);
    }
    for i in idx(1, n - 1) {
        phi += s.m[i] * s.a_com(i);
    }
    phi
}

/// Eq. (12): `F⃗^M_{k,k+1}`, the resultant on their distal ends of the muscles spanning joint
/// `k+1`; `k = 0..n−1`.
pub fn eq12(s: &State, k: usize) -> V2 {
    let (n, ns, k) = (z(s.n), z(s.n_s()), z(k));
    let mut f = V2::zeros();
    for j2 in idx(k + 1, (k + ns).min(n)) {
        for j1 in idx((z(j2) - ns).max(0), k) {
            f += s.pair_force(j2, j1);
        }
    }
    f
}

/// Eq. (13), left-hand side: `Σ_{j=n−n_s}^{n−1} (Σ_m J_n P^m_{nj} × F⃗^m_{nj}) · k̂`, the
/// moment about `J_n` of the given muscle forces on link `n`.
pub fn eq13_muscle_side(s: &State) -> f64 {
    let (n, ns) = (z(s.n), z(s.n_s()));
    let mut tau = 0.0;
    for j in idx((n - ns).max(0), n - 1) {
        tau += s.pair_moment(s.n, j, s.joint(s.n));
    }
    tau
}

/// Eq. (13), solved for the required `τ_n`: the moment about `J_n` that the muscles spanning
/// joint `n` must exert on link `n`.
pub fn eq13(s: &State) -> f64 {
    let nn = s.n;
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let mut tau = s.m[nn] * s.l_c[nn] * s.g_cos(th[nn] + s.eps_c[nn]) - s.r_own_moment(nn) - s.free_moment(nn);
    tau += s.i_j[nn] * thdd[nn];
    let mut sum = 0.0;
    for i in idx(1, z(nn) - 1) {
        let a = th[nn] + s.eps_c[nn] - th[i];
        sum += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    tau + s.m[nn] * s.l_c[nn] * sum
}

/// Eq. (17): `(J_k C_k × m_k a⃗_{C_k}) · k̂`, `k = 1..n`.
pub fn eq17(s: &State, k: usize) -> f64 {
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let mut sum = 0.0;
    for i in idx(0, z(k) - 1) {
        let a = th[k] + s.eps_c[k] - th[i];
        sum += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    s.m[k] * s.l_c[k] * sum + s.m[k] * sq(s.l_c[k]) * thdd[k]
}

/// Eq. (18): `(J_k J_{k+1} × Σ_{i=k+1}^{n} m_i a⃗_{C_i}) · k̂`, `k = 1..n−1`.
pub fn eq18(s: &State, k: usize) -> f64 {
    let (n, kk) = (z(s.n), z(k));
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let mut first = 0.0;
    for i in idx(0, kk - 1) {
        let a = th[k] - th[i];
        first += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    let mut t = s.l[k] * s.mass_sum(kk + 1, n) * first + s.mass_sum(kk + 1, n) * sq(s.l[k]) * thdd[k];
    let mut third = 0.0;
    for i in idx(kk + 1, n - 1) {
        let a = th[i] - th[k];
        third += s.mass_sum(z(i) + 1, n) * s.l[i] * (thdd[i] * a.cos() - sq(thd[i]) * a.sin());
    }
    t += (1.0 - delta(kk, n - 1)) * s.l[k] * third;
    let mut fourth = 0.0;
    for i in idx(kk + 1, n) {
        let a = th[i] + s.eps_c[i] - th[k];
        fourth += s.m[i] * s.l_c[i] * (thdd[i] * a.cos() - sq(thd[i]) * a.sin());
    }
    t + s.l[k] * fourth
}

/// Eq. (19): `(J_k J_{k+1} × Σ_{i=0}^{k} m_i a⃗_{C_i}) · k̂`, `k = 1..n`.
pub fn eq19(s: &State, k: usize) -> f64 {
    let kk = z(k);
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let mut first = 0.0;
    for i in idx(0, kk - 1) {
        let a = th[k] - th[i];
        first += s.mass_sum(z(i) + 1, kk) * s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    let mut second = 0.0;
    for i in idx(1, kk) {
        let a = th[k] - th[i] - s.eps_c[i];
        second += s.m[i] * s.l_c[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    s.l[k] * first + s.l[k] * second
}

/// Eq. (20), solved for `τ_k − τ_{k+1}` (the printed "τ_{k+1}" is `−τ_{k+1}`), with the
/// distal force sums; printed for `k = 1..n−1`; at `k = n` it is Eq. (13).
pub fn eq20(s: &State, k: usize) -> f64 {
    let (n, kk) = (z(s.n), z(k));
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    // The terms moved from the left-hand side.
    let mut d = s.m[k] * s.l_c[k] * s.g_cos(th[k] + s.eps_c[k]) - s.r_own_moment(k) - s.free_moment(k);
    for i in idx(kk + 1, n) {
        d += s.m[i] * s.l[k] * s.g_cos(th[k]) - s.r_lever_moment(i, k);
    }
    // The printed right-hand side.
    let mut sum = 0.0;
    for i in idx(0, kk - 1) {
        let a = th[k] + s.eps_c[k] - th[i];
        sum += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    d += s.m[k] * s.l_c[k] * sum;
    let mut sum = 0.0;
    for i in idx(0, kk - 1) {
        let a = th[k] - th[i];
        sum += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    d += s.l[k] * s.mass_sum(kk + 1, n) * sum;
    d += (s.i_j[k] + s.mass_sum(kk + 1, n) * sq(s.l[k])) * thdd[k];
    let mut sum = 0.0;
    for i in idx(kk + 1, n - 1) {
        let a = th[i] - th[k];
        sum += s.mass_sum(z(i) + 1, n) * s.l[i] * (thdd[i] * a.cos() - sq(thd[i]) * a.sin());
    }
    d += (1.0 - delta(kk, n - 1)) * s.l[k] * sum;
    let mut sum = 0.0;
    for i in idx(kk + 1, n) {
        let a = th[i] + s.eps_c[i] - th[k];
        sum += s.m[i] * s.l_c[i] * (thdd[i] * a.cos() - sq(thd[i]) * a.sin());
    }
    d + s.l[k] * sum
}

/// Eq. (21), solved for `τ_k − τ_{k+1}`, with the proximal force sums; printed for
/// `k = 1..n−1`; at `k = n` it exceeds Eq. (13) by `(J_n J_{n+1} × E) · k̂`.
pub fn eq21(s: &State, k: usize) -> f64 {
    let kk = z(k);
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let mut d = s.m[k] * s.l_c[k] * s.g_cos(th[k] + s.eps_c[k]) - s.r_own_moment(k) - s.free_moment(k);
    for i in idx(0, kk) {
        d -= s.m[i] * s.l[k] * s.g_cos(th[k]) - s.r_lever_moment(i, k);
    }
    let mut sum = 0.0;
    for i in idx(0, kk - 1) {
        let a = th[k] + s.eps_c[k] - th[i];
        sum += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    d += s.m[k] * s.l_c[k] * sum;
    let mut sum = 0.0;
    for i in idx(0, kk - 1) {
        let a = th[k] - th[i];
        sum += s.mass_sum(z(i) + 1, kk) * s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    d -= s.l[k] * sum;
    d += s.i_j[k] * thdd[k];
    let mut sum = 0.0;
    for i in idx(1, kk) {
        let a = th[k] - th[i] - s.eps_c[i];
        sum += s.m[i] * s.l_c[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
    }
    d - s.l[k] * sum
}

/// Eq. (22): `τ_k` produced by the given muscle forces, the moment about `J_k` of the forces
/// on their distal ends of the muscles spanning joint `k`; `k = 1..n`.
pub fn eq22(s: &State, k: usize) -> f64 {
    let (n, ns, kk) = (z(s.n), z(s.n_s()), z(k));
    let jk = s.joint(k);
    let mut tau = 0.0;
    for j2 in idx(kk, (kk + ns - 1).min(n)) {
        for j1 in idx((z(j2) - ns).max(0), kk - 1) {
            tau += s.pair_moment(j2, j1, jk);
        }
    }
    tau
}

/// Eq. (23): the required `τ_{k*}` from the loads on links `k*..n` (distal data); `k* = 1..n`.
pub fn eq23(s: &State, k_star: usize) -> f64 {
    let (n, ks) = (z(s.n), z(k_star));
    let nn = s.n;
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let mut tau = 0.0;
    for k in idx(ks, n) {
        tau += s.m[k] * s.l_c[k] * s.g_cos(th[k] + s.eps_c[k]) - s.r_own_moment(k) - s.free_moment(k);
    }
    for k in idx(ks, n - 1) {
        for i in idx(z(k) + 1, n) {
            tau += s.m[i] * s.l[k] * s.g_cos(th[k]) - s.r_lever_moment(i, k);
        }
    }
    for k in idx(ks, n) {
        let mut sum = 0.0;
        for i in idx(0, z(k) - 1) {
            let a = th[k] + s.eps_c[k] - th[i];
            sum += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
        }
        tau += s.m[k] * s.l_c[k] * sum;
    }
    for k in idx(ks, n - 1) {
        let mut sum = 0.0;
        for i in idx(0, z(k) - 1) {
            let a = th[k] - th[i];
            sum += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
        }
        tau += s.l[k] * s.mass_sum(z(k) + 1, n) * sum;
    }
    for k in idx(ks, n - 1) {
        tau += (s.i_j[k] + s.mass_sum(z(k) + 1, n) * sq(s.l[k])) * thdd[k];
    }
    tau += s.i_j[nn] * thdd[nn];
    for k in idx(ks, n - 1) {
        let mut sum = 0.0;
        for i in idx(z(k) + 1, n - 1) {
            let a = th[i] - th[k];
            sum += s.mass_sum(z(i) + 1, n) * s.l[i] * (thdd[i] * a.cos() - sq(thd[i]) * a.sin());
        }
        tau += (1.0 - delta(z(k), n - 1)) * s.l[k] * sum;
    }
    for k in idx(ks, n - 1) {
        let mut sum = 0.0;
        for i in idx(z(k) + 1, n) {
            let a = th[i] + s.eps_c[i] - th[k];
            sum += s.m[i] * s.l_c[i] * (thdd[i] * a.cos() - sq(thd[i]) * a.sin());
        }
        tau += s.l[k] * sum;
    }
    tau
}

/// Eq. (24): the required `τ_{k*}` with the proximal force sums (base load included) and the
/// distal moment sums; `k* = 1..n`.
pub fn eq24(s: &State, k_star: usize) -> f64 {
    let (n, ks) = (z(s.n), z(k_star));
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let mut tau = 0.0;
    for k in idx(ks, n) {
        tau += s.m[k] * s.l_c[k] * s.g_cos(th[k] + s.eps_c[k]) - s.r_own_moment(k) - s.free_moment(k);
    }
    for k in idx(ks, n - 1) {
        for i in idx(0, z(k)) {
            tau -= s.m[i] * s.l[k] * s.g_cos(th[k]) - s.r_lever_moment(i, k);
        }
    }
    for k in idx(ks, n) {
        let mut sum = 0.0;
        for i in idx(0, z(k) - 1) {
            let a = th[k] + s.eps_c[k] - th[i];
            sum += s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
        }
        tau += s.m[k] * s.l_c[k] * sum;
    }
    for k in idx(ks, n - 1) {
        let mut sum = 0.0;
        for i in idx(0, z(k) - 1) {
            let a = th[k] - th[i];
            sum += s.mass_sum(z(i) + 1, z(k)) * s.l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
        }
        tau -= s.l[k] * sum;
    }
    for k in idx(ks, n) {
        tau += s.i_j[k] * thdd[k];
    }
    for k in idx(ks, n - 1) {
        let mut sum = 0.0;
        for i in idx(1, z(k)) {
            let a = th[k] - th[i] - s.eps_c[i];
            sum += s.m[i] * s.l_c[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin());
        }
        tau -= s.l[k] * sum;
    }
    tau
}

fn require_links(s: &State, n: usize) -> Result<()> {
    if s.n == n {
        Ok(())
    } else {
        Err(Error::InvalidOption {
            argument: "state".into(),
            expected: format!("a state of a {n}-link chain"),
            found: format!("one of {} links", s.n),
        })
    }
}

/// Appendix A, two-link chain: `[τ_1, τ_2]` as printed (Eqs. (13) and (23) with `n = 2`).
/// Weight terms use [`State::g_cos`]; contact terms are summed over each link's contacts and
/// the free moments are subtracted as in Eq. (23). Errors unless `n = 2`.
pub fn appendix_a_two_link(s: &State) -> Result<[f64; 2]> {
    require_links(s, 2)?;
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let (m, l, lc, ec, ij) = (&s.m, &s.l, &s.l_c, &s.eps_c, &s.i_j);
    // m_k g l_Ck cos(θ_k + ε_Ck) − R_k l_Rk sin(γ_Rk − ε_Rk) − C_k
    let own = |k: usize| m[k] * s.g_cos(th[k] + ec[k]) * lc[k] - s.r_own_moment(k) - s.free_moment(k);
    let a21 = th[2] + ec[2] - th[1];

    let tau2 = own(2) + m[2] * lc[2] * l[1] * (thdd[1] * a21.cos() + sq(thd[1]) * a21.sin()) + ij[2] * thdd[2];

    let tau1 = (own(1) + own(2))
        + (m[2] * s.g_cos(th[1]) * l[1] - s.r_lever_moment(2, 1))
        + m[2] * lc[2] * l[1] * (thdd[1] * a21.cos() + sq(thd[1]) * a21.sin())
        + (ij[1] + m[2] * sq(l[1])) * thdd[1]
        + ij[2] * thdd[2]
        + l[1] * m[2] * lc[2] * (thdd[2] * a21.cos() - sq(thd[2]) * a21.sin());
    Ok([tau1, tau2])
}

/// Appendix A, three-link chain: `[τ_1, τ_2, τ_3]` as printed (Eqs. (13) and (23) with
/// `n = 3`), generalised as [`appendix_a_two_link`]. Errors unless `n = 3`.
pub fn appendix_a_three_link(s: &State) -> Result<[f64; 3]> {
    require_links(s, 3)?;
    let (th, thd, thdd) = (&s.theta, &s.theta_dot, &s.theta_ddot);
    let (m, l, lc, ec, ij) = (&s.m, &s.l, &s.l_c, &s.eps_c, &s.i_j);
    let own = |k: usize| m[k] * s.g_cos(th[k] + ec[k]) * lc[k] - s.r_own_moment(k) - s.free_moment(k);
    // l_i [θ̈_i cos(θ_k + ε_Ck − θ_i) + θ̇_i² sin(θ_k + ε_Ck − θ_i)]
    let com_on = |k: usize, i: usize| {
        let a = th[k] + ec[k] - th[i];
        l[i] * (thdd[i] * a.cos() + sq(thd[i]) * a.sin())
    };
    // [θ̈_i cos(θ_i + ε_Ci − θ_k) − θ̇_i² sin(θ_i + ε_Ci − θ_k)]
    let com_back = |i: usize, k: usize| {
        let a = th[i] + ec[i] - th[k];
        thdd[i] * a.cos() - sq(thd[i]) * a.sin()
    };
    // cos(θ_2 − θ_1), sin(θ_2 − θ_1)
    let (c21, s21) = ((th[2] - th[1]).cos(), (th[2] - th[1]).sin());

    let tau3 = own(3) + m[3] * lc[3] * (com_on(3, 1) + com_on(3, 2)) + ij[3] * thdd[3];

    let tau2 = (own(2) + own(3))
        + (m[3] * s.g_cos(th[2]) * l[2] - s.r_lever_moment(3, 2))
        + m[2] * lc[2] * com_on(2, 1)
        + m[3] * lc[3] * (com_on(3, 1) + com_on(3, 2))
        + l[2] * m[3] * l[1] * (thdd[1] * c21 + sq(thd[1]) * s21)
        + (ij[2] + m[3] * sq(l[2])) * thdd[2]
        + ij[3] * thdd[3]
        + l[2] * m[3] * lc[3] * com_back(3, 2);

    let tau1 = (own(1) + own(2) + own(3))
        + ((m[2] * s.g_cos(th[1]) * l[1] - s.r_lever_moment(2, 1))
            + (m[3] * s.g_cos(th[1]) * l[1] - s.r_lever_moment(3, 1)))
        + m[3] * s.g_cos(th[2]) * l[2]
        - s.r_lever_moment(3, 2)
        + m[2] * lc[2] * com_on(2, 1)
        + m[3] * lc[3] * (com_on(3, 1) + com_on(3, 2))
        + l[2] * m[3] * l[1] * (thdd[1] * c21 + sq(thd[1]) * s21)
        + (ij[1] + (m[2] + m[3]) * sq(l[1])) * thdd[1]
        + (ij[2] + m[3] * sq(l[2])) * thdd[2]
        + ij[3] * thdd[3]
        + l[1] * m[3] * l[2] * (thdd[2] * c21 - sq(thd[2]) * s21)
        + l[1] * (m[2] * lc[2] * com_back(2, 1) + m[3] * lc[3] * com_back(3, 1))
        + l[2] * m[3] * lc[3] * com_back(3, 2);
    Ok([tau1, tau2, tau3])
}

/// A slender rod of the joint-space textbook equations: centre of mass on the link axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlenderLink {
    /// `l_k`, joint to joint, m.
    pub length: f64,
    /// `m_k`, kg.
    pub mass: f64,
    /// `c_k`, distance of the centre of mass from the proximal joint, along the axis, m.
    pub com: f64,
    /// `I_k`, moment of inertia about the centre of mass, kg·m².
    pub inertia: f64,
}

/// The two-link joint-space equations of a chain of slender rods driven by ideal torque
/// actuators (Zatsiorsky's form), in relative angles `α` (`θ_1 = α_1`, `θ_2 = α_1 + α_2`),
/// with gravity `(0, −g)`:
///
/// $$\tau_1 = [I_1 + I_2 + m_1c_1^2 + m_2(l_1^2 + c_2^2 + 2l_1c_2\cos\alpha_2)]\ddot\alpha_1
///   {}+ [I_2 + m_2(c_2^2 + l_1c_2\cos\alpha_2)]\ddot\alpha_2 - m_2l_1c_2\sin\alpha_2(2\dot\alpha_1\dot\alpha_2 + \dot\alpha_2^2)
///   {}+ (m_1c_1 + m_2l_1)g\cos\alpha_1 + m_2c_2g\cos(\alpha_1+\alpha_2)$$
/// $$\tau_2 = [I_2 + m_2(c_2^2 + l_1c_2\cos\alpha_2)]\ddot\alpha_1 + (I_2 + m_2c_2^2)\ddot\alpha_2
///   {}+ m_2l_1c_2\sin\alpha_2\\,\dot\alpha_1^2 + m_2c_2g\cos(\alpha_1+\alpha_2)$$
pub fn textbook_two_link(
    links: &[SlenderLink; 2],
    g: f64,
    alpha: [f64; 2],
    alpha_dot: [f64; 2],
    alpha_ddot: [f64; 2],
) -> [f64; 2] {
    let [r1, r2] = links;
    let (m1, m2, l1, c1, c2, i1, i2) = (r1.mass, r2.mass, r1.length, r1.com, r2.com, r1.inertia, r2.inertia);
    let (ca2, sa2) = (alpha[1].cos(), alpha[1].sin());
    let [ad1, ad2] = alpha_dot;
    let [add1, add2] = alpha_ddot;
    let tau1 = (i1 + i2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * ca2)) * add1
        + (i2 + m2 * (c2 * c2 + l1 * c2 * ca2)) * add2
        - m2 * l1 * c2 * sa2 * (2.0 * ad1 * ad2 + ad2 * ad2)
        + (m1 * c1 + m2 * l1) * g * alpha[0].cos()
        + m2 * c2 * g * (alpha[0] + alpha[1]).cos();
    let tau2 = (i2 + m2 * (c2 * c2 + l1 * c2 * ca2)) * add1
        + (i2 + m2 * c2 * c2) * add2
        + m2 * l1 * c2 * sa2 * ad1 * ad1
        + m2 * c2 * g * (alpha[0] + alpha[1]).cos();
    [tau1, tau2]
}

/// The three-link joint-space equations of a chain of slender rods driven by ideal torque
/// actuators, in relative angles `α` (`θ_k = Σ_{i≤k} α_i`), gravity `(0, −g)`, derived here
/// from Lagrange's equations:
///
/// $$\tau_k = \sum_l M_{kl}(\alpha)\ddot\alpha_l + \sum_{l,m}\Gamma_{k,lm}\dot\alpha_l\dot\alpha_m + G_k,\qquad
///   \Gamma_{k,lm} = \tfrac12\Big(\frac{\partial M_{kl}}{\partial\alpha_m} + \frac{\partial M_{km}}{\partial\alpha_l}
///   {}- \frac{\partial M_{lm}}{\partial\alpha_k}\Big),\qquad G_k = \frac{\partial V}{\partial\alpha_k}.$$
///
/// With $a = I_1 + m_1c_1^2 + (m_2+m_3)l_1^2$, $b = I_2 + m_2c_2^2 + m_3l_2^2$,
/// $c = I_3 + m_3c_3^2$, $p = (m_2c_2 + m_3l_2)l_1$, $q = m_3c_3l_1$, $r = m_3c_3l_2$, the
/// joint-space mass matrix is
/// $M_{11} = a + b + c + 2p\cos\alpha_2 + 2q\cos(\alpha_2+\alpha_3) + 2r\cos\alpha_3$,
/// $M_{12} = b + c + p\cos\alpha_2 + q\cos(\alpha_2+\alpha_3) + 2r\cos\alpha_3$,
/// $M_{13} = c + q\cos(\alpha_2+\alpha_3) + r\cos\alpha_3$, $M_{22} = b + c + 2r\cos\alpha_3$,
/// $M_{23} = c + r\cos\alpha_3$, $M_{33} = c$; and with
/// $V = g\sum_k m_k y_{C_k}$, $G_3 = m_3c_3g\cos\theta_3$,
/// $G_2 = G_3 + (m_2c_2 + m_3l_2)g\cos\theta_2$, $G_1 = G_2 + (m_1c_1 + (m_2+m_3)l_1)g\cos\theta_1$.
pub fn textbook_three_link(
    links: &[SlenderLink; 3],
    g: f64,
    alpha: [f64; 3],
    alpha_dot: [f64; 3],
    alpha_ddot: [f64; 3],
) -> [f64; 3] {
    let [r1, r2, r3] = links;
    let (m1, m2, m3) = (r1.mass, r2.mass, r3.mass);
    let (l1, l2) = (r1.length, r2.length);
    let (c1, c2, c3) = (r1.com, r2.com, r3.com);
    let a = r1.inertia + m1 * c1 * c1 + (m2 + m3) * l1 * l1;
    let b = r2.inertia + m2 * c2 * c2 + m3 * l2 * l2;
    let c = r3.inertia + m3 * c3 * c3;
    let p = (m2 * c2 + m3 * l2) * l1;
    let q = m3 * c3 * l1;
    let r = m3 * c3 * l2;
    let (c2a, s2a) = (alpha[1].cos(), alpha[1].sin());
    let (c3a, s3a) = (alpha[2].cos(), alpha[2].sin());
    let (c23, s23) = ((alpha[1] + alpha[2]).cos(), (alpha[1] + alpha[2]).sin());

    let m11 = a + b + c + 2.0 * p * c2a + 2.0 * q * c23 + 2.0 * r * c3a;
    let m12 = b + c + p * c2a + q * c23 + 2.0 * r * c3a;
    let m13 = c + q * c23 + r * c3a;
    let m22 = b + c + 2.0 * r * c3a;
    let m23 = c + r * c3a;
    let m33 = c;
    let mass = [[m11, m12, m13], [m12, m22, m23], [m13, m23, m33]];

    // ∂M/∂α_1 = 0; ∂M/∂α_2 and ∂M/∂α_3 entry by entry.
    let d2_11 = -2.0 * p * s2a - 2.0 * q * s23;
    let d2_12 = -p * s2a - q * s23;
    let d2_13 = -q * s23;
    let d3_11 = -2.0 * q * s23 - 2.0 * r * s3a;
    let d3_12 = -q * s23 - 2.0 * r * s3a;
    let d3_13 = -q * s23 - r * s3a;
    let d3_22 = -2.0 * r * s3a;
    let d3_23 = -r * s3a;
    let dm = [
        [[0.0; 3]; 3],
        [[d2_11, d2_12, d2_13], [d2_12, 0.0, 0.0], [d2_13, 0.0, 0.0]],
        [[d3_11, d3_12, d3_13], [d3_12, d3_22, d3_23], [d3_13, d3_23, 0.0]],
    ];

    let th1 = alpha[0];
    let th2 = alpha[0] + alpha[1];
    let th3 = alpha[0] + alpha[1] + alpha[2];
    let g3 = m3 * c3 * g * th3.cos();
    let g2 = g3 + (m2 * c2 + m3 * l2) * g * th2.cos();
    let g1 = g2 + (m1 * c1 + (m2 + m3) * l1) * g * th1.cos();
    let grav = [g1, g2, g3];

    let mut tau = [0.0; 3];
    for k in 0..3 {
        let mut t = grav[k];
        for l in 0..3 {
            t += mass[k][l] * alpha_ddot[l];
            for mm in 0..3 {
                let christoffel = 0.5 * (dm[mm][k][l] + dm[l][k][mm] - dm[k][l][mm]);
                t += christoffel * alpha_dot[l] * alpha_dot[mm];
            }
        }
        tau[k] = t;
    }
    tau
}

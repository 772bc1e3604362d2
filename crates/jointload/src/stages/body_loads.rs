//! Body loads: what each body's own terms contribute to the paper's sums, Eqs. (2)–(4) and
//! (14)–(16).
//!
//! For body i the load
//!
//! $$\vec D_i = m_i\\,\vec a_{C_i} - m_i\\,\vec g - \sum_{c \in i}\vec R_c \qquad (\vec a_{C_0} = 0)$$
//!
//! is what the rest of the chain must supply to it, and its own moment about $J_i$ is
//!
//! $$M_i = I_{C_i}\ddot\theta_i + \big(\vec r_i \times m_i(\vec a_{C_i} - \vec g)\big)\cdot\hat k
//! - \sum_{c\in i}\big[(\vec{J_iP_c}\times\vec R_c)\cdot\hat k + C_c\big],$$
//!
//! with the contacts' forces $\vec R_c$ at $P_c$ and free moments $C_c$. A base acceleration
//! $\vec a_{J_1}$ replaces $\vec g$ by $\vec g - \vec a_{J_1}$ everywhere ([`gravity`]).

use super::kinematics::{com_acceleration, directions, joint_positions, next_joint_acceleration, offset_in};
use super::{gather, world, Workspace};
use crate::inputs::{Inputs, PointFrame};
use crate::lanes::{Lane, V};
use crate::model::Chain;

/// The effective gravity of the block: $\vec g - \vec a_{J_1}$.
#[inline(always)]
pub fn gravity<L: Lane>(chain: &Chain, inputs: &Inputs<'_>, s0: usize, valid: usize, bad: &mut L) -> V<L> {
    let g = V::splat(chain.gravity());
    match inputs.base_acceleration {
        Some(a) => g.sub(V { x: gather(bad, a, s0, valid, 2, 0), y: gather(bad, a, s0, valid, 2, 1) }),
        None => g,
    }
}

/// A link's inertial and weight load: $\vec D = m(\vec a_C - \vec g)$ and
/// $M = I_C\ddot\theta + \vec r\times\vec D$.
#[inline(always)]
pub fn inertial<L: Lane>(mass: f64, inertia: f64, r: V<L>, ac: V<L>, g: V<L>, w1: L) -> (V<L>, L) {
    let f = ac.sub(g).scale1(mass);
    (f, w1 * inertia + r.cross(f))
}

/// Kinematics and the inertial and weight loads of every body, in one pass over the links:
/// `u`, `ac`, `d`, `m_own` (the base: its weight only), `j` when `need_j` (positions of the
/// contact points and muscle attachments), `r` when `KEEP_R` (the mass matrix). Reads the
/// block's `th`, `thd` and `thdd`.
#[inline(always)]
pub fn links<L: Lane, const KEEP_R: bool>(ws: &mut Workspace<L>, chain: &Chain, g: V<L>, need_j: bool) {
    let n = chain.n_links();
    // Slices of known length, so that indexing by a link needs no check.
    let (l, m, com, ic) = (&chain.lengths()[..=n], &chain.masses()[..=n], &chain.coms()[..=n], &chain.inertias()[..=n]);
    let Workspace { u, j: jv, r: rv, ac, d, m_own, th, thd, thdd, .. } = ws;
    d[0] = g.scale1(-m[0]);
    m_own[0] = L::zero();
    let (l, m, com, ic) = (&l[1..=n], &m[1..=n], &com[1..=n], &ic[1..=n]);
    let (th, thd, thdd) = (&th[..n], &thd[..n], &thdd[..n]);
    let (u, ac, d, m_own) = (&mut u[1..=n], &mut ac[1..=n], &mut d[1..=n], &mut m_own[1..=n]);
    directions(th, u);
    let mut j = V::zero();
    let mut aj = V::zero();
    for i in 0..n {
        let w1 = thdd[i];
        let w2 = thd[i] * thd[i];
        let u = u[i];
        let w = u.perp();
        let r = offset_in(u, w, com[i]);
        let a = com_acceleration(aj, r, w1, w2);
        ac[i] = a;
        (d[i], m_own[i]) = inertial(m[i], ic[i], r, a, g, w1);
        if KEEP_R {
            rv[i + 1] = r;
        }
        if need_j {
            jv[i + 1] = j;
            j = j.add(u.scale1(l[i]));
        }
        aj = next_joint_acceleration(aj, u, w, l[i], w1, w2);
    }
    if need_j {
        jv[n + 1] = j;
    }
}

/// Link directions and joint positions only (no loads): `u` and `j`.
#[inline(always)]
pub fn positions<L: Lane>(ws: &mut Workspace<L>, chain: &Chain) {
    let n = chain.n_links();
    directions(&ws.th[..n], &mut ws.u[1..=n]);
    joint_positions(&ws.u, chain.lengths(), &mut ws.j, n);
}

/// Whether [`block`] computes the joint positions `j` for these inputs (it does when they
/// place contact points or muscle attachments).
pub fn needs_positions(inputs: &Inputs<'_>) -> bool {
    has_contacts(inputs) || inputs.muscle_forces.is_some()
}

/// Whether the inputs carry any contact load or point (contacts are then read and applied).
pub fn has_contacts(inputs: &Inputs<'_>) -> bool {
    inputs.contact_forces.is_some() || inputs.contact_moments.is_some() || inputs.contact_points.is_some()
}

/// Contact `c`'s load in the block: its body b, its world-frame force R and the moment of
/// the contact about $J_b$, $(\vec{J_bP_c}\times\vec R)\cdot\hat k + C_c$ (force at its
/// point, plus its free moment). Reads the force, the free moment and the point of the
/// inputs when given (so that a non-finite one is seen), else zero and the model's point.
/// Needs `u` and `j`.
// The block's geometry, the model, the inputs, which contact, which samples and the
// non-finite accumulator: each argument is one thing the load is read from.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn contact<L: Lane>(
    u: &[V<L>],
    j: &[V<L>],
    chain: &Chain,
    inp: &Inputs<'_>,
    c: usize,
    s0: usize,
    valid: usize,
    bad: &mut L,
) -> (usize, V<L>, L) {
    let nc = chain.n_contacts();
    let b = chain.contact_bodies()[c];
    let r = match inp.contact_forces {
        Some(f) => V { x: gather(bad, f, s0, valid, 2 * nc, 2 * c), y: gather(bad, f, s0, valid, 2 * nc, 2 * c + 1) },
        None => V::zero(),
    };
    let free = match inp.contact_moments {
        Some(mm) => gather(bad, mm, s0, valid, nc, c),
        None => L::zero(),
    };
    let p = contact_point(u, j, chain, inp, c, s0, valid, bad);
    (b, r, p.sub(j[b]).cross(r) + free)
}

/// The world position of contact `c`'s point in the block: the inputs' per-sample point when
/// given (read into `bad`), else the model's. Needs `u` and `j`.
#[allow(clippy::too_many_arguments)] // as `contact`
#[inline(always)]
pub fn contact_point<L: Lane>(
    u: &[V<L>],
    j: &[V<L>],
    chain: &Chain,
    inp: &Inputs<'_>,
    c: usize,
    s0: usize,
    valid: usize,
    bad: &mut L,
) -> V<L> {
    let nc = chain.n_contacts();
    let b = chain.contact_bodies()[c];
    match inp.contact_points {
        Some(p) => {
            let q = V { x: gather(bad, p, s0, valid, 2 * nc, 2 * c), y: gather(bad, p, s0, valid, 2 * nc, 2 * c + 1) };
            match inp.contact_point_frame {
                PointFrame::Link => world(u, j, b, q),
                PointFrame::World => q,
            }
        }
        None => world(u, j, b, V::splat(chain.contact_points()[c])),
    }
}

/// The contacts' forces into `d` and their moments about $J_b$ into `m_own`. Needs `j`.
#[inline(always)]
pub fn contacts<L: Lane>(ws: &mut Workspace<L>, chain: &Chain, inp: &Inputs<'_>, s0: usize, valid: usize, bad: &mut L) {
    for c in 0..chain.n_contacts() {
        let (b, r, moment) = contact(&ws.u, &ws.j, chain, inp, c, s0, valid, bad);
        ws.d[b] = ws.d[b].sub(r);
        if b > 0 {
            ws.m_own[b] -= moment;
        }
    }
}

/// Every body's load for the block of samples `s0..s0 + valid` at the accelerations
/// `theta_ddot` (zero when `None`): kinematics and the inertial and weight loads
/// ([`links`]), the contacts, and the spanning muscles' loads (Eqs. 12, 22) — what inverse
/// dynamics sums into joint loads. Reads θ, θ̇ (and θ̈) into the workspace and sets its `bad`
/// lanes; `r` is kept when `KEEP_R`. Returns the error of the earliest failing sample.
#[inline(always)]
pub fn block<L: Lane, const KEEP_R: bool>(
    ws: &mut Workspace<L>,
    chain: &Chain,
    inp: &Inputs<'_>,
    theta_ddot: Option<&[f64]>,
    s0: usize,
    valid: usize,
) -> crate::error::Result<()> {
    let n = chain.n_links();
    let has_contacts = has_contacts(inp);
    // Joint positions are needed only to place contact points and muscle attachments.
    let need_j = needs_positions(inp);
    let mut bad = L::zero();
    let g = gravity(chain, inp, s0, valid, &mut bad);
    bad += L::load_rows(&mut ws.th[..n], inp.theta, s0, valid, n, 0);
    bad += L::load_rows(&mut ws.thd[..n], inp.theta_dot, s0, valid, n, 0);
    match theta_ddot {
        Some(a) => bad += L::load_rows(&mut ws.thdd[..n], a, s0, valid, n, 0),
        None => ws.thdd[..n].fill(L::zero()),
    }
    links::<L, KEEP_R>(ws, chain, g, need_j);
    if has_contacts {
        contacts(ws, chain, inp, s0, valid, &mut bad);
    }
    let err = super::muscles::spanning_loads(ws, chain, inp.muscle_forces, s0, valid, &mut bad);
    ws.bad = bad;
    err
}

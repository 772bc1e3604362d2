//! Muscle geometry: lines of action, the spanning forces (Eq. 12), their moments (Eq. 22)
//! and moment arms.
//!
//! A muscle is a straight line between its proximal attachment $P_p$ and its distal one
//! $P_d$. With tension T, the force on its distal body is
//! $\vec F = T\\,\hat e$, $\hat e = (P_p - P_d)/|P_p - P_d|$, and at every joint k it spans
//! it adds
//!
//! $$\vec F^M_{k-1,k} \mathrel{+}= \vec F \quad\text{(Eq. 12)},\qquad
//! \tau^M_k \mathrel{+}= \big((P_d - J_k)\times\vec F\big)\cdot\hat k \quad\text{(Eq. 22)},$$
//!
//! so a joint a muscle does not span is never touched by it (its loads are unchanged to the
//! last bit). The moment arm of muscle m about joint k is the moment of a unit tension,
//! $R_{km} = ((P_d - J_k)\times\hat e)\cdot\hat k$, and exactly 0 where m does not span k. It
//! equals the virtual-work moment arm $-\partial L_m/\partial\alpha_k$ (L the muscle's
//! length, α_k the relative angle of joint k).

use super::{gather, world, Workspace};
use crate::error::{earliest, Error, Result};
use crate::lanes::{Lane, V};
use crate::model::Chain;

pub use crate::model::COINCIDENT_TOLERANCE;

/// Muscle `muscle` of `chain` has its attachment points `distance` apart in `sample`, no
/// more than [`COINCIDENT_TOLERANCE`].
pub fn coincident(chain: &Chain, sample: usize, muscle: usize, distance: f64) -> Error {
    Error::CoincidentAttachments {
        sample,
        muscle,
        name: chain.muscle_names()[muscle].to_owned(),
        distance,
        tolerance: COINCIDENT_TOLERANCE,
    }
}

/// A muscle's line: the vector from its distal attachment to its proximal one, its length,
/// and the distal attachment's world position. Needs the link directions `u` and the joint
/// positions `j`.
#[inline(always)]
pub fn line<L: Lane>(u: &[V<L>], j: &[V<L>], mu: &crate::model::ResolvedMuscle) -> (V<L>, L, V<L>) {
    let pd = world(u, j, mu.distal, V::splat(mu.distal_point));
    let dv = world(u, j, mu.proximal, V::splat(mu.proximal_point)).sub(pd);
    (dv, (dv.x * dv.x + dv.y * dv.y).sqrt(), pd)
}

/// Eqs. (12) and (22) for the block's tensions `t` (`N × M`, rows `s0..s0 + valid`) into
/// `fm` and `tm`, which are cleared first if a previous block left loads there. A lane with
/// no tension adds nothing; one whose attachment points coincide is reported (the first such
/// sample) and adds nothing. Needs `u` and `j`.
#[inline(always)]
pub fn spanning_loads<L: Lane>(
    ws: &mut Workspace<L>,
    chain: &Chain,
    t: Option<&[f64]>,
    s0: usize,
    valid: usize,
    bad: &mut L,
) -> Result<()> {
    if ws.muscles_dirty || t.is_some() {
        ws.fm.fill(V::zero());
        ws.tm.fill(L::zero());
        ws.muscles_dirty = false;
    }
    let Some(t) = t else { return Ok(()) };
    let mut err = Ok(());
    let nm = chain.n_muscles();
    for (mi, mu) in chain.muscles().iter().enumerate() {
        let tension = gather(bad, t, s0, valid, nm, mi);
        if (0..L::WIDTH).all(|l| tension.get(l) == 0.0) {
            continue;
        }
        ws.muscles_dirty = true;
        let (dv, len, pd) = line(&ws.u, &ws.j, mu);
        let mut scale = tension / len;
        for lane in 0..L::WIDTH {
            if tension.get(lane) == 0.0 {
                scale.set(lane, 0.0);
            } else if len.get(lane) <= COINCIDENT_TOLERANCE {
                scale.set(lane, 0.0);
                // A sample with a non-finite input is NaN whatever its geometry: not an error.
                if lane < valid && !bad.get(lane).is_nan() {
                    err = earliest(err, Err(coincident(chain, s0 + lane, mi, len.get(lane))));
                }
            }
        }
        let f = dv.scale(scale);
        for k in mu.spanned_joints() {
            ws.fm[k] = ws.fm[k].add(f);
            ws.tm[k] += pd.sub(ws.j[k]).cross(f);
        }
    }
    err
}

/// Every muscle's unit line of action at its distal end and that end's position, into
/// `line`; a lane whose attachment points coincide gets a zero line and is reported (the
/// first such sample, among the `valid` lanes). Needs `u` and `j`.
#[inline(always)]
pub fn lines_of_action<L: Lane>(ws: &mut Workspace<L>, chain: &Chain, s0: usize, valid: usize) -> Result<()> {
    let mut err = Ok(());
    for (mi, mu) in chain.muscles().iter().enumerate() {
        let (dv, len, pd) = line(&ws.u, &ws.j, mu);
        let mut inv = L::splat(1.0) / len;
        for lane in 0..L::WIDTH {
            if len.get(lane) <= COINCIDENT_TOLERANCE {
                inv.set(lane, 0.0);
                if lane < valid {
                    err = earliest(err, Err(coincident(chain, s0 + lane, mi, len.get(lane))));
                }
            }
        }
        ws.line[mi] = (dv.scale(inv), pd);
    }
    err
}

/// $R_{km}$ for joint k (1-based) and muscle m from [`lines_of_action`]; 0 where m does not
/// span k.
#[inline(always)]
pub fn moment_arm<L: Lane>(ws: &Workspace<L>, chain: &Chain, k: usize, m: usize) -> L {
    if chain.muscles()[m].spans(k) {
        let (e, pd) = ws.line[m];
        pd.sub(ws.j[k]).cross(e)
    } else {
        L::zero()
    }
}

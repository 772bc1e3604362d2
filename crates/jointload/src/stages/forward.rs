//! The right-hand side of the equations of motion, $M\ddot\theta = Q$, from inverse dynamics
//! at θ̈ = 0: what forward dynamics and the induced analysis solve for.
//!
//! The joint torque the dynamics requires is affine in θ̈, $\tau(\ddot\theta) = \tau^0 +$ (the
//! distal suffix sums of $M\ddot\theta$). The accelerations the loads produce are those for
//! which it equals what the actuators and the muscles provide, $\tau^a + \tau^M$, so with the
//! torque left unbalanced at rest, $x = \tau^a + \tau^M - \tau^0$, the generalised forces are
//! $Q_k = x_k - x_{k+1}$ ($x_{n+1} = 0$). The distal form is used because it does not depend
//! on the base's load.

use super::{body_loads, joint_loads, Workspace};
use crate::error::Result;
use crate::inputs::{Formulation, Inputs};
use crate::lanes::Lane;
use crate::model::Chain;

/// Inverse dynamics of samples `s0..s0 + valid` at θ̈ = 0, distal form: every body's load
/// ([`body_loads::block`], keeping the centre-of-mass offsets `r`), the applied joint torques
/// into `tau_in` (zero when not given), τ⁰ into `tau` and Φ⁰ − F^M into `phi`; the lanes with
/// a non-finite input in `ws.bad`.
#[inline(always)]
pub fn loads_at_rest<L: Lane>(
    ws: &mut Workspace<L>,
    chain: &Chain,
    inp: &Inputs<'_>,
    s0: usize,
    valid: usize,
) -> Result<()> {
    let n = chain.n_links();
    let err = body_loads::block::<L, true>(ws, chain, inp, None, s0, valid);
    match inp.joint_torque {
        Some(t) => {
            let bad = L::load_rows(&mut ws.tau_in[..n], t, s0, valid, n, 0);
            ws.bad += bad;
        }
        None => ws.tau_in[..n].fill(L::zero()),
    }
    joint_loads::joint_loads(ws, chain.lengths(), n, Formulation::Distal);
    err
}

/// After [`loads_at_rest`]: the unbalanced torque $x_k = \tau^a_k + \tau^M_k - \tau^0_k$ in
/// place of τ⁰ in `tau[1..=n]`, and `tau[n + 1]` = 0.
#[inline(always)]
pub fn unbalanced_torques<L: Lane>(ws: &mut Workspace<L>, n: usize) {
    let Workspace { tau_in, tm, tau, .. } = ws;
    for k in 1..=n {
        tau[k] = tau_in[k - 1] + tm[k] - tau[k];
    }
    tau[n + 1] = L::zero();
}

/// $Q_k = x_k - x_{k+1}$ into `q[k − 1]` for k = 1..=n, from `x[1..=n + 1]` (`x[n + 1]` = 0).
#[inline(always)]
pub fn generalised_forces<L: Lane>(x: &[L], q: &mut [L]) {
    for (k, q) in q.iter_mut().enumerate() {
        *q = x[k + 1] - x[k + 2];
    }
}

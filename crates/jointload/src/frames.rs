//! Joint forces resolved in a link frame: compression and shear.
//!
//! The joint force output Φ_{k−1,k} is the force on body k − 1, world frame. Clinically one
//! wants the force on a bone resolved along and across it — the tibiofemoral compression and
//! the anterior–posterior shear that loads the cruciate ligaments, or the L4–L5 compression.
//!
//! For joint k, with an optional frame angle α (e.g. the tibial plateau slope) that turns the
//! link axis counter-clockwise, $\hat e = (\cos(\theta + \alpha), \sin(\theta + \alpha))$ and
//! $\hat e_\perp = \hat k \times \hat e$:
//!
//! * on the **distal** link k (θ = θ_k): the force on it is $\vec F = -\vec\Phi_{k-1,k}$, applied
//!   at its proximal end $J_k$; the link's body lies along $+\hat u_k$ from there, so
//!   compression $= \vec F\cdot\hat e$ and shear $= \vec F\cdot\hat e_\perp$;
//! * on the **proximal** body k − 1 (θ = θ_{k−1}, θ_0 = 0 for the base): the force on it is
//!   $\vec F = \vec\Phi_{k-1,k}$, applied at its distal end; its body lies along $-\hat u_{k-1}$,
//!   so compression $= -\vec F\cdot\hat e$ and shear $= \vec F\cdot\hat e_\perp$.
//!
//! Compression is positive when the joint pushes the link toward its own body; shear is the
//! component along the (rotated) y axis $\hat w$ of that link. The map is linear, so the
//! contributions of the sources resolve the same way and still add up to the total.

use crate::error::{Error, Extent, Result};
use crate::model::Chain;

/// Which of the two bodies at a joint the force is resolved on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Side {
    /// Link k, distal to joint k (e.g. the tibia at the knee).
    #[default]
    Distal,
    /// Body k − 1, proximal to joint k (e.g. the femur at the knee; the base at joint 1).
    Proximal,
}

/// Resolve joint forces as (compression, shear) on one side of each joint.
///
/// * `theta`: `N × n` absolute link angles of the same samples;
/// * `joints`: the J joint numbers (1-based) the force rows belong to;
/// * `forces`: `N × J × K × 2` world-frame Φ_{k−1,k} (as `joint_force`), K vectors per joint
///   (1 for totals, S for per-source contributions);
/// * `frame_angle`: none, or one angle per selected joint (rad);
/// * `out`: `N × J × K × 2`, (compression, shear).
///
/// # Example
///
/// ```
/// use jointload::frames::{resolve_joint_forces, Side};
/// use jointload::{Chain, ChainSpec, Link};
/// let chain = Chain::new(ChainSpec { links: vec![Link::new("shank", 0.4, 3.0, [0.2, 0.0], 0.04)], ..Default::default() })
///     .unwrap();
/// // Shank hanging straight down (θ = −90°); the thigh pulls it up with 30 N: Φ_{0,1} on the
/// // thigh is 30 N downward, the force on the shank 30 N upward, i.e. against its axis.
/// let mut out = [0.0; 2];
/// resolve_joint_forces(&chain, &[-std::f64::consts::FRAC_PI_2], &[1], 1, &[0.0, -30.0], Side::Distal, None, &mut out)
///     .unwrap();
/// assert!((out[0] + 30.0).abs() < 1e-12); // −30 N compression: 30 N of tension (distraction)
/// assert!(out[1].abs() < 1e-12);
/// ```
#[allow(clippy::too_many_arguments)] // each argument is one array of the documented layout
pub fn resolve_joint_forces(
    chain: &Chain,
    theta: &[f64],
    joints: &[usize],
    per_joint: usize,
    forces: &[f64],
    side: Side,
    frame_angle: Option<&[f64]>,
    out: &mut [f64],
) -> Result<()> {
    let n = chain.n_links();
    let big_n = crate::inputs::samples_in(chain, theta)?;
    if let Some(&bad) = joints.iter().find(|&&k| k == 0 || k > n) {
        return Err(Error::InvalidOption {
            argument: "joints".into(),
            expected: format!("joint numbers in 1..={n}"),
            found: bad.to_string(),
        });
    }
    let nj = joints.len();
    let len = big_n * nj * per_joint * 2;
    for (argument, l) in [("forces", forces.len()), ("out", out.len())] {
        if l != len {
            return Err(Error::shape(
                argument,
                Extent::Values(len),
                Extent::Values(l),
                format!("{big_n} samples x {nj} joints x {per_joint} x 2"),
            ));
        }
    }
    if let Some(a) = frame_angle {
        if a.len() != nj {
            return Err(Error::shape("frame_angle", Extent::Values(nj), Extent::Values(a.len()), "one per joint"));
        }
    }
    for s in 0..big_n {
        for (jj, &k) in joints.iter().enumerate() {
            let alpha = frame_angle.map_or(0.0, |a| a[jj]);
            let (body_angle, sign_f, sign_c) = match side {
                Side::Distal => (theta[s * n + k - 1], -1.0, 1.0),
                Side::Proximal => (if k == 1 { 0.0 } else { theta[s * n + k - 2] }, 1.0, -1.0),
            };
            let (sn, cs) = (body_angle + alpha).sin_cos();
            for v in 0..per_joint {
                let at = 2 * ((s * nj + jj) * per_joint + v);
                let (fx, fy) = (sign_f * forces[at], sign_f * forces[at + 1]);
                out[at] = sign_c * (fx * cs + fy * sn);
                out[at + 1] = -fx * sn + fy * cs;
            }
        }
    }
    Ok(())
}

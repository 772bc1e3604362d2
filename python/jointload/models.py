"""Ready-made chains for a subject: named joints, muscles with their maximum forces, and the
source of every number.

* :func:`leg_extension` — the seated knee extension on a bench (the demo's model): thigh as
  the base, shank + foot one link, quadriceps (patellar tendon) and two hamstrings.

Reading joint torques anatomically: jointload's joint torque is counter-clockwise positive
(the torque on link k at its proximal joint, world frame X forward and Y up). For the
sagittal presets here, the subject faces +X and is seen from the right, so a positive torque
is hip flexion, knee extension and ankle dorsiflexion; :func:`anatomical_moments` returns the
joint torques under those names (negate for the opposite motion).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

import jointload as jl
from jointload import anthropometry as an

__all__ = ["ANATOMICAL", "anatomical_moments", "leg_extension"]

# What a positive (counter-clockwise) joint torque means at a named joint of a sagittal chain
# facing +X, seen from the right.
ANATOMICAL: dict[str, str] = {
    "hip": "hip flexion",
    "knee": "knee extension",
    "ankle": "ankle dorsiflexion",
}

# --- leg extension -----------------------------------------------------------------------------

# Attachment points, m. Thigh (base) points are in the world frame (origin at the knee, X
# forward, Y up: the thigh's anterior surface faces +Y, the hip is at -X); shank points are in
# the shank frame (x from the knee toward the ankle, y anterior). With them the quadriceps'
# moment arm about the knee grows from about 27 mm at 90 deg of flexion to about 54 mm at full
# extension, in the range of in-vivo MRI data (about 20 mm in deep flexion to 50 mm near
# extension), and the patellar tendon pulls the tibia anteriorly near extension and
# posteriorly in deep flexion, as reported.
PATELLA_INFERIOR_POLE = (0.020, 0.050)
TIBIAL_TUBEROSITY = (0.060, 0.035)
ISCHIAL_TUBEROSITY = (-0.410, -0.060)
SEMIMEMBRANOSUS_INSERTION = (0.025, -0.030)
BICEPS_FEMORIS_INSERTION = (0.020, -0.035)

# Rajagopal et al. (2015), IEEE Trans. Biomed. Eng. 63:2068, maximal isometric forces, N: the
# quadriceps' four heads share the patellar tendon (rectus femoris 2192, vastus lateralis
# 5149, vastus medialis 2748, vastus intermedius 1697).
QUADRICEPS_MAX = 2192.0 + 5149.0 + 2748.0 + 1697.0
BICEPS_FEMORIS_LONG_HEAD_MAX = 1313.0
SEMIMEMBRANOSUS_MAX = 2201.0


def leg_extension(body_mass: float = 75.0, height: float = 1.75) -> jl.Chain:
    """The seated leg extension: the thigh horizontal and fixed (the base), the shank and foot
    one link (Winter 2009, Table 4.1, "foot + leg": mass 0.061 of body mass, centre of mass
    0.606 of the leg length from the knee, radius of gyration 0.416; leg length 0.246 of
    stature), its joint the knee; the quadriceps through the patellar tendon and the biceps
    femoris long head and semimembranosus from the ischial tuberosity (F_max from Rajagopal et
    al. 2015); an ``ankle_weight`` contact at the malleolus. World origin at the knee; theta is
    the shank's absolute angle (knee flexion = -theta)."""
    shank = an.segment("foot + leg", body_mass, height)
    length = shank.length
    return jl.Chain(
        links=[shank.link("shank_foot", joint="knee")],
        base=jl.Base("thigh"),
        muscles=[
            jl.Muscle("quadriceps", origin=("thigh", PATELLA_INFERIOR_POLE), insertion=("shank_foot", TIBIAL_TUBEROSITY),
                      max_force=QUADRICEPS_MAX),
            jl.Muscle("biceps_femoris_long_head", origin=("thigh", ISCHIAL_TUBEROSITY),
                      insertion=("shank_foot", BICEPS_FEMORIS_INSERTION), max_force=BICEPS_FEMORIS_LONG_HEAD_MAX),
            jl.Muscle("semimembranosus", origin=("thigh", ISCHIAL_TUBEROSITY),
                      insertion=("shank_foot", SEMIMEMBRANOSUS_INSERTION), max_force=SEMIMEMBRANOSUS_MAX),
        ],
        contacts=[jl.Contact("ankle_weight", link="shank_foot", point=(length, 0.0))],
    )


def anatomical_moments(chain: jl.Chain, joint_torque: ArrayLike) -> dict[str, NDArray[np.float64]]:
    """The joint torques (..., n) of a sagittal preset under their anatomical names, positive
    as :data:`ANATOMICAL` says ("knee extension": the knee torque, positive when extending).
    Joints without an anatomical name are left out."""
    tau = np.asarray(joint_torque, dtype=np.float64)
    if tau.shape[-1:] != (chain.n_links,):
        raise ValueError(f"joint_torque: expected (..., {chain.n_links}) values, found shape {tau.shape}")
    return {ANATOMICAL[j]: tau[..., k] for k, j in enumerate(chain.joint_names) if j in ANATOMICAL}

"""Seated leg extension: knee torque, quadriceps tension and tibiofemoral load.

The exercise of Biscarini et al. (2014) on a bench: the subject sits with the thigh horizontal
and fixed (the base, body 0), and extends the knee against an ankle weight. The shank and foot
are one rigid link (n = 1) whose joint J_1 is the knee. World frame: X forward, Y up, origin at
the knee; the link angle theta is the absolute shank angle, so knee flexion = -theta
(theta = -90 deg: shank vertical, knee flexed 90 deg; theta = 0: full extension).

Model data (published magnitudes, carried over with their sources):

* Shank + foot: Winter, D. A. (2009), *Biomechanics and Motor Control of Human Movement*,
  4th ed., Table 4.1, row "foot + leg" (Dempster's data): mass 0.061 of body mass, centre of
  mass 0.606 of the segment length from the knee (femoral condyles), radius of gyration
  0.416 of the segment length about the centre of mass. Segment length: the leg, femoral
  condyles to medial malleolus, 0.246 of stature (Winter, after Drillis and Contini).
* Quadriceps via the patellar tendon: a straight line from the inferior pole of the patella
  (a point fixed on the thigh) to the tibial tuberosity. With the points below its moment arm
  about the knee grows from about 27 mm at 90 deg of flexion to about 54 mm at full
  extension, in the range of in-vivo MRI data (about 20 mm in deep flexion to 50 mm near
  extension), and the tendon pulls the tibia anteriorly near extension and posteriorly in
  deep flexion, as reported.
* Hamstrings: biceps femoris long head and semimembranosus, from the ischial tuberosity to
  the posterior proximal tibia/fibula, at a fixed co-contraction: tension = activation x
  maximal isometric force, with activations 9 % (biceps femoris) and 25 % (semimembranosus)
  of MVIC as measured in leg extension at 30 % of one-repetition maximum (Biscarini et al.
  2014, Am. J. Sports Med. 42:2103) and maximal isometric forces 1313 N and 2201 N
  (Rajagopal et al. 2015, IEEE Trans. Biomed. Eng. 63:2068). Tension = activation x maximal
  force ignores force-length-velocity effects; it is a demonstration value.
* Load: an ankle weight at the malleolus; its inertia is included, so the force it exerts on
  the shank is m_w (g - a_ankle).

The quadriceps tension is solved per sample from the library itself: the required knee torque
(joint_torque, which no muscle enters) minus the hamstrings' torque, divided by the torque of
a unit quadriceps tension (muscle_torque with tension 1 N), both from one batched call; a
second call with those tensions gives the joint loads (and a residual torque of ~0) and, with
contributions=True, the exact share of each source in them: the quadriceps against the
hamstrings' co-contraction, the weight of the shank and foot, the ankle weight and the motion
(the shank's angular acceleration and velocity). The demo prints the largest shares of the
tibiofemoral compression and shear at a few knee angles, and plots the shear's shares over the
motion (with matplotlib; ``python -m jointload demo --plot PATH``). Last, it estimates the
three muscles' forces by static optimisation (p = 2) instead of taking the measured
co-contraction, and compares the hamstrings' forces and the shear: the quadratic cost never
co-contracts, which is a modelling choice the user should see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

import jointload as jl
from jointload.models import (
    BICEPS_FEMORIS_LONG_HEAD_MAX,
    QUADRICEPS_MAX,
    SEMIMEMBRANOSUS_MAX,
)
from jointload.models import leg_extension as _leg_extension

# Biscarini et al. (2014): co-contraction in leg extension at 30 % 1RM, fraction of MVIC.
BICEPS_FEMORIS_ACTIVATION = 0.09
SEMIMEMBRANOSUS_ACTIVATION = 0.25


def leg_extension_chain(body_mass: float = 75.0, stature: float = 1.75) -> jl.Chain:
    """The seated leg-extension model (``jl.models.leg_extension``): thigh as base, shank +
    foot as one link, its joint the knee."""
    return _leg_extension(body_mass, stature)


PERIOD = 3.0


def knee_trajectory(
    n_samples: int = 301, period: float = PERIOD, t: NDArray[np.float64] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Knee flexion 90 deg -> 0 deg -> 90 deg over one period, cosine profile.

    Flexion phi(t) = 45 deg (1 + cos(2 pi t / T)); the shank angle is theta = -phi, with
    analytic derivatives. Returns t (N,) and theta, theta_dot, theta_ddot (N, 1); t is
    n_samples evenly spaced times over the period unless given.
    """
    t = np.linspace(0.0, period, n_samples) if t is None else np.asarray(t, dtype=np.float64)
    amplitude = math.radians(45.0)
    w = 2.0 * math.pi / period
    theta = -amplitude * (1.0 + np.cos(w * t))
    theta_dot = amplitude * w * np.sin(w * t)
    theta_ddot = amplitude * w * w * np.cos(w * t)
    return t, theta[:, None], theta_dot[:, None], theta_ddot[:, None]


@dataclass(frozen=True)
class LegExtension:
    """Per-sample results of the demo (SI units, angles in rad)."""

    t: NDArray[np.float64]
    knee_flexion: NDArray[np.float64]
    knee_torque: NDArray[np.float64]
    quadriceps_moment_arm: NDArray[np.float64]
    muscle_forces: NDArray[np.float64]
    joint_force: NDArray[np.float64]
    compression: NDArray[np.float64]
    shear: NDArray[np.float64]
    residual_torque: NDArray[np.float64]
    #: The second call, with contributions=True: every output and each source's share.
    result: jl.InverseDynamics


def extension_time(flexion_deg: float, period: float = PERIOD) -> float:
    """The time in the extension phase (0 .. period/2) at which the knee flexion is
    `flexion_deg` (0 .. 90)."""
    return math.acos(flexion_deg / 45.0 - 1.0) * period / (2.0 * math.pi)


def leg_extension(
    body_mass: float = 75.0,
    stature: float = 1.75,
    load_mass: float = 15.0,
    n_samples: int = 301,
    t: NDArray[np.float64] | None = None,
) -> LegExtension:
    """Run the leg-extension example at n_samples times over the motion (or at the times t);
    see the module docstring."""
    chain = leg_extension_chain(body_mass, stature)
    t, theta, theta_dot, theta_ddot = knee_trajectory(n_samples, t=t)
    n_samples = len(t)
    length = chain.links[0].length
    # Ankle-weight force on the shank: m_w (g - a_ankle), a_ankle = l (theta_ddot w - theta_dot^2 u).
    th, thd, thdd = theta[:, 0], theta_dot[:, 0], theta_ddot[:, 0]
    u = np.stack([np.cos(th), np.sin(th)], axis=-1)
    w = np.stack([-np.sin(th), np.cos(th)], axis=-1)
    a_ankle = length * (thdd[:, None] * w - (thd**2)[:, None] * u)
    load = load_mass * (np.asarray(chain.gravity) - a_ankle)
    contact_forces = load[:, None, :]  # (N, 1 contact, 2)

    hamstrings = np.array(
        [
            BICEPS_FEMORIS_ACTIVATION * BICEPS_FEMORIS_LONG_HEAD_MAX,
            SEMIMEMBRANOSUS_ACTIVATION * SEMIMEMBRANOSUS_MAX,
        ]
    )
    # Call 1, a (2, N) batch: row 0 with the hamstrings only, row 1 with a unit quadriceps tension.
    probe = np.zeros((2, n_samples, 3))
    probe[0, :, 1:] = hamstrings
    probe[1, :, 0] = 1.0
    stack = np.broadcast_to
    first = chain.inverse_dynamics(
        stack(theta, (2,) + theta.shape),
        stack(theta_dot, (2,) + theta.shape),
        stack(theta_ddot, (2,) + theta.shape),
        muscle_forces=probe,
        contact_forces=stack(contact_forces, (2,) + contact_forces.shape),
    )
    required = first.joint_torque[0, :, 0]
    hamstring_torque = first.muscle_torque[0, :, 0]
    moment_arm = first.muscle_torque[1, :, 0]  # N m per N of tension = m
    quadriceps = np.maximum((required - hamstring_torque) / moment_arm, 0.0)

    # Call 2: the solved tensions, and each source's share of the loads.
    tensions = np.column_stack([quadriceps, np.broadcast_to(hamstrings, (n_samples, 2))])
    res = chain.inverse_dynamics(
        theta, theta_dot, theta_ddot, muscle_forces=tensions, contact_forces=contact_forces, contributions=True
    )
    on_tibia = res.joint_force_in_link_frame(on="distal")
    return LegExtension(
        t=t,
        knee_flexion=-theta[:, 0],
        knee_torque=res.joint_torque[:, 0],
        quadriceps_moment_arm=moment_arm,
        muscle_forces=tensions,
        joint_force=res.joint_force[:, 0, :],
        compression=on_tibia[:, 0, 0],
        shear=on_tibia[:, 0, 1],
        residual_torque=res.residual_torque[:, 0],
        result=res,
    )


def format_table(r: LegExtension, rows: int = 13) -> str:
    """A fixed-width table of about `rows` samples spread over the motion."""
    idx = np.unique(np.linspace(0, len(r.t) - 1, rows).round().astype(int))
    header = (
        f"{'t':>5} {'knee flexion':>12} {'ext. torque':>11} {'quad arm':>8} {'quadriceps':>10} "
        f"{'|joint force|':>13} {'compression':>11} {'shear':>8}\n"
        f"{'(s)':>5} {'(deg)':>12} {'(N m)':>11} {'(mm)':>8} {'(N)':>10} "
        f"{'(N)':>13} {'(N)':>11} {'(N)':>8}"
    )
    lines = [header, "-" * len(header.splitlines()[0])]
    for i in idx:
        lines.append(
            f"{r.t[i]:5.2f} {math.degrees(r.knee_flexion[i]):12.1f} {r.knee_torque[i]:11.1f} "
            f"{1000 * r.quadriceps_moment_arm[i]:8.1f} {r.muscle_forces[i, 0]:10.0f} "
            f"{float(np.hypot(*r.joint_force[i])):13.0f} {r.compression[i]:11.0f} {r.shear[i]:8.0f}"
        )
    return "\n".join(lines)


# Short names of the demo chain's sources, for the printed shares.
SHORT_LABELS = {
    "muscle:quadriceps": "quadriceps",
    "muscle:biceps_femoris_long_head": "biceps femoris",
    "muscle:semimembranosus": "semimembranosus",
    "contact:ankle_weight": "ankle weight",
    "gravity:shank_foot": "shank weight",
    "angular_acceleration:shank_foot": "angular accel.",
    "angular_velocity:shank_foot": "angular vel.",
}

# The knee angles at which the demo lists the shares, deg of flexion (extension phase).
SHARE_ANGLES = (90.0, 60.0, 30.0, 0.0)


def format_shares(r: LegExtension) -> str:
    """For each sample of r: the knee compression and shear on the tibia, then every share
    of at least 0.5 N by source, largest first, in N."""
    res = r.result
    assert res.sources is not None
    parts = res.joint_force_contributions_in_link_frame(on="distal")[:, 0]  # (N, S, 2)
    lines = []
    for i in range(len(r.t)):
        for c, (name, total) in enumerate((("compression", r.compression[i]), ("shear", r.shear[i]))):
            values = parts[i, :, c]
            order = [j for j in np.argsort(-np.abs(values), kind="stable") if abs(values[j]) >= 0.5]
            shown = [f"{SHORT_LABELS.get(res.sources[j], res.sources[j])} {values[j]:+.0f}" for j in order]
            angle = f"{math.degrees(r.knee_flexion[i]):4.0f} deg" if c == 0 else ""
            line = f"{angle:>8}  {name:<11} {total:+6.0f} ="
            indent = len(line)
            for k, item in enumerate(shown):  # wrap between items at 92 columns
                sep = "," if k < len(shown) - 1 else ""
                if len(line) + 1 + len(item) + len(sep) > 92 and len(line) > indent:
                    lines.append(line)
                    line = " " * indent
                line += f" {item}{sep}"
            lines.append(line)
    return "\n".join(lines)


def write_shear_plot(r: LegExtension, path: str) -> str:
    """The contributions to the knee shear on the tibia over the motion, as a PNG at `path`
    (needs matplotlib). Returns the path."""
    from matplotlib.figure import Figure

    from jointload.plot import plot_contributions

    fig = Figure(figsize=(10.0, 5.5), layout="constrained")
    ax = fig.add_subplot()
    plot_contributions(r.result, 1, "shear", ax=ax, time=r.t, on="distal")
    ax.set_title(
        "Seated leg extension: shares of the knee shear on the tibia\n"
        "(> 0: the femur pushes the tibia anteriorly, PCL-type load; < 0: ACL-type load)"
    )
    ax.set_xlabel("time (s): knee flexion 90 deg at 0 s, full extension at 1.5 s, 90 deg at 3 s")
    ax.axvline(PERIOD / 2.0, color="0.4", linewidth=0.8, linestyle=":")
    fig.savefig(path, dpi=110)
    return path


@dataclass
class Estimated:
    """The leg extension with muscle forces from static optimisation (p = 2) instead of the
    measured co-contraction, at the times `t`."""

    t: NDArray[np.float64]
    knee_flexion: NDArray[np.float64]
    muscle_forces: NDArray[np.float64]  # (N, 3): quadriceps, biceps femoris, semimembranosus
    shear: NDArray[np.float64]
    compression: NDArray[np.float64]
    status: NDArray[np.str_]


def leg_extension_estimated(
    body_mass: float = 75.0, stature: float = 1.75, load_mass: float = 15.0, t: NDArray[np.float64] | None = None
) -> Estimated:
    """The same motion and load, the three muscles' forces estimated by static optimisation
    (the sum of squared activations, F_max from Rajagopal et al. 2015), then the knee load from
    them. The quadratic cost never activates an antagonist, so the hamstrings carry nothing
    and the quadriceps' shear is not offset."""
    chain = leg_extension_chain(body_mass, stature)
    t, theta, theta_dot, theta_ddot = knee_trajectory(301, t=t)
    length = chain.links[0].length
    th, thd, thdd = theta[:, 0], theta_dot[:, 0], theta_ddot[:, 0]
    u = np.stack([np.cos(th), np.sin(th)], axis=-1)
    w = np.stack([-np.sin(th), np.cos(th)], axis=-1)
    a_ankle = length * (thdd[:, None] * w - (thd**2)[:, None] * u)
    contact_forces = (load_mass * (np.asarray(chain.gravity) - a_ankle))[:, None, :]
    fmax = [QUADRICEPS_MAX, BICEPS_FEMORIS_LONG_HEAD_MAX, SEMIMEMBRANOSUS_MAX]
    so = chain.static_optimization(theta, theta_dot, theta_ddot, contact_forces=contact_forces, max_forces=fmax)
    res = chain.inverse_dynamics(
        theta, theta_dot, theta_ddot, contact_forces=contact_forces, muscle_forces=so.muscle_forces
    )
    on_tibia = res.joint_force_in_link_frame(on="distal")
    return Estimated(
        t=t,
        knee_flexion=-theta[:, 0],
        muscle_forces=so.muscle_forces,
        shear=on_tibia[:, 0, 1],
        compression=on_tibia[:, 0, 0],
        status=so.status,
    )


def format_estimated(measured: LegExtension, estimated: Estimated) -> str:
    """Measured co-contraction against static optimisation, sample by sample."""
    lines = [f"{'knee flexion':>12} {'hamstrings (measured / SO)':>27} {'shear (measured / SO)':>22}"]
    for i in range(len(estimated.t)):
        ham_m = measured.muscle_forces[i, 1:].sum()
        ham_e = estimated.muscle_forces[i, 1:].sum()
        lines.append(
            f"{np.degrees(estimated.knee_flexion[i]):10.0f} deg {ham_m:14.0f} / {ham_e:.0f} N "
            f"{measured.shear[i]:11.0f} / {estimated.shear[i]:.0f} N"
        )
    return "\n".join(lines)


def report(body_mass: float = 75.0, stature: float = 1.75, load_mass: float = 15.0) -> str:
    """The demo's printed text."""
    r = leg_extension(body_mass, stature, load_mass)
    times = np.array([extension_time(a) for a in SHARE_ANGLES])
    at = leg_extension(body_mass, stature, load_mass, t=times)
    estimated = leg_extension_estimated(body_mass, stature, load_mass, t=times)
    chain = leg_extension_chain(body_mass, stature)
    shank = chain.links[0]
    bf, sm = r.muscle_forces[0, 1], r.muscle_forces[0, 2]
    return "\n".join(
        [
            "Seated leg extension (jointload demo): knee 90 -> 0 -> 90 deg flexion in 3 s",
            f"  subject {body_mass:g} kg, {stature:g} m; shank + foot {shank.mass:.2f} kg, "
            f"{shank.length:.3f} m, I_C {shank.inertia:.4f} kg m^2 (Winter 2009, Table 4.1)",
            f"  ankle weight {load_mass:g} kg; hamstring co-contraction: biceps femoris {bf:.0f} N, "
            f"semimembranosus {sm:.0f} N",
            "",
            format_table(r),
            "",
            "ext. torque: knee torque required by the motion (extension positive); quad arm: quadriceps",
            "moment arm; quadriceps: tension that makes the muscles produce that torque. Compression",
            "and shear: the femur's force on the tibia (bone-on-bone plus ligaments) in the tibial",
            "frame; shear > 0: the femur pushes the tibia anteriorly (a PCL-type load); shear < 0:",
            "it pulls the tibia posteriorly, the restraint the ACL provides near extension.",
            f"max |residual torque| over the motion: {np.max(np.abs(r.residual_torque)):.1e} N m",
            "",
            "Where the knee load comes from (contributions=True): the exact share of each source, N,",
            "largest first, during the extension:",
            format_shares(at),
            "",
            "A muscle's share is the joint's reaction to its pull: the quadriceps presses the tibia",
            "onto the femur and, near extension, draws it forward (shear < 0: what the ACL resists);",
            "the co-contracting hamstrings push the shear the other way (> 0). The weights of the",
            "shank and of the ankle weight, and the shank's motion, make up the rest; the shares add",
            "up to the totals exactly (a share is what the load would be with that source alone).",
            "",
            "Muscle forces by static optimisation instead (chain.static_optimization, p = 2, F_max:",
            f"quadriceps {QUADRICEPS_MAX:.0f} N, the four heads; hamstrings as above; Rajagopal et al. 2015):",
            format_estimated(at, estimated),
            "The sum of squared activations never co-contracts: the hamstrings carry nothing and the",
            "shear is the quadriceps' alone. The measured co-contraction is a modelling input this",
            "cost cannot produce; give it as muscle_forces, as above, when it matters.",
        ]
    )

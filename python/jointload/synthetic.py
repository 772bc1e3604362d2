"""A synthetic walking trial in OpenSim's file formats, with its exact joint loads.

Made for trying the pipeline (``jointload analyze``) and for testing it: the motion is given
by smooth closed-form curves, so its derivatives, and hence the joint loads, are known
exactly. It is *not* a measured trial: the curves are shaped after the usual adult walking
pattern (one 1.1 s stride at about 1.3 m/s; the hip flexed about 25° at heel strike and
extended about 10° at 45 % of the stride; a knee-flexion bump of about 15° in loading response
and about 60° in swing; the ankle plantarflexing after heel strike, dorsiflexing through stance
and plantarflexing at push-off) and the ground reaction after its usual double-humped shape
(1.1 body weights at the humps, 0.8 in between, braking then propulsion of 0.2 body weights,
the centre of pressure moving from the heel to the forefoot), with numbers chosen here.

:func:`walking_trial` builds it for a :func:`jointload.models.lower_limb` chain;
:meth:`WalkingTrial.write` writes ``ik.mot`` (gait2392 coordinates in degrees: knee flexion
negative) and ``grf.mot`` (plate 1 under the right foot, plate 2 under the left, OpenSim
external-loads columns; unloaded rows carry the junk centre of pressure real plates give).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

import jointload as jl
from jointload import io as jio

__all__ = ["WalkingTrial", "walking_trial"]

_Array = NDArray[np.float64]

STRIDE = 1.1  # s
SPEED = 1.3  # m/s
STANCE = 0.6  # of the stride

# Coordinates (deg) as c + sum of a * exp(-((phase - m) / w)^2) + sum of b * sin(2 pi k phase + p)
_GAUSS = {
    "hip_flexion": (8.0, [], [(18.0, 1.0, math.pi / 2 - 2 * math.pi * 0.95)]),
    "knee_flexion": (3.0, [(15.0, 0.15, 0.07), (60.0, 0.70, 0.13)], []),
    "ankle_angle": (1.0, [(-7.0, 0.07, 0.05), (12.0, 0.45, 0.12), (-20.0, 0.64, 0.06)], []),
    "pelvis_tilt": (-2.0, [], [(2.0, 2.0, 0.0)]),
}


def _curve(name: str, t: _Array) -> tuple[_Array, _Array, _Array]:
    """Value, first and second time derivative of a coordinate (deg, deg/s, deg/s^2)."""
    c, gauss, sines = _GAUSS[name]
    phase = t / STRIDE
    v = np.full_like(t, c)
    d1 = np.zeros_like(t)
    d2 = np.zeros_like(t)
    for a, m, w in gauss:
        u = (phase - m) / w
        g = a * np.exp(-u * u)
        du = 1.0 / (w * STRIDE)
        v += g
        d1 += g * (-2.0 * u) * du
        d2 += g * (4.0 * u * u - 2.0) * du * du
    for b, k, p in sines:
        om = 2.0 * math.pi * k / STRIDE
        arg = om * t + p
        v += b * np.sin(arg)
        d1 += b * om * np.cos(arg)
        d2 -= b * om * om * np.sin(arg)
    return v, d1, d2


@dataclass
class WalkingTrial:
    """The trial: ``time`` (N,) s of the motion and ``grf_time`` of the plates; ``coordinates``
    the gait2392 columns (deg, m); ``grf`` the plates' columns; ``theta``, ``theta_dot``,
    ``theta_ddot`` (N, 3) the exact absolute link angles of the chain and their derivatives;
    ``base_acceleration`` (N, 2) the exact hip acceleration and ``hip_position`` (N, 2) its
    position in the files' frame; ``contact_forces`` (N, 1, 2),
    ``contact_points`` (N, 1, 2) (world frame, from the hip) and ``contact_moments`` (N, 1) the
    exact right-foot load at the motion's times; ``exact`` the chain's inverse dynamics with
    them."""

    chain: jl.Chain
    time: _Array
    grf_time: _Array
    coordinates: dict[str, _Array]
    grf: dict[str, _Array]
    theta: _Array
    theta_dot: _Array
    theta_ddot: _Array
    base_acceleration: _Array
    contact_forces: _Array
    contact_points: _Array
    contact_moments: _Array
    hip_position: _Array
    exact: jl.InverseDynamics

    def write(self, folder: str | os.PathLike[str]) -> tuple[str, str]:
        """Write ``ik.mot`` and ``grf.mot`` in ``folder``; returns their paths."""
        folder = os.fspath(folder)
        os.makedirs(folder, exist_ok=True)
        ik, grf = os.path.join(folder, "ik.mot"), os.path.join(folder, "grf.mot")
        jio.write_sto(ik, {"time": self.time, **self.coordinates}, name="synthetic_walk_ik", in_degrees=True)
        jio.write_sto(grf, {"time": self.grf_time, **self.grf}, name="synthetic_walk_grf")
        return ik, grf


def _plate(t: _Array, start: float, ankle_x: _Array, body_weight: float) -> dict[str, _Array]:
    """One plate's columns: a stance from ``start`` (s), the foot's ankle at ``ankle_x`` (m)
    at the times ``t``; the centre of pressure rolls from 5 cm behind the ankle (the heel) to
    15 cm ahead of it (the forefoot)."""
    s = (t - start) / (STANCE * STRIDE)
    on = (s >= 0.0) & (s <= 1.0)
    fy = np.where(on, body_weight * (1.178 * np.sin(np.pi * s) + 0.378 * np.sin(3 * np.pi * s)), 0.0)
    fx = np.where(on, -0.2 * body_weight * np.sin(2 * np.pi * s), 0.0)
    # Unloaded: the centre of pressure of an unloaded plate is noise over a near-zero force.
    px = np.where(on, ankle_x - 0.05 + 0.20 * np.clip(s, 0.0, 1.0), 300.0 * np.cos(37.0 * t))
    return {"vx": fx, "vy": fy, "vz": np.zeros_like(t), "px": px, "py": np.zeros_like(t), "pz": np.full_like(t, 0.1),
            "tx": np.zeros_like(t), "ty": np.where(on, 2.0 * np.sin(np.pi * s), 0.0), "tz": np.zeros_like(t)}


def _motion(chain: jl.Chain, t: _Array) -> dict[str, _Array]:
    """The coordinates, the exact link angles and their derivatives, the hip's position and
    acceleration and the ankle's position at the times ``t``."""
    from jointload import _gait10dof18musc as g10

    hip, hip1, hip2 = _curve("hip_flexion", t)
    knee, knee1, knee2 = _curve("knee_flexion", t)
    ankle, ankle1, ankle2 = _curve("ankle_angle", t)
    tilt, tilt1, tilt2 = _curve("pelvis_tilt", t)
    r = math.pi / 180.0
    t1, t2, t3 = np.radians(g10.GEOMETRY["default_angles_deg"])
    # As lower_limb_angles maps them: thigh = t1 + tilt + hip, shank = thigh + (t2 - t1) - knee
    # flexion, foot = shank + (t3 - t2) + ankle.
    theta = np.column_stack([t1 + r * (tilt + hip), t2 + r * (tilt + hip - knee), t3 + r * (tilt + hip - knee + ankle)])
    theta_dot = r * np.column_stack([tilt1 + hip1, tilt1 + hip1 - knee1, tilt1 + hip1 - knee1 + ankle1])
    theta_ddot = r * np.column_stack([tilt2 + hip2, tilt2 + hip2 - knee2, tilt2 + hip2 - knee2 + ankle2])
    # The hip: the pelvis origin plus the model's hip offset, scaled with the thigh, turned by the tilt.
    k = chain.links[0].length / g10.GEOMETRY["segments"]["thigh"]["length"]
    hx, hy = (k * v for v in g10.GEOMETRY["hip_in_pelvis"])
    om = 4.0 * math.pi / STRIDE
    c, s = np.cos(tilt * r), np.sin(tilt * r)
    offset = np.column_stack([c * hx - s * hy, s * hx + c * hy])
    turned = np.column_stack([-s * hx - c * hy, c * hx - s * hy])  # d(offset)/d(tilt)
    pelvis = np.column_stack([SPEED * t + 0.01 * np.sin(om * t), 0.02 * np.cos(om * t)])
    pelvis2 = np.column_stack([-0.01 * om * om * np.sin(om * t), -0.02 * om * om * np.cos(om * t)])
    lengths = [link.length for link in chain.links[:2]]
    ankle_from_hip = sum(L * np.column_stack([np.cos(theta[:, i]), np.sin(theta[:, i])]) for i, L in enumerate(lengths))
    return {
        "hip": hip, "knee": knee, "ankle": ankle, "tilt": tilt, "pelvis": pelvis,
        "theta": theta, "theta_dot": theta_dot, "theta_ddot": theta_ddot,
        "hip_position": pelvis + offset,
        "base_acceleration": pelvis2 + turned * (tilt2 * r)[:, None] - offset * ((tilt1 * r) ** 2)[:, None],
        "ankle_position": pelvis + offset + ankle_from_hip,
    }


def walking_trial(
    body_mass: float = 75.0,
    height: float = 1.75,
    *,
    rate: float = 100.0,
    grf_rate: float = 1000.0,
    noise_deg: float = 0.0,
    seed: int = 0,
) -> WalkingTrial:
    """One stride of the right leg (heel strike at 0 s), sampled at ``rate`` Hz from -0.2 s to
    1.3 s (margins for the filter), the plates at ``grf_rate`` Hz over the same span, for a
    subject of ``body_mass`` kg and ``height`` m. ``noise_deg`` adds Gaussian noise of that
    standard deviation (deg) to the angle columns (and 1 mm per degree to the pelvis position);
    the exact arrays stay noise-free."""
    from jointload.models import lower_limb

    chain = lower_limb(body_mass, height)
    t = np.arange(round(1.5 * rate) + 1) / rate - 0.2
    tg = np.arange(round(1.5 * grf_rate) + 1) / grf_rate - 0.2
    m, mg = _motion(chain, t), _motion(chain, tg)
    # The pelvis height that puts the ankle 8 cm above the floor at mid-stance.
    mid = _motion(chain, np.array([0.3 * STRIDE]))
    lift = 0.08 - float(mid["ankle_position"][0, 1])
    bw = body_mass * 9.81
    right = _plate(tg, 0.0, mg["ankle_position"][:, 0], bw)
    # The left foot: the right one's path half a stride later and half a stride ahead.
    left_x = _motion(chain, tg - 0.5 * STRIDE)["ankle_position"][:, 0] + 0.5 * SPEED * STRIDE
    left = _plate(tg, 0.5 * STRIDE, left_x, bw)
    grf: dict[str, _Array] = {}
    for number, plate in (("1", right), ("2", left)):
        for kind in ("v", "p"):
            for a in "xyz":
                grf[f"{number}_ground_force_{kind}{a}"] = plate[kind + a]
    for number, plate in (("1", right), ("2", left)):
        for a in "xyz":
            grf[f"{number}_ground_torque_{a}"] = plate["t" + a]
    # The exact right-foot load at the motion's times, applied at its centre of pressure.
    exact_plate = _plate(t, 0.0, m["ankle_position"][:, 0], bw)
    forces = np.column_stack([exact_plate["vx"], exact_plate["vy"]])[:, None, :]
    cop = np.column_stack([np.where(exact_plate["vy"] > 0.0, exact_plate["px"], 0.0), np.zeros_like(t)])
    hip_position = m["hip_position"] + np.array([0.0, lift])
    points = (cop - hip_position)[:, None, :]
    moments = exact_plate["tz"][:, None]
    theta, theta_dot, theta_ddot = m["theta"], m["theta_dot"], m["theta_ddot"]
    base_acceleration = m["base_acceleration"]
    exact = chain.inverse_dynamics(theta, theta_dot, theta_ddot, contact_forces=forces, contact_points=points,
                                   contact_point_frame="world", contact_moments=moments,
                                   base_acceleration=base_acceleration)
    pelvis = m["pelvis"] + np.array([0.0, lift])
    hip, knee, ankle, tilt = m["hip"], m["knee"], m["ankle"], m["tilt"]
    rng = np.random.default_rng(seed)

    def noisy(x: _Array, sd: float) -> _Array:
        return x + rng.normal(0.0, sd, x.shape) if sd > 0 else x

    coordinates = {
        "pelvis_tilt": noisy(tilt, noise_deg),
        "pelvis_tx": noisy(pelvis[:, 0], 1e-3 * noise_deg),
        "pelvis_ty": noisy(pelvis[:, 1], 1e-3 * noise_deg),
        "hip_flexion_r": noisy(hip, noise_deg),
        "knee_angle_r": noisy(-knee, noise_deg),
        "ankle_angle_r": noisy(ankle, noise_deg),
    }
    return WalkingTrial(chain, t, tg, coordinates, grf, theta, theta_dot, theta_ddot, base_acceleration, forces,
                        points, moments, hip_position, exact)

"""Joint angles to jointload's absolute link angles, and back.

jointload's angle θ_i is absolute: link i's direction from the world X axis, counter-clockwise
positive (X forward, Y up; the subject faces +X, seen from the right). Joint angles are
relative: q_i = θ_i − θ_{i−1}, with θ_0 the base's (0 for jointload's bases, which do not
rotate). :func:`absolute_angles` and :func:`relative_angles` convert between them along the
last axis.

:func:`lower_limb_angles` maps the coordinates of OpenSim's gait models onto the links of
``jointload.models.lower_limb``. Two families name and sign them differently:

* ``"gait2392"`` (also gait10dof18musc and most OpenSim 3 gait files): ``knee_angle_r`` is
  negative in flexion;
* ``"rajagopal2015"``: ``knee_angle_r`` is positive in flexion; its files carry
  ``knee_angle_r_beta`` columns, which is how the family is recognised when not named.

In both, ``pelvis_tilt``, ``hip_flexion_<side>`` and ``ankle_angle_<side>`` (dorsiflexion) are
counter-clockwise positive in the sagittal view, so θ_thigh = θ⁰_thigh + tilt + hip flexion,
θ_shank = θ_thigh + (θ⁰_shank − θ⁰_thigh) ∓ knee flexion and θ_foot = θ_shank + (θ⁰_foot −
θ⁰_shank) + dorsiflexion, θ⁰ the model's default pose. A left limb seen from the left, facing
+X, gives the same formulas. The preset's pelvis does not rotate: the tilt turns the limb,
not the pelvis's muscle attachments.
"""

from __future__ import annotations

import warnings
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["absolute_angles", "lower_limb_angles", "relative_angles", "warn_if_degrees"]


def absolute_angles(relative: ArrayLike, base: ArrayLike = 0.0) -> NDArray[np.float64]:
    """θ_i = base + q_1 + … + q_i along the last axis (rad)."""
    q = np.asarray(relative, dtype=np.float64)
    return np.asarray(np.cumsum(q, axis=-1) + np.asarray(base, dtype=np.float64)[..., None], dtype=np.float64)


def relative_angles(absolute: ArrayLike, base: ArrayLike = 0.0) -> NDArray[np.float64]:
    """q_i = θ_i − θ_{i−1} along the last axis, θ_0 = ``base`` (rad)."""
    theta = np.asarray(absolute, dtype=np.float64)
    first = theta[..., :1] - np.asarray(base, dtype=np.float64)[..., None]
    return np.concatenate([first, np.diff(theta, axis=-1)], axis=-1)


def warn_if_degrees(angles: NDArray[np.float64], name: str, stacklevel: int = 2) -> None:
    """Warn when angles taken as radians exceed 2π in magnitude (they look like degrees)."""
    worst = float(np.nanmax(np.abs(angles), initial=0.0))
    if worst > 2 * np.pi:
        warnings.warn(
            f"{name}: angles up to {worst:.3g} taken as radians look like degrees; pass in_degrees=True "
            "(or write inDegrees=yes in the file's header)",
            stacklevel=stacklevel + 1,
        )


def _column(table: Any, names: list[str]) -> NDArray[np.float64] | None:
    """The first of ``names`` found in ``table``, as a plain column or an OpenSim 4 state
    path; None when absent."""
    from jointload.io import column_names

    keys = column_names(table)
    for name in names:
        for k in keys:
            # A plain coordinate name, or an OpenSim 4 path /jointset/<joint>/<coordinate>/value.
            parts = k.strip("/").split("/")
            if k == name or (len(parts) >= 2 and parts[-1] == "value" and parts[-2] == name):
                return np.asarray(table[k], dtype=np.float64)
    return None


def lower_limb_angles(
    coordinates: Any,
    *,
    side: Literal["right", "left"] = "right",
    family: Literal["gait2392", "rajagopal2015"] | None = None,
    in_degrees: bool | None = None,
    name: str = "coordinates",
) -> tuple[NDArray[np.float64], str]:
    """The absolute angles (N, 3) of ``jointload.models.lower_limb``'s thigh, shank and foot
    from OpenSim coordinates (a table from ``jointload.io.read_sto``, or any mapping of column
    names to arrays), and the model family used. Angles in degrees when ``in_degrees`` (default:
    the table's ``attrs["in_degrees"]``, else radians). A missing ``pelvis_tilt`` is taken as 0;
    a missing hip, knee or ankle column is a ValueError naming it (and the table as ``name``
    says: a file's path, say). A knee angle of the other family's sign (beyond 20° the other
    way in 5 % of the samples) warns."""
    from jointload._gait10dof18musc import GEOMETRY

    s = {"right": "r", "left": "l"}.get(side)
    if s is None:
        raise ValueError(f"side: expected 'right' or 'left', found {side!r}")
    if family is None:
        family = "rajagopal2015" if _column(coordinates, [f"knee_angle_{s}_beta"]) is not None else "gait2392"
    if family not in ("gait2392", "rajagopal2015"):
        raise ValueError(f"family: expected 'gait2392' or 'rajagopal2015', found {family!r}")
    if in_degrees is None:
        in_degrees = bool(getattr(coordinates, "attrs", {}).get("in_degrees") or False)
    scale = np.pi / 180.0 if in_degrees else 1.0
    found = {}
    for what in (f"hip_flexion_{s}", f"knee_angle_{s}", f"ankle_angle_{s}"):
        c = _column(coordinates, [what])
        if c is None:
            raise ValueError(f"{name}: expected a column {what!r} (or /jointset/…/{what}/value), found none")
        found[what] = c * scale
    if not in_degrees:
        warn_if_degrees(np.column_stack(list(found.values())), name, stacklevel=3)
    # Knee flexion is negative in gait2392's files (range -120..10 deg) and positive in Rajagopal
    # 2015's (about 0..120 deg): a knee well past full extension the other way (20 deg, in 5 %
    # of the samples) was probably written by the other family.
    knee = found[f"knee_angle_{s}"]
    beyond = np.radians(20.0)
    if knee.size and np.isfinite(knee).any():
        high, low = float(np.nanpercentile(knee, 95)), float(np.nanpercentile(knee, 5))
        if (family == "gait2392" and high > beyond) or (family == "rajagopal2015" and low < -beyond):
            other = "rajagopal2015" if family == "gait2392" else "gait2392"
            sign, extreme = ("positive", high) if family == "gait2392" else ("negative", low)
            warnings.warn(
                f"{name}: knee_angle_{s} reaches {np.degrees(extreme):.0f} deg, flexion {sign} as in {other}'s "
                f"files, but is read as {family}'s; name the family (mapping=) if that is wrong",
                stacklevel=2,
            )
    tilt_column = _column(coordinates, ["pelvis_tilt"])
    tilt = np.zeros_like(found[f"hip_flexion_{s}"]) if tilt_column is None else tilt_column * scale
    knee_flexion = -found[f"knee_angle_{s}"] if family == "gait2392" else found[f"knee_angle_{s}"]
    t1, t2, t3 = np.radians(GEOMETRY["default_angles_deg"])
    thigh = t1 + tilt + found[f"hip_flexion_{s}"]
    shank = thigh + (t2 - t1) - knee_flexion
    foot = shank + (t3 - t2) + found[f"ankle_angle_{s}"]
    return np.column_stack([thigh, shank, foot]), family

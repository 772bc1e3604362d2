"""From recorded motion to joint loads: :func:`analyze` (needs scipy).

``analyze(chain, "ik.mot", "grf.mot", plates={"": "ground"})`` reads the motion (and the
ground reaction), filters both with the same zero-lag low-pass, differentiates the angles and
the base position twice, and runs inverse dynamics (and, when asked, static optimisation)
over the whole record in one batched call. The :class:`Analysis` it returns holds every
intermediate array, what was chosen and why (``provenance``), and writes the loads out
(``to_sto``, ``to_csv``, ``to_dataframe``, ``to_xarray``) and plots them (``plot``).

Which columns are read (``kinematics``: a ``.mot``/``.sto``/``.csv`` path, a pandas DataFrame
or a mapping of names to arrays, with a ``time`` column in seconds):

* a column per link name: the absolute link angles (jointload's θ), and ``<base>_tx`` and
  ``<base>_ty`` (when present) the world position of joint 1 in metres, from which the base
  acceleration follows; without them the base is fixed with joint 1 at the origin of the
  ground-reaction file's frame;
* ``mapping={"thigh": "column", ..., "<base>_tx": "column", "<base>_ty": "column"}``: the same,
  from other column names;
* for a chain made by :func:`jointload.models.lower_limb` (it says so in ``chain.metadata``):
  the coordinates of OpenSim's gait models, ``pelvis_tilt``, ``pelvis_tx``, ``pelvis_ty``,
  ``hip_flexion_<s>``, ``knee_angle_<s>`` and ``ankle_angle_<s>`` of the preset's side, in
  either sign family (``mapping="gait2392"`` or ``"rajagopal2015"``; recognised from the
  columns when not given: see :func:`jointload.kinematics.lower_limb_angles`). Joint 1 (the
  hip) is the pelvis origin plus the model's hip offset (gait10dof18musc: (-0.0707, -0.0661) m
  in the pelvis frame, scaled with the thigh) turned by the pelvis tilt.

Angles are in degrees when the file's header says ``inDegrees=yes`` (or ``in_degrees=True``),
else radians; radians above 2π in magnitude warn (they look like degrees).

The ground reaction (``grf``: a path or a table) is read per force plate with
:func:`jointload.io.force_plates`; ``plates`` routes a plate (by its column prefix or side
infix: ``""`` for ``ground_force_vx``, ``"1"`` for ``1_ground_force_vx``, ``"r"`` for
``ground_force_r_vx``) to a contact of the chain, several plates to one contact adding up. By
default a chain with one contact takes the plate of its preset's side (``"r"``/``"l"``) when the
file names sides, or the file's only plate. Each plate's force and its moment about the file's
origin are filtered (not the centre of pressure, which is meaningless under an unloaded plate
and jumps at contact); rows whose vertical force is below ``grf_threshold`` (N) are taken as
unloaded (force and moment zero) first. The load then acts at the file's origin with that
moment as a free moment, which is the same load as the force at the centre of pressure with
its free moment. The filtered load is interpolated onto the motion's times, and the analysis
keeps the samples inside the ground-reaction record.

Filtering: a second-order Butterworth run forward and backward (fourth order, no lag), 3 dB
down at ``cutoff`` Hz after both passes (:func:`jointload.signal.lowpass`); the ground reaction
with ``grf_cutoff``, which defaults to ``cutoff``: kinematics filtered more than the forces
make spurious joint-moment peaks at heel strike. ``cutoff=None`` (``grf_cutoff=None`` then
too) filters nothing, for data filtered already. The filter pads the record by odd extension;
accelerations in the first and last tenth of a second or so are still less reliable: record a
little more than you analyse. Derivatives: ``derivative="finite"`` (central differences, the
default), ``"savgol"`` or ``"spline"`` (:func:`jointload.signal.derivative`).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Mapping

import numpy as np
from numpy.typing import NDArray

import jointload as jl
from jointload import io as jio
from jointload import kinematics as jk
from jointload import signal as js

__all__ = ["Analysis", "analyze"]

_Array = NDArray[np.float64]

# OpenSim gait-model coordinates of the lower-limb preset, per joint, and the sign that turns
# jointload's (counter-clockwise) joint torque into each family's generalised force.
_COORDINATES = {"hip": "hip_flexion_{s}", "knee": "knee_angle_{s}", "ankle": "ankle_angle_{s}"}
_KNEE_SIGN = {"gait2392": 1.0, "rajagopal2015": -1.0}


def _load(source: Any, what: str) -> tuple[Any, str]:
    """A table from a path or a table; and how to name it in messages."""
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{what}: expected a motion file, found no file {path!r}")
        return jio.read_table(path), path
    if hasattr(source, "columns") or isinstance(source, Mapping):
        return source, what
    raise TypeError(f"{what}: expected a file path, a DataFrame or a mapping of columns, found {type(source).__name__}")


def _time(table: Any, where: str) -> tuple[_Array, float]:
    """The time column (s) and the sampling rate; not increasing, or a gap, is an error naming
    the row."""
    names = jio.column_names(table)
    key = next((n for n in names if n.lower() == "time"), None)
    if key is None:
        raise ValueError(f"{where}: expected a 'time' column, found {names[:5]}")
    t = np.asarray(table[key], dtype=np.float64)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"{where}: expected at least two samples, found {t.size}")
    step = np.diff(t)
    bad = np.flatnonzero(~(step > 0))
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(f"{where}: expected increasing time, found {t[i]!r} s at row {i + 1} after {t[i - 1]!r} s")
    typical = float(np.median(step))
    gaps = np.flatnonzero(step > 1.5 * typical)
    if gaps.size:
        i = int(gaps[0]) + 1
        raise ValueError(
            f"{where}: expected samples every {typical:.6g} s, found a gap of {step[i - 1]:.6g} s before row {i + 1} "
            f"(time {t[i]!r} s); resample the record or cut it there"
        )
    return t, (t.size - 1) / (t[-1] - t[0])


def _column(table: Any, name: str, where: str) -> _Array:
    if name not in jio.column_names(table):
        raise ValueError(f"{where}: expected a column {name!r}, found none (columns: {jio.column_names(table)[:8]}…)")
    return np.asarray(table[name], dtype=np.float64)


def _degrees(table: Any, in_degrees: bool | None) -> bool:
    if in_degrees is not None:
        return in_degrees
    return bool(getattr(table, "attrs", {}).get("in_degrees") or False)


def _angles(
    chain: jl.Chain, table: Any, where: str, mapping: Any, in_degrees: bool | None,
    hip_offset: tuple[float, float] | None,
) -> tuple[_Array, _Array | None, str | None, str]:
    """The absolute link angles (N, n) in rad, joint 1's position (N, 2) or None, the OpenSim
    family used (or None) and how the columns were chosen."""
    if not (mapping is None or isinstance(mapping, Mapping) or mapping in ("gait2392", "rajagopal2015")):
        raise ValueError(f"mapping: expected None, a dict of columns, 'gait2392' or 'rajagopal2015', found {mapping!r}")
    names = set(jio.column_names(table))
    links, base = list(chain.link_names), chain.base_name
    degrees = _degrees(table, in_degrees)
    scale = math.pi / 180.0 if degrees else 1.0
    if isinstance(mapping, Mapping) or (mapping is None and set(links) <= names):
        columns = dict(mapping) if isinstance(mapping, Mapping) else {}
        allowed = set(links) | {f"{base}_tx", f"{base}_ty"}
        unknown = sorted(set(columns) - allowed)
        if unknown:
            raise ValueError(f"mapping: expected keys among the link names {links} and {base!r}_tx/_ty, found {unknown}")
        theta = np.column_stack([_column(table, columns.get(n, n), where) for n in links]) * scale
        if not degrees:
            jk.warn_if_degrees(theta, where, stacklevel=4)
        tx, ty = columns.get(f"{base}_tx", f"{base}_tx"), columns.get(f"{base}_ty", f"{base}_ty")
        position = None
        if tx in names or ty in names:
            position = np.column_stack([_column(table, tx, where), _column(table, ty, where)])
            if not np.isfinite(position).all():
                raise ValueError(f"{where}: expected a finite {base}_tx and {base}_ty, found NaN or infinity")
        how = "the mapping's columns" if columns else "a column per link name"
        return theta, position, None, how + (" (in degrees)" if degrees else " (in radians)")
    meta = chain.metadata
    if meta.get("model") != "lower_limb":
        family_note = f" (mapping={mapping!r} names OpenSim coordinates, which only they have)" if mapping else ""
        raise ValueError(
            f"{where}: expected a column per link {links} (or mapping= naming them), found no "
            f"{sorted(set(links) - names)}; OpenSim coordinates are read for jointload.models.lower_limb "
            f"chains{family_note}"
        )
    side = meta.get("side", "right")
    theta, family = jk.lower_limb_angles(table, side=side, family=mapping, in_degrees=degrees, name=where)  # type: ignore[arg-type]
    s = side[0]
    how = (
        f"OpenSim coordinates of the {side} limb, {family} family "
        + ("(named)" if mapping else f"({'knee_angle_' + s + '_beta present' if family == 'rajagopal2015' else 'no knee_angle_' + s + '_beta column'})")
        + (" in degrees" if degrees else " in radians")
    )
    position = None
    tx, ty, tilt_column = (jk._column(table, [c]) for c in ("pelvis_tx", "pelvis_ty", "pelvis_tilt"))
    if tx is not None or ty is not None:
        from jointload._gait10dof18musc import GEOMETRY

        if tx is None or ty is None:
            missing = "pelvis_tx" if tx is None else "pelvis_ty"
            raise ValueError(f"{where}: expected a column {missing!r} beside the other pelvis translation, found none")
        pelvis = np.column_stack([tx, ty])
        tilt = tilt_column * scale if tilt_column is not None else np.zeros(len(pelvis))
        if hip_offset is None:
            k = chain.links[0].length / GEOMETRY["segments"]["thigh"]["length"]
            hx, hy = (k * v for v in GEOMETRY["hip_in_pelvis"])
        else:
            hx, hy = hip_offset
        if not (np.isfinite(pelvis).all() and np.isfinite(tilt).all()):
            raise ValueError(f"{where}: expected finite pelvis_tx, pelvis_ty and pelvis_tilt, found NaN or infinity")
        c, sn = np.cos(tilt), np.sin(tilt)
        position = pelvis + np.column_stack([c * hx - sn * hy, sn * hx + c * hy])
    return theta, position, family, how


def _filter(x: _Array, fs: float, cutoff: float | None, where: str) -> _Array:
    if cutoff is None:
        return x
    if x.shape[0] <= 9:
        raise ValueError(f"{where}: expected more than 9 samples to filter, found {x.shape[0]} (or pass cutoff=None)")
    return js.lowpass(x, fs, cutoff, axis=0)


def _plate_key(given: str, found: Mapping[str, Any]) -> str:
    """A plate named by its key ("1", "r", "") or by its column prefix as OpenSim's external
    loads name it ("1_ground_force_", "ground_force_r_", "ground_force_")."""
    key = str(given)
    if key not in found:
        key = jio.plate_key_of(key) or key
    if key not in found:
        listed = ", ".join(repr(k) for k in sorted(found))
        raise ValueError(f"plates: expected a plate among {listed} (or its column prefix), found {given!r}")
    return key


def _default_plates(chain: jl.Chain, plates: Mapping[str, Any]) -> dict[str, str]:
    contacts = list(chain.contact_names)
    if not contacts:
        raise ValueError("grf: expected a chain with a contact to put the force plates on, found none")
    if len(contacts) != 1:
        raise ValueError(
            f"plates: expected a mapping of force plates to the chain's contacts {contacts}, found none "
            f"(the file has plates {sorted(plates)})"
        )
    side = chain.metadata.get("side")
    if side is not None and side[0] in plates:
        return {side[0]: contacts[0]}
    if len(plates) == 1:
        return {next(iter(plates)): contacts[0]}
    raise ValueError(
        f"plates: expected which of the file's plates {sorted(plates)} acts on {contacts[0]!r}, found none; "
        f"e.g. plates={{{sorted(plates)[0]!r}: {contacts[0]!r}}}"
    )


@dataclass
class Analysis:
    """What :func:`analyze` computed, sample by sample (N samples, n links, C contacts, M
    muscles): ``time`` (N,) s; ``theta``, ``theta_dot``, ``theta_ddot`` (N, n) the filtered
    absolute link angles and their derivatives (rad, rad/s, rad/s²); ``base_position`` (N, 2)
    m, joint 1 in the files' frame (filtered), and ``base_acceleration`` (N, 2) m/s² (both None
    for a fixed base); ``contact_forces`` (N, C, 2) N, ``contact_points``
    (N, C, 2) m (world frame, from joint 1) and ``contact_moments`` (N, C) N·m, the ground
    reaction as applied; ``loads``, the :class:`jointload.InverseDynamics` result (with the
    estimated muscle forces when ``muscles="static_optimization"``); ``static_optimization``
    (or None); ``family``, the OpenSim coordinate family read (or None); ``provenance``, every
    choice made (cut-offs, design frequencies, derivative method, columns, time window)."""

    chain: jl.Chain
    time: _Array
    theta: _Array
    theta_dot: _Array
    theta_ddot: _Array
    base_position: _Array | None
    base_acceleration: _Array | None
    contact_forces: _Array
    contact_points: _Array
    contact_moments: _Array
    loads: jl.InverseDynamics
    static_optimization: jl.StaticOptimization | None
    family: str | None
    provenance: dict[str, Any] = field(default_factory=dict)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.chain.joint_names)

    def columns(self) -> tuple[dict[str, _Array], dict[str, str]]:
        """The exported columns (name -> (N,) array, ``time`` first) and their units.

        Per joint ``j`` with distal link ``b``: ``j_torque`` (N·m, counter-clockwise on ``b``);
        ``j_on_b_in_ground_fx``/``_fy`` (N, the joint force on ``b`` in the world frame, spanning
        muscles included, as OpenSim's JointReaction names a load on the child body);
        ``j_compression`` and ``j_shear`` (N, the same force in ``b``'s frame: compression
        positive, shear along the link's y axis). For OpenSim coordinates, also
        ``<coordinate>_moment`` (N·m) with that family's sign, as OpenSim's inverse dynamics
        names them. With static optimisation: ``<muscle>_force`` (N)."""
        loads = self.loads
        cols: dict[str, _Array] = {"time": self.time}
        units: dict[str, str] = {"time": "s"}
        tau = loads.joint_torque
        force = loads.joint_force
        link_frame = loads.joint_force_in_link_frame(on="distal")
        for k, (j, b) in enumerate(zip(self.chain.joint_names, self.chain.link_names)):
            cols[f"{j}_torque"] = tau[:, k]
            cols[f"{j}_on_{b}_in_ground_fx"] = -force[:, k, 0]
            cols[f"{j}_on_{b}_in_ground_fy"] = -force[:, k, 1]
            cols[f"{j}_compression"] = link_frame[:, k, 0]
            cols[f"{j}_shear"] = link_frame[:, k, 1]
            units.update({f"{j}_torque": "N m", f"{j}_on_{b}_in_ground_fx": "N", f"{j}_on_{b}_in_ground_fy": "N",
                          f"{j}_compression": "N", f"{j}_shear": "N"})
        if self.family is not None:
            s = self.chain.metadata.get("side", "right")[0]
            for k, j in enumerate(self.chain.joint_names):
                if j in _COORDINATES:
                    sign = _KNEE_SIGN[self.family] if j == "knee" else 1.0
                    name = _COORDINATES[j].format(s=s) + "_moment"
                    cols[name] = sign * tau[:, k]
                    units[name] = "N m"
        if self.static_optimization is not None:
            for m, name in enumerate(self.chain.muscle_names):
                cols[f"{name}_force"] = self.static_optimization.muscle_forces[:, m]
                units[f"{name}_force"] = "N"
        return cols, units

    def to_dataframe(self) -> Any:
        """The exported columns as a pandas DataFrame indexed by ``time`` (s); the units per
        column in ``df.attrs["units"]``, the provenance in ``df.attrs["provenance"]``."""
        import pandas as pd  # type: ignore[import-untyped, unused-ignore]

        cols, units = self.columns()
        frame = pd.DataFrame({k: v for k, v in cols.items() if k != "time"}, index=pd.Index(self.time, name="time"))
        frame.attrs["units"] = {k: v for k, v in units.items() if k != "time"}
        frame.attrs["provenance"] = dict(self.provenance)
        return frame

    def _header(self) -> dict[str, str]:
        out = {"units": "s for time; N m for *_torque and *_moment; N for *_fx, *_fy, *_compression, *_shear, *_force"}
        out.update({f"jointload_{k}": str(v) for k, v in self.provenance.items()})
        return out

    def to_sto(self, path: str | os.PathLike[str]) -> None:
        """Write the exported columns (:meth:`columns`) as an OpenSim storage file, with the
        units and the provenance as header lines."""
        cols, _ = self.columns()
        jio.write_sto(path, cols, name="jointload_joint_loads", header=self._header())

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write the exported columns (:meth:`columns`) as CSV (``time`` first)."""
        cols, _ = self.columns()
        jio.write_csv(path, cols)

    def to_xarray(self) -> Any:
        """An ``xarray.Dataset`` with dims ``time``, ``link``, ``joint``, ``xy``, ``component``
        (compression, shear) and ``muscle``; units (CF style) and long names in each variable's
        attributes, the provenance in the Dataset's."""
        import xarray as xr  # type: ignore[import-not-found, import-untyped, unused-ignore]

        loads = self.loads
        coords = {
            "time": ("time", self.time, {"units": "s"}),
            "link": list(self.chain.link_names),
            "joint": list(self.chain.joint_names),
            "xy": ["x", "y"],
            "component": ["compression", "shear"],
        }
        data: dict[str, Any] = {
            "theta": (("time", "link"), self.theta, {"units": "rad", "long_name": "absolute link angle"}),
            "theta_dot": (("time", "link"), self.theta_dot, {"units": "rad s-1", "long_name": "angular velocity"}),
            "theta_ddot": (("time", "link"), self.theta_ddot, {"units": "rad s-2", "long_name": "angular acceleration"}),
            "joint_torque": (("time", "joint"), loads.joint_torque, {"units": "N m", "long_name": "joint torque"}),
            "joint_force": (("time", "joint", "xy"), -loads.joint_force,
                            {"units": "N", "long_name": "joint force on the distal link, world frame"}),
            "joint_force_in_link_frame": (("time", "joint", "component"), loads.joint_force_in_link_frame(on="distal"),
                                          {"units": "N", "long_name": "joint force on the distal link, its frame"}),
        }
        if self.static_optimization is not None:
            coords["muscle"] = list(self.chain.muscle_names)
            data["muscle_forces"] = (("time", "muscle"), self.static_optimization.muscle_forces,
                                     {"units": "N", "long_name": "muscle tension (static optimisation)"})
        return xr.Dataset(data, coords=coords, attrs={k: str(v) for k, v in self.provenance.items()})

    def plot(self, path: str | os.PathLike[str] | None = None, joint: int | str | None = None) -> Any:
        """A figure of the joint torques and of one joint's compression and shear over time
        (default: the knee when the chain has one, else the last joint); written to ``path``
        (PNG) when given. Returns the matplotlib Figure (needs matplotlib)."""
        from matplotlib.figure import Figure

        names = list(self.chain.joint_names)
        if joint is None:
            k = names.index("knee") if "knee" in names else len(names) - 1
        elif isinstance(joint, str):
            if joint not in names:
                raise ValueError(f"joint: expected one of {names}, found {joint!r}")
            k = names.index(joint)
        else:
            if not 0 <= joint < len(names):
                raise ValueError(f"joint: expected an index in 0..{len(names) - 1}, found {joint!r}")
            k = joint
        fig = Figure(figsize=(9.0, 6.5), layout="constrained")
        top, bottom = fig.subplots(2, 1, sharex=True)
        for i, j in enumerate(names):
            top.plot(self.time, self.loads.joint_torque[:, i], label=j)
        top.set_ylabel("joint torque (N m)\n(counter-clockwise on the distal link)")
        top.legend(loc="best")
        top.axhline(0.0, color="0.6", linewidth=0.6)
        lf = self.loads.joint_force_in_link_frame(on="distal")
        b = self.chain.link_names[k]
        bottom.plot(self.time, lf[:, k, 0], label=f"{names[k]} compression on the {b}")
        bottom.plot(self.time, lf[:, k, 1], label=f"{names[k]} shear on the {b}")
        bottom.axhline(0.0, color="0.6", linewidth=0.6)
        bottom.set_ylabel("joint force (N)")
        bottom.set_xlabel("time (s)")
        bottom.legend(loc="best")
        threshold = max(float(self.provenance.get("grf_threshold_n", 20.0)), 1.0)
        loaded = np.any(self.contact_forces[..., 1] >= threshold, axis=-1) if self.contact_forces.size else None
        if loaded is not None and loaded.any():
            for ax in (top, bottom):
                ax.fill_between(self.time, 0, 1, where=loaded, transform=ax.get_xaxis_transform(), color="0.92",
                                zorder=0, label="ground reaction on" if ax is bottom else None)
            bottom.legend(loc="best")
        source = "static optimisation muscle forces" if self.static_optimization is not None else "no muscle forces"
        fig.suptitle(f"Joint loads ({source}; filtered at {self.provenance.get('cutoff_hz')} Hz)")
        if path is not None:
            fig.savefig(os.fspath(path), dpi=110)
        return fig


def analyze(
    chain: jl.Chain,
    kinematics: Any,
    grf: Any = None,
    *,
    plates: Mapping[str, str] | None = None,
    cutoff: float | None = 6.0,
    grf_cutoff: float | None = None,
    muscles: Literal["static_optimization"] | None = None,
    mapping: Mapping[str, str] | Literal["gait2392", "rajagopal2015"] | None = None,
    formulation: Literal["distal", "proximal"] = "distal",
    threads: int | None = None,
    derivative: Literal["finite", "savgol", "spline"] = "finite",
    grf_threshold: float = 20.0,
    in_degrees: bool | None = None,
    hip_offset: tuple[float, float] | None = None,
    progress: Callable[[str], None] | None = None,
) -> Analysis:
    """Joint loads from recorded motion (and ground reaction); see the module docstring for
    which columns are read, how the ground reaction is applied and how both are filtered.

    ``muscles="static_optimization"`` estimates the muscle tensions
    (:meth:`jointload.Chain.static_optimization`, default options) and computes the joint forces
    with them; ``muscles=None`` computes them without muscles. ``formulation`` and ``threads``
    go to :meth:`jointload.Chain.inverse_dynamics`; ``"proximal"`` needs the load on the base,
    so a plate must be routed to a contact on the base. ``hip_offset``: for OpenSim
    coordinates, the hip centre in the pelvis frame (m, x forward, y up) of the model the file
    was made with (default: gait10dof18musc's, scaled with the thigh; Rajagopal 2015's and
    scaled models differ: read it from the model's hip joint). Mistakes in the files or the arguments raise
    ValueError (or FileNotFoundError, TypeError) naming the file, the row or the column.
    ``progress``, when given, is called with the name of each stage as it starts (the command
    line shows them on a terminal)."""
    say = progress or (lambda stage: None)
    say("reading the motion")
    table, where = _load(kinematics, "kinematics")
    time, fs = _time(table, where)
    if muscles not in (None, "static_optimization"):
        raise ValueError(f"muscles: expected None or 'static_optimization', found {muscles!r}")
    if cutoff is not None and not (0.0 < float(cutoff) < fs / 2):
        raise ValueError(f"cutoff: expected a frequency in (0, {fs / 2:g}) Hz for {where} at {fs:.6g} Hz, found {cutoff!r}")
    if not (grf_threshold >= 0.0 and math.isfinite(grf_threshold)):
        raise ValueError(f"grf_threshold: expected a force >= 0 N, found {grf_threshold!r}")
    if formulation not in ("distal", "proximal"):
        raise ValueError(f"formulation: expected 'distal' or 'proximal', found {formulation!r}")
    fewest = {"finite": 3, "savgol": 11, "spline": 6}
    if derivative not in fewest:
        raise ValueError(f"derivative: expected 'finite', 'savgol' or 'spline', found {derivative!r}")
    if time.size < fewest[derivative]:
        raise ValueError(f"{where}: expected at least {fewest[derivative]} samples for derivative={derivative!r}, "
                         f"found {time.size}")
    theta_raw, position, family, how = _angles(chain, table, where, mapping, in_degrees, hip_offset)
    provenance: dict[str, Any] = {
        "kinematics": where,
        "columns": how,
        "sampling_rate_hz": round(fs, 6),
        "cutoff_hz": cutoff,
        "filter": "Butterworth, order 2, two passes (zero lag), odd padding" if cutoff is not None else "none",
        "derivative": derivative,
    }
    if cutoff is not None:
        provenance["design_cutoff_hz"] = round(js.design_cutoff(cutoff, fs, 2), 6)
    say("filtering and differentiating the motion")
    if not np.isfinite(theta_raw).all():
        raise ValueError(f"{where}: expected finite angles, found NaN or infinity (fill or cut the gaps first)")
    theta = _filter(theta_raw, fs, cutoff, where)
    theta_dot = js.derivative(theta, fs, order=1, method=derivative)
    theta_ddot = js.derivative(theta, fs, order=2, method=derivative)
    base_acceleration = None
    hip = np.zeros((time.size, 2))
    if position is not None:
        hip = _filter(position, fs, cutoff, where)
        base_acceleration = js.derivative(hip, fs, order=2, method=derivative)
        provenance["base"] = "joint 1's position from the columns, filtered, differentiated twice"
    else:
        provenance["base"] = "fixed, joint 1 at the ground-reaction frame's origin"
    C = chain.n_contacts
    forces = np.zeros((time.size, C, 2))
    moments = np.zeros((time.size, C))
    points = np.zeros((time.size, C, 2))
    keep = np.ones(time.size, dtype=bool)
    if grf is not None:
        say("reading and filtering the ground reaction")
        grf_table, grf_where = _load(grf, "grf")
        grf_time, grf_fs = _time(grf_table, grf_where)
        found = jio.force_plates(grf_table)
        if not found:
            raise ValueError(f"{grf_where}: expected force-plate columns (ground_force_vx, …), found none")
        routes = dict(plates) if plates is not None else _default_plates(chain, found)
        contacts = list(chain.contact_names)
        fc = cutoff if grf_cutoff is None else grf_cutoff
        if fc is not None and not (0.0 < float(fc) < grf_fs / 2):
            raise ValueError(f"grf_cutoff: expected a frequency in (0, {grf_fs / 2:g}) Hz for {grf_where}, found {fc!r}")
        provenance.update({"grf": grf_where, "grf_sampling_rate_hz": round(grf_fs, 6), "grf_cutoff_hz": fc,
                           "grf_threshold_n": grf_threshold, "plates": dict(routes)})
        inside = (time >= grf_time[0] - 1e-9) & (time <= grf_time[-1] + 1e-9)
        if not inside.any():
            raise ValueError(
                f"grf: expected a record covering some of the motion's samples ({time[0]:g}..{time[-1]:g} s), "
                f"found {grf_time[0]:g}..{grf_time[-1]:g} s"
            )
        keep &= inside
        for given, contact in routes.items():
            key = _plate_key(given, found)
            if contact not in contacts:
                raise ValueError(f"plates: expected contacts among {contacts}, found {contact!r} (plate {key!r})")
            plate = found[key]
            f = plate.force[:, :2].copy()
            bad = np.flatnonzero(~np.isfinite(f).all(axis=1))
            if bad.size:
                i = int(bad[0])
                raise ValueError(f"{grf_where}: plate {key!r}: expected a finite force, found NaN or infinity at row "
                                 f"{i + 1} (time {grf_time[i]:g} s)")
            moment = plate.point[:, 0] * f[:, 1] - plate.point[:, 1] * f[:, 0] + plate.torque[:, 2]
            unloaded = f[:, 1] < grf_threshold
            f[unloaded] = 0.0
            moment[unloaded] = 0.0
            bad = np.flatnonzero(~np.isfinite(moment))
            if bad.size:
                i = int(bad[0])
                raise ValueError(f"{grf_where}: plate {key!r}: expected a finite centre of pressure and torque while "
                                 f"loaded, found NaN or infinity at row {i + 1} (time {grf_time[i]:g} s)")
            load = _filter(np.column_stack([f, moment]), grf_fs, fc, grf_where)
            c = contacts.index(contact)
            for axis in range(3):
                resampled = np.interp(time, grf_time, load[:, axis])
                if axis < 2:
                    forces[:, c, axis] += resampled
                else:
                    moments[:, c] += resampled
        # The file's origin, from joint 1: where each load acts, its moment taken about it.
        points[:] = -hip[:, None, :]
    if formulation == "proximal":
        on_base = [name for name, c in zip(chain.contact_names, chain.contacts) if c.link in (0, chain.base_name)]
        loaded = grf is not None and any(contact in on_base for contact in provenance["plates"].values())
        if not loaded:
            raise ValueError(
                "formulation: 'proximal' takes the joint forces from the base's side, which needs the load on the "
                f"base; expected a plate routed to a contact on the base (contacts on it: {on_base}), found none; "
                "use 'distal'"
            )
    if not keep.all():
        provenance["time_window_s"] = (float(time[keep][0]), float(time[keep][-1]))
    rows = np.flatnonzero(keep)
    time, theta, theta_dot, theta_ddot = (np.ascontiguousarray(a[rows]) for a in (time, theta, theta_dot, theta_ddot))
    forces, points, moments = (np.ascontiguousarray(a[rows]) for a in (forces, points, moments))
    base_position = None
    if base_acceleration is not None:
        base_acceleration = np.ascontiguousarray(base_acceleration[rows])
        base_position = np.ascontiguousarray(hip[rows])
    common = dict(contact_forces=forces, contact_points=points, contact_point_frame="world", contact_moments=moments,
                  base_acceleration=base_acceleration)
    so = None
    muscle_forces = None
    if muscles == "static_optimization":
        say(f"static optimisation of {time.size} samples")
        so = chain.static_optimization(theta, theta_dot, theta_ddot, threads=threads, **common)  # type: ignore[arg-type]
        muscle_forces = so.muscle_forces
        provenance["muscles"] = "static optimisation (exponent 2, no reserves)"
    else:
        provenance["muscles"] = "none"
    say(f"inverse dynamics of {time.size} samples")
    loads = chain.inverse_dynamics(theta, theta_dot, theta_ddot, muscle_forces=muscle_forces, formulation=formulation,
                                   threads=threads, **common)  # type: ignore[arg-type]
    if family is not None:
        provenance["family"] = family
    return Analysis(chain, time, theta, theta_dot, theta_ddot, base_position, base_acceleration, forces, points, moments,
                    loads, so, family, provenance)

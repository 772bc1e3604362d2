"""jointload over labelled arrays: ``xarray`` in, an ``xarray.Dataset`` out, dask-backed or not.

The batched algorithms of :class:`jointload.Chain` with named dimensions. Signatures mirror the
methods with the chain first::

    import jointload as jl

    ds = jl.xarray.inverse_dynamics(chain, theta, theta_dot, theta_ddot,
                                    muscle_forces=forces, contributions=True)
    ds.joint_torque.sel(joint="knee")          # dims (..., ) with the batch dims kept
    ds.joint_force_contributions.sel(joint="knee", source="muscle:vasti", xy="y")

Inputs are ``xarray.DataArray`` objects. Their per-sample dimensions have fixed names:

=====================================  ==========================
input                                  per-sample dimensions
=====================================  ==========================
theta, theta_dot, theta_ddot           ``link``
joint_torque                           ``joint``
muscle_forces, max_forces              ``muscle``
contact_forces, contact_points         ``contact``, ``xy``
contact_moments                        ``contact``
base_acceleration                      ``xy``
moment_arms                            ``joint``, ``muscle``
=====================================  ==========================

Every other dimension is a batch dimension (``time``, ``trial``, ``subject``, …), kept in the
result, in any order, and broadcast by name between the inputs (an input without ``trial``
applies to every trial). Batch coordinates must agree between inputs (``join="exact"``). A
per-sample dimension with a coordinate must carry the chain's names (``chain.link_names``,
``chain.joint_names``, ``chain.muscle_names``, ``chain.contact_names``; ``("x", "y")``), in any
order: the inputs are reordered to the chain's. Instead of the arrays, a ``Dataset`` may be
given as ``theta``: its variables named like the arguments (``theta``, ``theta_dot``,
``muscle_forces``, …) are the inputs, and arguments given explicitly override them.

The result is an ``xarray.Dataset`` with one variable per output, named as the result's
attributes (``joint_torque``, ``joint_force``, ``joint_torque_contributions``, …). Its
per-sample dimensions are ``joint`` (coordinate ``chain.joint_names``), ``link``
(``chain.link_names``), ``muscle``, ``contact``, ``xy`` (``"x"``, ``"y"``), ``source`` (the source
labels, ``"gravity:thigh"``, ``"muscle:soleus"``, …), ``constraint`` (the constrained contacts)
and ``component`` (``"compression"``, ``"shear"``). Each variable's ``attrs`` hold its
``units`` (SI, written the CF / UDUNITS way: ``"N m"``, ``"rad s-2"``) and a ``description``; the Dataset's ``attrs`` hold the chain as JSON
(``Chain.from_json(ds.attrs["chain"])`` rebuilds it) and the options used.

Dask: an input backed by a dask array is computed chunk by chunk, lazily, wherever dask runs
(threads, processes, a ``dask.distributed`` cluster): each chunk of samples is one call of
the batched method (one dask task per chunk, each handed its input blocks without a copy;
chunks along the batch dimensions only: the per-sample dimensions are made one chunk). A numpy-backed input is one
call. Options and shapes are checked when the function is called (on an empty batch), not
when the graph is computed.

Threads: ``threads="auto"`` (the default) is ``threads=1`` for dask-backed inputs (each chunk
runs on the dask thread that computes it: dask's workers × threads are the parallelism, and
jointload does not start threads of its own on the same cores) and ``None`` (all cores, one
call) for numpy-backed ones. Give ``threads=`` explicitly to override, e.g. ``threads=None``
on a cluster of one single-threaded worker per machine. The count each call used is the
result's ``attrs["threads"]``.

xarray is an optional dependency: ``pip install 'jointload[xarray]'`` (and
``'jointload[dask]'`` for dask arrays and clusters). ``import jointload`` does not import it.
"""

from __future__ import annotations

from dataclasses import dataclass
from operator import getitem
from typing import Any, Iterable, Literal, Mapping, Sequence, Union

import numpy as np

try:
    import xarray as xr
except ImportError as _missing:  # pragma: no cover - exercised by hiding xarray
    raise ImportError(
        "jointload.xarray needs xarray, which is not installed: pip install 'jointload[xarray]' "
        "(or 'jointload[dask]' for dask arrays and clusters)"
    ) from _missing

from jointload import _blocks
from jointload._jointload import (
    CONTRIBUTION_OUTPUTS,
    OUTPUT_SPECS,
    Chain,
    InputError,
    ShapeError,
    __version__,
)

__all__ = ["forward_dynamics", "induced", "inverse_dynamics", "moment_arms", "static_optimization"]

# The per-sample dimensions of each input, in the order of its trailing axes.
INPUT_DIMS: dict[str, tuple[str, ...]] = {
    "theta": ("link",),
    "theta_dot": ("link",),
    "theta_ddot": ("link",),
    "joint_torque": ("joint",),
    "muscle_forces": ("muscle",),
    "max_forces": ("muscle",),
    "contact_forces": ("contact", "xy"),
    "contact_points": ("contact", "xy"),
    "contact_moments": ("contact",),
    "base_acceleration": ("xy",),
    "moment_arms": ("joint", "muscle"),
}

# Dimension names jointload gives per-sample axes: none may be a batch dimension.
PER_SAMPLE_DIMS = ("link", "joint", "selected_joint", "muscle", "contact", "xy", "source", "constraint", "component")

# The registry's units as CF / UDUNITS strings (what netCDF tools, cf-xarray and pint-xarray
# read), as in `Analysis.to_xarray`.
CF_UNITS = {"N·m": "N m", "N": "N", "m": "m", "m/s²": "m s-2", "rad/s²": "rad s-2", "kg·m²": "kg m2", "1": "1"}

# The two components of a joint force resolved in a link frame.
COMPONENTS = ("compression", "shear")

Threads = Union[int, None, Literal["auto"]]
_Side = Literal["distal", "proximal"]


def _labels(chain: Chain, dim: str) -> tuple[str, ...]:
    """The chain's names along an input's per-sample dimension."""
    return {
        "link": chain.link_names,
        "joint": chain.joint_names,
        "muscle": chain.muscle_names,
        "contact": chain.contact_names,
        "xy": ("x", "y"),
    }[dim]


_WHAT = {
    "link": "one per link of the chain",
    "joint": "one per joint of the chain",
    "muscle": "one per muscle of the chain",
    "contact": "one per contact of the chain",
    "xy": "the world-frame x and y components",
}


def _check_chain(chain: Any) -> Chain:
    if not isinstance(chain, Chain):
        raise TypeError(f"chain: expected a jointload.Chain, found {type(chain).__name__}")
    return chain


def _named(chain: Chain, name: str, value: Any, dims: tuple[str, ...], batch: bool) -> xr.DataArray:
    """`value` checked against the per-sample dimensions `dims`: present, of the chain's sizes,
    labelled with the chain's names (reordered to the chain's order when they are in another),
    and, unless `batch`, with no other dimension. The per-sample coordinates are dropped (the
    result gets the chain's) and a dask-backed array is made one chunk along them."""
    if not isinstance(value, xr.DataArray):
        wanted = ", ".join(repr(d) for d in dims)
        raise TypeError(
            f"{name}: expected an xarray.DataArray with dimension(s) {wanted}, found {type(value).__name__}"
        )
    if value.dtype.kind not in "fiu":
        raise InputError(f"{name}: expected real numbers (floats or integers), found dtype {value.dtype}")
    for d in dims:
        if d not in value.dims:
            raise ShapeError(
                f"{name}: expected a DataArray with a {d!r} dimension ({_WHAT[d]}), "
                f"found dimensions {tuple(value.dims)}"
            )
        size = len(_labels(chain, d))
        if value.sizes[d] != size:
            raise ShapeError(f"{name}: expected {size} along dimension {d!r} ({_WHAT[d]}), found {value.sizes[d]}")
    for other in value.dims:
        if other in dims:
            continue
        if not batch:
            raise ShapeError(
                f"{name}: expected only the dimension(s) {tuple(dims)} (one value for every sample), "
                f"found dimensions {tuple(value.dims)}"
            )
        if other in PER_SAMPLE_DIMS:
            raise ShapeError(
                f"{name}: expected batch dimensions besides {tuple(dims)}, found {other!r}, a per-sample "
                f"dimension of another input or output; rename it (e.g. value.rename({other}=...))"
            )
    for d in dims:
        if d not in value.indexes:
            continue
        labels = [str(x) for x in value.indexes[d]]
        expected = list(_labels(chain, d))
        if labels != expected:
            if sorted(labels) != sorted(expected):
                raise InputError(
                    f"{name}: expected the labels {expected} along dimension {d!r} (or no coordinate there), "
                    f"found {labels}"
                )
            value = value.isel({d: [labels.index(x) for x in expected]})
    value = value.drop_vars([c for c in value.coords if set(value[c].dims) & set(dims)])
    if value.chunks is not None:
        value = value.chunk({d: -1 for d in dims})
    return value


def _constant(chain: Chain, name: str, value: Any, dims: tuple[str, ...]) -> Any:
    """An argument that is the same for every sample: a DataArray with exactly `dims` becomes
    its values (in the chain's order); anything else is passed on as it is."""
    if isinstance(value, xr.DataArray):
        return _named(chain, name, value, dims, batch=False).transpose(*dims).values
    return value


def _frozen(value: Any) -> Any:
    """An iterable argument (joints=, outputs=, constraints=) as a tuple, so that the check
    call and the computation see the same items; strings and numbers as they are."""
    if value is None or isinstance(value, (str, bytes, int, np.integer)):
        return value
    try:
        return tuple(value)
    except TypeError:
        return value


def _gather(theta: Any, arrays: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
    """With a Dataset as `theta`, the inputs are its variables of the arguments' names, except
    those given explicitly."""
    if not isinstance(theta, xr.Dataset):
        return theta, arrays
    ds = theta
    if "theta" not in ds.data_vars:
        raise TypeError(
            "theta: expected a DataArray, or a Dataset with a variable 'theta', "
            f"found a Dataset with variables {sorted(map(str, ds.data_vars))}"
        )
    merged = {k: (ds[k] if v is None and k in ds.data_vars else v) for k, v in arrays.items()}
    return ds["theta"], merged


@dataclass(frozen=True)
class _Output:
    """One variable of the result: what to take from the method's result, its dimensions and
    the registry entry its units and description come from."""

    name: str
    dims: tuple[str, ...]
    spec: str
    call: Mapping[str, Any] | None = None  # keyword arguments when it is a method


def _apply(
    chain: Chain,
    method: str,
    arrays: Mapping[str, xr.DataArray],
    options: Mapping[str, Any],
    outputs: Sequence[_Output],
    probe: Any,
    coords: Mapping[str, Sequence[str]],
    attrs: Mapping[str, Any],
) -> xr.Dataset:
    """`chain.<method>` over the labelled inputs through `xarray.apply_ufunc`: one call for
    numpy-backed inputs, one per chunk for dask-backed ones. `probe` is the method's result on
    an empty batch, which gave the outputs' dtypes and per-sample sizes."""
    names = tuple(arrays)
    fetch = tuple((o.name, o.call) for o in outputs)
    # The outputs' dtypes and per-sample sizes, from the check call on an empty batch.
    probed = [_blocks.take(probe, method, o.name, o.call) for o in outputs]
    result = xr.apply_ufunc(
        _run_or_schedule,
        *(arrays[n] for n in names),
        input_core_dims=[list(INPUT_DIMS[n]) for n in names],
        output_core_dims=[list(o.dims) for o in outputs],
        kwargs=dict(
            chain=chain,
            method=method,
            names=names,
            core_ndims=tuple(len(INPUT_DIMS[n]) for n in names),
            options=dict(options),
            fetch=fetch,
            probed=tuple(probed),
        ),
        dask="allowed",
        keep_attrs=False,
    )
    results = result if isinstance(result, tuple) else (result,)
    ds = xr.Dataset({o.name: r for o, r in zip(outputs, results)})
    ds = ds.assign_coords({d: list(labels) for d, labels in coords.items() if d in ds.dims})
    for o in outputs:
        _, unit, doc = OUTPUT_SPECS[o.spec]
        var_attrs = {"description": doc}
        if ds[o.name].dtype.kind == "f":
            var_attrs = {"units": CF_UNITS.get(unit, unit), **var_attrs}
        if o.call is not None:
            var_attrs["description"] = f"{doc} Resolved as (compression, shear) on the {o.call['on']} link of each joint."
        ds[o.name].attrs.update(var_attrs)
    threads = options.get("threads")
    ds.attrs.update(
        {
            "chain": chain.to_json(),
            "jointload_version": __version__,
            "threads": "all cores" if threads is None else threads,
            **attrs,
        }
    )
    return ds


def _run_or_schedule(*arrays: Any, probed: Sequence[np.ndarray], core_ndims: Sequence[int], **kwargs: Any) -> Any:
    """What `xarray.apply_ufunc` calls with the inputs' data, per-sample axes last: on numpy
    arrays, the batched method once; on dask arrays, a graph of one task per chunk of the batch
    axes (see `_schedule`)."""
    if not any(hasattr(a, "dask") for a in arrays):
        return _blocks.run(*arrays, core_ndims=core_ndims, **kwargs)
    return _schedule(arrays, probed, core_ndims, kwargs)


def _schedule(arrays: Sequence[Any], probed: Sequence[np.ndarray], core_ndims: Sequence[int], kwargs: Mapping[str, Any]) -> Any:
    """One `_blocks.run_block` task per chunk of the batch axes, and one array per output.

    This is what `dask.array.apply_gufunc` builds, less one copy: apply_gufunc hands each task
    its inputs through `concatenate3`, which copies every block of an input even when its
    per-sample axes are one chunk (they are here), and the copy, a fresh allocation of every
    input per chunk, cost as much as the computation itself (10^6-sample chunks of a 3-link
    chain: about 0.17 s per chunk instead of 0.085 s, measured on the 2-worker benchmark).
    Here the blocks reach the task as they are (``concatenate=False``; a per-sample axis comes
    as a list of its one block, which `run_block` unwraps). Batch axes broadcast as numpy's
    do: xarray leaves out leading ones an input lacks and gives missing inner ones size 1.
    """
    import dask.array as da
    from dask.highlevelgraph import HighLevelGraph

    arrays = [da.asarray(a) for a in arrays]
    n_loop = max(a.ndim - k for a, k in zip(arrays, core_ndims))
    loop = tuple(f"b{i}" for i in range(n_loop))
    arginds: list[Any] = []
    for j, (a, k) in enumerate(zip(arrays, core_ndims)):
        arginds += [a, loop[n_loop - (a.ndim - k) :] + tuple(f"c{j}_{m}" for m in range(k))]
    metas = tuple(np.empty((0,) * n_loop, dtype=p.dtype) for p in probed)
    tmp = da.blockwise(
        _blocks.run_block, loop, *arginds, concatenate=False, meta=metas if len(metas) > 1 else metas[0],
        core_ndims=core_ndims, **kwargs,
    )
    keys = [k for k in _flat_keys(tmp.__dask_keys__())]
    leaves = []
    for i, p in enumerate(probed):
        core = p.shape[1:]
        name = f"{tmp.name}-{i}"
        layer = {(name,) + key[1:] + (0,) * len(core): ((getitem, key, i) if len(probed) > 1 else key) for key in keys}
        graph = HighLevelGraph.from_collections(name, layer, dependencies=[tmp])
        leaves.append(da.Array(graph, name, chunks=tmp.chunks + tuple((c,) for c in core), meta=np.empty((0,) * (n_loop + len(core)), dtype=p.dtype)))
    return tuple(leaves) if len(leaves) > 1 else leaves[0]


def _flat_keys(keys: Any) -> Iterable[Any]:
    """The keys of a dask array's nested key lists, in order."""
    if isinstance(keys, list):
        for k in keys:
            yield from _flat_keys(k)
    else:
        yield keys


def _prepare(chain: Chain, given: Mapping[str, Any]) -> dict[str, xr.DataArray]:
    """The inputs given (not None), checked and named."""
    return {k: _named(chain, k, v, INPUT_DIMS[k], batch=True) for k, v in given.items() if v is not None}


def _threads(threads: Threads, arrays: Mapping[str, xr.DataArray]) -> int | None:
    """threads="auto": one thread per chunk for dask-backed inputs, all cores otherwise."""
    if isinstance(threads, str) and threads == "auto":
        return 1 if any(a.chunks is not None for a in arrays.values()) else None
    return threads


def _empty(chain: Chain, arrays: Mapping[str, xr.DataArray]) -> dict[str, np.ndarray]:
    """An empty batch of each input: the check call's arguments."""
    return {k: np.zeros((0,) + tuple(len(_labels(chain, d)) for d in INPUT_DIMS[k])) for k in arrays}


def _require(name: str, value: Any) -> None:
    if value is None:
        raise TypeError(f"{name}: expected an xarray.DataArray (required), found None")


def _inputs(chain: Chain, theta: Any, given: dict[str, Any], required: Sequence[str] = ()) -> dict[str, xr.DataArray]:
    """The labelled inputs of a call: `theta` and those of `given` that are not None (with a
    Dataset as `theta`, its variables fill in those not given explicitly), `required` ones
    present, each checked and named."""
    theta, given = _gather(theta, given)
    for name in required:
        _require(name, given[name])
    return _prepare(chain, {"theta": theta, **given})


def _joint_dim(chain: Chain, joints: Sequence[int]) -> tuple[str, list[str]]:
    """The dimension of a selection of joints and its coordinate: ``joint`` when it is every
    joint in order (it is then the dimension of the totals too), else ``selected_joint``."""
    names = [chain.joint_names[k - 1] for k in joints]
    return ("joint" if list(joints) == list(range(1, chain.n_links + 1)) else "selected_joint"), names


def _contributions_in_link_frame(jdim: str, call: Mapping[str, Any]) -> _Output:
    """The per-source joint forces as (compression, shear) on a link, one row per joint of the
    selection `jdim` (``joint`` or ``selected_joint``); `call` holds the method's `on` and
    `frame_angle`."""
    return _Output(
        "joint_force_contributions_in_link_frame", (jdim, "source", "component"), "joint_force_contributions", call
    )


def _rows_angle(frame_angle: Any, joints: Sequence[int], n: int) -> Any:
    """One frame angle per joint (n values) as one per contribution row (the joints
    selected); a scalar or None as it is."""
    if frame_angle is None or np.ndim(frame_angle) != 1 or len(frame_angle) != n:
        return frame_angle
    return np.asarray(frame_angle, dtype=np.float64)[[k - 1 for k in joints]]


def inverse_dynamics(
    chain: Chain,
    theta: xr.DataArray | xr.Dataset,
    theta_dot: xr.DataArray | None = None,
    theta_ddot: xr.DataArray | None = None,
    *,
    muscle_forces: xr.DataArray | None = None,
    contact_forces: xr.DataArray | None = None,
    contact_points: xr.DataArray | None = None,
    contact_point_frame: Literal["link", "world"] = "link",
    contact_moments: xr.DataArray | None = None,
    base_acceleration: xr.DataArray | None = None,
    formulation: Literal["distal", "proximal"] = "distal",
    contributions: bool = False,
    joints: int | str | Iterable[int | str] | None = None,
    outputs: str | Iterable[str] | None = None,
    link_frame: _Side | None = None,
    frame_angle: Any = None,
    threads: Threads = "auto",
) -> xr.Dataset:
    """:meth:`jointload.Chain.inverse_dynamics` over labelled arrays (see the module's text for
    the dimensions, coordinates, dask and threads).

    Variables: the outputs computed (every one of ``jointload.OUTPUTS`` unless ``outputs=``
    chooses some), e.g. ``joint_torque`` (..., joint), N·m, and ``joint_force`` (..., joint, xy),
    N; with ``contributions=True`` also ``joint_torque_contributions`` (..., joint, source),
    ``joint_force_contributions`` (..., joint, source, xy) and ``muscle_torque_contributions``
    (..., joint, muscle). When ``joints=`` selects some joints (or another order), the
    contributions' joint dimension is ``selected_joint`` (coordinate: those joints' names)
    instead of ``joint``. ``link_frame="distal"`` or ``"proximal"`` adds
    ``joint_force_in_link_frame`` (..., joint, component) and, with contributions,
    ``joint_force_contributions_in_link_frame`` (..., joint, source, component): the joint
    force as (compression, shear) on that link, as ``InverseDynamics.joint_force_in_link_frame``
    (``frame_angle``: None, a scalar or one angle per joint, rad).
    """
    chain = _check_chain(chain)
    arrays = _inputs(
        chain,
        theta,
        dict(
            theta_dot=theta_dot,
            theta_ddot=theta_ddot,
            muscle_forces=muscle_forces,
            contact_forces=contact_forces,
            contact_points=contact_points,
            contact_moments=contact_moments,
            base_acceleration=base_acceleration,
        ),
        required=("theta_dot", "theta_ddot"),
    )
    frame_angle = _constant(chain, "frame_angle", frame_angle, ("joint",))
    options = dict(
        contact_point_frame=contact_point_frame,
        formulation=formulation,
        contributions=contributions,
        joints=_frozen(joints),
        outputs=_frozen(outputs),
        threads=_threads(threads, arrays),
    )
    probe = chain.inverse_dynamics(**_empty(chain, arrays), **options)  # type: ignore[arg-type]
    out = [_Output(name, OUTPUT_SPECS[name][0], name) for name in probe.outputs]
    coords: dict[str, Sequence[str]] = {d: _labels(chain, d) for d in ("link", "joint", "muscle", "xy")}
    coords["component"] = COMPONENTS
    if link_frame is not None:
        call = {"on": link_frame, "frame_angle": frame_angle}
        out.append(_Output("joint_force_in_link_frame", ("joint", "component"), "joint_force", call))
    if probe.joints is not None and probe.sources is not None:
        jdim, jnames = _joint_dim(chain, probe.joints)
        coords[jdim] = jnames
        coords["source"] = probe.sources
        for name in CONTRIBUTION_OUTPUTS:
            out.append(_Output(name, (jdim,) + OUTPUT_SPECS[name][0][1:], name))
        if link_frame is not None:
            call = {"on": link_frame, "frame_angle": _rows_angle(frame_angle, probe.joints, chain.n_links)}
            out.append(_contributions_in_link_frame(jdim, call))
    attrs = {"formulation": probe.formulation, "contact_point_frame": contact_point_frame}
    return _apply(chain, "inverse_dynamics", arrays, options, out, probe, coords, attrs)


def forward_dynamics(
    chain: Chain,
    theta: xr.DataArray | xr.Dataset,
    theta_dot: xr.DataArray | None = None,
    joint_torque: xr.DataArray | None = None,
    *,
    muscle_forces: xr.DataArray | None = None,
    contact_forces: xr.DataArray | None = None,
    contact_points: xr.DataArray | None = None,
    contact_point_frame: Literal["link", "world"] = "link",
    contact_moments: xr.DataArray | None = None,
    base_acceleration: xr.DataArray | None = None,
    threads: Threads = "auto",
) -> xr.Dataset:
    """:meth:`jointload.Chain.forward_dynamics` over labelled arrays: a Dataset with
    ``theta_ddot`` (..., link), rad s-2. ``joint_torque`` has the ``joint`` dimension."""
    chain = _check_chain(chain)
    arrays = _inputs(
        chain,
        theta,
        dict(
            theta_dot=theta_dot,
            joint_torque=joint_torque,
            muscle_forces=muscle_forces,
            contact_forces=contact_forces,
            contact_points=contact_points,
            contact_moments=contact_moments,
            base_acceleration=base_acceleration,
        ),
        required=("theta_dot",),
    )
    options = dict(contact_point_frame=contact_point_frame, threads=_threads(threads, arrays))
    probe = chain.forward_dynamics(**_empty(chain, arrays), **options)  # type: ignore[arg-type]
    out = [_Output("theta_ddot", ("link",), "theta_ddot")]
    coords = {"link": chain.link_names}
    return _apply(chain, "forward_dynamics", arrays, options, out, probe, coords, {})


def induced(
    chain: Chain,
    theta: xr.DataArray | xr.Dataset,
    theta_dot: xr.DataArray | None = None,
    joint_torque: xr.DataArray | None = None,
    *,
    muscle_forces: xr.DataArray | None = None,
    contact_forces: xr.DataArray | None = None,
    contact_points: xr.DataArray | None = None,
    contact_point_frame: Literal["link", "world"] = "link",
    contact_moments: xr.DataArray | None = None,
    base_acceleration: xr.DataArray | None = None,
    constraints: str | Iterable[str] | None = None,
    joints: int | str | Iterable[int | str] | None = None,
    link_frame: _Side | None = None,
    frame_angle: Any = None,
    threads: Threads = "auto",
) -> xr.Dataset:
    """:meth:`jointload.Chain.induced` over labelled arrays: a Dataset with ``theta_ddot``
    (..., link), ``joint_force`` (..., joint, xy), ``constraint_force`` (..., constraint, xy) and
    their per-source parts ``theta_ddot_contributions`` (..., link, source),
    ``joint_force_contributions`` (..., joint, source, xy), ``constraint_force_contributions``
    (..., constraint, source, xy). The ``joint`` dimension holds every joint (the default
    ``joints=``); when ``joints=`` selects some (or another order) it is ``selected_joint``
    (coordinate: their names), as in :func:`inverse_dynamics`. ``constraint`` holds the
    constrained contacts' names and ``source`` the induced analysis' source labels.
    ``link_frame=`` adds
    ``joint_force_in_link_frame`` (..., joint, component) and
    ``joint_force_contributions_in_link_frame`` (..., joint, source, component), as the
    methods of ``Induced`` (``frame_angle``: None, a scalar or one angle per joint of
    ``joints``, rad)."""
    chain = _check_chain(chain)
    arrays = _inputs(
        chain,
        theta,
        dict(
            theta_dot=theta_dot,
            joint_torque=joint_torque,
            muscle_forces=muscle_forces,
            contact_forces=contact_forces,
            contact_points=contact_points,
            contact_moments=contact_moments,
            base_acceleration=base_acceleration,
        ),
        required=("theta_dot",),
    )
    frame_angle = _constant(chain, "frame_angle", frame_angle, ("joint",))
    options = dict(
        contact_point_frame=contact_point_frame,
        constraints=_frozen(constraints),
        joints=_frozen(joints),
        threads=_threads(threads, arrays),
    )
    probe = chain.induced(**_empty(chain, arrays), **options)  # type: ignore[arg-type]
    jdim, jnames = _joint_dim(chain, probe.joints)
    out = [
        _Output("theta_ddot", ("link",), "theta_ddot"),
        _Output("joint_force", (jdim, "xy"), "induced_joint_force"),
        _Output("constraint_force", ("constraint", "xy"), "constraint_force"),
        _Output("theta_ddot_contributions", ("link", "source"), "theta_ddot_contributions"),
        _Output("joint_force_contributions", (jdim, "source", "xy"), "joint_force_contributions"),
        _Output("constraint_force_contributions", ("constraint", "source", "xy"), "constraint_force_contributions"),
    ]
    if link_frame is not None:
        call = {"on": link_frame, "frame_angle": frame_angle}
        out.append(_Output("joint_force_in_link_frame", (jdim, "component"), "induced_joint_force", call))
        out.append(_contributions_in_link_frame(jdim, call))
    coords = {
        "link": chain.link_names,
        jdim: jnames,
        "constraint": probe.constraints,
        "source": probe.sources,
        "xy": ("x", "y"),
        "component": COMPONENTS,
    }
    return _apply(chain, "induced", arrays, options, out, probe, coords, {"contact_point_frame": contact_point_frame})


def static_optimization(
    chain: Chain,
    theta: xr.DataArray | xr.Dataset,
    theta_dot: xr.DataArray | None = None,
    theta_ddot: xr.DataArray | None = None,
    *,
    contact_forces: xr.DataArray | None = None,
    contact_points: xr.DataArray | None = None,
    contact_point_frame: Literal["link", "world"] = "link",
    contact_moments: xr.DataArray | None = None,
    base_acceleration: xr.DataArray | None = None,
    max_forces: Any = None,
    exponent: float = 2.0,
    weights: Any = None,
    reserves: Any = None,
    moment_arms: xr.DataArray | None = None,
    joints: int | str | Iterable[int | str] | None = None,
    threads: Threads = "auto",
) -> xr.Dataset:
    """:meth:`jointload.Chain.static_optimization` over labelled arrays: a Dataset with
    ``muscle_forces`` and ``activation`` (..., muscle), ``reserve_torque`` and ``joint_torque``
    (..., joint), ``objective``, ``iterations`` (int64) and ``status`` (str) (...).

    ``max_forces``: None (the muscles' ``max_force``), one value per muscle (array-like, or a
    DataArray with only the ``muscle`` dimension), or a DataArray with batch dimensions too;
    ``weights`` (muscle) and ``reserves`` (joint): array-likes or DataArrays with only that
    dimension; ``moment_arms``: a DataArray (..., joint, muscle).

    The solver starts each sample from the previous sample's solution, and each chunk of a
    dask-backed input from scratch: a chunked computation equals the calls on each chunk to the
    bit, and one call on the whole batch to the solver's tolerance (not always to the bit;
    ``iterations`` may differ at the chunks' first samples).
    """
    chain = _check_chain(chain)
    arrays = _inputs(
        chain,
        theta,
        dict(
            theta_dot=theta_dot,
            theta_ddot=theta_ddot,
            contact_forces=contact_forces,
            contact_points=contact_points,
            contact_moments=contact_moments,
            base_acceleration=base_acceleration,
            moment_arms=moment_arms,
        ),
        required=("theta_dot", "theta_ddot"),
    )
    if isinstance(max_forces, xr.DataArray) and set(max_forces.dims) != {"muscle"}:
        # With batch dimensions: an input like the others (not taken from a Dataset's variables).
        arrays.update(_prepare(chain, {"max_forces": max_forces}))
        max_forces = None
    options = dict(
        contact_point_frame=contact_point_frame,
        exponent=exponent,
        weights=_constant(chain, "weights", weights, ("muscle",)),
        reserves=_constant(chain, "reserves", reserves, ("joint",)),
        joints=_frozen(joints),
        threads=_threads(threads, arrays),
    )
    if "max_forces" not in arrays:
        options["max_forces"] = _constant(chain, "max_forces", max_forces, ("muscle",))
    probe = chain.static_optimization(**_empty(chain, arrays), **options)  # type: ignore[arg-type]
    out = [
        _Output("muscle_forces", ("muscle",), "muscle_forces"),
        _Output("activation", ("muscle",), "activation"),
        _Output("reserve_torque", ("joint",), "reserve_torque"),
        _Output("joint_torque", ("joint",), "joint_torque"),
        _Output("objective", (), "objective"),
        _Output("iterations", (), "iterations"),
        _Output("status", (), "status"),
    ]
    coords = {"muscle": chain.muscle_names, "joint": chain.joint_names}
    attrs = {
        "joints": [chain.joint_names[k - 1] for k in probe.joints],
        "exponent": float(exponent),
        "contact_point_frame": contact_point_frame,
    }
    return _apply(chain, "static_optimization", arrays, options, out, probe, coords, attrs)


def moment_arms(chain: Chain, theta: xr.DataArray | xr.Dataset, *, threads: Threads = "auto") -> xr.Dataset:
    """:meth:`jointload.Chain.moment_arms` over labelled arrays: a Dataset with
    ``moment_arms`` (..., joint, muscle), m (exactly 0 where a muscle does not span a joint)."""
    chain = _check_chain(chain)
    arrays = _inputs(chain, theta, {})
    options = dict(threads=_threads(threads, arrays))
    probe = chain.moment_arms(**_empty(chain, arrays), **options)  # type: ignore[arg-type]
    out = [_Output("moment_arms", ("joint", "muscle"), "moment_arms")]
    coords = {"joint": chain.joint_names, "muscle": chain.muscle_names}
    return _apply(chain, "moment_arms", arrays, options, out, probe, coords, {})

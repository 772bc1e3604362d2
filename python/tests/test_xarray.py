"""jointload.xarray: the batched methods over labelled arrays, numpy- and dask-backed.

Oracle: the numpy API (Chain.inverse_dynamics and the others) called on the same numbers,
compared to the bit; the dimension names and coordinates are checked against the chain's
names and the numpy result's source labels. Dask-backed inputs are computed on the threaded
scheduler and on a two-process LocalCluster (one per module)."""

from __future__ import annotations

import logging
import os
import subprocess
import sys

import numpy as np
import pytest

import jointload as jl

xr = pytest.importorskip("xarray")
da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")

import jointload.xarray as jx  # noqa: E402
from _chains import leg_inputs, named_leg  # noqa: E402

# Per-sample dimensions of the inputs, spelled out here rather than read from the package.
DIMS = {
    "theta": ("link",),
    "theta_dot": ("link",),
    "theta_ddot": ("link",),
    "muscle_forces": ("muscle",),
    "contact_forces": ("contact", "xy"),
    "contact_points": ("contact", "xy"),
    "contact_moments": ("contact",),
    "base_acceleration": ("xy",),
}
BATCH = ("trial", "time")
# Units as CF / UDUNITS strings, spelled out here.
UNITS = {
    "joint_torque": "N m",
    "joint_force": "N",
    "spanning_muscle_force": "N",
    "intersegmental_force": "N",
    "muscle_torque": "N m",
    "residual_torque": "N m",
    "force_residual": "N",
    "com_acceleration": "m s-2",
    "joint_torque_contributions": "N m",
    "joint_force_contributions": "N",
    "muscle_torque_contributions": "N m",
}


def labelled(x: dict[str, np.ndarray], batch: tuple[str, ...] = BATCH) -> dict[str, "xr.DataArray"]:
    return {k: xr.DataArray(v, dims=batch + DIMS[k]) for k, v in x.items()}


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal to the bit, shape and dtype included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.fixture(scope="module")
def cluster():
    """A two-process cluster of single-threaded workers, started and closed by this module."""
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    ) as c, distributed.Client(c) as client:
        yield client


def test_import_jointload_does_not_import_xarray() -> None:
    code = "import sys, jointload; assert 'xarray' not in sys.modules and 'dask' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_xarray_is_an_import_error_naming_the_extra() -> None:
    # A stand-in module that fails to import, as a missing package does.
    code = (
        "import sys; sys.modules['xarray'] = None\n"
        "import jointload as jl\n"
        "try:\n    jl.xarray\nexcept ImportError as e:\n    print(e)\nelse:\n    raise SystemExit('no error')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert "jointload[xarray]" in out


def test_inverse_dynamics_equals_the_numpy_api_to_the_bit_with_named_dims() -> None:
    chain = named_leg()
    x = leg_inputs(np.random.default_rng(1), (3, 7))
    ds = jx.inverse_dynamics(chain, **labelled(x), contributions=True, link_frame="proximal", frame_angle=0.2)
    res = chain.inverse_dynamics(**x, contributions=True)
    for name in jl.OUTPUTS + jl.CONTRIBUTION_OUTPUTS:
        assert same(ds[name].values, getattr(res, name)), name
        assert ds[name].dims == BATCH + jl.OUTPUT_SPECS[name][0], name
        assert ds[name].attrs["units"] == UNITS[name], name
    assert same(ds.joint_force_in_link_frame.values, res.joint_force_in_link_frame(on="proximal", frame_angle=0.2))
    assert same(
        ds.joint_force_contributions_in_link_frame.values,
        res.joint_force_contributions_in_link_frame(on="proximal", frame_angle=0.2),
    )
    assert ds.joint_force_in_link_frame.dims == BATCH + ("joint", "component")
    assert list(ds.joint.values) == ["hip", "knee", "ankle"]
    assert list(ds.link.values) == ["thigh", "shank", "foot"]
    assert list(ds.muscle.values) == list(chain.muscle_names)
    assert tuple(ds.source.values) == res.sources
    assert list(ds.xy.values) == ["x", "y"] and list(ds.component.values) == ["compression", "shear"]
    assert jl.Chain.from_json(ds.attrs["chain"]) == chain
    assert ds.attrs["threads"] == "all cores"
    # Label-based selection reads the numpy result's entries.
    knee_soleus = ds.joint_force_contributions.sel(trial=2, time=5, joint="knee", source="muscle:soleus", xy="y")
    assert knee_soleus.item() == res.joint_force_contributions[2, 5, 1, res.sources.index("muscle:soleus"), 1]


def test_dimension_order_label_order_and_broadcasting_follow_the_names() -> None:
    chain = named_leg()
    x = leg_inputs(np.random.default_rng(2), (3, 7))
    ref = chain.inverse_dynamics(**x)
    given = labelled(x)
    # theta with its dimensions in another order and its links labelled in another order.
    order = [2, 0, 1]
    names = [chain.link_names[i] for i in order]
    given["theta"] = given["theta"].isel(link=order).assign_coords(link=names).transpose("link", "time", "trial")
    # contact points the same for every trial: no trial dimension, broadcast by name.
    given["contact_points"] = given["contact_points"].isel(trial=0, drop=True)
    x_points = np.broadcast_to(x["contact_points"][0], x["contact_points"].shape)
    ds = jx.inverse_dynamics(chain, **given)
    ref = chain.inverse_dynamics(**{**x, "contact_points": x_points})
    for name in jl.OUTPUTS:
        assert same(ds[name].transpose(*BATCH, ...).values, getattr(ref, name)), name
    assert list(ds.link.values) == list(chain.link_names)


def test_a_dataset_of_inputs_and_explicit_arguments_over_it() -> None:
    chain = named_leg()
    x = leg_inputs(np.random.default_rng(3), (2, 5))
    ds_in = xr.Dataset(labelled(x))
    other = np.zeros_like(x["muscle_forces"])
    ds = jx.inverse_dynamics(chain, ds_in, muscle_forces=xr.DataArray(other, dims=BATCH + ("muscle",)))
    ref = chain.inverse_dynamics(**{**x, "muscle_forces": other})
    assert same(ds.joint_force.values, ref.joint_force)
    assert same(ds.muscle_torque.values, ref.muscle_torque)


def test_selected_joints_get_their_own_dimension() -> None:
    chain = named_leg()
    x = leg_inputs(np.random.default_rng(4), (2, 5))
    ds = jx.inverse_dynamics(chain, **labelled(x), contributions=True, joints=["ankle", "knee"], link_frame="distal")
    res = chain.inverse_dynamics(**x, contributions=True, joints=["ankle", "knee"])
    assert ds.joint_torque_contributions.dims == BATCH + ("selected_joint", "source")
    assert list(ds.selected_joint.values) == ["ankle", "knee"]
    assert ds.joint_torque.dims == BATCH + ("joint",)
    for name in jl.CONTRIBUTION_OUTPUTS:
        assert same(ds[name].values, getattr(res, name)), name
    assert same(ds.joint_force_contributions_in_link_frame.values, res.joint_force_contributions_in_link_frame())
    # One angle per joint: the contribution rows take the selected joints' angles.
    angles = np.array([0.1, 0.2, 0.3])
    ds = jx.inverse_dynamics(
        chain, **labelled(x), contributions=True, joints=["ankle", "knee"], link_frame="distal", frame_angle=angles
    )
    assert same(ds.joint_force_in_link_frame.values, res.joint_force_in_link_frame(frame_angle=angles))
    assert same(
        ds.joint_force_contributions_in_link_frame.values,
        res.joint_force_contributions_in_link_frame(frame_angle=angles[[2, 1]]),
    )


def test_outputs_chooses_the_variables() -> None:
    chain = named_leg()
    x = leg_inputs(np.random.default_rng(5), (2, 5))
    ds = jx.inverse_dynamics(chain, **labelled(x), outputs=("joint_torque", "joint_force"))
    assert sorted(ds.data_vars) == ["joint_force", "joint_torque"]
    assert same(ds.joint_force.values, chain.inverse_dynamics(**x).joint_force)


def test_forward_dynamics_induced_static_optimization_and_moment_arms_equal_the_numpy_api() -> None:
    chain = named_leg()
    x = leg_inputs(np.random.default_rng(6), (2, 6))
    x["theta_ddot"] *= 0.05
    given = labelled(x)
    tau = np.random.default_rng(7).uniform(-50, 50, (2, 6, 3))
    tau_da = xr.DataArray(tau, dims=BATCH + ("joint",))
    loads = {k: x[k] for k in ("muscle_forces", "contact_forces", "contact_moments", "base_acceleration")}
    loads_da = {k: given[k] for k in loads}

    fd = jx.forward_dynamics(chain, given["theta"], given["theta_dot"], tau_da, **loads_da)
    ref = chain.forward_dynamics(x["theta"], x["theta_dot"], tau, **loads)
    assert same(fd.theta_ddot.values, ref.theta_ddot) and fd.theta_ddot.dims == BATCH + ("link",)
    assert fd.theta_ddot.attrs["units"] == "rad s-2"

    for k in ("contact_forces", "contact_moments"):  # the constrained contact's load is solved for
        loads.pop(k)
        loads_da.pop(k)
    ind = jx.induced(
        chain, given["theta"], given["theta_dot"], tau_da, **loads_da,
        constraints=["ground"], joints=["knee", "ankle"], link_frame="distal",
    )  # fmt: skip
    ref_i = chain.induced(
        x["theta"], x["theta_dot"], tau, **loads, constraints=["ground"], joints=["knee", "ankle"]
    )
    for name in ("theta_ddot", "joint_force", "constraint_force", "theta_ddot_contributions",
                 "joint_force_contributions", "constraint_force_contributions"):  # fmt: skip
        assert same(ind[name].values, getattr(ref_i, name)), name
    assert same(ind.joint_force_in_link_frame.values, ref_i.joint_force_in_link_frame())
    assert same(ind.joint_force_contributions_in_link_frame.values, ref_i.joint_force_contributions_in_link_frame())
    assert ind.joint_force_contributions.dims == BATCH + ("selected_joint", "source", "xy")
    assert list(ind.selected_joint.values) == ["knee", "ankle"] and list(ind.constraint.values) == ["ground"]
    assert tuple(ind.source.values) == ref_i.sources

    so = jx.static_optimization(chain, given["theta"], given["theta_dot"], given["theta_ddot"], reserves=[20.0] * 3)
    ref_s = chain.static_optimization(x["theta"], x["theta_dot"], x["theta_ddot"], reserves=[20.0] * 3)
    for name in ("muscle_forces", "activation", "reserve_torque", "joint_torque", "objective", "iterations", "status"):
        assert same(so[name].values, getattr(ref_s, name)), name
    assert so.muscle_forces.dims == BATCH + ("muscle",) and so.status.dims == BATCH
    assert list(so.joint.values) == ["hip", "knee", "ankle"]

    arms = jx.moment_arms(chain, given["theta"])
    assert same(arms.moment_arms.values, chain.moment_arms(x["theta"]))
    assert arms.moment_arms.dims == BATCH + ("joint", "muscle") and arms.moment_arms.attrs["units"] == "m"
    assert so.activation.attrs["units"] == "1" and "units" not in so.status.attrs


def test_bad_inputs_are_typed_errors_naming_the_argument() -> None:
    chain = named_leg()
    x = labelled(leg_inputs(np.random.default_rng(8), (2, 3)))
    th, thd, thdd = x["theta"], x["theta_dot"], x["theta_ddot"]
    with pytest.raises(jl.ShapeError, match=r"theta: expected a DataArray with a 'link' dimension.*\('trial', 'time', 'joint'\)"):
        jx.inverse_dynamics(chain, th.rename(link="joint"), thd, thdd)
    with pytest.raises(jl.ShapeError, match=r"theta_dot: expected 3 along dimension 'link'.*found 2"):
        jx.inverse_dynamics(chain, th, thd.isel(link=[0, 1]), thdd)
    with pytest.raises(jl.ShapeError, match=r"theta: expected batch dimensions besides \('link',\), found 'source'"):
        jx.inverse_dynamics(chain, th.rename(time="source"), thd.rename(time="source"), thdd.rename(time="source"))
    with pytest.raises(jl.InputError, match=r"muscle_forces: expected the labels \['rectus_femoris'.*found \['a', 'b', 'c'\]"):
        jx.inverse_dynamics(chain, th, thd, thdd, muscle_forces=x["muscle_forces"].assign_coords(muscle=["a", "b", "c"]))
    with pytest.raises(TypeError, match=r"theta_ddot: expected an xarray.DataArray with dimension\(s\) 'link', found ndarray"):
        jx.inverse_dynamics(chain, th, thd, thdd.values)
    with pytest.raises(TypeError, match=r"theta_ddot: expected an xarray.DataArray \(required\), found None"):
        jx.inverse_dynamics(chain, th, thd)
    with pytest.raises(TypeError, match=r"chain: expected a jointload.Chain"):
        jx.inverse_dynamics("leg", th, thd, thdd)
    with pytest.raises(jl.InputError, match="theta: expected real numbers"):
        jx.inverse_dynamics(chain, th.astype(str), thd, thdd)
    with pytest.raises(jl.ShapeError, match=r"reserves: expected only the dimension\(s\) \('joint',\)"):
        jx.static_optimization(chain, th, thd, thdd, reserves=x["theta"].rename(link="joint"))
    # Options are checked when the function is called, before any chunk is computed.
    lazy = {k: v.chunk(time=1) for k, v in x.items()}
    with pytest.raises(jl.InputError, match="formulation"):
        jx.inverse_dynamics(chain, lazy["theta"], lazy["theta_dot"], lazy["theta_ddot"], formulation="sideways")
    with pytest.raises(jl.InputError, match="joints"):
        jx.induced(chain, lazy["theta"], lazy["theta_dot"], joints=["elbow"])
    with pytest.raises(jl.InputError, match="outputs"):
        jx.inverse_dynamics(chain, lazy["theta"], lazy["theta_dot"], lazy["theta_ddot"], outputs="joint_torqe")


def chunked_inputs(n: int = 1003, chunk: int = 300) -> tuple[dict[str, np.ndarray], dict[str, "xr.DataArray"]]:
    """n samples along `time`, dask-backed in chunks of `chunk` (several, the last shorter)."""
    x = leg_inputs(np.random.default_rng(9), (n,))
    lazy = {k: xr.DataArray(v, dims=("time",) + DIMS[k]).chunk(time=chunk) for k, v in x.items()}
    # Chunks along a per-sample dimension too: they are made one before the call.
    lazy["contact_forces"] = lazy["contact_forces"].chunk(contact=2, xy=1)
    return x, lazy


def check_chunked(ds: "xr.Dataset", x: dict[str, np.ndarray], chain: jl.Chain) -> None:
    ref = chain.inverse_dynamics(**x, contributions=True)
    for name in jl.OUTPUTS + jl.CONTRIBUTION_OUTPUTS:
        assert same(ds[name].values, getattr(ref, name)), name
    assert same(ds.joint_force_in_link_frame.values, ref.joint_force_in_link_frame())


def test_dask_chunks_on_the_threaded_scheduler_equal_one_numpy_call() -> None:
    chain = named_leg()
    x, lazy = chunked_inputs()
    assert lazy["theta"].chunks == ((300, 300, 300, 103), (3,))
    ds = jx.inverse_dynamics(chain, **lazy, contributions=True, link_frame="distal")
    # Lazy: one task per chunk, one jointload thread in each.
    assert ds.joint_torque.chunks == ((300, 300, 300, 103), (3,))
    assert ds.attrs["threads"] == 1
    with dask.config.set(scheduler="threads"):
        computed = ds.compute()
    check_chunked(computed, x, chain)
    # threads= given explicitly is passed on.
    assert jx.inverse_dynamics(chain, **lazy, threads=2).attrs["threads"] == 2


def test_dask_chunks_broadcast_batch_dimensions_by_name() -> None:
    """Two batch dimensions chunked along both, an input lacking the leading one (contact
    points shared by every trial), one lacking the inner one (a base acceleration per trial),
    and theta's dimensions in another order: the same numbers as the numpy-backed call with
    those inputs broadcast by hand."""
    chain = named_leg()
    x = leg_inputs(np.random.default_rng(5), (5, 41))
    given = labelled(x)
    given["theta"] = given["theta"].transpose("link", "time", "trial")
    given["contact_points"] = given["contact_points"].isel(trial=0, drop=True)
    given["base_acceleration"] = given["base_acceleration"].isel(time=0, drop=True)
    lazy = {k: v.chunk({d: c for d, c in (("trial", 2), ("time", 16)) if d in v.dims}) for k, v in given.items()}
    ds = jx.inverse_dynamics(chain, **lazy, contributions=True)
    assert ds.joint_torque.chunks is not None
    with dask.config.set(scheduler="threads"):
        computed = ds.compute()
    x["contact_points"] = np.broadcast_to(x["contact_points"][0], x["contact_points"].shape)
    x["base_acceleration"] = np.broadcast_to(x["base_acceleration"][:, :1], x["base_acceleration"].shape)
    ref = chain.inverse_dynamics(**x, contributions=True)
    for name in jl.OUTPUTS + jl.CONTRIBUTION_OUTPUTS:
        assert same(computed[name].transpose(*BATCH, ...).values, getattr(ref, name)), name


def test_dask_tasks_get_their_input_blocks_without_a_copy(monkeypatch) -> None:
    """Each task computes on the input's own block (a view of the array dask was given), not a
    copy of it: dask.array.apply_gufunc copies every block (concatenate3), which cost as much
    as the computation on large chunks."""
    from jointload import _blocks

    chain = named_leg()
    x = leg_inputs(np.random.default_rng(3), (600,))
    seen: list[bool] = []
    real = _blocks.run

    def spy(*arrays, **kw):
        seen.append(np.shares_memory(arrays[0], x["theta"]))
        return real(*arrays, **kw)

    monkeypatch.setattr(_blocks, "run", spy)
    # A dask array whose three blocks are views of x["theta"] (the graph holds the views).
    name = "theta-views"
    blocks = {(name, i, 0): x["theta"][200 * i : 200 * (i + 1)] for i in range(3)}
    theta = xr.DataArray(da.Array(blocks, name, chunks=((200,) * 3, (3,)), dtype=np.float64), dims=("time", "link"))
    rest = {k: xr.DataArray(v, dims=("time",) + DIMS[k]).chunk(time=200) for k, v in x.items() if k != "theta"}
    ds = jx.inverse_dynamics(chain, theta, **rest)
    with dask.config.set(scheduler="sync"):
        computed = ds.compute()
    assert seen == [True, True, True]
    assert same(computed.joint_torque.values, chain.inverse_dynamics(**x).joint_torque)


def test_dask_chunks_on_a_process_cluster_equal_one_numpy_call(cluster) -> None:
    chain = named_leg()
    x, lazy = chunked_inputs(n=1201, chunk=250)
    ds = jx.inverse_dynamics(chain, **lazy, contributions=True, link_frame="distal")
    computed = cluster.compute(ds).result()
    check_chunked(computed, x, chain)
    # The chunks ran in the worker processes, not here.
    pids = set(cluster.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids


def test_static_optimization_chunks_equal_the_calls_on_each_chunk(cluster) -> None:
    chain = named_leg()
    t = np.linspace(0.0, 2.0, 701)[:, None]
    theta = np.concatenate([np.sin(t) - 1.5, 0.8 * np.sin(t) - 1.6, 0.3 * np.sin(t)], axis=1)
    theta_dot = np.gradient(theta, t[:, 0], axis=0)
    theta_ddot = np.gradient(theta_dot, t[:, 0], axis=0)
    lazy = [xr.DataArray(a, dims=("time", "link")).chunk(time=200) for a in (theta, theta_dot, theta_ddot)]
    so = cluster.compute(jx.static_optimization(chain, *lazy, reserves=[30.0] * 3)).result()
    # The solver starts each chunk afresh: the oracle is the numpy API on each chunk.
    parts = [
        chain.static_optimization(theta[s], theta_dot[s], theta_ddot[s], reserves=[30.0] * 3)
        for s in (slice(0, 200), slice(200, 400), slice(400, 600), slice(600, 701))
    ]
    for name in ("muscle_forces", "activation", "reserve_torque", "joint_torque", "objective", "iterations", "status"):
        assert same(so[name].values, np.concatenate([getattr(p, name) for p in parts])), name
    # And one call on the whole batch to the solver's tolerance.
    whole = chain.static_optimization(theta, theta_dot, theta_ddot, reserves=[30.0] * 3)
    np.testing.assert_allclose(so.muscle_forces.values, whole.muscle_forces, rtol=1e-9, atol=1e-8)


def test_dask_chunks_over_trials_of_forward_dynamics_and_induced(cluster) -> None:
    chain = named_leg()
    x = leg_inputs(np.random.default_rng(10), (5, 40))
    lazy = {k: v.chunk(trial=2) for k, v in labelled(x).items()}
    fd = cluster.compute(jx.forward_dynamics(chain, lazy["theta"], lazy["theta_dot"], muscle_forces=lazy["muscle_forces"]))
    assert same(
        fd.result().theta_ddot.values,
        chain.forward_dynamics(x["theta"], x["theta_dot"], muscle_forces=x["muscle_forces"]).theta_ddot,
    )
    with dask.config.set(scheduler="threads"):
        ind = jx.induced(chain, lazy["theta"], lazy["theta_dot"], constraints="ground").compute()
    ref = chain.induced(x["theta"], x["theta_dot"], constraints="ground")
    assert same(ind.joint_force_contributions.values, ref.joint_force_contributions)
    assert same(ind.constraint_force.values, ref.constraint_force)

"""Pickling: chains, their parts and every result class, protocols 2 to 5, and a chain sent
to a worker process. Oracle: the object pickled itself (every array equal to the bit, every
label, the chain, and its methods' outputs), and for the worker, the same call made here."""

from __future__ import annotations

import logging
import os
import pickle

import numpy as np
import pytest

import jointload as jl
from _chains import named_leg

PROTOCOLS = range(2, pickle.HIGHEST_PROTOCOL + 1)


def inputs(seed: int, batch: tuple[int, ...] = (4, 6)) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return dict(
        theta=rng.uniform(-3, 3, batch + (3,)),
        theta_dot=rng.uniform(-5, 5, batch + (3,)),
        theta_ddot=rng.uniform(-2, 2, batch + (3,)),
        muscle_forces=rng.uniform(0, 500, batch + (3,)),
        contact_forces=rng.uniform(-300, 300, batch + (3, 2)),
        contact_moments=rng.uniform(-5, 5, batch + (3,)),
        base_acceleration=rng.uniform(-3, 3, batch + (2,)),
    )


def same(a: object, b: object) -> bool:
    """Equal to the bit (numpy arrays: shape, dtype and bytes), or equal."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
    return a == b


def round_trips(obj: object):
    for protocol in PROTOCOLS:
        copy = pickle.loads(pickle.dumps(obj, protocol=protocol))
        assert type(copy) is type(obj) and copy is not obj
        yield copy


def check(copy: object, original: object, attributes: tuple[str, ...]) -> None:
    for name in attributes:
        a, b = getattr(copy, name), getattr(original, name)
        assert same(a, b), name
        if isinstance(a, np.ndarray):
            assert not a.flags.writeable, name
    assert repr(copy) == repr(original)


def test_chains_and_their_parts() -> None:
    chain = named_leg()
    for part in (*chain.links, chain.base, *chain.muscles, *chain.contacts):
        for copy in round_trips(part):
            assert copy == part
    for copy in round_trips(chain):
        assert copy == chain and copy.joint_names == ("hip", "knee", "ankle")


RESULT_ATTRIBUTES = ("batch_shape", "n_links", "formulation", "outputs", "sources", "joints", "body_names", "joint_names")


def test_inverse_dynamics() -> None:
    chain = named_leg()
    x = inputs(1)
    for res in (
        chain.inverse_dynamics(**x),
        chain.inverse_dynamics(**x, formulation="proximal", contributions=True, joints=["ankle", "hip"]),
        chain.inverse_dynamics(**x, outputs="joint_torque"),
    ):
        for copy in round_trips(res):
            check(copy, res, RESULT_ATTRIBUTES + tuple(res.outputs))
            assert copy.chain == chain
            for name in set(jl.OUTPUTS) - set(res.outputs):
                assert getattr(copy, name) is None
            if "joint_force" in res.outputs:
                for on in ("distal", "proximal"):
                    assert same(
                        copy.joint_force_in_link_frame(on=on, frame_angle=[0.1, 0.2, 0.3]),
                        res.joint_force_in_link_frame(on=on, frame_angle=[0.1, 0.2, 0.3]),
                    )
            if res.sources is not None:
                check(copy, res, jl.CONTRIBUTION_OUTPUTS)
                assert same(copy.joint_force_contributions_in_link_frame(), res.joint_force_contributions_in_link_frame())
                for component in ("torque", "shear", "muscle_torque"):
                    a, b = copy.contributions_table("ankle", component), res.contributions_table("ankle", component)
                    assert same(np.asarray(a), np.asarray(b)) and list(a.columns) == list(b.columns)


def test_inverse_dynamics_written_into_the_callers_arrays() -> None:
    # The result refers to the caller's arrays; the copy holds its own, read-only.
    chain = named_leg()
    x = inputs(2)
    out = {"joint_force": np.empty((4, 6, 3, 2))}
    res = chain.inverse_dynamics(**x, outputs=["joint_force"], out=out)
    for copy in round_trips(res):
        check(copy, res, ("joint_force",))
        assert not np.shares_memory(copy.joint_force, out["joint_force"])
        assert same(copy.joint_force_in_link_frame(), res.joint_force_in_link_frame())


def test_forward_dynamics() -> None:
    chain = named_leg()
    x = inputs(3)
    res = chain.forward_dynamics(x["theta"], x["theta_dot"], muscle_forces=x["muscle_forces"])
    for copy in round_trips(res):
        check(copy, res, ("theta_ddot", "batch_shape", "n_links"))


def test_induced() -> None:
    chain = named_leg()
    x = inputs(4)
    res = chain.induced(x["theta"], x["theta_dot"], muscle_forces=x["muscle_forces"], constraints=["ground"], joints=["knee"])
    names = ("theta_ddot", "joint_force", "constraint_force", "theta_ddot_contributions", "joint_force_contributions",
             "constraint_force_contributions", "sources", "joints", "constraints", "batch_shape", "n_links",
             "body_names", "joint_names")  # fmt: skip
    for copy in round_trips(res):
        check(copy, res, names)
        assert copy.chain == chain
        assert same(copy.joint_force_in_link_frame(on="proximal"), res.joint_force_in_link_frame(on="proximal"))
        assert same(copy.joint_force_contributions_in_link_frame(), res.joint_force_contributions_in_link_frame())
        assert same(np.asarray(copy.contributions_table("knee", "shear")), np.asarray(res.contributions_table("knee", "shear")))


def test_static_optimization() -> None:
    chain = named_leg()
    x = inputs(5)
    res = chain.static_optimization(x["theta"], x["theta_dot"], x["theta_ddot"], reserves=[1.0, 1.0, 1.0], joints=[2, 3])
    assert "optimal" in set(res.status.ravel())
    names = ("muscle_forces", "activation", "reserve_torque", "joint_torque", "objective", "iterations", "status",
             "joints", "batch_shape", "settled")  # fmt: skip
    assert sum(res.settled.values()) == np.count_nonzero(res.status == "optimal")
    for copy in round_trips(res):
        check(copy, res, names)


def test_a_tampered_state_is_a_typed_error() -> None:
    chain = named_leg()
    x = inputs(6)
    res = chain.inverse_dynamics(**x, contributions=True)
    rebuild, state = res.__reduce__()
    chain_, formulation, batch, joints, theta, arrays = state
    with pytest.raises(jl.ShapeError, match=r'arrays\["joint_torque"\]: expected shape \(4, 6, 3\).*found shape \(4, 3\)'):
        rebuild(chain_, formulation, batch, joints, theta, {**arrays, "joint_torque": np.zeros((4, 3))})
    with pytest.raises(jl.InputError, match=r"theta: expected a numpy.ndarray of dtype float64, found an array of dtype int64"):
        rebuild(chain_, formulation, batch, joints, theta.astype(np.int64), arrays)
    with pytest.raises(jl.InputError, match="formulation"):
        rebuild(chain_, "sideways", batch, joints, theta, arrays)
    fd = chain.forward_dynamics(x["theta"], x["theta_dot"])
    with pytest.raises(jl.InputError, match=r"theta_ddot: expected a float64 array of shape \(\.\.\., n\), found list"):
        fd.__reduce__()[0]([1.0, 2.0])
    so = chain.static_optimization(x["theta"], x["theta_dot"], x["theta_ddot"], reserves=[1.0] * 3)
    rebuild, state = so.__reduce__()
    with pytest.raises(jl.InputError, match=r"status: expected a numpy.ndarray of strings"):
        rebuild(*state[:-2], np.zeros((4, 6)), state[-1])
    for settled in ({**state[-1], "newton": -1}, {**state[-1], "other": 0}, dict(list(state[-1].items())[1:]), [0] * 6):
        with pytest.raises(jl.InputError, match=r"settled: expected a dict of non-negative ints with the keys four_sample_prediction, "):
            rebuild(*state[:-1], settled)


def compute_there(chain: jl.Chain, x: dict[str, np.ndarray]) -> tuple[int, jl.InverseDynamics, jl.Induced]:
    """Run in a worker process: its pid and two results, sent back pickled."""
    res = chain.inverse_dynamics(**x, contributions=True)
    ind = chain.induced(x["theta"], x["theta_dot"], muscle_forces=x["muscle_forces"], constraints="ground")
    return os.getpid(), res, ind


def test_a_chain_sent_to_a_worker_process_computes_the_same_results() -> None:
    distributed = pytest.importorskip("distributed")
    chain = named_leg()
    x = inputs(7, (50,))
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    ) as cluster, distributed.Client(cluster) as client:
        pid, res, ind = client.submit(compute_there, chain, x, pure=False).result()
    assert pid != os.getpid()
    _, here, ind_here = compute_there(chain, x)
    check(res, here, RESULT_ATTRIBUTES + jl.OUTPUTS + jl.CONTRIBUTION_OUTPUTS)
    check(ind, ind_here, ("theta_ddot", "joint_force", "constraint_force_contributions", "sources"))
    assert res.chain == chain and ind.chain == chain

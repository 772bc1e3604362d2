"""The Python interface: errors, array handling, batch shapes, persistence, threads, frames,
the demo and the stub. Each test has its own oracle (a hand computation, a second call, or a
reference run without the perturbation)."""

from __future__ import annotations

import concurrent.futures
import copy
import json
import math
import pickle
import re
import shutil
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import jointload as jl
from _chains import OUTPUTS, build, leg_inputs, random_samples, random_spec


def leg() -> jl.Chain:
    return jl.Chain(
        links=[
            jl.Link("thigh", length=0.451, mass=6.85, com=(0.195, 0.0), inertia=0.145),
            jl.Link("shank", length=0.406, mass=2.86, com=(0.176, 0.01), inertia=0.043),
            jl.Link("foot", length=0.162, mass=1.00, com=(0.05, 0.02), inertia=0.020),
        ],
        base=jl.Base("pelvis", mass=10.0, com=(0.0, 0.1)),
        muscles=[
            jl.Muscle("rectus_femoris", origin=("pelvis", (0.03, 0.05)), insertion=("shank", (0.06, 0.03))),
            jl.Muscle("gastrocnemius", origin=(1, (0.40, -0.03)), insertion=(3, (-0.05, 0.0))),
            jl.Muscle("soleus", origin=("shank", (0.1, -0.02)), insertion=("foot", (-0.04, 0.01))),
        ],
        contacts=[
            jl.Contact("ground", link="foot", point=(0.1, 0.0)),
            jl.Contact("seat", link=0),
            jl.Contact("brace", link="shank", point=(0.2, 0.03)),
        ],
        gravity=(0.0, -9.81),
    )


def call(chain: jl.Chain, inputs: dict, **kw) -> jl.InverseDynamics:
    i = dict(inputs)
    return chain.inverse_dynamics(i.pop("theta"), i.pop("theta_dot"), i.pop("theta_ddot"), **i, **kw)


def assert_identical(a: jl.InverseDynamics, b: jl.InverseDynamics) -> None:
    for name in OUTPUTS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), f"{name} differs"


def link(**kw) -> jl.Link:
    p = dict(name="a", length=0.3, mass=1.0, com=(0.1, 0.0), inertia=0.01)
    p.update(kw)
    return jl.Link(**p)


# --- model errors -------------------------------------------------------------------------------

MODEL_ERRORS = [
    ("mass nan", lambda: jl.Chain([link(mass=float("nan"))]), "links[0].mass"),
    ("length inf", lambda: jl.Chain([link(), link(name="b", length=float("inf"))]), "links[1].length"),
    ("com nan", lambda: jl.Chain([link(com=(0.0, float("nan")))]), "links[0].com[1]"),
    ("inertia nan", lambda: jl.Chain([link(inertia=float("nan"))]), "links[0].inertia"),
    ("gravity inf", lambda: jl.Chain([link()], gravity=(0.0, float("-inf"))), "gravity[1]"),
    ("base mass nan", lambda: jl.Chain([link()], base=jl.Base("b0", mass=float("nan"))), "base.mass"),
    ("base com inf", lambda: jl.Chain([link()], base=jl.Base("b0", com=(float("inf"), 0))), "base.com[0]"),
    (
        "muscle point nan",
        lambda: jl.Chain([link()], muscles=[jl.Muscle("m", (0, (0, 0)), (1, (float("nan"), 0)))]),
        "muscles[0].insertion.point[0]",
    ),
    (
        "contact point nan",
        lambda: jl.Chain([link()], contacts=[jl.Contact("c", 1, (0, float("nan")))]),
        "contacts[0].point[1]",
    ),
    ("zero mass", lambda: jl.Chain([link(), link(name="b", mass=0.0)]), "links[1].mass"),
    ("negative mass", lambda: jl.Chain([link(mass=-2.0)]), "links[0].mass"),
    ("negative inertia", lambda: jl.Chain([link(inertia=-1e-3)]), "links[0].inertia"),
    ("negative length", lambda: jl.Chain([link(length=-0.1)]), "links[0].length"),
    ("negative base mass", lambda: jl.Chain([link()], base=jl.Base("b0", mass=-1.0)), "base.mass"),
    (
        "unknown muscle body",
        lambda: jl.Chain([link()], muscles=[jl.Muscle("m", ("base", (0, 0)), ("shin", (0, 0)))]),
        "muscles[0].insertion",
    ),
    ("unknown contact body", lambda: jl.Chain([link()], contacts=[jl.Contact("c", "foot")]), "contacts[0].link"),
    ("body index too large", lambda: jl.Chain([link()], contacts=[jl.Contact("c", 2)]), "contacts[0].link"),
    (
        "negative body index",
        lambda: jl.Chain([link()], muscles=[jl.Muscle("m", (-1, (0, 0)), (1, (0, 0)))]),
        "muscles[0].origin",
    ),
    (
        "muscle on one link",
        lambda: jl.Chain([link(), link(name="b")], muscles=[jl.Muscle("m", ("b", (0, 0)), (2, (0.1, 0)))]),
        "muscles[0]",
    ),
    ("duplicate link names", lambda: jl.Chain([link(), link()]), "bodies"),
    ("link named like the base", lambda: jl.Chain([link(name="base")]), "bodies"),
    (
        "duplicate muscle names",
        lambda: jl.Chain([link()], muscles=[jl.Muscle("m", (0, (0, 0)), (1, (0, 0)))] * 2),
        "muscles",
    ),
    ("duplicate contact names", lambda: jl.Chain([link()], contacts=[jl.Contact("c", 1)] * 2), "contacts"),
    ("no links", lambda: jl.Chain([]), "links"),
    ("point of three numbers", lambda: jl.Link("a", 0.3, 1.0, (0.1, 0.0, 0.0), 0.01), "Link.com"),
    ("bad json", lambda: jl.Chain.from_json('{"links": 3}'), "json"),
    ("invalid json model", lambda: jl.Chain.from_json(jl.Chain([link()]).to_json().replace("1.0", "-1.0")), "mass"),
]


@pytest.mark.parametrize("what, make, argument", MODEL_ERRORS, ids=[m[0] for m in MODEL_ERRORS])
def test_bad_model_raises_model_error_naming_the_item(what: str, make, argument: str) -> None:
    with pytest.raises(jl.ModelError) as info:
        make()
    assert isinstance(info.value, ValueError) and isinstance(info.value, jl.JointloadError)
    assert argument in str(info.value), str(info.value)


def test_model_error_messages_say_what_was_expected_and_found() -> None:
    with pytest.raises(jl.ModelError, match=r"links\[1\]\.mass: expected a mass > 0 kg, found -3"):
        jl.Chain([link(), link(name="b", mass=-3.0)])
    with pytest.raises(jl.ModelError, match=r'no body is named "shin"; the bodies are \["base", "a"\]'):
        jl.Chain([link()], contacts=[jl.Contact("c", "shin")])
    with pytest.raises(jl.ModelError, match=r'found "a" at positions 0 and 1'):
        jl.Chain([link()], muscles=[jl.Muscle("a", (0, (0, 0)), (1, (0, 0)))] * 2, contacts=[])
    with pytest.raises(jl.ModelError, match=r"expected a body index in 0\.\.=1 \(0 is the base\), found -1"):
        jl.Chain([link()], contacts=[jl.Contact("c", -1)])


def test_wrong_types_raise_type_error() -> None:
    with pytest.raises(TypeError, match=r"links\[1\]"):
        jl.Chain([link(), {"name": "b"}])  # type: ignore[list-item]
    with pytest.raises(TypeError, match="Link.mass"):
        jl.Link("a", 0.3, "heavy", (0, 0), 0.1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="Muscle.origin"):
        jl.Muscle("m", "base", (1, (0, 0)))  # type: ignore[arg-type]


# --- shape and input errors -------------------------------------------------------------------


def shape_case(name: str, **changes):
    return pytest.param(name, changes, id=name)


SHAPE_ERRORS = [
    # (argument, replacement, expected shape text, found shape text)
    ("theta", np.zeros((4, 2)), "(..., 3)", "(4, 2)"),
    ("theta", np.float64(0.3), "(..., 3)", "()"),
    ("theta_dot", np.zeros((5, 3)), "(4, 3)", "(5, 3)"),
    ("theta_ddot", np.zeros((4, 1, 3)), "(4, 3)", "(4, 1, 3)"),
    ("muscle_forces", np.zeros((4, 2)), "(4, 3)", "(4, 2)"),
    ("contact_forces", np.zeros((4, 3)), "(4, 3, 2)", "(4, 3)"),
    ("contact_forces", np.zeros((4, 2, 2)), "(4, 3, 2)", "(4, 2, 2)"),
    ("contact_points", np.zeros((3, 3, 2)), "(4, 3, 2)", "(3, 3, 2)"),
    ("contact_moments", np.zeros((4, 3, 1)), "(4, 3)", "(4, 3, 1)"),
    ("base_acceleration", np.zeros((4, 3)), "(4, 2)", "(4, 3)"),
    ("base_acceleration", np.zeros(2), "(4, 2)", "(2,)"),
]


@pytest.mark.parametrize("argument, value, expected, found", SHAPE_ERRORS)
def test_wrong_shapes_raise_shape_error_with_expected_and_found(argument, value, expected, found) -> None:
    inputs = leg_inputs(np.random.default_rng(0), (4,))
    inputs[argument] = value
    with pytest.raises(jl.ShapeError) as info:
        call(leg(), inputs)
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert msg.startswith(argument + ":"), msg
    assert expected in msg and found in msg, msg


def test_frame_angle_shape_error() -> None:
    res = call(leg(), leg_inputs(np.random.default_rng(0), (4,)))
    with pytest.raises(jl.ShapeError, match=r"frame_angle: .*found shape \(2,\)"):
        res.joint_force_in_link_frame(frame_angle=[0.1, 0.2])
    with pytest.raises(jl.ShapeError, match=r"frame_angle: .*\(3,\).*found shape \(4, 3\)"):
        res.joint_force_in_link_frame(on="proximal", frame_angle=np.zeros((4, 3)))


def test_negative_tension_raises_input_error_with_sample_and_muscle() -> None:
    inputs = leg_inputs(np.random.default_rng(0), (2, 3))
    inputs["muscle_forces"][1, 1, 2] = -1.5  # flat sample 4, muscle 2
    with pytest.raises(jl.InputError) as info:
        call(leg(), inputs)
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert "muscle_forces" in msg and "sample 4" in msg and "muscle 2" in msg and "soleus" in msg and "-1.5" in msg


def test_coincident_muscle_attachments_raise_input_error() -> None:
    # The origin on link 1 at (0.3, 0) and the insertion at link 2's origin, J_2 = l_1 u_1:
    # they coincide in every sample.
    chain = jl.Chain(
        [link(length=0.3), link(name="b")],
        muscles=[jl.Muscle("short", origin=("a", (0.3, 0.0)), insertion=("b", (0.0, 0.0)))],
    )
    theta = np.array([[0.1, 0.2], [0.5, -0.4]])
    with pytest.raises(jl.InputError) as info:
        chain.inverse_dynamics(theta, theta, theta, muscle_forces=[[10.0], [20.0]])
    msg = str(info.value)
    assert "theta" in msg and "short" in msg and "sample 0" in msg and "coincident" in msg
    # With zero tension the line of action is not needed: no error.
    chain.inverse_dynamics(theta, theta, theta, muscle_forces=[[0.0], [0.0]])


@pytest.mark.parametrize(
    "kw, argument",
    [
        (dict(formulation="middle"), "formulation"),
        (dict(contact_point_frame="body"), "contact_point_frame"),
        (dict(threads=0), "threads"),
        (dict(threads=-3), "threads"),
        (dict(threads=2**70), "threads"),
        (dict(threads=jl.MAX_THREADS + 1), "threads"),
        (dict(outputs=("joint_torque", "torque")), "outputs"),
        (dict(outputs="joint_forces"), "outputs"),
        (dict(contributions=True, joints=[0]), "joints"),
        (dict(contributions=True, joints=(1, 4)), "joints"),
        (dict(contributions=True, joints=-1), "joints"),
        (dict(contributions=True, joints=["shank", "pelvis"]), "joints"),
        (dict(contributions=True, joints="tibia"), "joints"),
        (dict(joints=[1]), "joints"),
    ],
)
def test_bad_options_raise_input_error_naming_the_option(kw, argument) -> None:
    with pytest.raises(jl.InputError) as info:
        call(leg(), leg_inputs(np.random.default_rng(0), (4,)), **kw)
    assert str(info.value).startswith(argument + ":"), str(info.value)
    assert isinstance(info.value, ValueError)


def test_booleans_are_not_thread_counts_or_joint_numbers() -> None:
    inputs = leg_inputs(np.random.default_rng(0), (4,))
    with pytest.raises(TypeError, match=r"^threads:"):
        call(leg(), inputs, threads=True)
    with pytest.raises(TypeError, match=r"^joints:"):
        call(leg(), inputs, contributions=True, joints=[True])


def test_running_out_of_memory_is_not_reported_as_bad_input() -> None:
    class Huge:
        def __array__(self, dtype=None, copy=None):
            raise MemoryError("Unable to allocate 14.6 TiB")

    inputs = leg_inputs(np.random.default_rng(0), (4,))
    inputs["theta"] = Huge()
    with pytest.raises(MemoryError):
        call(leg(), inputs)


def test_non_numeric_input_raises_input_error_naming_the_argument() -> None:
    inputs = leg_inputs(np.random.default_rng(0), (2,))
    inputs["contact_moments"] = [["a", "b", "c"], ["d", "e", "f"]]
    with pytest.raises(jl.InputError, match="contact_moments"):
        call(leg(), inputs)
    with pytest.raises(jl.InputError, match=r"^on:"):
        call(leg(), leg_inputs(np.random.default_rng(0), (2,))).joint_force_in_link_frame(on="middle")


def test_option_values_that_are_accepted() -> None:
    inputs = leg_inputs(np.random.default_rng(0), (600,))
    base = call(leg(), inputs, threads=1)
    for threads in (None, 2, 3):
        assert_identical(call(leg(), inputs, threads=threads), base)
    assert_identical(call(leg(), inputs, contributions=False), base)


# --- NaN isolation ----------------------------------------------------------------------------


@pytest.mark.parametrize("threads", [1, 2])
def test_nan_in_one_sample_leaves_every_other_sample_bit_identical(threads: int) -> None:
    rng = np.random.default_rng(3)
    clean = leg_inputs(rng, (1500,))
    dirty = {k: v.copy() for k, v in clean.items()}
    dirty["theta"][7, 1] = np.nan
    dirty["theta_ddot"][600, 2] = np.inf
    dirty["contact_forces"][1100, 0, 1] = np.nan
    dirty["muscle_forces"][1300, 0] = np.nan
    bad = [7, 600, 1100, 1300]
    a = call(leg(), clean, threads=threads, formulation="proximal")
    b = call(leg(), dirty, threads=threads, formulation="proximal")
    keep = np.setdiff1d(np.arange(1500), bad)
    for name in OUTPUTS:
        x, y = getattr(a, name)[keep], getattr(b, name)[keep]
        assert x.tobytes() == y.tobytes(), name
    # The perturbed samples: every output is NaN (an infinity does not come out as ±inf).
    for name in OUTPUTS:
        assert np.isnan(getattr(b, name)[bad]).all(), name


# --- array-likes, shapes ----------------------------------------------------------------------


def test_c_fortran_strided_list_float32_and_other_layouts_give_identical_results() -> None:
    rng = np.random.default_rng(4)
    inputs = leg_inputs(rng, (9,))
    base = call(leg(), inputs)
    variants = {
        "fortran": {k: np.asfortranarray(v) for k, v in inputs.items()},
        "strided": {k: np.repeat(v, 2, axis=0)[::2] for k, v in inputs.items()},
        "reversed": {k: np.ascontiguousarray(v[::-1])[::-1] for k, v in inputs.items()},
        "lists": {k: v.tolist() for k, v in inputs.items()},
        "big-endian": {k: v.astype(">f8") for k, v in inputs.items()},
        "read-only": {k: np.frombuffer(v.tobytes(), dtype=np.float64).reshape(v.shape) for k, v in inputs.items()},
    }
    for v in variants.values():
        assert_identical(call(leg(), v), base)
    # Misaligned float64 data (a contiguous buffer at an odd byte offset).
    raw = np.zeros(inputs["theta"].size * 8 + 1, dtype=np.uint8)
    raw[1:] = np.frombuffer(inputs["theta"].tobytes(), dtype=np.uint8)
    theta = np.frombuffer(raw.data, dtype=np.float64, count=inputs["theta"].size, offset=1).reshape(9, 3)
    assert not theta.flags.aligned
    assert_identical(call(leg(), {**inputs, "theta": theta}), base)
    # float32 inputs: the same as their float64 values.
    f32 = {k: v.astype(np.float32) for k, v in inputs.items()}
    assert_identical(call(leg(), f32), call(leg(), {k: v.astype(np.float64) for k, v in f32.items()}))
    # Integer inputs and broadcast (zero-stride) views.
    ints = {k: np.round(v).astype(np.int64) for k, v in inputs.items()}
    assert_identical(call(leg(), ints), call(leg(), {k: v.astype(float) for k, v in ints.items()}))
    one = {k: v[:1] for k, v in inputs.items()}
    wide = {k: np.broadcast_to(v, (9,) + v.shape[1:]) for k, v in one.items()}
    assert_identical(call(leg(), wide), call(leg(), {k: np.ascontiguousarray(v) for k, v in wide.items()}))


def test_inputs_are_not_modified_and_outputs_are_read_only() -> None:
    inputs = leg_inputs(np.random.default_rng(5), (4,))
    before = {k: v.copy() for k, v in inputs.items()}
    res = call(leg(), inputs)
    for k in inputs:
        assert np.array_equal(inputs[k], before[k])
    for name in OUTPUTS:
        arr = getattr(res, name)
        assert arr.dtype == np.float64 and arr.flags.c_contiguous and not arr.flags.writeable
    with pytest.raises(AttributeError):
        res.joint_torque = np.zeros(3)  # type: ignore[misc]


def test_leading_batch_shapes_are_returned_unchanged() -> None:
    rng = np.random.default_rng(6)
    inputs = leg_inputs(rng, (3, 5))
    res = call(leg(), inputs)
    flat = call(leg(), {k: v.reshape((15,) + v.shape[2:]) for k, v in inputs.items()})
    expect = {
        "joint_torque": (3, 5, 3),
        "joint_force": (3, 5, 3, 2),
        "spanning_muscle_force": (3, 5, 3, 2),
        "intersegmental_force": (3, 5, 3, 2),
        "muscle_torque": (3, 5, 3),
        "residual_torque": (3, 5, 3),
        "force_residual": (3, 5, 2),
        "com_acceleration": (3, 5, 3, 2),
    }
    for name, shape in expect.items():
        assert getattr(res, name).shape == shape, name
        assert getattr(res, name).tobytes() == getattr(flat, name).tobytes(), name
    assert res.batch_shape == (3, 5)
    assert res.joint_force_in_link_frame().shape == (3, 5, 3, 2)
    # A single sample with no batch dimension.
    single = call(leg(), {k: v[1, 2] for k, v in inputs.items()})
    assert single.joint_torque.shape == (3,) and single.force_residual.shape == (2,)
    assert single.joint_force.tobytes() == res.joint_force[1, 2].tobytes()


@pytest.mark.parametrize("batch", [(0,), (2, 0), (0, 4)])
def test_empty_batches_give_empty_outputs(batch) -> None:
    res = call(leg(), leg_inputs(np.random.default_rng(0), batch))
    assert res.joint_torque.shape == batch + (3,)
    assert res.joint_force.shape == batch + (3, 2)
    assert res.force_residual.shape == batch + (2,)
    assert res.joint_force_in_link_frame(on="proximal", frame_angle=0.1).shape == batch + (3, 2)


def test_optional_inputs_default_to_zero_and_to_the_model_points() -> None:
    rng = np.random.default_rng(7)
    inputs = leg_inputs(rng, (5,))
    chain = leg()
    kin = {k: inputs[k] for k in ("theta", "theta_dot", "theta_ddot")}
    zeros = dict(
        muscle_forces=np.zeros((5, 3)),
        contact_forces=np.zeros((5, 3, 2)),
        contact_moments=np.zeros((5, 3)),
        base_acceleration=np.zeros((5, 2)),
    )
    assert_identical(call(chain, kin), call(chain, {**kin, **zeros}))
    # contact_points=None is the model's points, given explicitly in the link frame.
    model_points = np.broadcast_to(np.array([c.point for c in chain.contacts]), (5, 3, 2))
    loads = {**kin, "contact_forces": inputs["contact_forces"]}
    assert_identical(call(chain, loads), call(chain, {**loads, "contact_points": model_points}))
    # In the world frame, the same points give the same result.
    res = call(chain, loads)
    theta = inputs["theta"]
    world = np.empty((5, 3, 2))
    lengths = [lk.length for lk in chain.links]
    bodies = [3, 0, 2]  # ground on the foot, seat on the pelvis, brace on the shank
    for s in range(5):
        steps = [[lengths[i] * math.cos(theta[s, i]), lengths[i] * math.sin(theta[s, i])] for i in range(3)]
        joints = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
        for c, contact in enumerate(chain.contacts):
            b = bodies[c]
            p = np.array(contact.point)
            if b == 0:
                world[s, c] = p
            else:
                u = np.array([math.cos(theta[s, b - 1]), math.sin(theta[s, b - 1])])
                world[s, c] = joints[b - 1] + p[0] * u + p[1] * np.array([-u[1], u[0]])
    res_w = call(chain, {**loads, "contact_points": world}, contact_point_frame="world")
    for name in OUTPUTS:
        np.testing.assert_allclose(getattr(res_w, name), getattr(res, name), rtol=1e-12, atol=1e-9)


# --- persistence ------------------------------------------------------------------------------


def test_pickle_and_json_round_trips_give_bit_identical_results() -> None:
    chain = leg()
    inputs = leg_inputs(np.random.default_rng(8), (6,))
    base = call(chain, inputs)
    copies = [
        pickle.loads(pickle.dumps(chain)),
        pickle.loads(pickle.dumps(chain, protocol=2)),
        jl.Chain.from_json(chain.to_json()),
        jl.Chain.from_json(chain.to_json(indent=2)),
        copy.deepcopy(chain),
        copy.copy(chain),
    ]
    for c in copies:
        assert c == chain
        assert c.to_json() == chain.to_json()
        assert_identical(call(c, inputs), base)
    doc = json.loads(chain.to_json(indent=4))
    assert [lk["name"] for lk in doc["links"]] == ["thigh", "shank", "foot"]
    assert doc["muscles"][1]["origin"]["link"] == 1  # an index stays an index
    assert doc["muscles"][0]["origin"]["link"] == "pelvis"
    for part in (chain.links[0], chain.base, chain.muscles[1], chain.contacts[1]):
        assert pickle.loads(pickle.dumps(part)) == part
        assert eval(repr(part), {k: getattr(jl, k) for k in jl.__all__}) == part  # noqa: S307
    assert chain != jl.Chain([link()])


def test_round_trips_keep_every_bit_of_numbers_that_need_17_digits() -> None:
    rng = np.random.default_rng(81)

    def num() -> float:
        # Random mantissa bits over many magnitudes: the decimals need all 17 digits.
        return float(np.ldexp(1.0 + rng.random(), int(rng.integers(-20, 30))))

    for _ in range(200):
        links = [jl.Link(f"l{i}", num(), num(), (num(), -num()), num()) for i in range(3)]
        chain = jl.Chain(links, base=jl.Base("b", num(), (num(), num())), gravity=(num(), -num()))
        for c in (jl.Chain.from_json(chain.to_json()), pickle.loads(pickle.dumps(chain))):
            assert c == chain
            for a, b in zip(c.links, chain.links):
                assert (a.length, a.mass, a.com, a.inertia) == (b.length, b.mass, b.com, b.inertia)
            assert c.gravity == chain.gravity and c.base == chain.base


def test_metadata_round_trips_and_is_checked() -> None:
    links = [jl.Link("a", 0.4, 3.0, (0.2, 0.0), 0.04)]
    chain = jl.Chain(links, metadata={"model": "lower_limb", "side": "left"})
    assert chain.metadata == {"model": "lower_limb", "side": "left"}
    for c in (jl.Chain.from_json(chain.to_json()), pickle.loads(pickle.dumps(chain))):
        assert c == chain and c.metadata == chain.metadata
    assert jl.Chain(links) != chain and jl.Chain(links).metadata == {}
    assert 'metadata={"model": "lower_limb", "side": "left"}' in repr(chain)
    with pytest.raises(TypeError, match="metadata: expected a dict of str to str, found the item 'side': 1"):
        jl.Chain(links, metadata={"side": 1})
    with pytest.raises(TypeError, match="metadata: expected a dict of str to str or None, found list"):
        jl.Chain(links, metadata=["side"])  # type: ignore[arg-type]
    # The presets say what they are.
    assert jl.models.lower_limb(70.0, 1.7, side="left").metadata["side"] == "left"
    assert jl.models.upper_limb(70.0, 1.7).metadata["model"] == "upper_limb"


# --- chain properties -------------------------------------------------------------------------


def test_chain_properties_and_spanned_joints() -> None:
    chain = leg()
    assert chain.n_links == 3 and chain.n_muscles == 3 and chain.n_contacts == 3
    assert chain.link_names == ("thigh", "shank", "foot")
    assert chain.base_name == "pelvis"
    assert chain.muscle_names == ("rectus_femoris", "gastrocnemius", "soleus")
    assert chain.contact_names == ("ground", "seat", "brace")
    assert chain.gravity == (0.0, -9.81)
    assert chain.spanned_joints("rectus_femoris") == (1, 2)
    assert chain.spanned_joints(1) == (2, 3)
    assert chain.spanned_joints("soleus") == (3,)
    for bad in ("biceps", 3, -1):
        with pytest.raises(jl.InputError, match="^muscle:"):
            chain.spanned_joints(bad)
    text = repr(chain)
    assert "Chain(" in text and "rectus_femoris" in text and "spans joints [2, 3]" in text
    with pytest.raises(AttributeError):
        chain.n_links = 4  # type: ignore[misc]
    with pytest.raises((AttributeError, TypeError)):
        chain.extra = 1  # type: ignore[attr-defined]
    assert jl.polar(2.0, math.pi / 2) == pytest.approx((0.0, 2.0), abs=1e-15)
    assert jl.Chain([jl.Link("r", 1.0, 1.0, jl.polar(0.5, 0.2), 0.0)]).links[0].com == jl.polar(0.5, 0.2)
    assert jl.Chain([link()]).base == jl.Base("base")


# --- threads ----------------------------------------------------------------------------------


def test_concurrent_calls_from_python_threads_give_identical_results() -> None:
    chain = leg()
    jobs = [leg_inputs(np.random.default_rng(100 + i), (2000,)) for i in range(6)]
    expected = [call(chain, j, threads=1) for j in jobs]
    settings = [None, 1, 2]
    with concurrent.futures.ThreadPoolExecutor(max_workers=6) as pool:
        futures = [(i, pool.submit(call, chain, jobs[i % 6], threads=settings[i % 3])) for i in range(18)]
        for i, f in futures:
            assert_identical(f.result(), expected[i % 6])


def test_the_gil_is_released_during_the_batch() -> None:
    # A second Python thread keeps running while a long batch is computed: with the GIL held
    # its timestamps would show a gap as long as the call.
    rng = np.random.default_rng(9)
    spec = random_spec(rng, 2, n_muscles=40, n_contacts=2)
    chain = build(spec)
    s = random_samples(rng, spec, 1000)
    base = (s.theta, s.theta_dot, s.theta_ddot, s.muscle_forces + 1.0)
    reps = 1
    while True:  # grow the batch until one call takes at least 0.1 s
        theta, theta_dot, theta_ddot, tensions = (np.tile(x, (reps, 1)) for x in base)
        start = time.perf_counter()
        chain.inverse_dynamics(theta, theta_dot, theta_ddot, muscle_forces=tensions, threads=1)
        if time.perf_counter() - start > 0.1 or reps >= 4096:
            break
        reps *= 2
    stamps: list[float] = []
    done = threading.Event()

    def ticker() -> None:
        while not done.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.0005)

    t = threading.Thread(target=ticker)
    t.start()
    time.sleep(0.02)
    start = time.perf_counter()
    chain.inverse_dynamics(theta, theta_dot, theta_ddot, muscle_forces=tensions, threads=1)
    duration = time.perf_counter() - start
    done.set()
    t.join()
    during = [x for x in stamps if start <= x <= start + duration]
    gaps = np.diff([start] + during + [start + duration])
    assert duration > 0.05, f"the batch is too short to tell ({duration:.3f} s)"
    assert gaps.max() < 0.5 * duration, f"largest gap {gaps.max():.3f} s during a {duration:.3f} s call"


# --- joint force in a link frame --------------------------------------------------------------


def rotation(angle: float) -> np.ndarray:
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


@pytest.mark.parametrize("formulation", ["distal", "proximal"])
def test_joint_force_in_link_frame_matches_a_hand_rotation(formulation: str) -> None:
    rng = np.random.default_rng(10)
    inputs = leg_inputs(rng, (2, 4))
    res = call(leg(), inputs, formulation=formulation)
    theta = inputs["theta"]
    per_joint = np.array([0.1, -0.2, 0.3])
    for frame_angle in (None, 0.15, per_joint, per_joint.tolist(), np.float32(-0.4)):
        delta = np.broadcast_to(0.0 if frame_angle is None else np.asarray(frame_angle), (2, 4, 3))
        distal = res.joint_force_in_link_frame(on="distal", frame_angle=frame_angle)
        proximal = res.joint_force_in_link_frame(on="proximal", frame_angle=frame_angle)
        for idx in np.ndindex(2, 4):
            for k in range(3):
                phi = res.joint_force[idx + (k,)]
                # Distal: the force on link k+1 (= -phi) in its frame rotated by delta.
                local = rotation(theta[idx + (k,)] + delta[idx + (k,)]).T @ (-phi)
                np.testing.assert_allclose(distal[idx + (k,)], [local[0], local[1]], rtol=1e-13, atol=1e-11)
                # Proximal: phi on body k, whose body lies on the -x side of the joint.
                body_angle = 0.0 if k == 0 else theta[idx + (k - 1,)]
                local = rotation(body_angle + delta[idx + (k,)]).T @ phi
                np.testing.assert_allclose(proximal[idx + (k,)], [-local[0], local[1]], rtol=1e-13, atol=1e-11)


def test_compression_sign_on_hanging_and_standing_links() -> None:
    # One link held still by its joint torque: hanging (theta = -90 deg) it is pulled
    # (tension, compression < 0); standing (theta = +90 deg) it is pushed (compression > 0).
    m = 2.0
    chain = jl.Chain([jl.Link("rod", 1.0, m, (0.5, 0.0), 0.1)])
    theta = np.array([[-math.pi / 2], [math.pi / 2], [0.0]])
    res = chain.inverse_dynamics(theta, np.zeros_like(theta), np.zeros_like(theta))
    on_link = res.joint_force_in_link_frame()
    np.testing.assert_allclose(on_link[:, 0], [[-m * 9.81, 0.0], [m * 9.81, 0.0], [0.0, m * 9.81]], atol=1e-12)
    # On the base (the world frame, body along -X from J_1): the rod pulls it down, a shear -m g.
    on_base = res.joint_force_in_link_frame(on="proximal")
    np.testing.assert_allclose(on_base[:, 0], [[0.0, -m * 9.81]] * 3, atol=1e-12)
    # A plateau slope of 90 deg turns the shear of the horizontal rod into compression.
    np.testing.assert_allclose(res.joint_force_in_link_frame(frame_angle=math.pi / 2)[2, 0], [m * 9.81, 0.0], atol=1e-12)


# --- demo and stub ----------------------------------------------------------------------------


def test_demo_runs_and_prints_the_table(tmp_path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "jointload", "demo"], capture_output=True, text=True, timeout=60, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert any("knee flexion" in x and "compression" in x and "shear" in x for x in lines)
    assert any("(deg)" in x and "(N m)" in x and "(N)" in x for x in lines)
    rows = [x for x in lines if re.match(r"^ ?\d\.\d\d ", x)]  # the table's rows start with t (s)
    assert 10 <= len(rows) <= 15
    assert float(rows[0].split()[1]) == pytest.approx(90.0) and float(rows[len(rows) // 2].split()[1]) == pytest.approx(0.0)
    exe = shutil.which("jointload")
    if exe is not None:
        assert subprocess.run([exe, "demo", "--no-plot"], capture_output=True, timeout=60).returncode == 0
    from jointload.__main__ import main

    assert main(["demo", "--load", "5", "--no-plot"]) == 0
    assert main([]) == 2
    # Without --no-plot the PNG goes to the current directory when matplotlib is there.
    png = tmp_path / "jointload-demo-shear.png"
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert not png.exists() and "no plot" in out.stdout
    else:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and str(png.name) in out.stdout


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["demo", "--body-mass", "-5"], "body mass: expected a finite number > 0 kg, found -5"),
        (["demo", "--stature", "0"], "stature: expected a finite number > 0 m, found 0"),
        (["demo", "--load", "-1"], "ankle weight: expected a finite number >= 0 kg, found -1"),
        (["demo", "--plot", "/nonexistent/x.png"], "--plot: expected a path in an existing folder"),
        (["landing", "--stature", "abc"], "stature: expected a number of m, found 'abc'"),
    ],
)
def test_command_line_mistakes_end_in_one_line_and_status_2(argv, message, capsys) -> None:
    from jointload.__main__ import main

    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("jointload ")


def test_demo_prints_the_largest_shares_of_the_knee_load(tmp_path, capsys) -> None:
    from jointload.__main__ import main
    from jointload.demo import SHARE_ANGLES, extension_time, leg_extension

    path = tmp_path / "shear.png"
    assert main(["demo", "--plot", str(path)]) == 0
    text = capsys.readouterr().out
    if "no plot" not in text:
        assert path.read_bytes()[:4] == b"\x89PNG" and str(path) in text
    lines = text.splitlines()
    start = next(i for i, x in enumerate(lines) if x.startswith("Where the knee load comes from"))
    shares = "\n".join(lines[start:])
    # Oracle: the same motion at the four angles, its compression and shear on the tibia, and
    # each share from the contributions in the tibial frame.
    r = leg_extension(t=np.array([extension_time(a) for a in SHARE_ANGLES]))
    np.testing.assert_allclose(np.degrees(r.knee_flexion), SHARE_ANGLES, atol=1e-9)
    parts = r.result.joint_force_contributions_in_link_frame()[:, 0]
    sources = r.result.sources
    assert sources is not None
    quad, semimembranosus = sources.index("muscle:quadriceps"), sources.index("muscle:semimembranosus")
    for i, angle in enumerate(SHARE_ANGLES):
        block = re.search(rf"^ *{angle:.0f} deg  compression +([+-]\d+) = (.*?)\n +shear +([+-]\d+) = (.*?)(?=\n *\d+ deg|\n\n)", shares, re.M | re.S)
        assert block, angle
        assert int(block[1]) == round(r.compression[i]) and int(block[3]) == round(r.shear[i])
        for c, listed in ((0, block[2]), (1, block[4])):
            items = re.findall(r"([a-z][a-z .]+?) ([+-]\d+)", listed)
            values = [int(v) for _, v in items]
            assert values == sorted(values, key=abs, reverse=True)  # largest first
            assert sum(values) == pytest.approx(parts[i, :, c].sum(), abs=len(values))  # all shares >= 0.5 N
            assert int(dict(items)["quadriceps"]) == round(parts[i, quad, c])
    # The physics the text states: near extension the quadriceps draws the tibia forward
    # (shear < 0) and the hamstrings push the other way; the quadriceps compresses the knee.
    assert parts[3, quad, 1] < 0 < parts[3, semimembranosus, 1] and (parts[:, quad, 0] > 0).all()


def test_demo_quadriceps_tension_balances_the_knee_torque() -> None:
    from jointload.demo import leg_extension, leg_extension_chain

    r = leg_extension()
    assert np.max(np.abs(r.residual_torque)) < 1e-9
    assert np.all(r.muscle_forces[:, 0] > 0) and np.all(r.compression > 0)
    # Oracle: the knee torque of the solved tensions from each muscle's moment arm, by hand.
    chain = leg_extension_chain()
    theta = -r.knee_flexion
    for i in (0, 75, 150):
        u = np.array([math.cos(theta[i]), math.sin(theta[i])])
        w = np.array([-u[1], u[0]])
        torque = 0.0
        for j, muscle in enumerate(chain.muscles):
            (_, p0), (_, p1) = muscle.origin, muscle.insertion
            on_shank = p1[0] * u + p1[1] * w
            direction = (np.array(p0) - on_shank) / np.linalg.norm(np.array(p0) - on_shank)
            force = r.muscle_forces[i, j] * direction
            torque += on_shank[0] * force[1] - on_shank[1] * force[0]
        assert torque == pytest.approx(r.knee_torque[i], rel=1e-10)
    # The patellar-tendon moment arm grows toward extension (about 27 mm to 54 mm here).
    assert 0.02 < r.quadriceps_moment_arm[0] < 0.035 and 0.045 < r.quadriceps_moment_arm[150] < 0.06


def test_demo_static_optimisation_is_the_quadriceps_alone() -> None:
    """Oracle: with an extension torque to produce and the hamstrings its antagonists, the
    least sum of squared activations uses the quadriceps alone, F = tau / r (its moment arm
    from the demo's unit-tension probe), and the knee load is that of those tensions."""
    from jointload.demo import SHARE_ANGLES, extension_time, leg_extension, leg_extension_estimated

    t = np.array([extension_time(a) for a in SHARE_ANGLES])
    est = leg_extension_estimated(t=t)
    measured = leg_extension(t=t)
    assert (est.status == "optimal").all()
    assert (est.muscle_forces[:, 1:] == 0.0).all()
    # The knee torque the motion requires (joint_torque: no muscle enters it), all extension.
    required = measured.knee_torque
    assert (required > 0).all()
    np.testing.assert_allclose(est.muscle_forces[:, 0], required / measured.quadriceps_moment_arm, rtol=1e-9)


def test_stub_matches_the_native_module() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "jointload._jointload"], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_stub_lets_callers_pass_none_for_an_option(tmp_path) -> None:
    """None means an option's default at run time (checked here too), so a caller forwarding its
    own optional arguments type-checks against the stub."""
    code = '''
import numpy as np
import jointload as jl

chain = jl.Chain(links=[jl.Link("a", 0.3, 1.0, (0.1, 0.0), 0.01)], gravity=None)
z = np.zeros((2, 1))
res = chain.inverse_dynamics(z, z, z, formulation=None, contributions=None, contact_point_frame=None)
res.joint_force_in_link_frame(on=None)
chain.mass_matrix(z, coordinates=None)
chain.forward_dynamics(z, z, z, contact_point_frame=None)
'''
    script = tmp_path / "forwarding.py"
    script.write_text(code)
    exec(compile(code, str(script), "exec"), {})
    out = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-incremental", str(script)], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stdout + out.stderr

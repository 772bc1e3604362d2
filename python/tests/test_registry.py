"""The Python results follow the core's output registry: every inverse-dynamics output and
contribution the registry declares is an attribute of the result, of the declared shape, and
is declared in the type stub; the stub declares no output the registry does not have."""

from __future__ import annotations

import ast
import pathlib

import numpy as np

import jointload as jl

from _chains import build, random_samples, random_spec

STUB = pathlib.Path(jl.__file__).with_name("_jointload.pyi")


def stub_attributes(cls: str) -> set[str]:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    (node,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == cls]
    return {n.target.id for n in node.body if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)}


def test_the_stub_declares_exactly_the_registry_outputs_of_a_result() -> None:
    assert stub_attributes("InverseDynamics") == set(jl.OUTPUTS) | set(jl.CONTRIBUTION_OUTPUTS)
    assert set(jl.OUTPUTS) | set(jl.CONTRIBUTION_OUTPUTS) <= set(jl.OUTPUT_SPECS)


def test_every_registry_output_of_a_result_has_its_declared_shape() -> None:
    rng = np.random.default_rng(11)
    spec = random_spec(rng, 4)
    chain = build(spec)
    s = random_samples(rng, spec, 5)
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, contributions=True, joints=[1, 3], **s.kwargs())
    size = {"link": spec.n, "joint": spec.n, "muscle": chain.n_muscles, "source": len(res.sources), "xy": 2}
    for name in jl.OUTPUTS:
        axes, unit, doc = jl.OUTPUT_SPECS[name]
        assert getattr(res, name).shape == (5, *[size[a] for a in axes]), name
        assert unit and doc
        assert name in dir(res)
    for name in jl.CONTRIBUTION_OUTPUTS:
        axes, _, _ = jl.OUTPUT_SPECS[name]
        # The contribution rows are the selected joints.
        want = [2 if (a == "joint" and i == 0) else size[a] for i, a in enumerate(axes)]
        assert getattr(res, name).shape == (5, *want), name
    assert chain.mass_matrix(s.theta).shape == (5, *[size[a] for a in jl.OUTPUT_SPECS["mass_matrix"][0]])
    assert chain.moment_arms(s.theta).shape == (5, *[size[a] for a in jl.OUTPUT_SPECS["moment_arms"][0]])


def test_a_name_outside_the_registry_is_an_attribute_error() -> None:
    rng = np.random.default_rng(2)
    spec = random_spec(rng, 2)
    s = random_samples(rng, spec, 1)
    res = build(spec).inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot)
    try:
        res.joint_torques  # noqa: B018
    except AttributeError as e:
        assert "joint_torques" in str(e)
    else:
        raise AssertionError("no AttributeError")
    # mass_matrix is in the registry but is not an output of inverse dynamics.
    assert not hasattr(res, "mass_matrix")

"""The Python results follow the core's output registry: every inverse-dynamics output and
contribution the registry declares is an attribute of the result, of the declared shape, and
is declared in the type stub; the stub declares no output the registry does not have."""

from __future__ import annotations

import ast
import pathlib

import numpy as np
import pytest

import jointload as jl

from _chains import build, random_samples, random_spec

STUB = pathlib.Path(jl.__file__).with_name("_jointload.pyi")


def stub_properties(cls: str) -> set[str]:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    (node,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == cls]
    return {
        n.name
        for n in node.body
        if isinstance(n, ast.FunctionDef) and any(isinstance(d, ast.Name) and d.id == "property" for d in n.decorator_list)
    }


def test_the_stub_declares_exactly_the_registry_outputs_of_a_result() -> None:
    outputs = set(jl.OUTPUTS) | set(jl.CONTRIBUTION_OUTPUTS)
    assert stub_properties("InverseDynamics") & set(jl.OUTPUT_SPECS) == outputs
    assert outputs <= set(jl.OUTPUT_SPECS)


def test_help_documents_each_output_with_its_shape_and_unit() -> None:
    import pydoc

    text = pydoc.render_doc(jl.InverseDynamics)
    for name in jl.OUTPUTS + jl.CONTRIBUTION_OUTPUTS:
        dims, unit, meaning = jl.OUTPUT_SPECS[name]
        doc = getattr(jl.InverseDynamics, name).__doc__
        assert doc.startswith("(..., " + ", ".join(dims) + "), " + unit + ": " + meaning), name
        assert name in text and meaning[:40] in text
    # Equality only: no order comparisons to list (they could only raise).
    for cls in (jl.Chain, jl.Link, jl.Base, jl.Muscle, jl.Contact):
        assert "__lt__" not in pydoc.render_doc(cls) and "__eq__" in vars(cls)
    with pytest.raises(TypeError):
        jl.Base("a") < jl.Base("b")  # noqa: B015


def test_every_registry_output_has_its_documented_shape() -> None:
    rng = np.random.default_rng(11)
    spec = random_spec(rng, 4)
    chain = build(spec)
    s = random_samples(rng, spec, 5)
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, contributions=True, joints=[1, 3], **s.kwargs())
    n, m, S, J = spec.n, chain.n_muscles, len(res.sources), 2
    # The shapes the documentation gives, written out here (not read from the registry).
    documented = {
        "joint_torque": (5, n),
        "joint_force": (5, n, 2),
        "spanning_muscle_force": (5, n, 2),
        "intersegmental_force": (5, n, 2),
        "muscle_torque": (5, n),
        "residual_torque": (5, n),
        "force_residual": (5, 2),
        "com_acceleration": (5, n, 2),
        "joint_torque_contributions": (5, J, S),
        "joint_force_contributions": (5, J, S, 2),
        "muscle_torque_contributions": (5, J, m),
    }
    assert set(documented) == set(jl.OUTPUTS) | set(jl.CONTRIBUTION_OUTPUTS)
    size = {"link": n, "joint": n, "muscle": m, "source": S, "xy": 2}
    for name, shape in documented.items():
        assert getattr(res, name).shape == shape, name
        assert name in dir(res)
        axes, unit, doc = jl.OUTPUT_SPECS[name]
        # The registry's axes give the same shape (the contribution rows: the selected joints).
        assert (5, *[J if (a == "joint" and name in jl.CONTRIBUTION_OUTPUTS) else size[a] for a in axes]) == shape, name
        assert unit and doc
    assert chain.mass_matrix(s.theta).shape == (5, n, n)
    assert chain.moment_arms(s.theta).shape == (5, n, m)
    assert chain.forward_dynamics(s.theta, s.theta_dot).theta_ddot.shape == (5, n)
    assert [jl.OUTPUT_SPECS[k][0] for k in ("mass_matrix", "moment_arms", "theta_ddot")] == [
        ("link", "link"),
        ("joint", "muscle"),
        ("link",),
    ]


def test_a_name_outside_the_registry_is_an_attribute_error() -> None:
    rng = np.random.default_rng(2)
    spec = random_spec(rng, 2)
    s = random_samples(rng, spec, 1)
    res = build(spec).inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot)
    with pytest.raises(AttributeError, match="joint_torques"):
        res.joint_torques  # noqa: B018
    # mass_matrix is in the registry but is not an output of inverse dynamics.
    assert not hasattr(res, "mass_matrix")

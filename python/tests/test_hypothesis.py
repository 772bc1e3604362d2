"""Property tests (hypothesis): random chains, inputs and array layouts against the independent
Newton-Euler solver (tests/_reference.py); the two formulations agree when a base contact
balances the system; contributions add up to the totals; hostile inputs raise only the
documented exception types. Bounded to run in well under a minute."""

from __future__ import annotations

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import jointload as jl  # noqa: E402
from _chains import OUTPUTS, build, random_samples, random_spec  # noqa: E402
from _reference import Sample, batch_loads  # noqa: E402

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)


def close(actual: np.ndarray, expected: np.ndarray, rtol: float = 1e-9) -> bool:
    scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
    return actual.shape == expected.shape and float(np.max(np.abs(actual - expected), initial=0.0)) <= rtol * scale


def layout(a: np.ndarray, how: str, shape: tuple[int, ...]) -> np.ndarray:
    """The same values (N, ...) in another batch shape and memory layout."""
    b = a.reshape(shape + a.shape[1:])
    if how == "fortran":
        return np.asfortranarray(b)
    if how == "strided":
        # Every other element of a larger buffer: a non-contiguous view with the same values.
        big = np.empty(b.shape[:-1] + (2 * b.shape[-1],))
        big[..., ::2] = b
        return big[..., ::2]
    if how == "float32":
        return b.astype(np.float32)
    return b


@st.composite
def cases(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(1, 6))
    spec = random_spec(rng, n, n_muscles=draw(st.integers(0, 4)), n_contacts=draw(st.integers(1, 3)))
    shape = draw(st.sampled_from([(6,), (2, 3), (3, 2), (1, 6)]))
    return spec, build(spec, rng), random_samples(rng, spec, 6), shape, draw(st.sampled_from(["c", "fortran", "strided"]))


@SETTINGS
@given(cases(), st.sampled_from(["distal", "proximal"]))
def test_any_chain_any_layout_matches_newton_euler(case, formulation) -> None:
    spec, chain, s, shape, how = case
    args = [layout(x, how, shape) for x in (s.theta, s.theta_dot, s.theta_ddot)]
    kwargs = {k: layout(v, how, shape) for k, v in s.kwargs().items()}
    res = chain.inverse_dynamics(*args, formulation=formulation, **kwargs)
    ref = batch_loads(spec, s.theta, s.theta_dot, s.theta_ddot, s.muscle_forces, s.contact_forces,
                      s.contact_moments, s.base_acceleration, formulation=formulation)
    for name in OUTPUTS:
        got = getattr(res, name)
        assert got.shape[: len(shape)] == shape, name
        assert close(got.reshape((6,) + got.shape[len(shape):]), ref[name]), name


@SETTINGS
@given(cases())
def test_formulations_agree_when_a_base_contact_balances_the_system(case) -> None:
    spec, chain, s, _, _ = case
    for i in range(len(s.theta)):
        sample = Sample(spec, s.theta[i], s.theta_dot[i], s.theta_ddot[i], s.muscle_forces[i], s.contact_forces[i],
                        None, "link", s.contact_moments[i], s.base_acceleration[i])
        s.contact_forces[i, 0] -= sample.force_residual()  # contact 0 is on the base
    distal = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **s.kwargs())
    proximal = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, formulation="proximal", **s.kwargs())
    assert close(distal.force_residual, np.zeros_like(distal.force_residual), rtol=1e-10)
    for name in OUTPUTS:
        assert close(getattr(proximal, name), getattr(distal, name)), name


@SETTINGS
@given(cases(), st.sampled_from(["distal", "proximal"]))
def test_contributions_add_up_to_the_totals(case, formulation) -> None:
    _, chain, s, _, _ = case
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, formulation=formulation, contributions=True,
                                 **s.kwargs())
    assert close(res.joint_torque_contributions.sum(axis=-1), res.joint_torque)
    assert close(res.joint_force_contributions.sum(axis=-2), res.joint_force)
    assert close(res.muscle_torque_contributions.sum(axis=-1), res.muscle_torque)


DOCUMENTED = (jl.InputError, jl.ShapeError, jl.ModelError, TypeError)

hostile_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 1e160, 5e-324, 0.0, -0.0]),
)


@st.composite
def hostile_arrays(draw, n: int):
    kind = draw(st.sampled_from(["ok", "shape", "dtype", "empty", "object", "scalar"]))
    rows = draw(st.integers(0, 3))
    if kind == "shape":
        return np.zeros((rows, n + draw(st.integers(1, 3))))
    if kind == "dtype":
        return draw(st.sampled_from([np.array([["a"] * n]), np.zeros((1, n), dtype=complex),
                                     np.zeros((1, n), dtype="datetime64[s]"), np.zeros((1, n), dtype=bool)]))
    if kind == "empty":
        return np.zeros((0, n))
    if kind == "object":
        return np.array([[None] * n], dtype=object)
    if kind == "scalar":
        return draw(hostile_numbers)
    return np.array([[draw(hostile_numbers) for _ in range(n)] for _ in range(max(rows, 1))])


@SETTINGS
@given(cases(), st.data())
def test_hostile_inputs_raise_only_documented_errors(case, data) -> None:
    spec, chain, s, _, _ = case
    n = spec.n
    theta = data.draw(hostile_arrays(n))
    kwargs = {}
    if data.draw(st.booleans()):
        kwargs["muscle_forces"] = data.draw(hostile_arrays(len(spec.muscles)))
    if data.draw(st.booleans()):
        kwargs["threads"] = data.draw(st.sampled_from([0, -1, 1, 2, 10**6, 2.5, "2"]))
    if data.draw(st.booleans()):
        kwargs["formulation"] = data.draw(st.sampled_from(["distal", "proximal", "Distal", "", None, 3]))
    try:
        res = chain.inverse_dynamics(theta, theta, theta, **kwargs)
    except DOCUMENTED:
        return
    # Accepted: every sample is either all finite or (a non-finite or overflowing input) all NaN.
    batch = res.joint_torque.shape[:-1]
    flat = [getattr(res, name).reshape(batch + (-1,)) if getattr(res, name).size else
            getattr(res, name).reshape(batch + (0,)) for name in OUTPUTS]
    out = np.concatenate(flat, axis=-1)  # every output of each sample
    assert np.all(np.isfinite(out).all(axis=-1) | np.isnan(out).all(axis=-1))

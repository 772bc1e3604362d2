"""jointload against an independent Newton-Euler solver (tests/_reference.py).

Random chains: n = 1..8 links with off-axis centres of mass and any inertia, muscles spanning
1..n joints (the base included), several contacts per body (the base included) with free
moments and per-sample points in either frame, a translating base, any gravity vector.
Every output of both formulations is compared, to 1e-10 of the output's magnitude.
"""

from __future__ import annotations

import numpy as np
import pytest

from _chains import OUTPUTS, build, random_samples, random_spec
from _reference import Sample, batch_loads


def assert_close(actual: np.ndarray, expected: np.ndarray, what: str, rtol: float = 1e-10) -> None:
    assert actual.shape == expected.shape, what
    scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
    err = float(np.max(np.abs(actual - expected), initial=0.0))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} for magnitude {scale:.3e}"


def run_case(seed: int, formulation: str, points: str | None):
    rng = np.random.default_rng(seed)
    n = 1 + seed % 8
    spec = random_spec(rng, n)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 6)
    kwargs = s.kwargs()
    if points is not None:
        kwargs["contact_points"] = rng.uniform(-0.5, 0.9, s.contact_forces.shape)
        kwargs["contact_point_frame"] = points
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, formulation=formulation, **kwargs)
    ref = batch_loads(
        spec,
        s.theta,
        s.theta_dot,
        s.theta_ddot,
        s.muscle_forces,
        s.contact_forces,
        s.contact_moments,
        s.base_acceleration,
        contact_points=kwargs.get("contact_points"),
        point_frame=points or "link",
        formulation=formulation,
    )
    return res, ref


@pytest.mark.parametrize("formulation", ["distal", "proximal"])
@pytest.mark.parametrize("points", [None, "link", "world"])
@pytest.mark.parametrize("seed", range(16))
def test_every_output_matches_newton_euler(seed: int, formulation: str, points: str | None) -> None:
    res, ref = run_case(seed, formulation, points)
    for name in OUTPUTS:
        assert_close(getattr(res, name), ref[name], f"{formulation} {name} (seed {seed}, points {points})")


def consistent_base_load(rng: np.random.Generator, n: int) -> tuple:
    """A chain and samples whose first base contact carries the load the whole-system balance
    requires (E = 0), from the oracle's own sums."""
    spec = random_spec(rng, n)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 5)
    for i in range(len(s.theta)):
        sample = Sample(
            spec, s.theta[i], s.theta_dot[i], s.theta_ddot[i], s.muscle_forces[i], s.contact_forces[i],
            None, "link", s.contact_moments[i], s.base_acceleration[i],
        )  # fmt: skip
        # Contact 0 is on the base: taking the residual E off it makes E zero.
        s.contact_forces[i, 0] -= sample.force_residual()
    return spec, chain, s


@pytest.mark.parametrize("seed", range(12))
def test_distal_equals_proximal_when_base_load_balances_the_system(seed: int) -> None:
    rng = np.random.default_rng(1000 + seed)
    _, chain, s = consistent_base_load(rng, 1 + seed % 8)
    distal = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **s.kwargs())
    proximal = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, formulation="proximal", **s.kwargs())
    assert_close(distal.force_residual, np.zeros_like(distal.force_residual), "E", rtol=1e-11)
    for name in OUTPUTS:
        assert_close(getattr(proximal, name), getattr(distal, name), name)


@pytest.mark.parametrize("seed", range(12))
def test_formulations_differ_by_the_force_residual_for_any_base_load(seed: int) -> None:
    # Eq. (10) - Eq. (9) = -E and Eq. (24) - Eq. (23) = ((J_n - J_k) x E) . k, with J from the oracle.
    rng = np.random.default_rng(2000 + seed)
    n = 1 + seed % 8
    spec = random_spec(rng, n)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 5)
    distal = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **s.kwargs())
    proximal = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, formulation="proximal", **s.kwargs())
    e = distal.force_residual
    assert float(np.max(np.abs(e))) > 1.0  # the base load is arbitrary: the test has teeth
    assert_close(proximal.joint_force - distal.joint_force, np.broadcast_to(-e[:, None, :], distal.joint_force.shape), "dPhi")
    for i in range(len(s.theta)):
        sample = Sample(
            spec, s.theta[i], s.theta_dot[i], s.theta_ddot[i], s.muscle_forces[i], s.contact_forces[i],
            None, "link", s.contact_moments[i], s.base_acceleration[i],
        )  # fmt: skip
        jn = sample.joint[n]
        expected = np.array([(jn - sample.joint[k])[0] * e[i, 1] - (jn - sample.joint[k])[1] * e[i, 0] for k in range(1, n + 1)])
        assert_close(proximal.joint_torque[i] - distal.joint_torque[i], expected, "dtau")


def test_oracle_agrees_with_a_hand_solved_pendulum() -> None:
    # The oracle itself against statics and dynamics done by hand: one link of mass m, centre
    # of mass at distance c on its axis, inertia I, at angle theta with thd, thdd.
    m, c, inertia, length = 3.0, 0.4, 0.2, 1.0
    theta, thd, thdd = 0.7, 1.3, -2.1
    spec = random_spec(np.random.default_rng(0), 1, n_muscles=0, n_contacts=1)
    spec.masses[:] = m
    spec.coms[:] = [c, 0.0]
    spec.inertias[:] = inertia
    spec.lengths[:] = length
    spec.gravity = (0.0, -9.81)
    s = Sample(spec, np.array([theta]), np.array([thd]), np.array([thdd]), np.zeros(0), np.zeros((1, 2)), None, "link", np.zeros(1), np.zeros(2))
    loads = s.loads("distal")
    # tau = (I + m c^2) thdd + m g c cos(theta); joint force on the base = -(m a_C - m g).
    assert loads.joint_torque[0] == pytest.approx((inertia + m * c * c) * thdd + m * 9.81 * c * np.cos(theta), rel=1e-13)
    u = np.array([np.cos(theta), np.sin(theta)])
    a_c = c * (thdd * np.array([-u[1], u[0]]) - thd**2 * u)
    np.testing.assert_allclose(loads.joint_force[0], -(m * a_c - m * np.array([0.0, -9.81])), rtol=1e-13)


def test_muscle_spanning_the_whole_chain_drops_out_of_the_residual_balance() -> None:
    # A physical check of the muscle model on a chain at rest without gravity: a single muscle
    # from the base to the last link. Its torque about J_1 equals r x F of its distal end, and
    # the joint force at joint 1 is exactly that end force (nothing else loads the chain).
    rng = np.random.default_rng(5)
    spec = random_spec(rng, 3, n_muscles=1, n_contacts=1)
    spec.gravity = (0.0, 0.0)
    spec.muscles = [(0, (0.05, 0.1), 3, (0.1, 0.02))]
    chain = build(spec)
    theta = np.array([[0.3, 0.9, 1.6]])
    z = np.zeros_like(theta)
    res = chain.inverse_dynamics(theta, z, z, muscle_forces=[[100.0]])
    s = Sample(spec, theta[0], z[0], z[0], np.array([100.0]), np.zeros((1, 2)), None, "link", np.zeros(1), np.zeros(2))
    f, p = s.muscle_ends[3][0]
    assert np.linalg.norm(f) == pytest.approx(100.0)
    assert res.muscle_torque[0, 0] == pytest.approx(p[0] * f[1] - p[1] * f[0], rel=1e-12)
    assert res.joint_torque[0] == pytest.approx(np.zeros(3), abs=1e-12)
    np.testing.assert_allclose(res.joint_force[0, 0], f, rtol=1e-12)
    np.testing.assert_allclose(res.intersegmental_force[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(res.residual_torque[0], -res.muscle_torque[0], rtol=1e-12)


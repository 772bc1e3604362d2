"""Mass matrix, moment arms and forward dynamics, each against its own oracle.

* The mass matrix against the kinetic energy of the links summed in numpy from each centre of
  mass's velocity and each link's spin, against Pinocchio's `crba` on the chain mapped as in
  test_pinocchio.py (relative coordinates), and against inverse dynamics, whose generalised
  forces Q_i = tau_i - tau_(i+1) are affine in the accelerations with M as coefficients.
* The moment arms against central differences of the muscle lengths computed in numpy from the
  chain's geometry: R_km = -dL_m/d alpha_k, alpha_k the relative angle of joint k (turning it
  turns links k..n rigidly about J_k); exactly zero where the muscle does not span the joint.
* Forward dynamics against Pinocchio's `aba` (contacts, free moments and muscle end forces as
  `fext`, a base acceleration as gravity g - a), against the rate of change of the kinetic
  energy (the power of every applied force, summed in numpy), against a hand-solved pendulum,
  and as the inverse of inverse dynamics (the round trip, and residual_torque == joint_torque).

Pinocchio's coordinates are relative: q_k = theta_k - theta_(k-1), so the absolute angular
accelerations are the cumulative sums of its ddq, and its joint torques are jointload's tau_k
(the moment about J_k acting on links k..n).
"""

from __future__ import annotations

import numpy as np
import pytest

import pinocchio as pin  # noqa: E402  (the peer is in the `test` extra: a missing one must fail)

import jointload as jl
from _chains import Spec, build, random_samples, random_spec
from _reference import batch_loads
from test_pinocchio import external_forces, pinocchio_model, relative


def close(actual: np.ndarray, expected: np.ndarray, what: str, rtol: float, scale: float | None = None) -> None:
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape}, expected {expected.shape}"
    if scale is None:
        scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
    err = float(np.max(np.abs(actual - expected), initial=0.0))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} for magnitude {scale:.3e} (rtol {rtol:g})"


def case(seed: int, n_samples: int = 5, **kw) -> tuple[Spec, jl.Chain, object]:
    """A seeded random chain of n = 1..8 links (muscles, contacts, any gravity) and samples."""
    rng = np.random.default_rng(seed)
    spec = random_spec(rng, 1 + seed % 8, **kw)
    chain = build(spec, rng)
    return spec, chain, random_samples(rng, spec, n_samples)


def cumulative(n: int) -> np.ndarray:
    """T with theta = T q: lower-triangular ones."""
    return np.tril(np.ones((n, n)))


# --- the chain's geometry in numpy (the oracle's own kinematics) ------------------------------


def perp(a: np.ndarray) -> np.ndarray:
    """k x a, over the last axis."""
    return np.stack([-a[..., 1], a[..., 0]], axis=-1)


def frames(spec: Spec, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(J (..., n+1, 2) with J_1 = 0, u (..., n, 2), w (..., n, 2)) at absolute angles theta (..., n)."""
    u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    steps = spec.lengths[:, None] * u
    joints = np.concatenate([np.zeros(theta.shape[:-1] + (1, 2)), np.cumsum(steps, axis=-2)], axis=-2)
    return joints, u, perp(u)


def world_point(spec: Spec, theta: np.ndarray, body: int, p) -> np.ndarray:
    """A point of body `body` (0 the base: world coordinates; i: link i's frame) in the world."""
    p = np.asarray(p, float)
    if body == 0:
        return np.broadcast_to(p, theta.shape[:-1] + (2,))
    joints, u, w = frames(spec, theta)
    return joints[..., body - 1, :] + p[0] * u[..., body - 1, :] + p[1] * w[..., body - 1, :]


def point_velocity(spec: Spec, theta: np.ndarray, theta_dot: np.ndarray, body: int, p) -> np.ndarray:
    """Velocity of a body point relative to the base: sum_(j<i) thd_j l_j w_j + thd_i k x (P - J_i)."""
    if body == 0:
        return np.zeros(theta.shape[:-1] + (2,))
    joints, _, w = frames(spec, theta)
    i = body - 1
    v = np.sum(theta_dot[..., :i, None] * spec.lengths[:i, None] * w[..., :i, :], axis=-2)
    return v + theta_dot[..., i, None] * perp(world_point(spec, theta, body, p) - joints[..., i, :])


def kinetic_energy(spec: Spec, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
    """sum_i 1/2 m_i |v_Ci|^2 + 1/2 I_i thd_i^2, per sample."""
    e = np.zeros(theta.shape[:-1])
    for i in range(spec.n):
        v = point_velocity(spec, theta, theta_dot, i + 1, spec.coms[i])
        e += 0.5 * spec.masses[i] * np.sum(v * v, axis=-1) + 0.5 * spec.inertias[i] * theta_dot[..., i] ** 2
    return e


def muscle_length(spec: Spec, theta: np.ndarray, j: int) -> np.ndarray:
    a, pa, b, pb = spec.muscles[j]
    d = world_point(spec, theta, b, pb) - world_point(spec, theta, a, pa)
    return np.sqrt(np.sum(d * d, axis=-1))


def spans(spec: Spec, j: int) -> tuple[int, ...]:
    """The joints (1-based) between the muscle's two bodies."""
    a, _, b, _ = spec.muscles[j]
    return tuple(range(min(a, b) + 1, max(a, b) + 1))


# --- mass matrix ------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(16))
def test_mass_matrix_is_symmetric_positive_definite_in_both_coordinates(seed: int) -> None:
    spec, chain, s = case(100 + seed, 8)
    for coordinates in ("absolute", "relative"):
        m = chain.mass_matrix(s.theta, coordinates=coordinates)
        assert m.shape == (8, spec.n, spec.n) and m.dtype == np.float64
        scale = float(np.max(np.abs(m)))
        assert float(np.max(np.abs(m - np.swapaxes(m, -1, -2)))) <= 1e-12 * scale, coordinates
        np.linalg.cholesky(m)  # raises LinAlgError unless every sample's matrix is positive definite


@pytest.mark.parametrize("seed", range(16))
def test_half_theta_dot_m_theta_dot_is_the_kinetic_energy_of_the_links(seed: int) -> None:
    spec, chain, s = case(200 + seed, 8)
    m = chain.mass_matrix(s.theta)
    for theta_dot in (s.theta_dot, np.random.default_rng(seed).standard_normal(s.theta.shape)):
        energy = 0.5 * np.einsum("si,sij,sj->s", theta_dot, m, theta_dot)
        expected = kinetic_energy(spec, s.theta, theta_dot)
        close(energy, expected, f"energy (seed {seed})", 1e-12, scale=float(np.max(expected)))


@pytest.mark.parametrize("seed", range(16))
def test_relative_mass_matrix_equals_pinocchio_crba_and_the_transformed_absolute_one(seed: int) -> None:
    spec, chain, s = case(300 + seed, 6)
    n = spec.n
    m_abs = chain.mass_matrix(s.theta)
    m_rel = chain.mass_matrix(s.theta, coordinates="relative")
    t = cumulative(n)
    close(m_rel, t.T @ m_abs @ t, f"T^T M T (seed {seed})", 1e-12)
    model = pinocchio_model(spec)
    data = model.createData()
    for i in range(len(s.theta)):
        upper = np.array(pin.crba(model, data, relative(s.theta[i])))
        expected = np.triu(upper) + np.triu(upper, 1).T  # crba is only bound to fill the upper triangle
        close(m_rel[i], expected, f"crba (seed {seed}, sample {i})", 1e-12)


@pytest.mark.parametrize("seed", range(16))
def test_mass_matrix_columns_are_the_acceleration_coefficients_of_the_generalised_forces(seed: int) -> None:
    # tau of inverse dynamics is affine in theta_ddot for fixed theta, theta_dot and loads, and
    # Q_i = tau_i - tau_(i+1) = (M theta_ddot)_i + terms without theta_ddot: stepping theta_ddot
    # from 0 to e_j changes Q by column j of M, whatever the velocities, gravity and loads.
    spec, chain, s = case(400 + seed, 3)
    n = spec.n
    m = chain.mass_matrix(s.theta)
    rows = n + 1
    rep = {k: np.repeat(v, rows, axis=0) for k, v in s.kwargs().items()}
    theta_ddot = np.tile(np.vstack([np.zeros(n), np.eye(n)]), (len(s.theta), 1))
    res = chain.inverse_dynamics(np.repeat(s.theta, rows, axis=0), np.repeat(s.theta_dot, rows, axis=0), theta_ddot, **rep)
    tau = res.joint_torque.reshape(len(s.theta), rows, n)
    q = tau - np.concatenate([tau[..., 1:], np.zeros(tau.shape[:-1] + (1,))], axis=-1)
    columns = np.swapaxes(q[:, 1:] - q[:, :1], -1, -2)  # [sample, i, j] = Q_i(e_j) - Q_i(0)
    # The differences cancel torques far larger than M: the tolerance is relative to those.
    scale = max(float(np.max(np.abs(m))), float(np.max(np.abs(tau))))
    close(m, columns, f"M from inverse dynamics (seed {seed})", 1e-12, scale=scale)


def test_mass_matrix_depends_only_on_the_chain_s_shape_not_its_orientation() -> None:
    # The kinetic energy is invariant under rotating the whole chain about J_1: adding the same
    # angle to every theta_i leaves M unchanged, in both coordinates.
    spec, chain, s = case(500, 6)
    assert spec.n == 5
    for coordinates in ("absolute", "relative"):
        m = chain.mass_matrix(s.theta, coordinates=coordinates)
        turned = chain.mass_matrix(s.theta + np.linspace(-2.0, 2.0, 6)[:, None], coordinates=coordinates)
        close(turned, m, coordinates, 1e-12)


# --- moment arms ------------------------------------------------------------------------------


def length_rate(spec: Spec, theta: np.ndarray, j: int, k: int, h: float = 1e-4) -> np.ndarray:
    """dL_j/d alpha_k by central differences with one Richardson step (error O(h^4))."""
    shift = np.zeros(spec.n)
    shift[k - 1 :] = 1.0  # alpha_k turns links k..n rigidly about J_k

    def d(step: float) -> np.ndarray:
        return (muscle_length(spec, theta + step * shift, j) - muscle_length(spec, theta - step * shift, j)) / (2 * step)

    return (4.0 * d(h) - d(2 * h)) / 3.0


@pytest.mark.parametrize("seed", range(16))
def test_moment_arms_are_minus_the_rate_of_muscle_length_with_joint_angle(seed: int) -> None:
    spec, chain, s = case(600 + seed, 6, n_muscles=int(np.random.default_rng(seed).integers(1, 8)))
    n, n_m = spec.n, len(spec.muscles)
    r = chain.moment_arms(s.theta)
    assert r.shape == (6, n, n_m) and r.dtype == np.float64
    for j in range(n_m):
        assert chain.spanned_joints(j) == spans(spec, j), f"muscle {j}"
        for k in range(1, n + 1):
            if k in spans(spec, j):
                # Rounding in the differences is ~1e-16 L / h; the moment arms are ~0.1 m.
                close(r[:, k - 1, j], -length_rate(spec, s.theta, j, k), f"R[{k},{j}] (seed {seed})", 1e-9, scale=1.0)
            else:
                assert np.all(r[:, k - 1, j] == 0.0), f"muscle {j} does not span joint {k} (seed {seed})"


@pytest.mark.parametrize("seed", range(8))
def test_moment_arms_times_tensions_are_the_muscle_torque_of_inverse_dynamics(seed: int) -> None:
    spec, chain, s = case(700 + seed, 6, n_muscles=4)
    r = chain.moment_arms(s.theta)
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **s.kwargs())
    close(np.einsum("skm,sm->sk", r, s.muscle_forces), res.muscle_torque, f"R T (seed {seed})", 1e-12)


# --- forward dynamics -------------------------------------------------------------------------


def pinocchio_accelerations(spec: Spec, s, tau: np.ndarray, i: int, loads: bool) -> np.ndarray:
    """Absolute theta_ddot of sample i from pin.aba: contacts, free moments and muscles as fext."""
    model = pinocchio_model(spec)
    g = np.asarray(spec.gravity) - (s.base_acceleration[i] if loads else 0.0)
    model.gravity = pin.Motion(np.array([g[0], g[1], 0.0, 0.0, 0.0, 0.0]))
    data = model.createData()
    q, v = relative(s.theta[i]), relative(s.theta_dot[i])
    if loads:
        pin.forwardKinematics(model, data, q)  # external_forces reads data.oMi
        sample = {
            "contact_forces": s.contact_forces[i],
            "contact_moments": s.contact_moments[i],
            "muscle_forces": s.muscle_forces[i],
        }
        ddq = pin.aba(model, data, q, v, tau[i], external_forces(spec, data, sample, muscles=True))
    else:
        ddq = pin.aba(model, data, q, v, tau[i])
    return np.cumsum(ddq)


@pytest.mark.parametrize("loads", [False, True], ids=["kinematics only", "every load"])
@pytest.mark.parametrize("seed", range(16))
def test_forward_dynamics_equals_pinocchio_aba(seed: int, loads: bool) -> None:
    spec, chain, s = case(800 + seed, 4)
    tau = np.random.default_rng(seed).uniform(-60.0, 60.0, s.theta.shape)
    kw = s.kwargs() if loads else {}
    res = chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=tau, **kw)
    assert isinstance(res, jl.ForwardDynamics)
    assert res.theta_ddot.shape == s.theta.shape and res.batch_shape == (len(s.theta),)
    for i in range(len(s.theta)):
        expected = pinocchio_accelerations(spec, s, tau, i, loads)
        close(res.theta_ddot[i], expected, f"theta_ddot (seed {seed}, sample {i}, loads {loads})", 1e-9)


@pytest.mark.parametrize("points", [None, "link", "world"])
@pytest.mark.parametrize("seed", range(16))
def test_forward_dynamics_inverts_inverse_dynamics_with_every_load(seed: int, points: str | None) -> None:
    spec, chain, s = case(900 + seed, 5)
    kw = s.kwargs()
    if points is not None:
        kw["contact_points"] = np.random.default_rng(seed).uniform(-0.5, 0.9, s.contact_forces.shape)
        kw["contact_point_frame"] = points
    ids = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **kw)
    # With the muscles among the loads, the actuators supply the residual torque ...
    fd = chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=ids.residual_torque, **kw)
    close(fd.theta_ddot, s.theta_ddot, f"with muscles (seed {seed}, points {points})", 1e-10)
    # ... and without them, the whole required joint torque.
    no_muscles = {k: v for k, v in kw.items() if k != "muscle_forces"}
    fd = chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=ids.joint_torque, **no_muscles)
    close(fd.theta_ddot, s.theta_ddot, f"without muscles (seed {seed}, points {points})", 1e-10)


@pytest.mark.parametrize("seed", range(16))
def test_inverse_dynamics_at_the_forward_accelerations_requires_the_applied_torque(seed: int) -> None:
    spec, chain, s = case(1000 + seed, 5)
    applied = np.random.default_rng(seed).uniform(-80.0, 80.0, s.theta.shape)
    fd = chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=applied, **s.kwargs())
    ids = chain.inverse_dynamics(s.theta, s.theta_dot, fd.theta_ddot, **s.kwargs())
    # The residual cancels the muscle, contact and gravity torques: relative to the largest.
    scale = max(1.0, *(float(np.max(np.abs(x))) for x in (applied, ids.joint_torque, ids.muscle_torque)))
    close(ids.residual_torque, applied, f"residual torque (seed {seed})", 1e-10, scale=scale)
    # joint_torque=None is no applied torque.
    fd0 = chain.forward_dynamics(s.theta, s.theta_dot, **s.kwargs())
    fdz = chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=np.zeros_like(applied), **s.kwargs())
    assert fd0.theta_ddot.tobytes() == fdz.theta_ddot.tobytes()
    ids0 = chain.inverse_dynamics(s.theta, s.theta_dot, fd0.theta_ddot, **s.kwargs())
    close(ids0.residual_torque, np.zeros_like(applied), f"no torque (seed {seed})", 1e-10, scale=scale)


@pytest.mark.parametrize("seed", range(12))
def test_forward_dynamics_balances_the_power_of_every_applied_force(seed: int) -> None:
    # dT/dt = sum_i (m_i v_Ci . a_Ci + I_i thd_i thdd_i) must equal the power of gravity and the
    # base's inertial force (m (g - a) . v_C), of the joint actuators (tau_k (thd_k - thd_(k-1))),
    # of the muscles (-T dL/dt), of the contact forces (F . v_P) and free moments (M thd_body),
    # all in the frame translating with the base; a_C from the oracle's own kinematics.
    spec, chain, s = case(1100 + seed, 6)
    n = spec.n
    applied = np.random.default_rng(seed).uniform(-40.0, 40.0, s.theta.shape)
    fd = chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=applied, **s.kwargs())
    th, thd, thdd = s.theta, s.theta_dot, fd.theta_ddot
    joints, u, w = frames(spec, th)
    g_eff = np.asarray(spec.gravity) - s.base_acceleration  # (N, 2)
    d_energy = np.zeros(len(th))
    power = [np.sum(applied * relative_rates(thd), axis=-1)]
    a_joint = np.zeros((len(th), 2))
    for i in range(n):
        rc = world_point(spec, th, i + 1, spec.coms[i]) - joints[:, i]
        v_c = point_velocity(spec, th, thd, i + 1, spec.coms[i])
        a_c = a_joint + thdd[:, i, None] * perp(rc) - thd[:, i, None] ** 2 * rc
        d_energy += spec.masses[i] * np.sum(v_c * a_c, axis=-1) + spec.inertias[i] * thd[:, i] * thdd[:, i]
        power.append(spec.masses[i] * np.sum(g_eff * v_c, axis=-1))
        a_joint = a_joint + spec.lengths[i] * (thdd[:, i, None] * w[:, i] - thd[:, i, None] ** 2 * u[:, i])
    for j, (a, pa, b, pb) in enumerate(spec.muscles):
        d = world_point(spec, th, b, pb) - world_point(spec, th, a, pa)
        rate = np.sum(d * (point_velocity(spec, th, thd, b, pb) - point_velocity(spec, th, thd, a, pa)), axis=-1)
        power.append(-s.muscle_forces[:, j] * rate / np.sqrt(np.sum(d * d, axis=-1)))
    for c, (body, point) in enumerate(spec.contacts):
        power.append(np.sum(s.contact_forces[:, c] * point_velocity(spec, th, thd, body, point), axis=-1))
        if body > 0:
            power.append(s.contact_moments[:, c] * thd[:, body - 1])
    total = np.sum(power, axis=0)
    scale = max(1.0, float(np.max(np.sum(np.abs(power), axis=0))))
    close(d_energy, total, f"dT/dt (seed {seed})", 1e-10, scale=scale)


def relative_rates(theta_dot: np.ndarray) -> np.ndarray:
    """q_dot_k = thd_k - thd_(k-1), thd_0 = 0 (the base does not turn)."""
    return np.diff(theta_dot, axis=-1, prepend=0.0)


def test_forward_dynamics_and_mass_matrix_of_a_hand_solved_pendulum() -> None:
    # One link, centre of mass at c = (cx, cy) in its frame, inertia I about it, applied torque
    # tau, base acceleration a: (I + m |c|^2) thdd = tau + (r x m (g - a)).z with r = cx u + cy w.
    # The velocity adds nothing: the centripetal force passes through the joint.
    m, length, cx, cy, inertia = 2.5, 0.6, 0.35, -0.08, 0.07
    g = np.array([1.5, -9.81])
    chain = jl.Chain([jl.Link("rod", length, m, (cx, cy), inertia)], gravity=tuple(g))
    theta = np.array([[0.0], [0.7], [-2.2], [3.0]])
    theta_dot = np.array([[0.0], [4.0], [-1.0], [9.0]])
    tau = np.array([[0.0], [3.0], [-7.5], [1.0]])
    a = np.array([[0.0, 0.0], [1.0, -2.0], [-3.0, 0.5], [0.0, 4.0]])
    u = np.column_stack([np.cos(theta[:, 0]), np.sin(theta[:, 0])])
    r = cx * u + cy * perp(u)
    f = m * (g - a)
    expected = (tau[:, 0] + r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]) / (inertia + m * (cx * cx + cy * cy))
    res = chain.forward_dynamics(theta, theta_dot, joint_torque=tau, base_acceleration=a)
    np.testing.assert_allclose(res.theta_ddot[:, 0], expected, rtol=1e-13, atol=1e-13)
    mm = chain.mass_matrix(theta)
    assert mm.shape == (4, 1, 1)
    np.testing.assert_allclose(mm[:, 0, 0], inertia + m * (cx * cx + cy * cy), rtol=1e-14)
    np.testing.assert_allclose(chain.mass_matrix(theta, coordinates="relative"), mm, rtol=1e-14)


# --- singular models --------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 4])
def test_massless_rotation_of_the_last_link_is_a_model_error_but_inverse_dynamics_works(n: int) -> None:
    # The last link with its mass on its joint and no inertia: turning it alone costs no
    # energy, so M is singular whatever the angles.
    rng = np.random.default_rng(1200 + n)
    spec = random_spec(rng, n)
    spec.inertias[-1] = 0.0
    spec.coms[-1] = (0.0, 0.0)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 4)
    for call in (
        lambda: chain.mass_matrix(s.theta),
        lambda: chain.mass_matrix(s.theta, coordinates="relative"),
        lambda: chain.forward_dynamics(s.theta, s.theta_dot),
        lambda: chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=s.theta_ddot, **s.kwargs()),
    ):
        with pytest.raises(jl.ModelError) as info:
            call()
        assert isinstance(info.value, jl.JointloadError) and isinstance(info.value, ValueError)
    # Inverse dynamics needs no inverse of M: it still agrees with the Newton-Euler oracle.
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **s.kwargs())
    ref = batch_loads(
        spec, s.theta, s.theta_dot, s.theta_ddot, s.muscle_forces, s.contact_forces, s.contact_moments,
        s.base_acceleration,
    )  # fmt: skip
    for name in ("joint_torque", "joint_force", "residual_torque"):
        close(getattr(res, name), ref[name], name, 1e-10)
    # Moment arms are geometry alone: a singular mass matrix does not concern them.
    assert chain.moment_arms(s.theta).shape == (4, n, len(spec.muscles))


def test_links_without_inertia_that_still_move_mass_are_not_singular() -> None:
    # Link 2 has its mass on its joint and no inertia but carries link 3; link 3 has no inertia
    # but its centre of mass off the joint. Both rotations move mass: M is positive definite.
    rng = np.random.default_rng(1300)
    spec = random_spec(rng, 3, n_muscles=0, n_contacts=1)
    spec.inertias[:] = [0.05, 0.0, 0.0]
    spec.coms[1] = (0.0, 0.0)
    spec.coms[2] = (0.2, 0.03)
    chain = build(spec)
    s = random_samples(rng, spec, 6)
    m = chain.mass_matrix(s.theta)
    np.linalg.cholesky(m)
    energy = 0.5 * np.einsum("si,sij,sj->s", s.theta_dot, m, s.theta_dot)
    close(energy, kinetic_energy(spec, s.theta, s.theta_dot), "energy", 1e-12)
    fd = chain.forward_dynamics(s.theta, s.theta_dot)
    assert np.isfinite(fd.theta_ddot).all()


# --- inputs, errors, batches ------------------------------------------------------------------


def small_case(n_samples: int = 4) -> tuple[Spec, jl.Chain, object]:
    """Three links, two muscles, two contacts."""
    rng = np.random.default_rng(1400)
    spec = random_spec(rng, 3, n_muscles=2, n_contacts=2)
    return spec, build(spec, rng), random_samples(rng, spec, n_samples)


def fd_inputs(s) -> dict:
    return dict(
        theta=s.theta,
        theta_dot=s.theta_dot,
        joint_torque=s.theta_ddot,
        contact_points=np.zeros_like(s.contact_forces),
        **s.kwargs(),
    )


FD_SHAPE_ERRORS = [
    ("theta", np.zeros((4, 2))),
    ("theta", np.float64(0.3)),
    ("theta_dot", np.zeros((5, 3))),
    ("theta_dot", np.zeros((4, 1, 3))),
    ("joint_torque", np.zeros((4, 2))),
    ("muscle_forces", np.zeros((4, 3))),
    ("contact_forces", np.zeros((4, 2))),
    ("contact_forces", np.zeros((4, 3, 2))),
    ("contact_points", np.zeros((4, 1, 2))),
    ("contact_moments", np.zeros((4, 2, 1))),
    ("base_acceleration", np.zeros((4, 3))),
    ("base_acceleration", np.zeros(2)),
]


@pytest.mark.parametrize("argument, value", FD_SHAPE_ERRORS)
def test_forward_dynamics_wrong_shapes_raise_shape_error_naming_the_argument(argument: str, value) -> None:
    _, chain, s = small_case()
    inputs = fd_inputs(s)
    inputs[argument] = value
    with pytest.raises(jl.ShapeError) as info:
        chain.forward_dynamics(inputs.pop("theta"), inputs.pop("theta_dot"), **inputs)
    assert isinstance(info.value, ValueError)
    assert argument in str(info.value), str(info.value)


@pytest.mark.parametrize("theta", [np.zeros((4, 2)), np.zeros((4, 4)), np.float64(0.3), np.zeros((2, 0))])
def test_mass_matrix_and_moment_arms_wrong_shapes_raise_shape_error(theta) -> None:
    _, chain, _ = small_case()
    for call in (chain.mass_matrix, lambda t: chain.mass_matrix(t, coordinates="relative"), chain.moment_arms):
        with pytest.raises(jl.ShapeError, match="theta"):
            call(theta)


def test_unknown_coordinates_raise_input_error() -> None:
    _, chain, s = small_case()
    for bad in ("foo", "absolute "):
        with pytest.raises(jl.InputError, match="coordinates") as info:
            chain.mass_matrix(s.theta, coordinates=bad)
        assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("threads", [1, 2])
def test_nan_in_one_sample_leaves_every_other_sample_bit_identical(threads: int) -> None:
    rng = np.random.default_rng(1500)
    spec = random_spec(rng, 4, n_muscles=3, n_contacts=2)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 1500)  # several chunks on two threads
    torque = rng.uniform(-50.0, 50.0, s.theta.shape)
    theta = s.theta.copy()
    theta[7, 0] = np.nan
    theta[1100, 2] = np.nan
    bad = [7, 1100]
    keep = np.setdiff1d(np.arange(1500), bad)
    for call in (
        lambda th: chain.mass_matrix(th, threads=threads),
        lambda th: chain.mass_matrix(th, coordinates="relative", threads=threads),
        lambda th: chain.forward_dynamics(th, s.theta_dot, joint_torque=torque, threads=threads, **s.kwargs()).theta_ddot,
    ):
        clean, dirty = call(s.theta), call(theta)
        assert clean[keep].tobytes() == dirty[keep].tobytes()
        assert np.isfinite(clean).all() and np.isnan(dirty[bad]).all()
    clean, dirty = chain.moment_arms(s.theta, threads=threads), chain.moment_arms(theta, threads=threads)
    assert clean[keep].tobytes() == dirty[keep].tobytes()
    spanning = np.zeros((4, 3), bool)
    for j in range(3):
        spanning[[k - 1 for k in spans(spec, j)], j] = True
    assert np.isnan(dirty[bad][:, spanning]).all()
    # Where a muscle spans no joint the moment arm is 0 by definition: 0 or NaN are both read as
    # "no moment arm" there; nothing else is.
    rest = dirty[bad][:, ~spanning]
    assert ((rest == 0.0) | np.isnan(rest)).all()
    # Non-finite velocities, torques and loads of forward dynamics stay in their sample too.
    inputs = dict(theta_dot=s.theta_dot.copy(), joint_torque=torque.copy(), **{k: v.copy() for k, v in s.kwargs().items()})
    inputs["theta_dot"][20, 1] = np.inf
    inputs["joint_torque"][600, 3] = np.nan
    inputs["muscle_forces"][900, 2] = np.nan
    inputs["contact_forces"][1300, 1, 0] = -np.inf
    bad = [20, 600, 900, 1300]
    keep = np.setdiff1d(np.arange(1500), bad)
    clean = chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=torque, threads=threads, **s.kwargs()).theta_ddot
    dirty = chain.forward_dynamics(s.theta, threads=threads, **inputs).theta_ddot
    assert clean[keep].tobytes() == dirty[keep].tobytes()
    assert np.isnan(dirty[bad]).all()


def test_leading_batch_shapes_are_returned_unchanged() -> None:
    spec, chain, s = small_case(12)
    n, n_m = spec.n, len(spec.muscles)

    def shaped(x: np.ndarray, batch: tuple[int, ...]) -> np.ndarray:
        return x.reshape(batch + x.shape[1:])

    kw = {k: shaped(v, (3, 4)) for k, v in s.kwargs().items()}
    theta, theta_dot, tau = (shaped(x, (3, 4)) for x in (s.theta, s.theta_dot, s.theta_ddot))
    flat_fd = chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=s.theta_ddot, **s.kwargs())
    fd = chain.forward_dynamics(theta, theta_dot, joint_torque=tau, **kw)
    assert fd.theta_ddot.shape == (3, 4, n) and fd.batch_shape == (3, 4)
    assert fd.theta_ddot.tobytes() == flat_fd.theta_ddot.tobytes()
    for coordinates in ("absolute", "relative"):
        m = chain.mass_matrix(theta, coordinates=coordinates)
        assert m.shape == (3, 4, n, n)
        assert m.tobytes() == chain.mass_matrix(s.theta, coordinates=coordinates).tobytes()
    r = chain.moment_arms(theta)
    assert r.shape == (3, 4, n, n_m) and r.tobytes() == chain.moment_arms(s.theta).tobytes()
    # One sample without a batch dimension.
    one = chain.forward_dynamics(s.theta[5], s.theta_dot[5], joint_torque=s.theta_ddot[5],
                                 **{k: v[5] for k, v in s.kwargs().items()})  # fmt: skip
    assert one.theta_ddot.shape == (n,) and one.batch_shape == ()
    assert one.theta_ddot.tobytes() == flat_fd.theta_ddot[5].tobytes()
    assert chain.mass_matrix(s.theta[5]).shape == (n, n)
    assert chain.mass_matrix(s.theta[5]).tobytes() == chain.mass_matrix(s.theta)[5].tobytes()
    assert chain.moment_arms(s.theta[5]).shape == (n, n_m)
    # Empty batches, and a chain without muscles.
    assert chain.mass_matrix(np.zeros((0, n))).shape == (0, n, n)
    assert chain.moment_arms(np.zeros((2, 0, n))).shape == (2, 0, n, n_m)
    assert chain.forward_dynamics(np.zeros((0, n)), np.zeros((0, n))).theta_ddot.shape == (0, n)
    bare = jl.Chain(list(chain.links))
    assert bare.moment_arms(s.theta).shape == (12, n, 0)


@pytest.mark.parametrize("threads", [None, 2, 3])
def test_thread_counts_give_bit_identical_results(threads) -> None:
    _, chain, s = small_case(1100)  # several chunks on two threads
    torque = np.random.default_rng(1700).uniform(-50.0, 50.0, s.theta.shape)
    for call in (
        lambda t: chain.mass_matrix(s.theta, threads=t),
        lambda t: chain.mass_matrix(s.theta, coordinates="relative", threads=t),
        lambda t: chain.moment_arms(s.theta, threads=t),
        lambda t: chain.forward_dynamics(s.theta, s.theta_dot, joint_torque=torque, threads=t, **s.kwargs()).theta_ddot,
    ):
        assert call(threads).tobytes() == call(1).tobytes()

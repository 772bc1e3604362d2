"""jointload against Pinocchio's recursive Newton-Euler algorithm (a peer implementation).

The chain becomes a serial chain of revolute-Z joints: joint 1 at the origin, joint k placed
at (l_(k-1), 0, 0) in the previous link's frame, each body with its mass, its centre of mass
(x, y, 0) in the joint frame and I_zz = I_C about it. Pinocchio's joint coordinates are
relative: q_k = theta_k - theta_(k-1) (theta_0 = 0), and likewise for v and a. A base
acceleration a_J1 is Pinocchio's gravity g - a_J1.

Contact forces, free moments and muscle end forces become external forces `fext`: spatial
forces acting on each body, expressed in its joint's local frame about the joint origin.
After `rnea`, `data.f[k]` is the spatial force that body k-1 exerts on the subtree of body k
through joint k, in joint k's frame (Featherstone's f_k), so the force on body k-1 by link k
is -(R_k f_k.linear), and tau_k = f_k.angular z.

* fext = contacts only: tau = joint_torque (muscles do not enter the required torque) and
  -R_k f_k = intersegmental_force;
* fext = contacts + muscles: tau = residual_torque (what actuators add to the muscles) and
  -R_k f_k = joint_force (bone on bone: the muscles are separate forces).
"""

from __future__ import annotations

import numpy as np
import pytest

# A plain import: the peer is in the `test` extra, and a missing peer must fail the suite
# rather than skip the cross-check silently.
import pinocchio as pin  # noqa: E402

from _chains import Spec, build, random_samples, random_spec  # noqa: E402


def pinocchio_model(spec: Spec):
    model = pin.Model()
    parent = 0
    for i in range(spec.n):
        placement = pin.SE3(np.eye(3), np.array([spec.lengths[i - 1], 0.0, 0.0]) if i > 0 else np.zeros(3))
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        izz = float(spec.inertias[i])
        inertia = pin.Inertia(float(spec.masses[i]), np.array([spec.coms[i, 0], spec.coms[i, 1], 0.0]), np.diag([izz, izz, izz]))
        model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
        parent = joint
    return model


def relative(x: np.ndarray) -> np.ndarray:
    return np.diff(x, prepend=0.0)


def external_forces(spec: Spec, data, sample: dict, muscles: bool):
    """fext: per joint (body), the applied forces in the joint frame, about the joint origin."""
    n = spec.n
    wrench = [np.zeros(6) for _ in range(n + 1)]  # world frame, about each body's joint origin

    def world(body: int, p) -> np.ndarray:
        p3 = np.array([p[0], p[1], 0.0])
        if body == 0:
            return p3
        return data.oMi[body].act(p3)

    def add(body: int, force: np.ndarray, point: np.ndarray) -> None:
        if body == 0:
            return  # on the base (Pinocchio's universe): it enters no joint load here
        f3 = np.array([force[0], force[1], 0.0])
        origin = data.oMi[body].translation
        wrench[body][:3] += f3
        wrench[body][3:] += np.cross(point - origin, f3)

    for c, (body, point) in enumerate(spec.contacts):
        add(body, sample["contact_forces"][c], world(body, point))
        if body > 0:
            wrench[body][5] += sample["contact_moments"][c]
    if muscles:
        for j, (a, pa, b, pb) in enumerate(spec.muscles):
            xa, xb = world(a, pa), world(b, pb)
            d = (xb - xa) / np.linalg.norm(xb - xa)
            t = sample["muscle_forces"][j]
            add(a, (t * d)[:2], xa)
            add(b, (-t * d)[:2], xb)
    fext = pin.StdVec_Force()
    fext.append(pin.Force.Zero())
    for k in range(1, n + 1):
        rot = data.oMi[k].rotation
        fext.append(pin.Force(rot.T @ wrench[k][:3], rot.T @ wrench[k][3:]))
    return fext


def pinocchio_loads(spec: Spec, s, i: int, muscles: bool) -> tuple[np.ndarray, np.ndarray]:
    """(tau (n,), force on body k-1 by link k (n, 2)) from pin.rnea for sample i."""
    model = pinocchio_model(spec)
    g = np.asarray(spec.gravity) - s.base_acceleration[i]
    model.gravity = pin.Motion(np.array([g[0], g[1], 0.0, 0.0, 0.0, 0.0]))
    data = model.createData()
    q, v, a = relative(s.theta[i]), relative(s.theta_dot[i]), relative(s.theta_ddot[i])
    pin.forwardKinematics(model, data, q)
    sample = {
        "contact_forces": s.contact_forces[i],
        "contact_moments": s.contact_moments[i],
        "muscle_forces": s.muscle_forces[i],
    }
    tau = pin.rnea(model, data, q, v, a, external_forces(spec, data, sample, muscles))
    phi = np.array([-(data.oMi[k].rotation @ data.f[k].linear)[:2] for k in range(1, spec.n + 1)])
    return np.asarray(tau).copy(), phi


def close(actual: np.ndarray, expected: np.ndarray, what: str) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    err = float(np.max(np.abs(actual - expected)))
    assert err <= 1e-9 * scale, f"{what}: max error {err:.3e} for magnitude {scale:.3e}"


@pytest.mark.parametrize("seed", range(24))
def test_rnea_agrees_with_jointload(seed: int) -> None:
    rng = np.random.default_rng(7000 + seed)
    spec = random_spec(rng, 1 + seed % 8)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 4)
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **s.kwargs())
    for i in range(len(s.theta)):
        tau, phi = pinocchio_loads(spec, s, i, muscles=False)
        close(res.joint_torque[i], tau, f"joint_torque (seed {seed}, sample {i})")
        close(res.intersegmental_force[i], phi, f"intersegmental_force (seed {seed}, sample {i})")
        tau, phi = pinocchio_loads(spec, s, i, muscles=True)
        close(res.residual_torque[i], tau, f"residual_torque (seed {seed}, sample {i})")
        close(res.joint_force[i], phi, f"joint_force (seed {seed}, sample {i})")


def test_pinocchio_data_f_convention_on_a_hanging_link() -> None:
    # One horizontal link at rest: body 0 holds it up with its weight, so data.f[1].linear is
    # +m g upward on the link, and the force on the base by the link is -m g.
    rng = np.random.default_rng(0)
    spec = random_spec(rng, 1, n_muscles=0, n_contacts=1)
    spec.gravity = (0.0, -9.81)
    model = pinocchio_model(spec)
    model.gravity = pin.Motion(np.array([0.0, -9.81, 0.0, 0.0, 0.0, 0.0]))
    data = model.createData()
    zero = np.zeros(1)
    pin.rnea(model, data, zero, zero, zero)
    assert data.f[1].linear[1] == pytest.approx(spec.masses[0] * 9.81, rel=1e-14)
    res = build(spec).inverse_dynamics([0.0], [0.0], [0.0])
    assert res.joint_force[0, 1] == pytest.approx(-spec.masses[0] * 9.81, rel=1e-14)

"""The induced analysis from Python, each result against its own oracle.

* With contacts held fixed: the accelerations and reactions against a KKT solve of
  Pinocchio's constrained dynamics (`crba`, `rnea` with the loads as `fext`, the contact
  point's Jacobian and classical acceleration from a Pinocchio frame), solved here in numpy.
* Per source: a muscle alone, a torque alone, through the same Pinocchio KKT solve.
* The parts sum over the sources to the totals, and the totals are inverse dynamics at those
  accelerations with the reactions applied as contact forces.
* The tables, the link-frame resolution, the errors, and the landing example (the soleus: an
  exact 0 in the inverse-dynamics contributions at the knee, a load in the induced ones).
"""

from __future__ import annotations

import numpy as np
import pytest

import pinocchio as pin  # noqa: E402  (the peer is in the `test` extra: a missing one must fail)

import jointload as jl
from _chains import Spec, build, random_samples, random_spec
from test_pinocchio import external_forces, pinocchio_model, relative


def close(actual, expected, what: str, rtol: float = 1e-9, scale: float | None = None) -> None:
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape}, expected {expected.shape}"
    if scale is None:
        scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
    err = float(np.max(np.abs(actual - expected), initial=0.0))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} for magnitude {scale:.3e} (rtol {rtol:g})"


def constrained_case(seed: int):
    """A random chain of 3..7 links with one contact held fixed on link 2.. (two on a chain of
    5 or more: the j-th constrained body from the base on link 2j or beyond, links b_i..b_j
    at least 2(j - i) - 1 apart), and samples whose constrained contacts carry no load."""
    rng = np.random.default_rng(9100 + seed)
    n = 3 + seed % 5
    spec = random_spec(rng, n)
    spec.inertias = np.maximum(spec.inertias, 0.01)  # well-conditioned mass matrices
    bodies = [int(rng.integers(2, n + 1))]
    if n >= 5 and seed % 2 == 0:
        bodies = [2, int(rng.integers(4, n + 1))]
    anchors = len(spec.contacts)
    for b in bodies:
        spec.contacts.append((b, tuple(rng.uniform(-0.2, 0.6, 2))))
    chain = build(spec, rng)
    s = random_samples(rng, spec, 3)
    names = [f"contact{anchors + i}" for i in range(len(bodies))]
    s.contact_forces[:, anchors:] = 0.0
    s.contact_moments[:, anchors:] = 0.0
    tau = rng.uniform(-40.0, 40.0, s.theta.shape)
    return spec, chain, s, tau, names, list(range(anchors, anchors + len(bodies)))


def kkt(spec: Spec, s, i: int, tau: np.ndarray, constrained: list[int], muscles: bool):
    """Pinocchio's constrained dynamics of sample i: (theta_ddot (n,), reactions (K, 2))."""
    model = pinocchio_model(spec)
    frames = []
    for c in constrained:
        body, point = spec.contacts[c]
        placement = pin.SE3(np.eye(3), np.array([point[0], point[1], 0.0]))
        frames.append(model.addFrame(pin.Frame(f"anchor{c}", body, placement, pin.FrameType.OP_FRAME)))
    g = np.asarray(spec.gravity) - s.base_acceleration[i]
    model.gravity = pin.Motion(np.array([g[0], g[1], 0.0, 0.0, 0.0, 0.0]))
    data = model.createData()
    n = spec.n
    q, v = relative(s.theta[i]), relative(s.theta_dot[i])
    pin.forwardKinematics(model, data, q, v, np.zeros(n))
    pin.updateFramePlacements(model, data)
    loads = {
        "contact_forces": s.contact_forces[i],
        "contact_moments": s.contact_moments[i],
        "muscle_forces": s.muscle_forces[i],
    }
    h = pin.rnea(model, data, q, v, np.zeros(n), external_forces(spec, data, loads, muscles))
    m = pin.crba(model, data, q)
    m = np.triu(m) + np.triu(m, 1).T
    pin.computeJointJacobians(model, data, q)
    rows, drift = [], []
    for f in frames:
        rows.append(pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[:2])
        pin.forwardKinematics(model, data, q, v, np.zeros(n))
        drift.append(pin.getFrameClassicalAcceleration(model, data, f, pin.LOCAL_WORLD_ALIGNED).linear[:2])
    k = len(frames)
    jac = np.vstack(rows) if k else np.zeros((0, n))
    # M qdd + h = tau + J^T lambda,  J qdd + Jdot v = -a_base (the points do not move in the
    # inertial frame; Pinocchio's base frame translates with J_1).
    a = np.block([[m, -jac.T], [jac, np.zeros((2 * k, 2 * k))]])
    rhs = np.concatenate([tau - h, (-s.base_acceleration[i][None, :] - np.array(drift).reshape(k, 2)).ravel()])
    x = np.linalg.solve(a, rhs)
    return np.cumsum(x[:n]), x[n:].reshape(k, 2)


@pytest.mark.parametrize("seed", range(20))
def test_constrained_dynamics_agree_with_a_pinocchio_kkt_solve(seed: int) -> None:
    spec, chain, s, tau, names, constrained = constrained_case(seed)
    res = chain.induced(s.theta, s.theta_dot, tau, constraints=names, **s.kwargs())
    assert res.constraints == tuple(names)
    for i in range(len(s.theta)):
        thdd, lam = kkt(spec, s, i, tau[i], constrained, muscles=True)
        close(res.theta_ddot[i], thdd, f"theta_ddot (seed {seed}, sample {i})", rtol=1e-8)
        close(res.constraint_force[i], lam, f"constraint_force (seed {seed}, sample {i})", rtol=1e-8)


@pytest.mark.parametrize("seed", range(8))
def test_one_muscle_or_one_torque_alone_is_pinocchio_with_that_source_alone(seed: int) -> None:
    spec, chain, s, tau, names, constrained = constrained_case(seed)
    res = chain.induced(s.theta, s.theta_dot, tau, constraints=names, **s.kwargs())
    labels = res.sources
    bare = Spec(**{**spec.__dict__, "gravity": (0.0, 0.0)})
    for i in range(len(s.theta)):
        quiet = random_samples(np.random.default_rng(0), spec, len(s.theta))
        for arr in (quiet.theta_dot, quiet.muscle_forces, quiet.contact_forces, quiet.contact_moments, quiet.base_acceleration):
            arr[...] = 0.0
        quiet.theta = s.theta
        for j in range(len(spec.muscles)):
            one = quiet.muscle_forces.copy()
            one[i, j] = s.muscle_forces[i, j]
            alone = type(quiet)(**{**quiet.__dict__, "muscle_forces": one})
            thdd, lam = kkt(bare, alone, i, np.zeros(spec.n), constrained, muscles=True)
            at = labels.index(f"muscle:muscle{j}")
            close(res.theta_ddot_contributions[i, :, at], thdd, f"muscle{j} (seed {seed})", rtol=1e-8)
            close(res.constraint_force_contributions[i, :, at], lam, f"muscle{j} reaction (seed {seed})", rtol=1e-8)
        for k in range(spec.n):
            one = np.zeros(spec.n)
            one[k] = tau[i, k]
            thdd, lam = kkt(bare, quiet, i, one, constrained, muscles=False)
            at = labels.index(f"torque:{spec.names[k + 1]}")
            close(res.theta_ddot_contributions[i, :, at], thdd, f"torque {k + 1} (seed {seed})", rtol=1e-8)


@pytest.mark.parametrize("seed", range(12))
def test_parts_sum_to_totals_and_totals_are_inverse_dynamics_with_the_reactions(seed: int) -> None:
    spec, chain, s, tau, names, constrained = constrained_case(seed)
    joints = [1, spec.n] if seed % 2 else None
    res = chain.induced(s.theta, s.theta_dot, tau, constraints=names, joints=joints, **s.kwargs())
    for total, parts, what in [
        (res.theta_ddot, res.theta_ddot_contributions, "theta_ddot"),
        (res.joint_force, res.joint_force_contributions, "joint_force"),
        (res.constraint_force, res.constraint_force_contributions, "constraint_force"),
    ]:
        axis = -1 if what == "theta_ddot" else -2
        close(parts.sum(axis=axis), total, what, rtol=1e-10, scale=max(1.0, float(np.abs(parts).max())))
    forces = s.contact_forces.copy()
    forces[:, constrained] += res.constraint_force
    kw = {**s.kwargs(), "contact_forces": forces}
    inv = chain.inverse_dynamics(s.theta, s.theta_dot, res.theta_ddot, **kw)
    close(inv.residual_torque, tau, "residual torque at the induced accelerations", rtol=1e-8,
          scale=max(1.0, float(np.abs(inv.joint_torque).max()), float(np.abs(inv.muscle_torque).max())))
    rows = [k - 1 for k in res.joints]
    close(res.joint_force, inv.joint_force[:, rows], "joint_force", rtol=1e-9)
    assert res.joints == tuple(joints or range(1, spec.n + 1))
    # The link-frame resolutions are inverse dynamics' own, and the parts resolve to the total.
    on_link = res.joint_force_in_link_frame(on="proximal", frame_angle=0.1)
    close(on_link, inv.joint_force_in_link_frame(on="proximal", frame_angle=0.1)[:, rows], "compression/shear")
    parts = res.joint_force_contributions_in_link_frame(on="proximal", frame_angle=0.1)
    close(parts.sum(axis=-2), on_link, "link-frame parts", rtol=1e-10, scale=max(1.0, float(np.abs(parts).max())))


def test_a_table_lists_every_source_and_the_total() -> None:
    spec, chain, s, tau, names, _ = constrained_case(3)
    res = chain.induced(s.theta, s.theta_dot, tau, constraints=names, **s.kwargs())
    table = res.contributions_table(2, "shear", on="distal")
    assert list(table.columns) == [*res.sources, "total"]
    parts = res.joint_force_contributions_in_link_frame(on="distal")[:, 1, :, 1]
    np.testing.assert_array_equal(table.to_numpy()[:, :-1], parts)
    np.testing.assert_array_equal(table["total"].to_numpy(), res.joint_force_in_link_frame()[:, 1, 1])
    x = res.contributions_table(spec.names[2], "force_x")
    np.testing.assert_array_equal(x.to_numpy()[:, :-1], res.joint_force_contributions[:, 1, :, 0])
    with pytest.raises(jl.InputError, match=r"component: expected \"force_x\", \"force_y\", \"compression\" or \"shear\""):
        res.contributions_table(2, "torque")
    # Only the constrained contact's source is gone; every prescribed one is a source.
    assert [x for x in res.sources if x.startswith("contact:")] == [
        f"contact:{c}" for c in chain.contact_names if c not in names
    ]
    assert res.body_names == tuple(spec.names)


def test_bad_constraints_and_loads_are_typed_errors() -> None:
    spec, chain, s, tau, names, constrained = constrained_case(0)
    with pytest.raises(jl.InputError, match=r'constraints: expected names of the chain\'s contacts .* found "nope"'):
        chain.induced(s.theta, s.theta_dot, constraints=["nope"])
    with pytest.raises(TypeError, match="constraints: expected None or contact names"):
        chain.induced(s.theta, s.theta_dot, constraints=[3])
    with pytest.raises(jl.ModelError, match="twice"):
        chain.induced(s.theta, s.theta_dot, constraints=[names[0], names[0]])
    forces = np.zeros_like(s.contact_forces)
    forces[2, constrained[0], 1] = 5.0
    with pytest.raises(jl.InputError, match=rf'contact_forces: expected 0 for contact {constrained[0]} .* at sample 2'):
        chain.induced(s.theta, s.theta_dot, contact_forces=forces, constraints=names)
    with pytest.raises(TypeError, match="theta_ddot"):
        chain.induced(s.theta, s.theta_dot, theta_ddot=s.theta)  # type: ignore[call-arg]
    # A NaN stays in its sample.
    theta = s.theta.copy()
    theta[1, 0] = np.nan
    res = chain.induced(theta, s.theta_dot, constraints=names)
    assert np.isnan(res.theta_ddot[1]).all() and np.isnan(res.constraint_force_contributions[1]).all()
    assert np.isfinite(res.theta_ddot[[0, 2]]).all()


def test_the_landing_example_shows_the_soleus_loading_the_knee() -> None:
    from jointload.landing import analyse, report

    r = analyse()
    ic, ish, dc, dsh = r.muscles["soleus"]
    # The soleus does not span the knee: inverse dynamics gives it an exact 0 there ...
    assert (dc, dsh) == (0.0, 0.0)
    assert 2 not in r.chain.spanned_joints("soleus")
    # ... the induced analysis a load of hundreds of newtons.
    assert abs(ic) > 100.0 and abs(ish) > 100.0
    # Both decompositions add up to the same knee load (the induced one's total is inverse
    # dynamics at the accelerations and ground reaction it found).
    inv_total = r.inverse.joint_force_in_link_frame(on="distal")[0, 1]
    close(r.total, inv_total, "knee load")
    parts = r.inverse.joint_force_contributions_in_link_frame(on="distal")[0, 0]
    close(parts.sum(axis=0), inv_total, "inverse-dynamics parts", rtol=1e-12)
    text = report()
    assert "soleus" in text and f"{ic:11.1f}" in text and f"{dc:11.1f}" in text


def test_plot_contributions_draws_an_induced_result() -> None:
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jointload.plot import plot_contributions

    spec, chain, s, tau, names, _ = constrained_case(4)
    res = chain.induced(s.theta, s.theta_dot, tau, constraints=names, **s.kwargs())
    fig, ax = plt.subplots()
    assert plot_contributions(res, spec.names[2], "compression", ax=ax) is ax
    values = res.contributions_table(2, "compression").to_numpy()
    (total,) = [line for line in ax.get_lines() if line.get_label() == "total"]
    np.testing.assert_array_equal(total.get_ydata(), values[:, -1])
    assert ax.get_title().startswith("Induced contributions to the compression on " + spec.names[2])
    with pytest.raises(jl.InputError, match="component"):
        plot_contributions(res, 2, "torque")
    plt.close(fig)


def test_the_landing_command_prints_the_table(capsys) -> None:
    from jointload.__main__ import main
    from jointload.landing import report

    assert main(["landing"]) == 0
    out = capsys.readouterr().out
    assert out.strip() == report().strip()
    assert "soleus" in out and "spans knee" in out


def test_the_readme_table_is_the_landing_example() -> None:
    import pathlib
    import re

    from jointload.landing import TENSIONS, analyse

    readme = (pathlib.Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    r = analyse()
    for muscle, values in r.muscles.items():
        (row,) = re.findall(rf"^\| {muscle} \|(.*)\|$", readme, re.M)
        cells = [c.strip().replace("−", "-") for c in row.split("|")]
        assert float(cells[0]) == TENSIONS[muscle]
        assert cells[1] == ("yes" if 2 in r.chain.spanned_joints(muscle) else "no")
        assert [float(c) for c in cells[2:]] == [round(v, 1) for v in values], muscle
    (row,) = re.findall(r"^\| total \|(.*)\|$", readme, re.M)
    cells = [float(c.strip()) for c in row.split("|") if c.strip()]
    assert cells == [round(r.total[0], 1), round(r.total[1], 1)] * 2

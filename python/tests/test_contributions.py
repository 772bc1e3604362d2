"""Unique contributions through Python, and `outputs=`.

The oracle for every entry is the independent Newton-Euler solver of tests/_reference.py,
evaluated with only one source switched on (the equations are linear in every source at fixed
positions): a body's weight as its only load (zero gravity, the weight m g as a contact force
at its centre of mass), one contact's force and free moment, one muscle's tension, one link's
angular acceleration (all velocities zero), one link's angular velocity (all accelerations
zero), or the base acceleration (zero gravity). Random chains with muscles spanning 1..n
joints, several contacts per body with free moments and per-sample points, a translating base
and any gravity vector; both formulations.
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
import pytest

import jointload as jl
from _chains import Samples, Spec, build, random_samples, random_spec
from _reference import Sample

FORMULATIONS = ("distal", "proximal")


# --- the sources, from the spec alone ---------------------------------------------------------


def source_list(spec: Spec) -> list[tuple[str, int]]:
    """(kind, index) in the documented order: gravity of bodies 0..n, contacts, muscles, angular
    accelerations and velocities of links 1..n, the base acceleration."""
    n = spec.n
    return (
        [("gravity", b) for b in range(n + 1)]
        + [("contact", c) for c in range(len(spec.contacts))]
        + [("muscle", j) for j in range(len(spec.muscles))]
        + [("angular_acceleration", i) for i in range(1, n + 1)]
        + [("angular_velocity", i) for i in range(1, n + 1)]
        + [("base_acceleration", 0)]
    )


def expected_labels(spec: Spec) -> tuple[str, ...]:
    names = spec.names
    out = []
    for kind, i in source_list(spec):
        if kind in ("gravity", "angular_acceleration", "angular_velocity"):
            out.append(f"{kind}:{names[i]}")
        elif kind == "contact":
            out.append(f"contact:contact{i}")
        elif kind == "muscle":
            out.append(f"muscle:muscle{i}")
        else:
            out.append("base_acceleration")
    return tuple(out)


def reference_with_only(spec: Spec, s: Samples, i: int, source: tuple[str, int], points, frame: str, formulation: str):
    """The oracle's loads of sample i with only `source` switched on."""
    n, m, c = spec.n, len(spec.muscles), len(spec.contacts)
    kind, k = source
    zeros_n = np.zeros(n)
    theta_dot, theta_ddot = zeros_n.copy(), zeros_n.copy()
    tensions = np.zeros(m)
    forces = np.zeros((c, 2))
    moments = np.zeros(c)
    base_acc = np.zeros(2)
    pts = None if points is None else points[i]
    quiet = dataclasses.replace(spec, gravity=(0.0, 0.0))
    if kind == "gravity":
        # The weight as the only load: a force m g at the centre of mass (world frame for the base).
        com = spec.base_com if k == 0 else tuple(spec.coms[k - 1])
        mass = spec.base_mass if k == 0 else float(spec.masses[k - 1])
        quiet = dataclasses.replace(quiet, contacts=[(k, com)])
        forces = (mass * np.asarray(spec.gravity, float))[None, :]
        moments = np.zeros(1)
        pts = None
    elif kind == "contact":
        forces[k] = s.contact_forces[i, k]
        moments[k] = s.contact_moments[i, k]
    elif kind == "muscle":
        tensions[k] = s.muscle_forces[i, k]
    elif kind == "angular_acceleration":
        theta_ddot[k - 1] = s.theta_ddot[i, k - 1]
    elif kind == "angular_velocity":
        theta_dot[k - 1] = s.theta_dot[i, k - 1]
    else:
        base_acc = s.base_acceleration[i]
    sample = Sample(quiet, s.theta[i], theta_dot, theta_ddot, tensions, forces, pts, frame, moments, base_acc)
    return sample.loads(formulation)


def case(seed: int, n_samples: int = 3):
    """A random chain, its samples and the call's keyword arguments (points in a random frame)."""
    rng = np.random.default_rng(seed)
    n = 1 + seed % 6
    spec = random_spec(rng, n)
    chain = build(spec, rng)
    s = random_samples(rng, spec, n_samples)
    kwargs = s.kwargs()
    frame = ("link", "world", None)[seed % 3]
    points = None
    if frame is not None:
        points = rng.uniform(-0.5, 0.9, s.contact_forces.shape)
        kwargs.update(contact_points=points, contact_point_frame=frame)
    return spec, chain, s, kwargs, points, frame or "link"


def run(chain: jl.Chain, s: Samples, **kwargs) -> jl.InverseDynamics:
    return chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **kwargs)


def arr(x: np.ndarray | None) -> np.ndarray:
    assert x is not None
    return x


# --- every entry against the oracle -----------------------------------------------------------


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("seed", range(12))
def test_each_contribution_equals_newton_euler_with_only_that_source(seed: int, formulation: str) -> None:
    spec, chain, s, kwargs, points, frame = case(seed)
    res = run(chain, s, formulation=formulation, contributions=True, **kwargs)
    assert res.sources == expected_labels(spec)
    assert res.joints == tuple(range(1, spec.n + 1))
    tq, fc, mt = arr(res.joint_torque_contributions), arr(res.joint_force_contributions), arr(res.muscle_torque_contributions)
    for i in range(len(s.theta)):
        for si, source in enumerate(source_list(spec)):
            ref = reference_with_only(spec, s, i, source, points, frame, formulation)
            scale = max(1.0, float(np.max(np.abs(ref.joint_force))), float(np.max(np.abs(ref.joint_torque))))
            what = f"seed {seed} {formulation} sample {i} source {res.sources[si]}"
            np.testing.assert_allclose(tq[i, :, si], ref.joint_torque, rtol=0, atol=1e-10 * scale, err_msg=what)
            np.testing.assert_allclose(fc[i, :, si], ref.joint_force, rtol=0, atol=1e-10 * scale, err_msg=what)
            if source[0] == "muscle":
                ms = max(1.0, float(np.max(np.abs(ref.muscle_torque))))
                np.testing.assert_allclose(mt[i, :, source[1]], ref.muscle_torque, rtol=0, atol=1e-10 * ms, err_msg=what)


def test_the_oracle_sees_what_the_contributions_split() -> None:
    # The one-source runs of the oracle add up to its full run (linearity), so the entry-wise
    # test above holds the contributions to the same physics as the totals.
    spec, chain, s, kwargs, points, frame = case(5)
    for formulation in FORMULATIONS:
        for i in range(len(s.theta)):
            full = Sample(
                spec, s.theta[i], s.theta_dot[i], s.theta_ddot[i], s.muscle_forces[i], s.contact_forces[i],
                None if points is None else points[i], frame, s.contact_moments[i], s.base_acceleration[i],
            ).loads(formulation)  # fmt: skip
            parts = [reference_with_only(spec, s, i, src, points, frame, formulation) for src in source_list(spec)]
            np.testing.assert_allclose(sum(p.joint_force for p in parts), full.joint_force, atol=1e-9)
            np.testing.assert_allclose(sum(p.joint_torque for p in parts), full.joint_torque, atol=1e-9)
            np.testing.assert_allclose(sum(p.muscle_torque for p in parts), full.muscle_torque, atol=1e-9)


# --- sums, structural zeros -------------------------------------------------------------------


def assert_sums_to(parts: np.ndarray, total: np.ndarray, what: str, axis: int = -1) -> None:
    """|sum of the parts - total| <= 1e-12 of the sum of |parts|, entry by entry."""
    err = np.abs(parts.sum(axis=axis) - total)
    bound = 1e-12 * np.abs(parts).sum(axis=axis)
    worst = np.unravel_index(np.argmax(err - bound), err.shape)
    assert np.all(err <= bound), f"{what}: error {err[worst]:.3e} > {bound[worst]:.3e} at {worst}"


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("seed", range(16))
def test_contributions_sum_to_the_totals(seed: int, formulation: str) -> None:
    rng = np.random.default_rng(500 + seed)
    n = 1 + seed % 8
    spec = random_spec(rng, n)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 40)
    res = run(chain, s, formulation=formulation, contributions=True, **s.kwargs())
    assert_sums_to(arr(res.joint_torque_contributions), arr(res.joint_torque), "joint_torque")
    assert_sums_to(arr(res.joint_force_contributions), arr(res.joint_force), "joint_force", axis=-2)
    assert_sums_to(arr(res.muscle_torque_contributions), arr(res.muscle_torque), "muscle_torque")
    # Link frames: the same linear map on parts and totals.
    for on in ("distal", "proximal"):
        angle = rng.uniform(-0.5, 0.5, n)
        parts = res.joint_force_contributions_in_link_frame(on=on, frame_angle=angle)
        assert parts.shape == (40, n, len(arr(res.sources)), 2)
        assert_sums_to(parts, res.joint_force_in_link_frame(on=on, frame_angle=angle), f"link frame {on}", axis=-2)


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("seed", range(8))
def test_structural_zeros_are_exact(seed: int, formulation: str) -> None:
    rng = np.random.default_rng(700 + seed)
    n = 2 + seed % 6
    spec = random_spec(rng, n, n_muscles=4, n_contacts=4)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 20)
    s.muscle_forces += 1.0  # every muscle pulls
    res = run(chain, s, formulation=formulation, contributions=True, **s.kwargs())
    tq, fc, mt = arr(res.joint_torque_contributions), arr(res.joint_force_contributions), arr(res.muscle_torque_contributions)
    sources = source_list(spec)
    col = {src: i for i, src in enumerate(sources)}
    for j in range(len(spec.muscles)):
        # Every muscle: exactly 0 in the required torque.
        assert np.all(tq[..., col[("muscle", j)]] == 0.0)
        spanned = set(chain.spanned_joints(j))
        for k in range(1, n + 1):
            if k in spanned:
                assert np.all(mt[:, k - 1, j] != 0.0) and np.all(np.any(fc[:, k - 1, col[("muscle", j)]] != 0.0, axis=-1))
            else:
                assert np.all(fc[:, k - 1, col[("muscle", j)]] == 0.0), (j, k)
                assert np.all(mt[:, k - 1, j] == 0.0), (j, k)
    bodies_of = {("gravity", b): b for b in range(n + 1)}
    bodies_of.update({("contact", c): b for c, (b, _) in enumerate(spec.contacts)})
    for src, b in bodies_of.items():
        for k in range(1, n + 1):
            if formulation == "distal" and b < k:
                # The loads beyond joint k only: a body proximal to it (the base always) is out.
                assert np.all(tq[:, k - 1, col[src]] == 0.0) and np.all(fc[:, k - 1, col[src]] == 0.0), (src, k)
            if formulation == "proximal" and b >= k:
                # Eq. (10): the base and the links before joint k only.
                assert np.all(fc[:, k - 1, col[src]] == 0.0), (src, k)
    if formulation == "proximal":
        for i in range(1, n + 1):
            for k in range(1, i + 1):  # link i's motion loads only bodies i.. (distal to joint k <= i)
                for kind in ("angular_acceleration", "angular_velocity"):
                    assert np.all(fc[:, k - 1, col[(kind, i)]] == 0.0), (kind, i, k)


# --- joints=, batch shapes, threads, NaN ------------------------------------------------------


def test_joints_subsets_give_exactly_the_corresponding_rows() -> None:
    spec, chain, s, kwargs, _, _ = case(4, n_samples=7)  # n = 5
    full = run(chain, s, contributions=True, **kwargs)
    for joints, rows in (([3, 1], [2, 0]), ((5,), [4]), ("link2", [1]), (4, [3]), (np.array([2, 2, 5]), [1, 1, 4]),
                         (["link1", 3], [0, 2]), ([], [])):  # fmt: skip
        sub = run(chain, s, contributions=True, joints=joints, **kwargs)
        assert sub.joints == tuple(r + 1 for r in rows)
        for name in ("joint_torque_contributions", "joint_force_contributions", "muscle_torque_contributions"):
            a, b = getattr(sub, name), getattr(full, name)[:, rows]
            assert a.shape == b.shape and a.tobytes() == b.tobytes(), (joints, name)
        # The totals do not depend on the selection.
        assert arr(sub.joint_torque).tobytes() == arr(full.joint_torque).tobytes()
    sub = run(chain, s, contributions=True, joints=[4, 2], **kwargs)
    angle = np.array([0.3, -0.2])
    lf = sub.joint_force_contributions_in_link_frame(on="proximal", frame_angle=angle)
    full_lf = full.joint_force_contributions_in_link_frame(on="proximal", frame_angle=[0, -0.2, 0, 0.3, 0])
    assert lf.tobytes() == full_lf[:, [3, 1]].tobytes()
    with pytest.raises(jl.ShapeError, match=r"frame_angle: .*\(2,\).*found shape \(5,\)"):
        sub.joint_force_contributions_in_link_frame(frame_angle=np.zeros(5))


def test_leading_batch_shapes_and_a_single_sample() -> None:
    spec, chain, s, kwargs, _, _ = case(2, n_samples=6)  # n = 3
    ns, m = len(source_list(spec)), len(spec.muscles)
    shaped = {k: np.reshape(v, (2, 3) + np.shape(v)[1:]) if isinstance(v, np.ndarray) else v for k, v in kwargs.items()}
    th, thd, thdd = (x.reshape(2, 3, 3) for x in (s.theta, s.theta_dot, s.theta_ddot))
    res = chain.inverse_dynamics(th, thd, thdd, contributions=True, joints=[1, 3], **shaped)
    flat = run(chain, s, contributions=True, joints=[1, 3], **kwargs)
    expect = {
        "joint_torque_contributions": (2, 3, 2, ns),
        "joint_force_contributions": (2, 3, 2, ns, 2),
        "muscle_torque_contributions": (2, 3, 2, m),
    }
    for name, shape in expect.items():
        a = getattr(res, name)
        assert a.shape == shape, name
        assert a.tobytes() == getattr(flat, name).tobytes(), name
        assert a.dtype == np.float64 and a.flags.c_contiguous and not a.flags.writeable, name
    assert res.joint_force_contributions_in_link_frame().shape == (2, 3, 2, ns, 2)
    one = chain.inverse_dynamics(
        th[1, 2], thd[1, 2], thdd[1, 2], contributions=True, **{k: v[1, 2] if isinstance(v, np.ndarray) else v for k, v in shaped.items()}
    )
    assert arr(one.joint_torque_contributions).shape == (3, ns)
    assert arr(one.joint_force_contributions)[[0, 2]].tobytes() == arr(res.joint_force_contributions)[1, 2].tobytes()
    empty = chain.inverse_dynamics(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), contributions=True)
    assert arr(empty.joint_force_contributions).shape == (0, 3, ns, 2)


def test_without_contributions_the_attributes_are_none_and_the_methods_say_why() -> None:
    spec, chain, s, kwargs, _, _ = case(3)
    res = run(chain, s, **kwargs)
    for name in ("sources", "joints", "joint_torque_contributions", "joint_force_contributions", "muscle_torque_contributions"):
        assert getattr(res, name) is None, name
    with pytest.raises(jl.InputError, match=r"^contributions: expected True"):
        res.joint_force_contributions_in_link_frame()
    with pytest.raises(jl.InputError, match=r"^contributions: expected True"):
        res.contributions_table(1, "torque")


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_threads_do_not_change_the_contributions(formulation: str) -> None:
    rng = np.random.default_rng(11)
    spec = random_spec(rng, 4)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 1100)  # several chunks of 256
    one = run(chain, s, formulation=formulation, contributions=True, threads=1, **s.kwargs())
    for threads in (2, None):
        other = run(chain, s, formulation=formulation, contributions=True, threads=threads, **s.kwargs())
        for name in ("joint_torque_contributions", "joint_force_contributions", "muscle_torque_contributions"):
            assert arr(getattr(other, name)).tobytes() == arr(getattr(one, name)).tobytes(), (threads, name)


def test_nan_in_one_sample_leaves_the_other_samples_contributions_bit_identical() -> None:
    rng = np.random.default_rng(12)
    spec = random_spec(rng, 3, n_muscles=2, n_contacts=2)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 600)
    dirty = dataclasses.replace(s, theta=s.theta.copy(), contact_forces=s.contact_forces.copy())
    dirty.theta[5, 1] = np.nan
    dirty.contact_forces[400, 1, 0] = np.inf
    a = run(chain, s, contributions=True, threads=2, **s.kwargs())
    b = run(chain, dirty, contributions=True, threads=2, **dirty.kwargs())
    keep = np.setdiff1d(np.arange(600), [5, 400])
    for name in ("joint_torque_contributions", "joint_force_contributions", "muscle_torque_contributions"):
        assert getattr(a, name)[keep].tobytes() == getattr(b, name)[keep].tobytes(), name
    assert not np.isfinite(arr(b.joint_torque_contributions)[5]).all()


# --- contributions_table ----------------------------------------------------------------------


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
            jl.Muscle("hamstrings", origin=("pelvis", (-0.05, -0.04)), insertion=("shank", (0.04, -0.03))),
            jl.Muscle("soleus", origin=("shank", (0.1, -0.02)), insertion=("foot", (-0.04, 0.01))),
        ],
        contacts=[jl.Contact("ground", link="foot", point=(0.1, 0.0)), jl.Contact("seat", link=0)],
    )


def leg_result(batch=(2, 5), **kw) -> jl.InverseDynamics:
    rng = np.random.default_rng(20)
    chain = leg()
    return chain.inverse_dynamics(
        rng.uniform(-2, 2, batch + (3,)),
        rng.uniform(-3, 3, batch + (3,)),
        rng.uniform(-10, 10, batch + (3,)),
        muscle_forces=rng.uniform(10, 400, batch + (3,)),
        contact_forces=rng.uniform(-200, 200, batch + (2, 2)),
        contact_moments=rng.uniform(-4, 4, batch + (2,)),
        base_acceleration=rng.uniform(-2, 2, batch + (2,)),
        contributions=True,
        **kw,
    )


def table_columns(table) -> tuple[list[str], np.ndarray]:
    if isinstance(table, np.ndarray):
        names = list(table.dtype.names)
        return names, np.column_stack([table[c] for c in names])
    return list(table.columns), table.to_numpy()


def hide_pandas(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError


@pytest.mark.parametrize("backend", ["pandas", "structured"])
def test_contributions_table_lists_each_source_and_the_total(backend: str, monkeypatch) -> None:
    if backend == "pandas":
        pd = pytest.importorskip("pandas")
    else:
        hide_pandas(monkeypatch)
    res = leg_result(joints=[2, 3])
    sources = arr(res.sources)
    tq, fc, mt = arr(res.joint_torque_contributions), arr(res.joint_force_contributions), arr(res.muscle_torque_contributions)
    lf = {on: res.joint_force_contributions_in_link_frame(on=on, frame_angle=[0.2, -0.1]) for on in ("distal", "proximal")}
    lf_total = {on: res.joint_force_in_link_frame(on=on, frame_angle=[0.0, 0.2, -0.1]) for on in ("distal", "proximal")}
    muscles = [x for x in sources if x.startswith("muscle:")]
    assert muscles == ["muscle:rectus_femoris", "muscle:hamstrings", "muscle:soleus"]
    for joint, row, k in ((2, 0, 2), ("shank", 0, 2), ("foot", 1, 3), (np.int64(3), 1, 3)):
        cases = {
            "torque": (tq[..., row, :], arr(res.joint_torque)[..., k - 1], sources, {}),
            "force_x": (fc[..., row, :, 0], arr(res.joint_force)[..., k - 1, 0], sources, {}),
            "force_y": (fc[..., row, :, 1], arr(res.joint_force)[..., k - 1, 1], sources, {}),
            "muscle_torque": (mt[..., row, :], arr(res.muscle_torque)[..., k - 1], muscles, {}),
        }
        angle = [0.2, -0.1][row]
        for on in ("distal", "proximal"):
            kw = dict(on=on, frame_angle=angle)
            cases[f"compression {on}"] = (lf[on][..., row, :, 0], lf_total[on][..., k - 1, 0], sources, kw)
            cases[f"shear {on}"] = (lf[on][..., row, :, 1], lf_total[on][..., k - 1, 1], sources, kw)
        for name, (parts, total, columns, kw) in cases.items():
            table = res.contributions_table(joint, name.split()[0], **kw)
            if backend == "pandas":
                assert isinstance(table, pd.DataFrame)
            else:
                assert isinstance(table, np.ndarray) and table.dtype.names is not None and table.shape == (10,)
            names, values = table_columns(table)
            assert names == list(columns) + ["total"], name
            # Rows: the samples, the (2, 5) batch flattened in C order.
            assert values[:, :-1].tobytes() == np.ascontiguousarray(parts.reshape(10, -1)).tobytes(), (joint, name)
            assert values[:, -1].tobytes() == np.ascontiguousarray(total.reshape(10)).tobytes(), (joint, name)
            assert np.allclose(values[:, :-1].sum(axis=1), values[:, -1], rtol=1e-12, atol=1e-9)
    # The default link frame: on="distal", no frame angle.
    _, v = table_columns(res.contributions_table(2, "shear"))
    assert v[:, :-1].tobytes() == np.ascontiguousarray(res.joint_force_contributions_in_link_frame()[..., 0, :, 1].reshape(10, -1)).tobytes()


def test_contributions_table_total_without_the_output_is_the_sum_of_the_parts() -> None:
    res = leg_result(outputs=("muscle_torque",))
    names, values = table_columns(res.contributions_table(1, "torque"))
    np.testing.assert_allclose(values[:, -1], values[:, :-1].sum(axis=1), rtol=1e-14, atol=1e-12)
    full = leg_result()
    np.testing.assert_allclose(values[:, -1], arr(full.joint_torque)[..., 0].reshape(-1), rtol=1e-11, atol=1e-9)
    _, shear = table_columns(res.contributions_table(1, "shear", on="proximal"))
    np.testing.assert_allclose(shear[:, -1], full.joint_force_in_link_frame(on="proximal")[..., 0, 1].reshape(-1), rtol=1e-11, atol=1e-9)


def test_contributions_table_errors() -> None:
    res = leg_result(joints=[2, 3])
    with pytest.raises(jl.InputError, match=r"^joint: .*\(2, 3\).*found 1"):
        res.contributions_table(1, "torque")
    with pytest.raises(jl.InputError, match=r"^joint: .*found \"pelvis\" \(the base"):
        res.contributions_table("pelvis", "torque")
    with pytest.raises(jl.InputError, match=r"^joint: .*found \"tibia\""):
        res.contributions_table("tibia", "torque")
    with pytest.raises(jl.InputError, match=r"^joint: .*found 4"):
        res.contributions_table(4, "torque")
    with pytest.raises(TypeError, match=r"^joint:"):
        res.contributions_table(2.0, "torque")  # type: ignore[arg-type]
    with pytest.raises(jl.InputError, match=r"^component: .*\"torque\".*found \"force\""):
        res.contributions_table(2, "force")  # type: ignore[arg-type]
    with pytest.raises(jl.InputError, match=r"^on: "):
        res.contributions_table(2, "torque", on="distal")
    with pytest.raises(jl.InputError, match=r"^frame_angle: "):
        res.contributions_table(2, "force_x", frame_angle=0.1)
    with pytest.raises(jl.InputError, match=r"^on: "):
        res.contributions_table(2, "shear", on="tibia")  # type: ignore[arg-type]
    with pytest.raises(jl.ShapeError, match=r"^frame_angle: "):
        res.contributions_table(2, "shear", frame_angle=[0.1, 0.2])  # type: ignore[arg-type]


# --- the plot ---------------------------------------------------------------------------------


def test_plot_contributions_draws_the_stacks_and_the_total() -> None:
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jointload.plot import plot_contributions

    res = leg_result(batch=(30,))
    t = np.linspace(0.0, 1.0, 30)
    for component, unit in (("torque", "N·m"), ("shear", "N"), ("muscle_torque", "N·m"), ("force_y", "N")):
        fig, ax = plt.subplots()
        out = plot_contributions(res, "shank", component, ax=ax, time=t)
        assert out is ax
        _, values = table_columns(res.contributions_table(2, component))
        (total,) = [line for line in ax.get_lines() if line.get_label() == "total"]
        assert np.array_equal(total.get_xdata(), t) and np.array_equal(total.get_ydata(), values[:, -1])
        nonzero = int(np.count_nonzero(np.any(values[:, :-1] != 0.0, axis=0)))
        assert len(ax.collections) == 2 * nonzero  # a positive and a negative band per source
        legend = [x.get_text() for x in ax.get_legend().get_texts()]
        assert legend[-1] == "total" and len(legend) == nonzero + 1
        assert unit in ax.get_ylabel() and ax.get_xlabel() == "time (s)"
        # The positive parts stack up from 0 and the negative parts down: the bands reach the
        # sums of each sign (a source negative somewhere and positive elsewhere is in both).
        parts = values[:, :-1]
        assert (parts < 0).any() and (parts > 0).any()
        ys = np.concatenate([p.vertices[:, 1] for band in ax.collections for p in band.get_paths()])
        assert ys.min() == pytest.approx(np.clip(parts, None, 0).sum(axis=1).min(), rel=1e-12)
        assert ys.max() == pytest.approx(np.clip(parts, 0, None).sum(axis=1).max(), rel=1e-12)
        plt.close(fig)
    # top=k: the k largest by peak |value|, the rest lumped; a new figure without ax.
    ax = plot_contributions(res, 2, "torque", top=2)
    legend = [x.get_text() for x in ax.get_legend().get_texts()]
    _, values = table_columns(res.contributions_table(2, "torque"))
    peak = np.max(np.abs(values[:, :-1]), axis=0)
    sources = arr(res.sources)
    assert legend[:2] == [sources[i] for i in np.argsort(-peak)[:2]]
    assert legend[2].startswith("other (") and legend[3] == "total" and len(legend) == 4
    assert ax.get_xlabel() == "sample"
    assert len(ax.collections) == 6  # two bands for each of the 2 + "other"
    plt.close("all")


def test_plot_contributions_errors(monkeypatch) -> None:
    from jointload.plot import plot_contributions

    with pytest.raises(ValueError, match=r"1-D batch.*\(2, 5\)"):
        plot_contributions(leg_result(batch=(2, 5)), 1, "torque")
    with pytest.raises(ValueError, match=r"1-D batch.*\(\)"):
        plot_contributions(leg_result(batch=()), 1, "torque")
    res = leg_result(batch=(8,))
    with pytest.raises(ValueError, match=r"^time: "):
        plot_contributions(res, 1, "torque", time=np.zeros(7))
    with pytest.raises(ValueError, match=r"^top: "):
        plot_contributions(res, 1, "torque", top=0)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match=r"jointload\[plot\]"):
        plot_contributions(res, 1, "torque")


# --- outputs= ---------------------------------------------------------------------------------


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("threads", [1, 2])
def test_outputs_subset_is_bit_identical_and_none_elsewhere(formulation: str, threads: int) -> None:
    rng = np.random.default_rng(30)
    spec = random_spec(rng, 4)
    chain = build(spec, rng)
    s = random_samples(rng, spec, 1300)  # several chunks of 512
    full = run(chain, s, formulation=formulation, threads=threads, **s.kwargs())
    assert full.outputs == jl.OUTPUTS
    subsets = [(name,) for name in jl.OUTPUTS] + [("joint_torque", "joint_force"), ("residual_torque", "intersegmental_force"), ()]
    for subset in subsets:
        res = run(chain, s, formulation=formulation, threads=threads, outputs=subset, **s.kwargs())
        assert res.outputs == tuple(o for o in jl.OUTPUTS if o in subset)
        for name in jl.OUTPUTS:
            if name in subset:
                assert getattr(res, name).tobytes() == getattr(full, name).tobytes(), (subset, name)
                assert not getattr(res, name).flags.writeable
            else:
                assert getattr(res, name) is None, (subset, name)
    # One name alone, a list, duplicates; with contributions.
    one = run(chain, s, formulation=formulation, outputs="joint_force", contributions=True, **s.kwargs())
    assert one.outputs == ("joint_force",)
    assert arr(one.joint_force_contributions).tobytes() == arr(
        run(chain, s, formulation=formulation, contributions=True, **s.kwargs()).joint_force_contributions
    ).tobytes()
    assert run(chain, s, outputs=["muscle_torque", "muscle_torque"], **s.kwargs()).outputs == ("muscle_torque",)


def test_joint_force_in_link_frame_needs_the_joint_force() -> None:
    res = leg_result(outputs=("joint_torque",))
    with pytest.raises(jl.InputError, match=r'^outputs: expected outputs including "joint_force"'):
        res.joint_force_in_link_frame()
    # The contributions in a link frame do not need it.
    assert res.joint_force_contributions_in_link_frame().shape == (2, 5, 3, len(arr(res.sources)), 2)


def test_outputs_and_joints_argument_errors() -> None:
    chain = leg()
    z = np.zeros((2, 3))
    with pytest.raises(jl.InputError, match=r'^outputs: expected None or output names among "joint_torque", .*found "torque"'):
        chain.inverse_dynamics(z, z, z, outputs=["joint_torque", "torque"])  # type: ignore[list-item]
    with pytest.raises(TypeError, match="^outputs:"):
        chain.inverse_dynamics(z, z, z, outputs=[1])  # type: ignore[list-item]
    with pytest.raises(TypeError, match="^outputs:"):
        chain.inverse_dynamics(z, z, z, outputs=3)  # type: ignore[arg-type]
    with pytest.raises(jl.InputError, match=r"^joints: expected a joint number in 1\.\.=3 .*found 0"):
        chain.inverse_dynamics(z, z, z, contributions=True, joints=[1, 0])
    with pytest.raises(jl.InputError, match=r"^joints: expected None unless contributions=True"):
        chain.inverse_dynamics(z, z, z, joints=[1])
    with pytest.raises(TypeError, match="^joints:"):
        chain.inverse_dynamics(z, z, z, contributions=True, joints=[1.5])  # type: ignore[list-item]


def test_contributions_of_a_hand_solved_pendulum() -> None:
    # One link (mass m, centre of mass c on its axis, inertia I) at angle theta, with a muscle
    # from the base: the torque about J_1 splits into m g c cos(theta) (weight),
    # (I + m c^2) thdd (angular acceleration) and nothing from the velocity (its centripetal
    # force passes through J_1); the joint force into the weight's -m g ... by hand.
    m, c, inertia = 3.0, 0.4, 0.2
    chain = jl.Chain(
        [jl.Link("rod", 1.0, m, (c, 0.0), inertia)],
        muscles=[jl.Muscle("m", ("base", (0.0, 0.1)), ("rod", (0.5, 0.0)))],
    )
    theta, thd, thdd = 0.7, 1.3, -2.1
    res = chain.inverse_dynamics([theta], [thd], [thdd], muscle_forces=[50.0], contributions=True)
    assert res.sources == ("gravity:base", "gravity:rod", "muscle:m", "angular_acceleration:rod", "angular_velocity:rod", "base_acceleration")
    tq = arr(res.joint_torque_contributions)[0]
    g = 9.81
    assert tq.tolist() == pytest.approx([0.0, m * g * c * math.cos(theta), 0.0, (inertia + m * c * c) * thdd, 0.0, 0.0], abs=1e-12)
    u = np.array([math.cos(theta), math.sin(theta)])
    w = np.array([-u[1], u[0]])
    fc = arr(res.joint_force_contributions)[0]
    # Phi_(0,1) = -(m a_C - m g - R): the weight pulls the base down, the motion's inertial forces.
    np.testing.assert_allclose(fc[1], [0.0, -m * g], atol=1e-12)
    np.testing.assert_allclose(fc[3], -m * c * thdd * w, atol=1e-12)
    np.testing.assert_allclose(fc[4], m * c * thd**2 * u, atol=1e-12)
    # The muscle: its force on the rod, toward the base attachment.
    p = 0.5 * u
    d = (np.array([0.0, 0.1]) - p) / np.linalg.norm(np.array([0.0, 0.1]) - p)
    np.testing.assert_allclose(fc[2], 50.0 * d, atol=1e-12)
    assert arr(res.muscle_torque_contributions)[0, 0] == pytest.approx(p[0] * 50.0 * d[1] - p[1] * 50.0 * d[0], abs=1e-12)

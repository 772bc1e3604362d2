"""Static optimisation from Python against reference solvers that share nothing with it:
quadprog's dual active-set QP (Goldfarb-Idnani) for p = 2, scipy's SLSQP for other exponents,
on random problems including degenerate ones (muscles with identical moment arms, bounds
active, a joint with one muscle, infeasible torques with and without reserves)."""

from __future__ import annotations

import numpy as np
import pytest
import quadprog  # type: ignore[import-untyped]
from scipy.optimize import minimize  # type: ignore[import-untyped]

import jointload as jl
from _chains import build, random_samples, random_spec


def problem(seed: int, n_muscles: int | None = None):
    """A random chain whose muscles carry max forces, its motion scaled to torques the muscles
    can mostly meet, and the joints its muscles span."""
    rng = np.random.default_rng(8800 + seed)
    spec = random_spec(rng, 1 + seed % 4, n_muscles=n_muscles if n_muscles is not None else int(rng.integers(1, 7)))
    chain = build(spec, rng)
    s = random_samples(rng, spec, 6)
    s.theta_dot *= 0.2
    s.theta_ddot *= 0.05
    fmax = rng.uniform(200.0, 2000.0, len(spec.muscles))
    joints = [k for k in range(1, spec.n + 1) if any(a < k <= b or b < k <= a for a, _, b, _ in spec.muscles)]
    return chain, s, fmax, joints, rng


def reference_qp(r: np.ndarray, tau: np.ndarray, fmax: np.ndarray, weights: np.ndarray, rho: np.ndarray | None):
    """quadprog: min sum w (F/Fmax)^2 + sum (r/rho)^2 s.t. R F + r = tau, 0 <= F <= Fmax."""
    m, j = len(fmax), len(tau)
    k = j if rho is not None else 0
    h = np.concatenate([2.0 * weights / fmax**2, 2.0 / rho**2 if rho is not None else np.zeros(0)])
    g = np.diag(h)
    eq = np.hstack([r, np.eye(j)[:, :k]])  # (J, V)
    box = np.vstack([np.eye(m + k)[:m], -np.eye(m + k)[:m]])  # F >= 0, -F >= -Fmax
    c = np.vstack([eq, box]).T
    b = np.concatenate([tau, np.zeros(m), -fmax])
    x = quadprog.solve_qp(g, np.zeros(m + k), c, b, meq=j)[0]
    return x, 0.5 * float(x @ g @ x)


@pytest.mark.parametrize("seed", range(30))
def test_quadratic_cost_agrees_with_quadprog(seed: int) -> None:
    chain, s, fmax, joints, rng = problem(seed)
    if not joints:
        pytest.skip("no joint is spanned")
    m = len(fmax)
    weights = rng.uniform(0.5, 2.0, m)
    rho = rng.uniform(2.0, 30.0, chain.n_links) if seed % 2 else None
    arms = chain.moment_arms(s.theta).copy()
    if m >= 2 and seed % 3 == 0:
        arms[..., -1] = arms[..., 0]  # two muscles with identical moment arms
    if seed % 5 == 0:
        fmax = fmax * 0.05  # bounds active
    kw = dict(contact_forces=s.contact_forces, contact_moments=s.contact_moments, base_acceleration=s.base_acceleration)
    so = chain.static_optimization(
        s.theta, s.theta_dot, s.theta_ddot, max_forces=fmax, weights=weights, reserves=rho,
        moment_arms=arms, joints=joints, **kw,
    )
    tau = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **kw).joint_torque
    np.testing.assert_array_equal(so.joint_torque, tau)
    rows = [k - 1 for k in joints]
    for i in range(len(s.theta)):
        try:
            x, cost = reference_qp(arms[i][rows], tau[i][rows], fmax, weights, rho[rows] if rho is not None else None)
        except ValueError as e:
            assert "inconsistent" in str(e)
            assert rho is None and so.status[i] == "infeasible", (seed, i, so.status[i])
            assert np.isnan(so.muscle_forces[i]).all() and np.isnan(so.objective[i])
            continue
        assert so.status[i] == "optimal", (seed, i, so.status[i])
        assert so.objective[i] == pytest.approx(cost, rel=1e-9, abs=1e-15)
        np.testing.assert_allclose(so.muscle_forces[i], x[:m], rtol=0, atol=1e-7 * fmax.max())
        assert (so.muscle_forces[i] >= 0).all() and (so.muscle_forces[i] <= fmax).all()
        np.testing.assert_allclose(so.activation[i], so.muscle_forces[i] / fmax, rtol=1e-15)
        residual = arms[i][rows] @ so.muscle_forces[i] + so.reserve_torque[i][rows] - tau[i][rows]
        assert np.abs(residual).max() <= 1e-9, residual


@pytest.mark.parametrize("seed", range(30))
def test_linear_cost_agrees_with_highs(seed: int) -> None:
    """p = 1 without reserves is a linear programme: scipy's linprog (HiGHS) gives the optimal
    cost; the optimum need not be unique, so the forces are checked for feasibility and cost."""
    from scipy.optimize import linprog  # type: ignore[import-untyped]

    chain, s, fmax, joints, rng = problem(seed)
    if not joints:
        pytest.skip("no joint is spanned")
    m = len(fmax)
    weights = rng.uniform(0.5, 2.0, m)
    arms = chain.moment_arms(s.theta).copy()
    if m >= 2 and seed % 3 == 0:
        arms[..., -1] = arms[..., 0]  # a tie: two muscles with the same moment arms
    so = chain.static_optimization(
        s.theta, s.theta_dot, s.theta_ddot, max_forces=fmax, weights=weights, exponent=1.0,
        moment_arms=arms, joints=joints,
    )
    rows = [k - 1 for k in joints]
    for i in range(len(s.theta)):
        r, tau = arms[i][rows], so.joint_torque[i][rows]
        lp = linprog(weights / fmax, A_eq=r, b_eq=tau, bounds=list(zip(np.zeros(m), fmax)), method="highs")
        if lp.status == 2:  # infeasible
            assert so.status[i] == "infeasible", (seed, i, so.status[i])
            continue
        assert lp.status == 0, lp.message
        assert so.status[i] == "optimal", (seed, i, so.status[i])
        assert so.objective[i] == pytest.approx(lp.fun, rel=1e-9, abs=1e-12)
        f = so.muscle_forces[i]
        assert (f >= 0).all() and (f <= fmax).all()
        assert np.abs(r @ f - tau).max() <= 1e-9
        assert so.objective[i] == pytest.approx(float(weights @ (f / fmax)), rel=1e-12)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("p", [1.5, 3.0])
def test_other_exponents_agree_with_scipy(seed: int, p: float) -> None:
    chain, s, fmax, joints, rng = problem(seed, n_muscles=4)
    if not joints:
        pytest.skip("no joint is spanned")
    so = chain.static_optimization(s.theta, s.theta_dot, s.theta_ddot, max_forces=fmax, exponent=p, joints=joints)
    arms = chain.moment_arms(s.theta)
    rows = [k - 1 for k in joints]
    for i in range(len(s.theta)):
        if so.status[i] != "optimal":
            assert so.status[i] == "infeasible"
            continue
        r, tau = arms[i][rows], so.joint_torque[i][rows]

        # In activations a = F / F_max, the cost scaled to order 1 (a positive constant does
        # not move the optimum), so that SLSQP's tolerances mean something.
        unit = max(float(so.objective[i]), 1e-300)
        ra = r * fmax

        def cost(a: np.ndarray) -> float:
            return float(np.sum(np.clip(a, 0, None) ** p)) / unit

        def grad(a: np.ndarray) -> np.ndarray:
            return p * np.clip(a, 0, None) ** (p - 1) / unit

        best = None
        for start in (so.activation[i] * 0.9 + 0.05, np.full(len(fmax), 0.5), so.activation[i]):
            out = minimize(
                cost, start, jac=grad, method="SLSQP", bounds=[(0.0, 1.0)] * len(fmax),
                constraints=[{"type": "eq", "fun": lambda a: ra @ a - tau, "jac": lambda a: ra}],
                options={"ftol": 1e-13, "maxiter": 1000},
            )
            # SLSQP may stop on "positive directional derivative" at its precision: any
            # feasible end point is an upper bound of the optimum.
            if np.abs(ra @ out.x - tau).max() < 1e-6 and (out.x >= -1e-12).all() and (out.x <= 1 + 1e-12).all() and (best is None or out.fun < best.fun):
                best = out
        assert best is not None
        # jointload's estimate is as good as SLSQP's (whose equality holds only to about 1e-7,
        # which lets its cost dip by about as much), and the two agree.
        assert so.objective[i] <= best.fun * unit * (1 + 1e-7)
        assert so.objective[i] == pytest.approx(best.fun * unit, rel=1e-6)
        assert np.abs(r @ so.muscle_forces[i] - tau).max() <= 1e-9


def test_one_muscle_joint_reserves_statuses_and_nan() -> None:
    chain = jl.Chain(
        links=[jl.Link("l", length=0.3, mass=1.0, com=(0.1, 0.0), inertia=0.01)],
        muscles=[jl.Muscle("m", origin=("base", (0.0, 0.05)), insertion=("l", (0.05, 0.0)), max_force=100.0)],
        gravity=(0.0, 0.0),
    )
    theta = np.zeros((3, 1))
    thdd = np.array([[500.0], [50.0], [np.nan]])  # 10 N m (beyond 0.05 m x 100 N), 1 N m, NaN
    arms = np.full((3, 1, 1), 0.05)
    so = chain.static_optimization(theta, np.zeros_like(theta), thdd, moment_arms=arms)
    assert list(so.status) == ["infeasible", "optimal", "non_finite_input"]
    assert so.muscle_forces[1, 0] == pytest.approx(20.0, rel=1e-12)
    assert np.isnan(so.muscle_forces[[0, 2]]).all()
    assert so.iterations.dtype == np.int64 and so.status.dtype.kind == "U"
    with_reserve = chain.static_optimization(theta[:1], np.zeros((1, 1)), thdd[:1], moment_arms=arms[:1], reserves=1.0)
    assert with_reserve.status[0] == "optimal"
    assert with_reserve.muscle_forces[0, 0] == pytest.approx(100.0, rel=1e-12)
    assert with_reserve.reserve_torque[0, 0] == pytest.approx(5.0, rel=1e-10)
    assert jl.STATUS == ("optimal", "infeasible", "max_iterations", "non_finite_input")


def test_errors_name_the_argument() -> None:
    chain, s, fmax, joints, _ = problem(1)
    with pytest.raises(jl.InputError, match="max_forces: expected the muscles' maximum forces"):
        chain.static_optimization(s.theta, s.theta_dot, s.theta_ddot)
    with pytest.raises(jl.ShapeError, match="^max_forces: "):
        chain.static_optimization(s.theta, s.theta_dot, s.theta_ddot, max_forces=fmax[:-1] if len(fmax) > 1 else [1.0, 2.0])
    with pytest.raises(jl.InputError, match="exponent: expected a finite number >= 1"):
        chain.static_optimization(s.theta, s.theta_dot, s.theta_ddot, max_forces=fmax, exponent=0.5)
    with pytest.raises(jl.ModelError, match="max_force"):
        jl.Muscle("m", ("base", (0, 0)), (1, (0.1, 0)), max_force=-1.0)
    lonely = jl.Chain(
        links=[jl.Link("a", 0.3, 1.0, (0.1, 0.0), 0.01), jl.Link("b", 0.3, 1.0, (0.1, 0.0), 0.01)],
        muscles=[jl.Muscle("m", ("base", (0.0, 0.05)), ("a", (0.05, 0.0)), max_force=300.0)],
    )
    z = np.zeros((1, 2))
    with pytest.raises(jl.ModelError, match=r'joint 2 \("b"\) is spanned by no muscle'):
        lonely.static_optimization(z, z, z)
    assert lonely.static_optimization(z, z, z, joints=[1]).status[0] == "optimal"
    # max_force survives JSON and pickling.
    again = jl.Chain.from_json(lonely.to_json())
    assert again.muscles[0].max_force == 300.0 and again == lonely


def test_given_moment_arms_reproduce_the_geometric_ones() -> None:
    chain, s, fmax, joints, _ = problem(3)
    a = chain.static_optimization(s.theta, s.theta_dot, s.theta_ddot, max_forces=fmax, reserves=10.0)
    b = chain.static_optimization(
        s.theta, s.theta_dot, s.theta_ddot, max_forces=fmax, reserves=10.0, moment_arms=chain.moment_arms(s.theta)
    )
    np.testing.assert_array_equal(a.muscle_forces, b.muscle_forces)
    np.testing.assert_array_equal(a.reserve_torque, b.reserve_torque)


SO_OUT = ("muscle_forces", "activation", "reserve_torque", "joint_torque", "objective")


def so_out_case():
    """A trajectory of the 3-link chain of problem(2) over 2 x 700 samples (several chunks of
    256 on two threads), with a NaN sample, reserves at every joint."""
    chain, s, fmax, joints, rng = problem(2, n_muscles=5)
    n, m = chain.n_links, chain.n_muscles
    t = np.linspace(0.0, 2.0, 1400)[:, None]
    theta = (0.3 * np.sin(2 * np.pi * t + np.arange(n)) - 0.5).reshape(2, 700, n)
    theta_dot = (0.6 * np.pi * np.cos(2 * np.pi * t + np.arange(n))).reshape(2, 700, n)
    theta_ddot = (-1.2 * np.pi**2 * np.sin(2 * np.pi * t + np.arange(n))).reshape(2, 700, n)
    theta[1, 33, 0] = np.nan
    shapes = {"muscle_forces": (2, 700, m), "activation": (2, 700, m), "reserve_torque": (2, 700, n),
              "joint_torque": (2, 700, n), "objective": (2, 700)}
    return chain, (theta, theta_dot, theta_ddot), dict(max_forces=fmax, reserves=30.0), shapes


@pytest.mark.parametrize("threads", [1, 2])
def test_out_arrays_receive_the_estimates_and_are_returned(threads: int) -> None:
    """The caller's arrays get the very bits of a call without out= (the two only differ in who
    allocates); every value is written (they start at a value no output takes)."""
    chain, args, kw, shapes = so_out_case()
    bufs = {name: np.full(shapes[name], 7.25e300) for name in SO_OUT}
    res = chain.static_optimization(*args, threads=threads, out=bufs, **kw)
    fresh = chain.static_optimization(*args, threads=threads, **kw)
    for name in SO_OUT:
        got = getattr(res, name)
        assert got is bufs[name], name
        assert got.flags.writeable, name  # the caller's array stays the caller's
        assert got.tobytes() == getattr(fresh, name).tobytes(), name
        assert not (got == 7.25e300).any(), name
    assert res.status[1, 33] == "non_finite_input" and (res.status == fresh.status).all()
    assert res.iterations.tobytes() == fresh.iterations.tobytes()
    # Arrays not given are made as usual, read-only; a second call overwrites in full.
    only = {"muscle_forces": bufs["muscle_forces"]}
    swapped = tuple(a[::-1].copy() for a in args)
    res2 = chain.static_optimization(*swapped, threads=threads, out=only, **kw)
    assert res2.muscle_forces is bufs["muscle_forces"] and not res2.activation.flags.writeable
    assert bufs["muscle_forces"].tobytes() == chain.static_optimization(*swapped, **kw).muscle_forces.tobytes()


def test_out_errors_name_the_array() -> None:
    chain, args, kw, shapes = so_out_case()
    ok = {name: np.empty(shapes[name]) for name in SO_OUT}
    with pytest.raises(jl.InputError, match=r'^out: expected keys among "muscle_forces", "activation", "reserve_torque", "joint_torque", "objective", found "status"'):
        chain.static_optimization(*args, out={"status": np.empty((2, 700))}, **kw)
    with pytest.raises(jl.ShapeError, match=r'^out\["reserve_torque"\]: expected shape \(2, 700, 3\)'):
        chain.static_optimization(*args, out={"reserve_torque": ok["muscle_forces"]}, **kw)
    per_sample = np.full(shapes["muscle_forces"], 900.0)
    with pytest.raises(jl.InputError, match=r'^out\["activation"\]: expected an array that shares no memory .* overlaps max_forces$'):
        chain.static_optimization(*args, out={"activation": per_sample}, **{**kw, "max_forces": per_sample})
    with pytest.raises(jl.InputError, match=r'^out\["activation"\]: .*overlaps out\["muscle_forces"\]$'):
        chain.static_optimization(*args, out={"muscle_forces": ok["muscle_forces"], "activation": ok["muscle_forces"]}, **kw)
    frozen = ok["objective"].copy()
    frozen.flags.writeable = False
    with pytest.raises(jl.InputError, match=r'^out\["objective"\]: .*read-only'):
        chain.static_optimization(*args, out={"objective": frozen}, **kw)


def test_status_and_iterations_are_made_once_and_pickle_unread() -> None:
    import copy
    import pickle

    chain, args, kw, shapes = so_out_case()
    so = chain.static_optimization(*args, **kw)
    # Pickled before status or iterations were ever read: the state makes them.
    again = pickle.loads(pickle.dumps(so))
    assert again.status.tolist() == so.status.tolist() and again.status[1, 33] == "non_finite_input"
    assert again.iterations.dtype == np.int64 and again.iterations.tobytes() == so.iterations.tobytes()
    # Made once, then the same read-only array at every read.
    assert so.status is so.status and so.iterations is so.iterations
    assert not so.status.flags.writeable and not so.iterations.flags.writeable
    # A copy of a result written into out= arrays leaves those arrays the caller's (writeable).
    bufs = {name: np.empty(shapes[name]) for name in SO_OUT}
    res = chain.static_optimization(*args, out=bufs, **kw)
    twin = copy.copy(res)
    assert all(bufs[name].flags.writeable for name in SO_OUT)
    assert np.shares_memory(twin.muscle_forces, bufs["muscle_forces"]) and not twin.muscle_forces.flags.writeable
    chain.static_optimization(*args, out=bufs, **kw)  # the arrays can still be written


def test_results_alive_together_keep_their_own_codes() -> None:
    """The code buffers behind status and iterations are reused once a result has gone: a
    result's codes are its own while it lives, whatever calls come after it."""
    chain, args, kw, shapes = so_out_case()
    theta, theta_dot, theta_ddot = (a.reshape(-1, a.shape[-1]) for a in args)

    def run(bad: int, n: int):
        th = theta[:n].copy()
        th[:, 0] = np.where(np.isnan(th[:, 0]), 0.1, th[:, 0])
        th[bad, 0] = np.nan
        return chain.static_optimization(th, theta_dot[:n], theta_ddot[:n], **kw)

    def bad_samples(so):
        return np.flatnonzero(so.status != "optimal").tolist()

    a = run(3, 1400)
    b = run(5, 1400)
    assert bad_samples(a) == [3] and bad_samples(b) == [5]
    del a  # its buffers may serve the next calls
    c = run(7, 300)
    d = run(250, 1400)
    assert bad_samples(c) == [7] and c.status.shape == (300,) and c.iterations.shape == (300,)
    assert bad_samples(d) == [250] and bad_samples(b) == [5]
    assert (b.iterations[[5]] == 0).all() and (c.iterations > 0).sum() == 299


def test_settled_counts_follow_the_documented_schedule() -> None:
    """One joint, three muscles of positive moment arms, a small positive torque that varies
    smoothly: every muscle stays free at every sample, so the active set never changes. By the
    documented schedule each work item of 256 samples starts cold (its first sample is solved
    by Newton's method, ended or not by the exact solution of its active set), the next samples
    are predicted four at a time, and the last three of the item, too few for a group, one at a
    time. 1000 samples are items of 256, 256, 256 and 232: 4 by Newton, 3 x 252 + 228 = 984
    four at a time, 4 x 3 = 12 one at a time. A NaN sample is counted nowhere."""
    chain = jl.Chain(
        links=[jl.Link("l", length=0.3, mass=1.0, com=(0.1, 0.0), inertia=0.01)],
        muscles=[
            jl.Muscle(f"m{i}", origin=("base", (0.0, 0.05)), insertion=("l", (0.05, 0.0)), max_force=500.0 + 100 * i)
            for i in range(3)
        ],
        gravity=(0.0, 0.0),
    )
    big_n = 1000
    t = np.linspace(0.0, 1.0, big_n)
    theta = np.zeros((big_n, 1))
    thdd = (200.0 + 50.0 * np.sin(2 * np.pi * t))[:, None]  # 2 to 3 N m: a few newtons per muscle
    arms = np.broadcast_to(np.array([0.03, 0.05, 0.04])[None, None, :], (big_n, 1, 3)).copy()
    so = chain.static_optimization(theta, np.zeros_like(theta), thdd, moment_arms=arms, threads=1)
    assert (so.status == "optimal").all()
    assert ((so.muscle_forces > 0) & (so.muscle_forces < [500.0, 600.0, 700.0])).all()  # all free
    settled = so.settled
    assert list(settled) == ["four_sample_prediction", "prediction", "newton", "exact_active_set",
                             "linear_active_set", "duality_gap"]  # fmt: skip
    assert settled["four_sample_prediction"] == 984 and settled["prediction"] == 12
    assert settled["newton"] + settled["exact_active_set"] == 4
    assert settled["linear_active_set"] == settled["duality_gap"] == 0
    assert chain.static_optimization(theta, np.zeros_like(theta), thdd, moment_arms=arms, threads=2).settled == settled
    # Sample 10 NaN: lane 1 of the group 9-12. Each lane is accepted or refused on its own, so
    # 9, 11 and 12 are still settled four at a time, and 10 is refused, tried alone and counted
    # nowhere.
    thdd[10] = np.nan
    nan = chain.static_optimization(theta, np.zeros_like(theta), thdd, moment_arms=arms, threads=1)
    assert list(nan.status).count("non_finite_input") == 1
    assert {**nan.settled, "four_sample_prediction": 984} == settled
    assert nan.settled["four_sample_prediction"] == 983

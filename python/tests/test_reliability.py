"""Interrupts pass through, and non-finite per-sample inputs follow the one rule (their sample
is NaN, the others are unaffected) rather than failing the batch."""

from __future__ import annotations

import numpy as np
import pytest

import jointload as jl


def chain() -> jl.Chain:
    # Muscle "knee" runs from a base point 0.3 m from J_1 to the knee J_2 = 0.3 û_1: its two
    # attachments coincide when θ_1 = 1 rad.
    p = (0.3 * np.cos(1.0), 0.3 * np.sin(1.0))
    return jl.Chain(
        [
            jl.Link("thigh", length=0.3, mass=5.0, com=(0.12, 0.0), inertia=0.05),
            jl.Link("shank", length=0.3, mass=3.0, com=(0.12, 0.0), inertia=0.03),
        ],
        muscles=[
            jl.Muscle("rf", origin=("base", (0.01, 0.02)), insertion=("shank", (0.1, 0.01))),
            jl.Muscle("knee", origin=("base", p), insertion=("shank", (0.0, 0.0))),
        ],
    )


THETA = np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, -0.2], [0.9, 0.1]])


class Raises:
    """An array-like / number / index / iterable whose conversion raises `exc`."""

    def __init__(self, exc: type[BaseException]) -> None:
        self.exc = exc

    def __array__(self, *args, **kwargs):
        raise self.exc

    def __float__(self) -> float:
        raise self.exc

    def __index__(self) -> int:
        raise self.exc

    def __iter__(self):
        raise self.exc


@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit, MemoryError])
def test_interrupts_raised_while_converting_an_argument_pass_through(exc: type[BaseException]) -> None:
    c = chain()
    z = np.zeros_like(THETA)
    with pytest.raises(exc):
        c.inverse_dynamics(Raises(exc), z, z)
    with pytest.raises(exc):
        c.inverse_dynamics(THETA, z, z, muscle_forces=Raises(exc))
    with pytest.raises(exc):
        c.forward_dynamics(THETA, z, Raises(exc))
    with pytest.raises(exc):
        c.mass_matrix(Raises(exc))
    with pytest.raises(exc):
        c.inverse_dynamics(THETA, z, z, threads=Raises(exc))
    with pytest.raises(exc):
        c.inverse_dynamics(THETA, z, z, contributions=True, joints=Raises(exc))
    with pytest.raises(exc):
        jl.Link("a", length=Raises(exc), mass=1.0, com=(0.1, 0.0), inertia=0.01)
    with pytest.raises(exc):
        jl.Link("a", length=0.3, mass=1.0, com=(Raises(exc), 0.0), inertia=0.01)
    with pytest.raises(exc):
        jl.Chain(Raises(exc))


def test_ordinary_conversion_errors_are_still_reported_as_bad_arguments() -> None:
    c = chain()
    z = np.zeros_like(THETA)
    with pytest.raises(jl.InputError, match="^theta: "):
        c.inverse_dynamics(Raises(ValueError), z, z)
    with pytest.raises(TypeError, match="length"):
        jl.Link("a", length=Raises(ValueError), mass=1.0, com=(0.1, 0.0), inertia=0.01)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_tension_makes_only_its_sample_nan(bad: float) -> None:
    c = chain()
    z = np.zeros_like(THETA)
    tensions = np.full((5, 2), 50.0)
    clean = c.inverse_dynamics(THETA, z, z, muscle_forces=tensions, contributions=True)
    tensions[2, 0] = bad
    res = c.inverse_dynamics(THETA, z, z, muscle_forces=tensions, contributions=True)
    for name in ("joint_force", "muscle_torque", "joint_torque", "joint_force_contributions"):
        got, want = getattr(res, name), getattr(clean, name)
        assert np.isnan(got[2]).all(), name
        keep = [0, 1, 3, 4]
        assert got[keep].tobytes() == want[keep].tobytes(), name
    fd = c.forward_dynamics(THETA, z, muscle_forces=tensions)
    assert np.isnan(fd.theta_ddot[2]).all() and np.isfinite(fd.theta_ddot[[0, 1, 3, 4]]).all()


@pytest.mark.parametrize("what", ["velocity", "tension"])
def test_a_sample_whose_outputs_overflow_is_wholly_nan(what: str) -> None:
    # Finite inputs whose outputs overflow: theta_dot = 1e160 squares to inf; two tensions of
    # 1e308 on the same joints add to inf. Without the rule the sample mixes inf, NaN and
    # finite values (the joint torque needs no tension and stays finite).
    c = chain()
    z = np.zeros_like(THETA)
    theta_dot = np.ones_like(THETA)
    tensions = np.full((5, 2), 50.0)
    if what == "velocity":
        theta_dot[3, 0] = 1e160
    else:
        tensions[3] = 1e308
    res = c.inverse_dynamics(THETA, theta_dot, z, muscle_forces=tensions, contributions=True)
    for name in ("joint_force", "muscle_torque", "joint_torque", "residual_torque", "joint_force_contributions"):
        got = getattr(res, name)
        assert np.isnan(got[3]).all(), name
        assert np.isfinite(got[[0, 1, 2, 4]]).all(), name
    ind = c.induced(THETA, theta_dot, muscle_forces=tensions)
    assert np.isnan(ind.joint_force_contributions[3]).all()
    assert np.isfinite(ind.joint_force_contributions[[0, 1, 2, 4]]).all()


def test_coincident_attachments_in_a_sample_with_a_non_finite_input_are_not_an_error() -> None:
    c = chain()
    theta = THETA.copy()
    theta[3] = [1.0, 0.5]  # muscle "knee" has coincident attachments in sample 3
    z = np.zeros_like(theta)
    tensions = np.full((5, 2), 50.0)
    with pytest.raises(jl.InputError, match="coincident"):
        c.inverse_dynamics(theta, z, z, muscle_forces=tensions)
    tensions[3, 0] = np.nan  # ... but that sample is NaN anyway
    for contributions in (False, True):
        res = c.inverse_dynamics(theta, z, z, muscle_forces=tensions, contributions=contributions)
        assert np.isnan(res.joint_force[3]).all() and np.isfinite(res.joint_force[[0, 1, 2, 4]]).all()


def os_threads() -> int:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("Threads:"))


def test_thread_counts_are_capped_at_the_cpus_and_only_the_default_pool_is_kept() -> None:
    import os

    cpus = len(os.sched_getaffinity(0))
    c = chain()
    rng = np.random.default_rng(0)
    theta = rng.uniform(-2, 2, (5000, 2))
    z = np.zeros_like(theta)
    c.inverse_dynamics(theta, z, z)  # the default pool, kept
    baseline = os_threads()
    want = c.inverse_dynamics(theta, z, z, threads=1).joint_force
    for k in (3, 64, 1024, 5, 17):
        got = c.inverse_dynamics(theta, z, z, threads=k).joint_force
        assert got.tobytes() == want.tobytes()
        # At most one thread per CPU was started, and none is left once the call returns.
        assert os_threads() <= baseline + cpus
    import time

    deadline = time.monotonic() + 5
    while os_threads() > baseline and time.monotonic() < deadline:
        time.sleep(0.05)
    assert os_threads() <= baseline


def _work(args):
    import numpy as np

    c, which = args
    theta = np.random.default_rng(1).uniform(-2, 2, (4000, 2))
    z = np.zeros_like(theta)
    if which == "inverse":
        return float(c.inverse_dynamics(theta, z, z).joint_torque.sum())
    if which == "contributions":
        return float(c.inverse_dynamics(theta, z, z, contributions=True).joint_torque_contributions.sum())
    if which == "forward":
        return float(c.forward_dynamics(theta, z).theta_ddot.sum())
    return float(c.mass_matrix(theta).sum())


def test_a_forked_child_runs_multi_threaded_batches() -> None:
    import multiprocessing
    import os

    c = chain()
    jobs = [(c, w) for w in ("inverse", "contributions", "forward", "mass")]
    # The parent runs every batched algorithm on several threads first.
    expected = [_work(j) for j in jobs]
    ctx = multiprocessing.get_context("fork")
    pool = ctx.Pool(2)
    try:
        got = pool.map_async(_work, jobs).get(timeout=float(os.environ.get("JL_FORK_TIMEOUT", "120")))
    finally:
        pool.terminate()
        pool.join()
    assert got == expected


def long_chain() -> tuple[jl.Chain, int]:
    """24 links and 60 long muscles: about 10 µs per sample of inverse dynamics."""
    n = 24
    links = [jl.Link(f"l{i}", length=0.1, mass=1.0, com=(0.05, 0.0), inertia=0.01) for i in range(n)]
    muscles = [jl.Muscle(f"m{i}", origin=("base", (0.01 * (i % 5), 0.02)), insertion=(f"l{n - 1 - i % 4}", (0.05, 0.01))) for i in range(60)]
    return jl.Chain(links, muscles=muscles), n


@pytest.mark.parametrize("threads", [1, None])
def test_ctrl_c_interrupts_a_long_call_promptly(threads) -> None:
    import os
    import signal
    import threading
    import time

    c, n = long_chain()
    rng = np.random.default_rng(3)
    # Size the batch to about 1.5 s here (at most 1.2·10⁶ samples, 1.5 GB), from a timed
    # sample of 50,000.
    m = 50_000
    probe = rng.uniform(-2, 2, (m, n))
    t0 = time.perf_counter()
    c.inverse_dynamics(probe, 0 * probe, 0 * probe, muscle_forces=np.full((m, 60), 10.0), outputs="joint_torque", threads=threads)
    per_sample = (time.perf_counter() - t0) / m
    N = int(min(1_200_000, max(100_000, 1.5 / per_sample)))
    full = N * per_sample
    if full < 0.6:
        pytest.skip(f"this machine runs the longest batch allowed in {full:.2f} s: too short to interrupt")
    theta = rng.uniform(-2, 2, (N, n))
    z = np.zeros_like(theta)
    tensions = np.full((N, 60), 10.0)
    out = np.full((N, n), np.nan)
    # Ctrl-C raises KeyboardInterrupt through Python's own SIGINT handler. A process started
    # in the background by a shell without job control inherits SIGINT ignored, and Python
    # then installs no handler: the signal is dropped before jointload could see it. So the
    # test sets the handler an interactive session has, for its duration.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT))
    try:
        timer.start()
        t0 = time.perf_counter()
        with pytest.raises(KeyboardInterrupt):
            c.inverse_dynamics(theta, z, z, muscle_forces=tensions, outputs="joint_torque", out={"joint_torque": out}, threads=threads)
        took = time.perf_counter() - t0
        timer.join()
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    # Stopped well before the end; the samples before the stop are written, the rest untouched.
    assert took < 0.2 + full / 2, (took, full)
    written = ~np.isnan(out).any(axis=1)
    k = int(written.sum())
    assert 0 < k < N and written[:k].all()
    want = c.inverse_dynamics(theta[:k], z[:k], z[:k], muscle_forces=tensions[:k], outputs="joint_torque", threads=1)
    assert out[:k].tobytes() == want.joint_torque.tobytes()
    # No thread of the batch is left running: a new call works and gives the same bits.
    again = c.inverse_dynamics(theta[:k], z[:k], z[:k], muscle_forces=tensions[:k], outputs="joint_torque", threads=threads)
    assert again.joint_torque.tobytes() == want.joint_torque.tobytes()


COERCIONS = {
    "dates": (np.array(["2020-01-01", "2020-01-02"], dtype="datetime64[D]").reshape(2, 1), "dates or durations"),
    "strings of digits": (np.array([["1.0"], ["2"]]), "strings"),
    "complex": (np.array([[1 + 1j], [2 + 0j]]), "complex numbers"),
    "None in an object array": (np.array([[None], [1.0]], dtype=object), "Python objects"),
    "None in a list": ([[None], [1.0]], "Python objects"),
    "booleans": (np.array([[True], [False]]), "booleans"),
    "a bool among the numbers of a list": ([[True], [2.0]], "booleans among the numbers of a list"),
    "a numpy bool among the numbers of a tuple": (((1.0,), (np.False_,)), "booleans among the numbers of a tuple"),
    "a bool array among the arrays of a list": ([np.array([True]), np.array([2.0])], "booleans among the numbers of a list"),
}


@pytest.mark.parametrize("what", sorted(COERCIONS))
@pytest.mark.parametrize("argument", ["theta", "theta_ddot", "muscle_forces"])
def test_non_real_inputs_are_refused_not_coerced(what: str, argument: str) -> None:
    """numpy would make each of these a float64 array without a word (dates as day numbers,
    "1.0" as 1.0, 1+1j as 1 with a warning, None as NaN, True as 1)."""
    chain = jl.Chain(
        links=[jl.Link("a", 0.3, 1.0, (0.1, 0.0), 0.01)],
        muscles=[jl.Muscle("m", ("base", (0.0, 0.05)), ("a", (0.1, 0.0)))],
    )
    z = np.zeros((2, 1))
    kw = {"theta": z, "theta_dot": z, "theta_ddot": z, "muscle_forces": z}
    kw[argument] = COERCIONS[what][0]
    with pytest.raises(jl.InputError, match=rf"^{argument}: expected real numbers .*found {COERCIONS[what][1]}"):
        chain.inverse_dynamics(kw["theta"], kw["theta_dot"], kw["theta_ddot"], muscle_forces=kw["muscle_forces"])


def test_real_dtypes_are_converted_exactly() -> None:
    chain = jl.Chain(links=[jl.Link("a", 0.3, 1.0, (0.1, 0.0), 0.01)])
    theta = np.array([[0.5], [-1.0]])
    ref = chain.inverse_dynamics(theta, 0 * theta, 0 * theta).joint_torque
    for same in (theta.astype(np.float32), theta.astype(np.float16), [[0.5], [-1]]):
        got = chain.inverse_dynamics(same, 0 * theta, 0 * theta).joint_torque
        np.testing.assert_array_equal(got, chain.inverse_dynamics(np.asarray(same, np.float64), 0 * theta, 0 * theta).joint_torque)
    ints = chain.inverse_dynamics(np.array([[1], [0]], dtype=np.int32), 0 * theta, 0 * theta).joint_torque
    np.testing.assert_array_equal(ints, chain.inverse_dynamics(np.array([[1.0], [0.0]]), 0 * theta, 0 * theta).joint_torque)
    assert ref.shape == (2, 1)


def test_true_is_not_a_body_or_a_number() -> None:
    with pytest.raises(TypeError, match="Muscle.origin: expected a body name .* found bool"):
        jl.Muscle("m", (True, (0.0, 0.0)), (1, (0.1, 0.0)))
    with pytest.raises(TypeError, match="Contact.link: expected a body name .* found bool"):
        jl.Contact("c", True, (0.0, 0.0))
    with pytest.raises(TypeError, match="Link.length: expected a real number, found bool"):
        jl.Link("a", True, 1.0, (0.0, 0.0), 0.1)


# --- errors that name their argument ------------------------------------------------------------

def _two() -> jl.Chain:
    return jl.Chain([jl.Link("a", 1.0, 1.0, (0.5, 0.0), 0.1), jl.Link("b", 1.0, 1.0, (0.5, 0.0), 0.1)])


_Z = np.zeros((3, 2))
UNCLEAR = {
    "formulation=3": (lambda: _two().inverse_dynamics(_Z, _Z, _Z, formulation=3), TypeError,
                      "formulation: expected a str, found int"),
    "contributions=1": (lambda: _two().inverse_dynamics(_Z, _Z, _Z, contributions=1), TypeError,
                        "contributions: expected True or False, found int"),
    "Link(1, ...)": (lambda: jl.Link(1, 1.0, 1.0, (0.0, 0.0), 0.0), TypeError, "Link.name: expected a str, found int"),
    "Base mass='x'": (lambda: jl.Base("b", mass="x"), TypeError, "Base.mass: expected a real number, found str"),
    "lone surrogate": (lambda: jl.Link("\ud800", 1.0, 1.0, (0.0, 0.0), 0.0), jl.ModelError,
                       "Link.name: expected text (valid Unicode), found a str with an unpaired surrogate"),
    "to_json(indent=-1)": (lambda: _two().to_json(indent=-1), jl.InputError,
                           "indent: expected None or a whole number >= 0, found -1"),
    "3-number com in JSON": (
        lambda: jl.Chain.from_json('{"links":[{"name":"a","length":1,"mass":1,"com":[0,0,0],"inertia":0}]}'),
        jl.ModelError, "json: expected a point [x, y] of 2 numbers, found 3 numbers at line 1"),
    "body -1 in JSON": (
        lambda: jl.Chain.from_json('{"links":[{"name":"a","length":1,"mass":1,"com":[0,0],"inertia":0}],'
                                   '"contacts":[{"name":"c","link":-1}]}'),
        jl.ModelError, "json: expected a body name or a body index >= 0 (0 the base), found -1"),
    "coordinates=1": (lambda: _two().mass_matrix(_Z, coordinates=1), TypeError, "coordinates: expected a str, found int"),
    "on=2": (lambda: _two().inverse_dynamics(_Z, _Z, _Z).joint_force_in_link_frame(on=2), TypeError,
             "on: expected a str, found int"),
    "component=0": (lambda: _two().inverse_dynamics(_Z, _Z, _Z, contributions=True).contributions_table("b", 0),
                    TypeError, "component: expected a str, found int"),
    "exponent='x'": (lambda: _two().static_optimization(_Z, _Z, _Z, exponent="x"), TypeError,
                     "exponent: expected a real number, found str"),
    "exponent=10**400": (lambda: _two().static_optimization(_Z, _Z, _Z, exponent=10**400), jl.InputError,
                         "exponent: expected a real number, found an int too large for a float"),
    "indent=2**70": (lambda: _two().to_json(indent=2**70), jl.InputError,
                     "indent: expected None or a whole number >= 0 (at most 64 is used), found 1180591620717411303424"),
    "json with a surrogate": (lambda: jl.Chain.from_json("\ud800"), jl.ModelError,
                              "json: expected text (valid Unicode), found a str with an unpaired surrogate"),
    "json null": (lambda: jl.Chain.from_json("null"), jl.ModelError, "json: invalid type: null, expected a chain "
                  "description (an object with \"links\""),
    "1-number point": (
        lambda: jl.Chain.from_json('{"links":[{"name":"a","length":1,"mass":1,"com":[0],"inertia":0}]}'),
        jl.ModelError, "expected a point [x, y] of 2 numbers, found 1 number at line 1"),
}


@pytest.mark.parametrize("case", sorted(UNCLEAR))
def test_errors_name_the_argument_and_what_was_expected(case: str) -> None:
    call, kind, message = UNCLEAR[case]
    with pytest.raises(kind) as e:
        call()
    assert message in str(e.value)


def test_numpy_bools_and_strings_are_accepted_as_options() -> None:
    c = _two()
    th = np.random.default_rng(1).uniform(-1, 1, (4, 2))
    ref = c.inverse_dynamics(th, th, th, contributions=True, formulation="proximal")
    got = c.inverse_dynamics(th, th, th, contributions=np.True_, formulation=np.str_("proximal"))
    assert got.joint_torque_contributions.tobytes() == ref.joint_torque_contributions.tobytes()
    with pytest.raises(TypeError, match="contributions: expected True or False, found int"):
        c.inverse_dynamics(th, th, th, contributions=0)


def test_none_means_the_default_for_options() -> None:
    c = _two()
    rng = np.random.default_rng(0)
    th = rng.uniform(-1, 1, (4, 2))
    ref = c.inverse_dynamics(th, th, th)
    got = c.inverse_dynamics(th, th, th, formulation=None, contact_point_frame=None, contributions=None)
    assert got.joint_force.tobytes() == ref.joint_force.tobytes() and got.joint_torque_contributions is None


def test_a_long_name_list_is_capped_in_messages() -> None:
    n = 20_000
    c = jl.Chain([jl.Link(f"l{i}", 0.1, 1.0, (0.05, 0.0), 0.01) for i in range(n)])
    z = np.zeros((1, n))
    with pytest.raises(jl.InputError) as e:
        c.inverse_dynamics(z, z, z, contributions=True, joints=["zz"])
    text = str(e.value)
    assert '"l9", … (20000 in all)' in text and '"l10"' not in text and len(text) < 400


def test_an_input_that_another_threads_call_writes_into_is_named() -> None:
    import threading

    c, n = long_chain()
    N = 300_000
    theta = np.random.default_rng(4).uniform(-2, 2, (N, n))
    z = np.zeros_like(theta)
    tensions = np.full((N, 60), 10.0)
    out = np.full((N, n), np.nan)
    worker = threading.Thread(target=lambda: c.inverse_dynamics(theta, z, z, muscle_forces=tensions,
                                                                 outputs="joint_torque", out={"joint_torque": out},
                                                                 threads=1))
    worker.start()
    # Once the first sample is written, the first call holds out for writing until it returns.
    while worker.is_alive() and np.isnan(out[0, 0]):
        pass
    if not worker.is_alive():
        worker.join()
        pytest.skip("the first call ended before the second could start")
    with pytest.raises(jl.InputError) as e:
        # out as the angles of another call, while the first writes it.
        c.inverse_dynamics(out, z, z, muscle_forces=tensions, outputs="joint_torque", threads=1)
    alive = worker.is_alive()
    worker.join()
    assert str(e.value).startswith("theta: expected an array that no call is writing into"), str(e.value)
    assert alive or not np.isnan(out).any()

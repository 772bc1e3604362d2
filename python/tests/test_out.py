"""`out=`: outputs written into the caller's arrays.

The oracle for the values is the independent Newton-Euler solver of tests/_reference.py; the
same call without `out=` must give the same bits (the two only differ in who allocates).
"""

from __future__ import annotations

import numpy as np
import pytest

import jointload as jl
from _chains import build, random_samples, random_spec
from _reference import batch_loads

TAILS = {
    "joint_torque": ("n",),
    "joint_force": ("n", 2),
    "spanning_muscle_force": ("n", 2),
    "intersegmental_force": ("n", 2),
    "muscle_torque": ("n",),
    "residual_torque": ("n",),
    "force_residual": (2,),
    "com_acceleration": ("n", 2),
}


def shape_of(name: str, batch: tuple[int, ...], n: int) -> tuple[int, ...]:
    return batch + tuple(n if d == "n" else d for d in TAILS[name])


def case(seed: int, n_samples: int):
    rng = np.random.default_rng(seed)
    spec = random_spec(rng, 1 + seed % 6)
    chain = build(spec, rng)
    return spec, chain, random_samples(rng, spec, n_samples)


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("seed", range(4))
def test_out_arrays_receive_every_output_and_are_returned(seed: int, threads: int) -> None:
    spec, chain, s = case(seed, 1100)  # several chunks of 512 on two threads
    n = spec.n
    # Filled with a value no output takes, so that an element left unwritten shows.
    bufs = {name: np.full(shape_of(name, (1100,), n), 7.25e300) for name in jl.OUTPUTS}
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, threads=threads, out=bufs, **s.kwargs())
    fresh = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, threads=threads, **s.kwargs())
    ref = batch_loads(
        spec, s.theta, s.theta_dot, s.theta_ddot, s.muscle_forces, s.contact_forces, s.contact_moments,
        s.base_acceleration,
    )
    for name in jl.OUTPUTS:
        got = getattr(res, name)
        assert got is bufs[name], name
        assert got.flags.writeable, name  # the caller's array stays the caller's
        assert got.tobytes() == getattr(fresh, name).tobytes(), name
        scale = max(1.0, float(np.max(np.abs(ref[name]))))
        assert float(np.max(np.abs(got - ref[name]))) <= 1e-10 * scale, name
    # Methods of the result work on the caller's arrays too.
    assert res.joint_force_in_link_frame().tobytes() == fresh.joint_force_in_link_frame().tobytes()


def test_out_with_a_subset_batch_shapes_and_reuse() -> None:
    spec, chain, s = case(5, 24)
    n = spec.n
    batch = (2, 3, 4)
    th, td, tdd = (x.reshape(batch + (n,)) for x in (s.theta, s.theta_dot, s.theta_ddot))
    tau = np.empty(batch + (n,))
    phi = np.empty(batch + (n, 2))
    outs = ("joint_torque", "joint_force", "com_acceleration")
    res = chain.inverse_dynamics(th, td, tdd, outputs=outs, out={"joint_torque": tau, "joint_force": phi})
    assert res.joint_torque is tau and res.joint_force is phi
    # The output not given an array is allocated as usual, read-only; the others are None.
    assert res.com_acceleration is not None and not res.com_acceleration.flags.writeable
    assert res.muscle_torque is None
    fresh = chain.inverse_dynamics(th, td, tdd, outputs=outs)
    assert tau.tobytes() == fresh.joint_torque.tobytes() and phi.tobytes() == fresh.joint_force.tobytes()
    # Reused for a second batch: overwritten in full.
    res2 = chain.inverse_dynamics(th[::-1].copy(), td, tdd, outputs=outs, out={"joint_torque": tau, "joint_force": phi})
    assert tau.tobytes() == chain.inverse_dynamics(th[::-1].copy(), td, tdd).joint_torque.tobytes()
    assert res2.joint_torque is tau
    # An empty batch is fine with empty arrays.
    z = np.zeros((0, n))
    assert chain.inverse_dynamics(z, z, z, out={"joint_torque": np.empty((0, n))}).joint_torque.shape == (0, n)


def test_out_argument_errors_name_the_array_and_what_was_wrong() -> None:
    spec, chain, s = case(2, 6)
    n = spec.n
    th, td, tdd = s.theta, s.theta_dot, s.theta_ddot
    ok = np.empty((6, n))

    def bad(out, **kw):
        return chain.inverse_dynamics(th, td, tdd, out=out, **kw)

    with pytest.raises(TypeError, match=r"^out: expected None or a dict"):
        bad([ok])
    with pytest.raises(TypeError, match=r"^out: expected output names \(str\) as keys"):
        bad({1: ok})
    with pytest.raises(jl.InputError, match=r'^out: expected keys among "joint_torque", .*found "torque"'):
        bad({"torque": ok})
    with pytest.raises(jl.InputError, match=r'^out: expected keys among the outputs computed .*found "joint_torque", which outputs= leaves out'):
        bad({"joint_torque": ok}, outputs=("joint_force",))
    with pytest.raises(jl.ShapeError, match=r'^out\["joint_torque"\]: expected shape \(6, %d\).*found shape \(6, %d\)' % (n, n + 1)):
        bad({"joint_torque": np.empty((6, n + 1))})
    with pytest.raises(jl.ShapeError, match=r'^out\["joint_force"\]: expected shape \(6, %d, 2\)' % n):
        bad({"joint_force": ok})
    with pytest.raises(jl.InputError, match=r'^out\["joint_torque"\]: expected a numpy.ndarray of dtype float64.*float32'):
        bad({"joint_torque": ok.astype(np.float32)})
    with pytest.raises(TypeError, match=r'^out\["joint_torque"\]: expected a numpy.ndarray of dtype float64, found list'):
        bad({"joint_torque": ok.tolist()})
    # The same number of values in another shape is still the wrong shape.
    with pytest.raises(jl.ShapeError, match=r'^out\["joint_torque"\]: expected shape \(6, %d\)' % n):
        bad({"joint_torque": np.empty((n, 6))})
    with pytest.raises(jl.ShapeError, match=r'^out\["joint_torque"\]: expected shape \(6, %d\)' % n):
        bad({"joint_torque": np.empty(6 * n)})
    with pytest.raises(jl.InputError, match=r'^out\["joint_torque"\]: expected a numpy.ndarray of dtype float64 \(native byte order\)'):
        bad({"joint_torque": np.empty((6, n), dtype=">f8")})
    if n > 1:
        with pytest.raises(jl.InputError, match=r'^out\["joint_torque"\]: .*found one that is not C-contiguous'):
            bad({"joint_torque": np.empty((n, 6)).T})
    frozen = np.empty((6, n))
    frozen.flags.writeable = False
    with pytest.raises(jl.InputError, match=r'^out\["joint_torque"\]: .*found one that is read-only'):
        bad({"joint_torque": frozen})
    # Sharing memory with an input or with another output.
    with pytest.raises(jl.InputError, match=r'^out\["joint_torque"\]: expected an array that shares no memory with the inputs or the other outputs, found one that overlaps theta_dot$'):
        bad({"joint_torque": td})
    # Views of one buffer: disjoint ones are fine, overlapping ones are not.
    pool = np.empty((3, 6, n, 2))
    res = bad({"joint_force": pool[0], "intersegmental_force": pool[2]})
    assert res.joint_force.base is pool and np.array_equal(pool[0], res.joint_force)
    flat = np.empty(2 * 6 * n * 2)
    with pytest.raises(jl.InputError, match=r'found one that overlaps out\["joint_force"\]$'):
        bad({"joint_force": flat[: 6 * n * 2].reshape(6, n, 2), "intersegmental_force": flat[2 : 2 + 6 * n * 2].reshape(6, n, 2)})
    both = np.empty((6, n, 2))
    with pytest.raises(jl.InputError, match=r'^out\["intersegmental_force"\]: .*found one that overlaps out\["joint_force"\]$'):
        bad({"joint_force": both, "intersegmental_force": both})
    # A call rejected while its arguments are checked writes nothing.
    before = ok.copy()
    with pytest.raises(jl.ShapeError):
        chain.inverse_dynamics(th, td, tdd[:, :0], out={"joint_torque": ok})
    assert ok.tobytes() == before.tobytes()


def test_nan_in_one_sample_with_out() -> None:
    spec, chain, s = case(3, 9)
    n = spec.n
    th = s.theta.copy()
    th[4, 0] = np.nan
    tau = np.zeros((9, n))
    chain.inverse_dynamics(th, s.theta_dot, s.theta_ddot, out={"joint_torque": tau}, **s.kwargs())
    assert np.isnan(tau[4]).all()
    clean = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **s.kwargs()).joint_torque
    keep = np.arange(9) != 4
    assert tau[keep].tobytes() == clean[keep].tobytes()


def test_a_result_of_out_refers_to_theta_and_one_without_copies_it() -> None:
    spec, chain, s = case(4, 7)
    n = spec.n
    th = s.theta.copy()
    tau = np.empty((7, n))
    phi = np.empty((7, n, 2))
    viewed = chain.inverse_dynamics(th, s.theta_dot, s.theta_ddot, out={"joint_force": phi}, **s.kwargs())
    copied = chain.inverse_dynamics(th, s.theta_dot, s.theta_ddot, **s.kwargs())
    # Only joint_torque given: the result's joint_force is its own, and so is its theta.
    own = chain.inverse_dynamics(th, s.theta_dot, s.theta_ddot, out={"joint_torque": tau}, **s.kwargs())
    before = viewed.joint_force_in_link_frame().copy()
    assert before.tobytes() == copied.joint_force_in_link_frame().tobytes()
    # The oracle of the rotation: (compression, shear) of -F on link k, in its frame at theta_k.
    def resolve(theta: np.ndarray, force: np.ndarray) -> np.ndarray:
        u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        w = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
        f = -force
        return np.stack([(f * u).sum(-1), (f * w).sum(-1)], axis=-1)
    th += 0.5  # in place, after the call
    after = viewed.joint_force_in_link_frame()
    np.testing.assert_allclose(after, resolve(th, viewed.joint_force), rtol=0, atol=1e-9)
    assert copied.joint_force_in_link_frame().tobytes() == before.tobytes()
    assert own.joint_force_in_link_frame().tobytes() == before.tobytes()
    # numpy refuses to resize a theta the result holds in place.
    flat = np.zeros((7, n))
    held = chain.inverse_dynamics(flat, s.theta_dot, s.theta_ddot, out={"joint_force": phi})
    with pytest.raises(ValueError, match="reference"):
        flat.resize((8, n))
    assert held.joint_force_in_link_frame().shape == (7, n, 2)


def test_out_with_contributions_and_the_proximal_formulation() -> None:
    spec, chain, s = case(1, 600)
    n = spec.n
    for formulation in ("distal", "proximal"):
        tau = np.full((600, n), 7.25e300)
        phi = np.full((600, n, 2), 7.25e300)
        kw = dict(formulation=formulation, contributions=True, **s.kwargs())
        res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, out={"joint_torque": tau, "joint_force": phi}, **kw)
        fresh = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, **kw)
        assert res.joint_torque is tau and res.joint_force is phi
        for name in jl.OUTPUTS + ("joint_torque_contributions", "joint_force_contributions", "muscle_torque_contributions"):
            assert getattr(res, name).tobytes() == getattr(fresh, name).tobytes(), (formulation, name)
        assert res.joint_force_contributions_in_link_frame().tobytes() == fresh.joint_force_contributions_in_link_frame().tobytes()
    # With contributions the result keeps its own theta: changing the caller's does not matter.
    th = s.theta.copy()
    res = chain.inverse_dynamics(th, s.theta_dot, s.theta_ddot, out={"joint_force": phi}, contributions=True, **s.kwargs())
    before = res.joint_force_contributions_in_link_frame().copy()
    th += 1.0
    assert res.joint_force_contributions_in_link_frame().tobytes() == before.tobytes()


def test_an_out_array_resized_since_the_call_is_a_shape_error() -> None:
    spec, chain, s = case(2, 5)
    n = spec.n
    tau = np.empty((5, n))
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, out={"joint_torque": tau}, contributions=True, **s.kwargs())
    assert res.contributions_table(1, "torque").shape[0] == 5
    tau.resize((9, n), refcheck=False)  # the caller's array, grown in place behind the result's back
    with pytest.raises(jl.ShapeError, match=r"^joint_torque: expected the %d contiguous values this result was computed with, found %d values" % (5 * n, 9 * n)):
        res.contributions_table(1, "torque")


def test_a_call_failing_on_coincident_attachments_has_written_the_batch() -> None:
    # The origin on link 1 at (0.3, 0) and the insertion at link 2's origin: they coincide.
    chain = jl.Chain(
        [jl.Link("a", length=0.3, mass=1.0, com=(0.1, 0.0), inertia=0.01), jl.Link("b", length=0.3, mass=1.0, com=(0.1, 0.0), inertia=0.01)],
        muscles=[jl.Muscle("short", origin=("a", (0.3, 0.0)), insertion=("b", (0.0, 0.0)))],
    )
    theta = np.array([[0.1, 0.2], [0.5, -0.4], [1.0, 0.3]])
    bufs = {"joint_force": np.full((3, 2, 2), 7.25e300), "muscle_torque": np.full((3, 2), 7.25e300)}
    with pytest.raises(jl.InputError, match="coincident"):
        chain.inverse_dynamics(theta, theta, theta, muscle_forces=[[10.0], [0.0], [5.0]], out=bufs)
    # The muscle adds nothing where it has no line of action: as if its tension were zero.
    expected = chain.inverse_dynamics(theta, theta, theta, muscle_forces=[[0.0], [0.0], [0.0]])
    for name, buf in bufs.items():
        assert buf.tobytes() == getattr(expected, name).tobytes(), name


@pytest.mark.parametrize("name", jl.OUTPUTS)
def test_every_output_name_is_accepted_and_named_in_errors(name: str) -> None:
    spec, chain, s = case(3, 4)
    n = spec.n
    good = np.empty(shape_of(name, (4,), n))
    res = chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, out={name: good}, **s.kwargs())
    assert getattr(res, name) is good
    with pytest.raises(jl.ShapeError, match=r'^out\["%s"\]: expected shape' % name):
        chain.inverse_dynamics(s.theta, s.theta_dot, s.theta_ddot, out={name: np.empty((5,) + good.shape[1:])}, **s.kwargs())
    # An out= array overlapping theta: both views of one buffer.
    buf = np.zeros(4 * n + good.size)
    theta = buf[: 4 * n].reshape(4, n)
    theta[...] = s.theta
    clash = buf[4 * n - 1 : 4 * n - 1 + good.size].reshape(good.shape)
    with pytest.raises(jl.InputError, match=r'^out\["%s"\]: expected an array that shares no memory .*overlaps theta$' % name):
        chain.inverse_dynamics(theta, s.theta_dot, s.theta_ddot, out={name: clash}, **s.kwargs())

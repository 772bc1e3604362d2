"""Random chains and per-sample inputs for the tests, as plain data and as jointload chains."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import jointload as jl

# The inverse-dynamics outputs, in the package's order, spelled out here rather than read from the package.
OUTPUTS = (
    "joint_torque",
    "joint_force",
    "spanning_muscle_force",
    "intersegmental_force",
    "muscle_torque",
    "residual_torque",
    "force_residual",
    "com_acceleration",
)


@dataclass
class Spec:
    """A chain as plain numbers: the oracle's view, independent of the bindings."""

    lengths: np.ndarray  # (n,)
    masses: np.ndarray  # (n,)
    coms: np.ndarray  # (n, 2) link frame
    inertias: np.ndarray  # (n,)
    base_mass: float
    base_com: tuple[float, float]
    # (body_a, point_a, body_b, point_b), bodies 0..n (0 the base), points in the body frame.
    muscles: list[tuple[int, tuple[float, float], int, tuple[float, float]]]
    # (body, default point) per contact.
    contacts: list[tuple[int, tuple[float, float]]]
    gravity: tuple[float, float]
    names: list[str] = field(default_factory=list)  # base first, then the links

    @property
    def n(self) -> int:
        return len(self.lengths)


def random_spec(rng: np.random.Generator, n: int, n_muscles: int | None = None, n_contacts: int | None = None) -> Spec:
    lengths = rng.uniform(0.1, 0.7, n)
    masses = rng.uniform(0.3, 12.0, n)
    # Non-slender links: centres of mass off the link axis, any inertia (including zero).
    coms = np.column_stack([rng.uniform(-0.2, 0.6, n) * lengths, rng.uniform(-0.15, 0.15, n)])
    inertias = rng.uniform(0.0, 0.6, n)
    if n > 1:
        inertias[rng.integers(n)] = 0.0
    m = int(rng.integers(0, 7)) if n_muscles is None else n_muscles
    muscles = []
    for i in range(m):
        p = int(rng.integers(0, n)) if i > 0 else 0  # the first muscle is always base-attached
        d = int(rng.integers(p + 1, n + 1))
        pa = tuple(rng.uniform(-0.15, 0.15, 2))
        pb = tuple(rng.uniform(-0.15, 0.15, 2) + [rng.uniform(0.0, 0.7), 0.0])
        if rng.random() < 0.5:
            muscles.append((p, pa, d, pb))
        else:
            muscles.append((d, pb, p, pa))
    c = int(rng.integers(1, 7)) if n_contacts is None else n_contacts
    contacts = []
    for i in range(c):
        body = 0 if i == 0 else int(rng.integers(0, n + 1))  # the first contact is on the base
        contacts.append((body, tuple(rng.uniform(-0.3, 0.8, 2))))
    gravity = (0.0, -9.81) if rng.random() < 0.5 else tuple(rng.uniform(-12.0, 12.0, 2))
    names = ["pelvis"] + [f"link{i + 1}" for i in range(n)]
    return Spec(
        lengths=lengths,
        masses=masses,
        coms=coms,
        inertias=inertias,
        base_mass=float(rng.uniform(0.0, 20.0)),
        base_com=tuple(rng.uniform(-0.3, 0.3, 2)),
        muscles=muscles,
        contacts=contacts,
        gravity=gravity,
        names=names,
    )


def build(spec: Spec, rng: np.random.Generator | None = None) -> jl.Chain:
    """The jointload chain of a spec; bodies referred to by name or index at random."""
    rng = rng or np.random.default_rng(0)

    def ref(b: int) -> str | int:
        return spec.names[b] if rng.random() < 0.5 else b

    return jl.Chain(
        links=[
            jl.Link(spec.names[i + 1], float(spec.lengths[i]), float(spec.masses[i]), spec.coms[i], spec.inertias[i])
            for i in range(spec.n)
        ],
        base=jl.Base(spec.names[0], mass=spec.base_mass, com=spec.base_com),
        muscles=[
            jl.Muscle(f"muscle{j}", origin=(ref(a), pa), insertion=(ref(b), pb))
            for j, (a, pa, b, pb) in enumerate(spec.muscles)
        ],
        contacts=[jl.Contact(f"contact{j}", link=ref(b), point=p) for j, (b, p) in enumerate(spec.contacts)],
        gravity=spec.gravity,
    )


@dataclass
class Samples:
    theta: np.ndarray  # (N, n)
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    muscle_forces: np.ndarray  # (N, M)
    contact_forces: np.ndarray  # (N, C, 2)
    contact_moments: np.ndarray  # (N, C)
    base_acceleration: np.ndarray  # (N, 2)
    contact_points: np.ndarray | None = None  # (N, C, 2), frame given separately

    def kwargs(self) -> dict:
        return dict(
            muscle_forces=self.muscle_forces,
            contact_forces=self.contact_forces,
            contact_moments=self.contact_moments,
            base_acceleration=self.base_acceleration,
        )


def random_samples(rng: np.random.Generator, spec: Spec, n_samples: int) -> Samples:
    n, m, c = spec.n, len(spec.muscles), len(spec.contacts)
    tensions = rng.uniform(0.0, 800.0, (n_samples, m))
    tensions[rng.random((n_samples, m)) < 0.2] = 0.0
    return Samples(
        theta=rng.uniform(-np.pi, np.pi, (n_samples, n)),
        theta_dot=rng.uniform(-6.0, 6.0, (n_samples, n)),
        theta_ddot=rng.uniform(-30.0, 30.0, (n_samples, n)),
        muscle_forces=tensions,
        contact_forces=rng.uniform(-300.0, 300.0, (n_samples, c, 2)),
        contact_moments=rng.uniform(-15.0, 15.0, (n_samples, c)),
        base_acceleration=rng.uniform(-6.0, 6.0, (n_samples, 2)),
    )


def named_leg() -> jl.Chain:
    """A three-link leg whose joints (hip, knee, ankle) are named apart from its links, so that a
    label taken from the wrong list shows, with a maximum force per muscle and three contacts."""
    return jl.Chain(
        links=[
            jl.Link("thigh", length=0.451, mass=6.85, com=(0.195, 0.0), inertia=0.145, joint="hip"),
            jl.Link("shank", length=0.406, mass=2.86, com=(0.176, 0.01), inertia=0.043, joint="knee"),
            jl.Link("foot", length=0.162, mass=1.00, com=(0.05, 0.02), inertia=0.020, joint="ankle"),
        ],
        base=jl.Base("pelvis", mass=10.0, com=(0.0, 0.1)),
        muscles=[
            jl.Muscle("rectus_femoris", ("pelvis", (0.03, 0.05)), ("shank", (0.06, 0.03)), max_force=1200.0),
            jl.Muscle("gastrocnemius", (1, (0.40, -0.03)), (3, (-0.05, 0.0)), max_force=1500.0),
            jl.Muscle("soleus", ("shank", (0.1, -0.02)), ("foot", (-0.04, 0.01)), max_force=3000.0),
        ],
        contacts=[
            jl.Contact("ground", link="foot", point=(0.1, 0.0)),
            jl.Contact("seat", link=0),
            jl.Contact("brace", link="shank", point=(0.2, 0.03)),
        ],
    )


def leg_inputs(rng: np.random.Generator, batch: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Every per-sample input of a three-link, three-muscle, three-contact chain (`named_leg`, or
    any chain of those sizes), of batch shape `batch`; contact points in either frame."""
    return dict(
        theta=rng.uniform(-3, 3, batch + (3,)),
        theta_dot=rng.uniform(-5, 5, batch + (3,)),
        theta_ddot=rng.uniform(-20, 20, batch + (3,)),
        muscle_forces=rng.uniform(0, 500, batch + (3,)),
        contact_forces=rng.uniform(-300, 300, batch + (3, 2)),
        contact_points=rng.uniform(-0.2, 0.4, batch + (3, 2)),
        contact_moments=rng.uniform(-5, 5, batch + (3,)),
        base_acceleration=rng.uniform(-3, 3, batch + (2,)),
    )

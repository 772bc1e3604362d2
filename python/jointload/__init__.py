"""jointload: closed-form joint torques and joint reaction forces of planar n-link chains.

The method is Biscarini, A. (2021), *Non-Slender n-Link Chain Driven by Single-Joint and
Multi-Joint Muscle Actuators: Closed-Form Dynamic Equations and Joint Reaction Forces*,
Appl. Sci. 11, 6860, https://doi.org/10.3390/app11156860.

Conventions (SI units, radians):

* World frame: X horizontal, Y up, counter-clockwise positive; its origin is joint 1 (J_1).
* Bodies: 0 is the base, 1..n the links from the base outward. Joint k joins body k-1 and
  link k at J_k and is stored at index k-1 of every output. Where a body is given by index,
  0 is the base and i is link i.
* theta_i is the *absolute* angle of link i from the world X axis. Link i's frame has its
  origin at J_i and its x axis toward J_(i+1); points on a link are given in its frame, points
  on the base in the world frame.
* joint_force[..., k-1, :] is the force on body k-1 exerted by link k at J_k (world frame),
  including the spanning muscles' share; the force on link k is its negative.

Example::

    import numpy as np
    import jointload as jl

    chain = jl.Chain(
        links=[jl.Link("upper_arm", length=0.30, mass=2.0, com=(0.13, 0.0), inertia=0.015),
               jl.Link("forearm", length=0.27, mass=1.5, com=(0.12, 0.0), inertia=0.010)],
        muscles=[jl.Muscle("biceps", origin=("base", (0.0, 0.02)), insertion=("forearm", (0.04, 0.01)))],
    )
    theta = np.array([[0.1, 0.9], [-0.2, 0.5]])
    res = chain.inverse_dynamics(theta, np.zeros_like(theta), np.zeros_like(theta),
                                 muscle_forces=[[150.0], [120.0]])
    res.joint_torque            # (2, 2), N m
    res.joint_force_in_link_frame(on="distal")   # (2, 2, 2): compression, shear

Unique contributions: ``contributions=True`` also returns each source's exact share of the
joint loads (``res.sources``; ``res.joint_torque_contributions`` (..., J, S),
``res.joint_force_contributions`` (..., J, S, 2), ``res.muscle_torque_contributions``
(..., J, M), ``res.joint_force_contributions_in_link_frame()``), ``res.contributions_table(
joint, component)`` tabulates one joint output by source (pandas if installed), and
``jointload.plot_contributions`` plots it (matplotlib: the ``plot`` extra)::

    res = chain.inverse_dynamics(theta, np.zeros_like(theta), np.zeros_like(theta),
                                 muscle_forces=[[150.0], [120.0]], contributions=True)
    res.contributions_table("forearm", "shear")   # elbow shear on the forearm, by source

Induced loads: ``chain.induced(theta, theta_dot, ..., constraints=["ground"])`` splits the
accelerations, the joint forces and the reactions of contacts held fixed among the sources
through the mass matrix, so that a muscle loads the joints it does not span (``Induced``:
``theta_ddot_contributions``, ``joint_force_contributions``, ``constraint_force_contributions``,
``contributions_table``; ``plot_contributions`` draws it too).

Muscle forces by static optimisation: ``chain.static_optimization(theta, theta_dot, theta_ddot,
...)`` estimates the tensions that meet the joint torques at the least activation cost (the
muscles' ``max_force``), and ``inverse_dynamics(..., muscle_forces=so.muscle_forces)`` gives the
joint reaction forces from them.

``outputs=("joint_torque", "joint_force")`` computes only those outputs (faster for large
batches); the others are None.

Labelled arrays and dask: ``jointload.xarray`` runs the same methods over ``xarray.DataArray``
inputs with named dimensions, dask-backed ones chunk by chunk (the ``xarray`` and ``dask``
extras; imported on first use of ``jl.xarray``, never by ``import jointload``). Chains and
results pickle, so they travel to and from dask workers.
"""

from typing import TYPE_CHECKING, Any

from jointload._jointload import (
    CONTRIBUTION_OUTPUTS,
    MAX_THREADS,
    OUTPUT_SPECS,
    OUTPUTS,
    STATUS,
    Base,
    Chain,
    Contact,
    ForwardDynamics,
    Induced,
    InputError,
    InverseDynamics,
    JointloadError,
    Link,
    ModelError,
    Muscle,
    ShapeError,
    StaticOptimization,
    __version__,
    polar,
)
from jointload.plot import plot_contributions


def _document_outputs() -> None:
    """InverseDynamics computes its outputs' arrays on first use; give each output a property
    with its meaning, shape and unit, so that help() and editors show them."""
    def output(name: str) -> property:
        dims, unit, doc = OUTPUT_SPECS[name]
        shape = "(..., " + ", ".join(dims) + ")"
        text = f"{shape}, {unit}: {doc} None when not computed (see outputs= and contributions=)."
        return property(lambda self: InverseDynamics._output(self, name), doc=text)

    for name in OUTPUTS + CONTRIBUTION_OUTPUTS:
        setattr(InverseDynamics, name, output(name))


def _no_ordering() -> None:
    """The model classes compare for equality only; drop the order comparisons the native
    equality slot brings along (they could only raise TypeError), so that help() does not list
    them. Ordering still raises TypeError, as for any unordered type."""
    for cls in (Chain, Link, Base, Muscle, Contact):
        for name in ("__lt__", "__le__", "__gt__", "__ge__"):
            if name in vars(cls):
                delattr(cls, name)


_document_outputs()
_no_ordering()
from jointload import anthropometry  # noqa: E402  (it builds Links: after the core types)
from jointload import io, kinematics, models, signal  # noqa: E402
from jointload.analysis import Analysis, analyze  # noqa: E402

if TYPE_CHECKING:
    from jointload import xarray


def __getattr__(name: str) -> Any:
    # `jointload.xarray` needs xarray, an optional dependency: it is imported on first use
    # (an ImportError naming the extra to install when xarray is missing).
    if name == "xarray":
        import importlib

        return importlib.import_module("jointload.xarray")
    raise AttributeError(f"module 'jointload' has no attribute {name!r}")

__all__ = [
    "Analysis",
    "CONTRIBUTION_OUTPUTS",
    "MAX_THREADS",
    "OUTPUT_SPECS",
    "OUTPUTS",
    "STATUS",
    "Base",
    "Chain",
    "Contact",
    "ForwardDynamics",
    "Induced",
    "InputError",
    "InverseDynamics",
    "JointloadError",
    "Link",
    "ModelError",
    "Muscle",
    "ShapeError",
    "StaticOptimization",
    "__version__",
    "analyze",
    "anthropometry",
    "io",
    "kinematics",
    "models",
    "plot_contributions",
    "polar",
    "signal",
]

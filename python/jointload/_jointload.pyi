# Hand-kept stub of the native module `jointload._jointload` (crates/jointload-py).
# Checked against the built module by `python -m mypy.stubtest jointload._jointload`.
# An option given as None means its default (as the signatures' defaults show), so that a
# caller can pass its own optional arguments through.
from typing import Any, Iterable, Literal, Mapping, SupportsFloat, SupportsIndex, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Base",
    "Chain",
    "Contact",
    "ForwardDynamics",
    "Induced",
    "InputError",
    "InverseDynamics",
    "JointloadError",
    "Link",
    "MAX_THREADS",
    "ModelError",
    "Muscle",
    "OUTPUTS",
    "OUTPUT_SPECS",
    "CONTRIBUTION_OUTPUTS",
    "STATUS",
    "ShapeError",
    "StaticOptimization",
    "__version__",
    "polar",
]

__version__: str
MAX_THREADS: int
# The names accepted by `Chain.inverse_dynamics(outputs=...)`, in the registry's order.
OUTPUTS: tuple[str, ...]
# The per-source outputs of `Chain.inverse_dynamics(contributions=True)`.
CONTRIBUTION_OUTPUTS: tuple[str, ...]
# The core's output registry: name -> (per-sample axes, unit, description).
OUTPUT_SPECS: dict[str, tuple[tuple[str, ...], str, str]]
# The status names of `StaticOptimization.status`, in the order of their codes.
STATUS: tuple[str, ...]

class JointloadError(ValueError):
    """Base class of every jointload error; a subclass of ValueError."""

class ModelError(JointloadError):
    """The chain is not a valid model for what is asked: a bad description (raised when the chain is built), a mass matrix that is singular (raised by mass_matrix, forward_dynamics and induced), or constraints that leave no freedom or are redundant (induced)."""

class ShapeError(JointloadError):
    """An input array has the wrong shape."""

class InputError(JointloadError):
    """An input has a value outside its domain."""

# A body by name, or by index: 0 is the base, i is link i.
_Body = str | int
_Point = Iterable[SupportsFloat]
_Float = SupportsFloat | SupportsIndex
_Array = NDArray[np.float64]
_Output = Literal[
    "joint_torque",
    "joint_force",
    "spanning_muscle_force",
    "intersegmental_force",
    "muscle_torque",
    "residual_torque",
    "force_residual",
    "com_acceleration",
]
_Component = Literal["torque", "force_x", "force_y", "compression", "shear", "muscle_torque"]
_ForceComponent = Literal["force_x", "force_y", "compression", "shear"]

def polar(r: float, angle: float) -> tuple[float, float]:
    """(r cos(angle), r sin(angle)): a point in polar form in a link frame."""

@final
class Link:
    def __new__(
        cls, name: str, length: _Float, mass: _Float, com: _Point, inertia: _Float, joint: str | None = None
    ) -> Link: ...
    @property
    def name(self) -> str: ...
    @property
    def joint(self) -> str | None: ...
    @property
    def length(self) -> float: ...
    @property
    def mass(self) -> float: ...
    @property
    def com(self) -> tuple[float, float]: ...
    @property
    def inertia(self) -> float: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class Base:
    def __new__(cls, name: str, mass: float = 0.0, com: _Point = (0.0, 0.0)) -> Base: ...
    @property
    def name(self) -> str: ...
    @property
    def mass(self) -> float: ...
    @property
    def com(self) -> tuple[float, float]: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class Muscle:
    def __new__(
        cls, name: str, origin: tuple[_Body, _Point], insertion: tuple[_Body, _Point], max_force: _Float | None = None
    ) -> Muscle: ...
    @property
    def name(self) -> str: ...
    @property
    def max_force(self) -> float | None: ...
    @property
    def origin(self) -> tuple[_Body, tuple[float, float]]: ...
    @property
    def insertion(self) -> tuple[_Body, tuple[float, float]]: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class Contact:
    def __new__(cls, name: str, link: _Body, point: _Point = (0.0, 0.0)) -> Contact: ...
    @property
    def name(self) -> str: ...
    @property
    def link(self) -> _Body: ...
    @property
    def point(self) -> tuple[float, float]: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class Chain:
    def __new__(
        cls,
        links: Iterable[Link],
        base: Base | None = None,
        muscles: Iterable[Muscle] = (),
        contacts: Iterable[Contact] = (),
        gravity: _Point | None = (0.0, -9.81),
        metadata: Mapping[str, str] | None = None,
    ) -> Chain: ...
    @property
    def n_links(self) -> int: ...
    @property
    def n_muscles(self) -> int: ...
    @property
    def n_contacts(self) -> int: ...
    @property
    def link_names(self) -> tuple[str, ...]: ...
    @property
    def joint_names(self) -> tuple[str, ...]: ...
    @property
    def base_name(self) -> str: ...
    @property
    def muscle_names(self) -> tuple[str, ...]: ...
    @property
    def contact_names(self) -> tuple[str, ...]: ...
    @property
    def gravity(self) -> tuple[float, float]: ...
    @property
    def metadata(self) -> dict[str, str]: ...
    @property
    def links(self) -> tuple[Link, ...]: ...
    @property
    def base(self) -> Base: ...
    @property
    def muscles(self) -> tuple[Muscle, ...]: ...
    @property
    def contacts(self) -> tuple[Contact, ...]: ...
    def spanned_joints(self, muscle: str | int) -> tuple[int, ...]: ...
    def to_json(self, indent: int | None = None) -> str: ...
    @classmethod
    def from_json(cls, s: str) -> Chain: ...
    def inverse_dynamics(
        self,
        theta: ArrayLike,
        theta_dot: ArrayLike,
        theta_ddot: ArrayLike,
        *,
        muscle_forces: ArrayLike | None = None,
        contact_forces: ArrayLike | None = None,
        contact_points: ArrayLike | None = None,
        contact_point_frame: Literal["link", "world"] | None = "link",
        contact_moments: ArrayLike | None = None,
        base_acceleration: ArrayLike | None = None,
        formulation: Literal["distal", "proximal"] | None = "distal",
        contributions: bool | None = False,
        joints: int | str | Iterable[int | str] | None = None,
        outputs: _Output | Iterable[_Output] | None = None,
        out: Mapping[_Output, NDArray[np.float64]] | None = None,
        threads: int | None = None,
    ) -> InverseDynamics: ...
    def mass_matrix(
        self,
        theta: ArrayLike,
        coordinates: Literal["absolute", "relative"] | None = "absolute",
        *,
        threads: int | None = None,
    ) -> _Array: ...
    def moment_arms(self, theta: ArrayLike, *, threads: int | None = None) -> _Array: ...
    def forward_dynamics(
        self,
        theta: ArrayLike,
        theta_dot: ArrayLike,
        joint_torque: ArrayLike | None = None,
        *,
        muscle_forces: ArrayLike | None = None,
        contact_forces: ArrayLike | None = None,
        contact_points: ArrayLike | None = None,
        contact_point_frame: Literal["link", "world"] | None = "link",
        contact_moments: ArrayLike | None = None,
        base_acceleration: ArrayLike | None = None,
        threads: int | None = None,
    ) -> ForwardDynamics: ...
    def induced(
        self,
        theta: ArrayLike,
        theta_dot: ArrayLike,
        joint_torque: ArrayLike | None = None,
        *,
        muscle_forces: ArrayLike | None = None,
        contact_forces: ArrayLike | None = None,
        contact_points: ArrayLike | None = None,
        contact_point_frame: Literal["link", "world"] | None = "link",
        contact_moments: ArrayLike | None = None,
        base_acceleration: ArrayLike | None = None,
        constraints: str | Iterable[str] | None = None,
        joints: int | str | Iterable[int | str] | None = None,
        threads: int | None = None,
    ) -> Induced: ...
    def static_optimization(
        self,
        theta: ArrayLike,
        theta_dot: ArrayLike,
        theta_ddot: ArrayLike,
        *,
        contact_forces: ArrayLike | None = None,
        contact_points: ArrayLike | None = None,
        contact_point_frame: Literal["link", "world"] | None = "link",
        contact_moments: ArrayLike | None = None,
        base_acceleration: ArrayLike | None = None,
        max_forces: ArrayLike | None = None,
        exponent: float | None = 2.0,
        weights: ArrayLike | None = None,
        reserves: ArrayLike | None = None,
        moment_arms: ArrayLike | None = None,
        joints: int | str | Iterable[int | str] | None = None,
        threads: int | None = None,
        out: Mapping[Literal["muscle_forces", "activation", "reserve_torque", "joint_torque", "objective"], NDArray[np.float64]]
        | None = None,
    ) -> StaticOptimization: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class InverseDynamics:
    # The outputs are read-only properties (jointload's __init__ documents each from the output
    # registry; `_output` serves them); the test suite checks that this list and `OUTPUTS` name
    # the same outputs. Each is None when `outputs=` left it out, and the caller's own array
    # when given in `out=`. They are typed as arrays, as every call without `outputs=` returns
    # them all.
    @property
    def joint_torque(self) -> _Array: ...
    @property
    def joint_force(self) -> _Array: ...
    @property
    def spanning_muscle_force(self) -> _Array: ...
    @property
    def intersegmental_force(self) -> _Array: ...
    @property
    def muscle_torque(self) -> _Array: ...
    @property
    def residual_torque(self) -> _Array: ...
    @property
    def force_residual(self) -> _Array: ...
    @property
    def com_acceleration(self) -> _Array: ...
    # None unless computed with contributions=True.
    @property
    def joint_torque_contributions(self) -> _Array | None: ...
    @property
    def joint_force_contributions(self) -> _Array | None: ...
    @property
    def muscle_torque_contributions(self) -> _Array | None: ...
    def _output(self, name: str) -> _Array | None: ...
    @property
    def sources(self) -> tuple[str, ...] | None: ...
    @property
    def joints(self) -> tuple[int, ...] | None: ...
    @property
    def outputs(self) -> tuple[_Output, ...]: ...
    @property
    def batch_shape(self) -> tuple[int, ...]: ...
    @property
    def n_links(self) -> int: ...
    @property
    def formulation(self) -> Literal["distal", "proximal"]: ...
    @property
    def chain(self) -> Chain: ...
    @property
    def body_names(self) -> tuple[str, ...]: ...
    @property
    def joint_names(self) -> tuple[str, ...]: ...
    def joint_force_in_link_frame(
        self,
        on: Literal["distal", "proximal"] | None = "distal",
        frame_angle: ArrayLike | None = None,
    ) -> _Array: ...
    def joint_force_contributions_in_link_frame(
        self,
        on: Literal["distal", "proximal"] | None = "distal",
        frame_angle: ArrayLike | None = None,
    ) -> _Array: ...
    # A pandas.DataFrame when pandas is installed, else a numpy structured array.
    def contributions_table(
        self,
        joint: int | str,
        component: _Component,
        *,
        on: Literal["distal", "proximal"] | None = None,
        frame_angle: SupportsFloat | None = None,
    ) -> Any: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

@final
class ForwardDynamics:
    @property
    def theta_ddot(self) -> _Array: ...
    @property
    def batch_shape(self) -> tuple[int, ...]: ...
    @property
    def n_links(self) -> int: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

@final
class Induced:
    @property
    def theta_ddot(self) -> _Array: ...
    @property
    def joint_force(self) -> _Array: ...
    @property
    def constraint_force(self) -> _Array: ...
    @property
    def theta_ddot_contributions(self) -> _Array: ...
    @property
    def joint_force_contributions(self) -> _Array: ...
    @property
    def constraint_force_contributions(self) -> _Array: ...
    @property
    def sources(self) -> tuple[str, ...]: ...
    @property
    def joints(self) -> tuple[int, ...]: ...
    @property
    def constraints(self) -> tuple[str, ...]: ...
    @property
    def batch_shape(self) -> tuple[int, ...]: ...
    @property
    def n_links(self) -> int: ...
    @property
    def chain(self) -> Chain: ...
    @property
    def body_names(self) -> tuple[str, ...]: ...
    @property
    def joint_names(self) -> tuple[str, ...]: ...
    def joint_force_in_link_frame(
        self,
        on: Literal["distal", "proximal"] | None = "distal",
        frame_angle: ArrayLike | None = None,
    ) -> _Array: ...
    def joint_force_contributions_in_link_frame(
        self,
        on: Literal["distal", "proximal"] | None = "distal",
        frame_angle: ArrayLike | None = None,
    ) -> _Array: ...
    # A pandas.DataFrame when pandas is installed, else a numpy structured array.
    def contributions_table(
        self,
        joint: int | str,
        component: _ForceComponent,
        *,
        on: Literal["distal", "proximal"] | None = None,
        frame_angle: SupportsFloat | None = None,
    ) -> Any: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

@final
class StaticOptimization:
    @property
    def muscle_forces(self) -> _Array: ...
    @property
    def activation(self) -> _Array: ...
    @property
    def reserve_torque(self) -> _Array: ...
    @property
    def joint_torque(self) -> _Array: ...
    @property
    def objective(self) -> _Array: ...
    @property
    def iterations(self) -> NDArray[np.int64]: ...
    @property
    def status(self) -> NDArray[np.str_]: ...
    @property
    def settled(self) -> dict[str, int]: ...
    @property
    def joints(self) -> tuple[int, ...]: ...
    @property
    def batch_shape(self) -> tuple[int, ...]: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...

"""Obstacles: primitive solids placed in the world frame (all lengths [m], angles [rad]).

Each kind is a frozen dataclass that validates itself, turns into a coal
shape with its world placement (:meth:`Obstacle.shape`), and into a JSON
object with a ``"kind"`` (:meth:`Obstacle.to_dict`, :func:`obstacle_from_dict`).

* :class:`Sphere`: ``center``, ``radius``.
* :class:`Box`: ``center``, full edge lengths ``size`` (as URDF's
  ``<box size>``; MuJoCo's ``size`` is the half of it) along the box's axes,
  which are the world's turned by ``rpy`` (roll, pitch, yaw about the fixed
  x, y, z axes, as URDF origins: R = Rz(yaw) Ry(pitch) Rx(roll)).
* :class:`Capsule`: the points within ``radius`` of the segment ``start``-``end``.
* :class:`Plane`: the half-space behind a plane through ``point``: the solid is
  where ``(x - point) . normal < 0``, the free side is where ``normal`` points
  (a floor: ``Plane(point=(0, 0, 0), normal=(0, 0, 1))``). ``normal`` need not
  be a unit vector.
"""

from __future__ import annotations

import abc
import math
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, ClassVar

import coal
import numpy as np
import pinocchio as pin

from ..exceptions import SceneError
from ..robots.collision import z_axis_to
from ..validation import is_real_number

Vector = tuple[float, float, float]


def _vector(value: object, what: str) -> Vector:
    """``value`` as three finite floats, or a :class:`SceneError` naming ``what``."""
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise SceneError(f"{what} must be three numbers [x, y, z], got {value!r}")
    items = list(value)  # type: ignore[call-overload]
    if len(items) != 3 or not all(is_real_number(v) for v in items):
        raise SceneError(f"{what} must be three numbers [x, y, z], got {value!r}")
    vector = tuple(_float(v) for v in items)
    if not all(math.isfinite(v) for v in vector):
        raise SceneError(f"{what} must be finite, got {list(vector)}")
    return vector  # type: ignore[return-value]


def _float(value: object) -> float:
    """A real number as a float; an integer too large for one becomes infinite (and is refused)."""
    try:
        return float(value)  # type: ignore[arg-type]
    except OverflowError:
        return math.inf


def _positive(value: object, what: str) -> float:
    """``value`` as a finite float > 0, or a :class:`SceneError` naming ``what``."""
    if not is_real_number(value):
        raise SceneError(f"{what} must be a number [m], got {value!r}")
    number = _float(value)
    if not (math.isfinite(number) and number > 0.0):
        raise SceneError(f"{what} must be finite and positive [m], got {number}")
    return number


@dataclass(frozen=True)
class Obstacle(abc.ABC):
    """A solid fixed in the world. Subclasses set :attr:`kind` and validate in ``__post_init__``.

    Attributes:
        name: Name in reports and messages, keyword-only ("" until a
            :class:`~powercube_snac.scenes.Scene` names it ``obstacle<i>``).
    """

    #: The ``"kind"`` of its JSON object.
    kind: ClassVar[str]
    name: str = field(default="", kw_only=True)

    @abc.abstractmethod
    def shape(self) -> tuple[coal.CollisionGeometry, pin.SE3]:
        """The coal shape and its placement in the world."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of this obstacle: ``{"kind": ..., "name": ..., <fields>}``."""
        out: dict[str, Any] = {"kind": self.kind}
        for item in fields(self):
            value = getattr(self, item.name)
            out[item.name] = list(value) if isinstance(value, tuple) else value
        return out

    def _check_name(self) -> None:
        if not isinstance(self.name, str):
            raise SceneError(f"a {self.kind}'s name must be a string, got {self.name!r}")


@dataclass(frozen=True)
class Sphere(Obstacle):
    """A ball: ``center`` [m] and ``radius`` [m] > 0."""

    center: Vector
    radius: float
    kind: ClassVar[str] = "sphere"

    def __post_init__(self) -> None:
        """Validate the fields (:class:`SceneError`)."""
        object.__setattr__(self, "center", _vector(self.center, "sphere center"))
        object.__setattr__(self, "radius", _positive(self.radius, "sphere radius"))
        self._check_name()

    def shape(self) -> tuple[coal.CollisionGeometry, pin.SE3]:
        """A coal sphere at the centre."""
        return coal.Sphere(self.radius), pin.SE3(np.eye(3), np.array(self.center))


@dataclass(frozen=True)
class Box(Obstacle):
    """A box: ``center`` [m], full edge lengths ``size`` [m] > 0, orientation ``rpy`` [rad]."""

    center: Vector
    size: Vector
    rpy: Vector = (0.0, 0.0, 0.0)
    kind: ClassVar[str] = "box"

    def __post_init__(self) -> None:
        """Validate the fields (:class:`SceneError`)."""
        object.__setattr__(self, "center", _vector(self.center, "box center"))
        size = _vector(self.size, "box size")
        if not all(side > 0.0 for side in size):
            raise SceneError(f"box size must be three positive edge lengths [m], got {list(size)}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "rpy", _vector(self.rpy, "box rpy"))
        self._check_name()

    @property
    def rotation(self) -> np.ndarray:
        """Box axes in the world (columns), from :attr:`rpy`."""
        return np.asarray(pin.rpy.rpyToMatrix(np.array(self.rpy)))

    def shape(self) -> tuple[coal.CollisionGeometry, pin.SE3]:
        """A coal box (full sizes) at the centre, turned by ``rpy``."""
        return coal.Box(*self.size), pin.SE3(self.rotation, np.array(self.center))


@dataclass(frozen=True)
class Capsule(Obstacle):
    """The points within ``radius`` [m] > 0 of the segment ``start``-``end`` [m] (equal ends: a ball)."""

    start: Vector
    end: Vector
    radius: float
    kind: ClassVar[str] = "capsule"

    def __post_init__(self) -> None:
        """Validate the fields (:class:`SceneError`)."""
        object.__setattr__(self, "start", _vector(self.start, "capsule start"))
        object.__setattr__(self, "end", _vector(self.end, "capsule end"))
        object.__setattr__(self, "radius", _positive(self.radius, "capsule radius"))
        self._check_name()

    def shape(self) -> tuple[coal.CollisionGeometry, pin.SE3]:
        """A coal capsule (its axis is the local z) centred between the ends."""
        start, end = np.array(self.start), np.array(self.end)
        length = float(np.linalg.norm(end - start))
        rotation = z_axis_to((end - start) / length) if length > 0.0 else np.eye(3)
        return coal.Capsule(self.radius, length), pin.SE3(rotation, 0.5 * (start + end))


@dataclass(frozen=True)
class Plane(Obstacle):
    """The half-space behind the plane through ``point`` [m]; ``normal`` points to the free side."""

    point: Vector
    normal: Vector
    kind: ClassVar[str] = "plane"

    def __post_init__(self) -> None:
        """Validate the fields (:class:`SceneError`)."""
        object.__setattr__(self, "point", _vector(self.point, "plane point"))
        normal = _vector(self.normal, "plane normal")
        if not float(np.linalg.norm(normal)) > 1e-12:
            raise SceneError(f"plane normal must be a non-zero vector, got {list(normal)}")
        object.__setattr__(self, "normal", normal)
        self._check_name()

    @property
    def unit_normal(self) -> np.ndarray:
        """The normal scaled to length 1."""
        normal = np.array(self.normal)
        return normal / np.linalg.norm(normal)

    def shape(self) -> tuple[coal.CollisionGeometry, pin.SE3]:
        """A coal half-space ``n . x <= n . point`` (placed at the world origin)."""
        n = self.unit_normal
        return coal.Halfspace(n, float(n @ np.array(self.point))), pin.SE3.Identity()


#: Obstacle classes by the ``"kind"`` of their JSON object.
OBSTACLES: dict[str, type[Obstacle]] = {cls.kind: cls for cls in (Sphere, Box, Capsule, Plane)}


def obstacle_from_dict(data: object, where: str) -> Obstacle:
    """The obstacle of a JSON object ``{"kind": ..., ...}``.

    Args:
        data: The decoded JSON object.
        where: Where it is in the file, for the message (``"obstacles[2]"``).

    Raises:
        SceneError: Not an object, an unknown kind, missing or unknown fields, bad values.
    """
    if not isinstance(data, dict):
        raise SceneError(f"{where} must be a JSON object with a 'kind', got {type(data).__name__}")
    kind = data.get("kind")
    if kind not in OBSTACLES:
        raise SceneError(f"{where}: unknown kind {kind!r}; the kinds are {sorted(OBSTACLES)}")
    cls = OBSTACLES[kind]
    names = {item.name for item in fields(cls)}
    required = {item.name for item in fields(cls) if item.default is MISSING}
    given = set(data) - {"kind"}
    if given - names or required - given:
        raise SceneError(
            f"{where} ({kind}): fields {sorted(names)} (required: {sorted(required)}), got {sorted(given)}"
        )
    try:
        return cls(**{key: data[key] for key in given})
    except SceneError as exc:
        raise SceneError(f"{where}: {exc.reason}") from exc

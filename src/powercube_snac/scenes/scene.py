"""A scene: obstacles in the world and whether the robot's links may touch each other.

>>> from powercube_snac.scenes import Scene, Sphere
>>> scene = Scene([Sphere(center=(0.45, 0.1, 0.35), radius=0.06)], self_collision=True)

The file format (``Scene.save`` / ``Scene.load``) is one JSON object::

    {
      "format": "powercube-snac scene",
      "version": 1,
      "self_collision": true,
      "meshes": "capsule",
      "obstacles": [
        {"kind": "sphere", "name": "ball", "center": [0.45, 0.1, 0.35], "radius": 0.06},
        {"kind": "box", "name": "shelf", "center": [0.5, 0, 0.3], "size": [0.3, 0.6, 0.02],
         "rpy": [0, 0, 0]},
        {"kind": "capsule", "name": "pillar", "start": [0.3, -0.4, 0], "end": [0.3, -0.4, 1],
         "radius": 0.05},
        {"kind": "plane", "name": "floor", "point": [0, 0, -0.08], "normal": [0, 0, 1]}
      ]
    }

``format``, ``version`` and ``obstacles`` are required; ``self_collision``
(default false), ``meshes`` (how robot meshes are modelled, default
``"capsule"``, see :mod:`powercube_snac.robots.collision`) and each
obstacle's ``name`` (default ``obstacle<i>``) and ``rpy`` (default zeros)
are optional. The obstacles' fields are those of
:mod:`powercube_snac.scenes.obstacles` (lengths [m], angles [rad]).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import SceneError
from ..files import write_text_atomically
from ..robots.collision import MESH_MODES
from .obstacles import Obstacle, obstacle_from_dict
from .world import CollisionWorld, Distances, collision_world

if TYPE_CHECKING:
    from ..robots.robot import Robot

#: The ``"format"`` of a scene file.
FORMAT = "powercube-snac scene"
#: The ``"version"`` this package writes and reads.
VERSION = 1
#: Largest scene file read [bytes], and most obstacles in a scene.
MAX_FILE_BYTES, MAX_OBSTACLES = 1 << 20, 1000
_FIELDS = {"format", "version", "self_collision", "meshes", "obstacles"}


@dataclass(frozen=True)
class Scene:
    """Obstacles placed in the world, and whether self-collision counts (immutable, hashable).

    Attributes:
        obstacles: The obstacles, each named (``obstacle<i>`` where no name was given).
        self_collision: Also check the robot's self pairs.
        meshes: How the robot's meshes are modelled (one of
            :data:`powercube_snac.robots.collision.MESH_MODES`).
    """

    obstacles: tuple[Obstacle, ...] = ()
    self_collision: bool = False
    meshes: str = "capsule"

    def __post_init__(self) -> None:
        """Validate and name the obstacles.

        Raises:
            SceneError: An obstacle that is not an :class:`Obstacle`, two with
                one name, too many, a non-bool ``self_collision`` or an unknown
                ``meshes``.
        """
        if isinstance(self.obstacles, (Obstacle, str, bytes, dict)) or not hasattr(
            self.obstacles, "__iter__"
        ):
            raise SceneError(f"obstacles must be a list of obstacles, got {self.obstacles!r}")
        given = list(self.obstacles)
        if len(given) > MAX_OBSTACLES:
            raise SceneError(f"{len(given)} obstacles; at most {MAX_OBSTACLES} are supported")
        named = []
        for i, obstacle in enumerate(given):
            if not isinstance(obstacle, Obstacle):
                raise SceneError(
                    f"obstacles[{i}] is a {type(obstacle).__name__}, not an obstacle; "
                    "use Sphere, Box, Capsule or Plane from powercube_snac.scenes"
                )
            named.append(obstacle if obstacle.name else dataclasses.replace(obstacle, name=f"obstacle{i}"))
        names = [o.name for o in named]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise SceneError(f"obstacle names must be unique; repeated: {repeated}")
        if not isinstance(self.self_collision, (bool, np.bool_)):
            raise SceneError(f"self_collision must be true or false, got {self.self_collision!r}")
        object.__setattr__(self, "self_collision", bool(self.self_collision))
        if self.meshes not in MESH_MODES:
            raise SceneError(f"meshes must be one of {list(MESH_MODES)}, got {self.meshes!r}")
        object.__setattr__(self, "obstacles", tuple(named))

    # -- queries ----------------------------------------------------------------------
    def world(self, robot: Robot) -> CollisionWorld:
        """The robot in this scene: its pairs and their distances (built once, then cached)."""
        return collision_world(robot, self)

    def clearance(self, robot: Robot, q: object) -> float:
        """The smallest signed distance [m] over every pair at ``q`` [rad]: negative in collision.

        ``inf`` if there is nothing to check (no obstacles and no self-collision).
        """
        return self.world(robot).clearance(q)

    def distances(
        self, robot: Robot, q: object, *, gradient: bool = False, within: float | None = None
    ) -> Distances:
        """Pairs' distances, witness points and normals at ``q`` (see :meth:`CollisionWorld.distances`)."""
        return self.world(robot).distances(q, gradient=gradient, within=within)

    def clearance_gradient(self, robot: Robot, q: object) -> np.ndarray:
        """d(clearance)/dtheta [m/rad] at ``q``: the closest pair's gradient."""
        return self.world(robot).clearance_gradient(q)

    # -- JSON -------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The JSON object of the file format (see the module docstring)."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "self_collision": self.self_collision,
            "meshes": self.meshes,
            "obstacles": [obstacle.to_dict() for obstacle in self.obstacles],
        }

    def to_json(self) -> str:
        """A canonical one-line JSON text (sorted keys): equal scenes give equal texts."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: object, source: str | None = None) -> Scene:
        """The scene of a decoded JSON object.

        Args:
            data: The object.
            source: The file it came from, for messages.

        Raises:
            SceneError: Anything malformed, named with ``source``.
        """
        try:
            return cls._from_dict(data)
        except SceneError as exc:
            if source is None:
                raise
            raise SceneError(exc.reason, source) from exc

    @classmethod
    def _from_dict(cls, data: object) -> Scene:
        if not isinstance(data, dict):
            raise SceneError(f"the file must hold one JSON object, got {type(data).__name__}")
        unknown = set(data) - _FIELDS
        missing = {"format", "version", "obstacles"} - set(data)
        if unknown or missing:
            raise SceneError(
                f"unknown fields {sorted(unknown)}, missing fields {sorted(missing)}; "
                f"a scene has {sorted(_FIELDS)}"
            )
        if data["format"] != FORMAT:
            raise SceneError(f"format is {data['format']!r}, not {FORMAT!r}: not a scene file")
        if data["version"] != VERSION or isinstance(data["version"], bool):
            raise SceneError(f"version {data['version']!r}; this package reads version {VERSION}")
        obstacles = data["obstacles"]
        if not isinstance(obstacles, list):
            raise SceneError(f"obstacles must be a list, got {type(obstacles).__name__}")
        if len(obstacles) > MAX_OBSTACLES:
            raise SceneError(f"{len(obstacles)} obstacles; at most {MAX_OBSTACLES} are supported")
        return cls(
            tuple(obstacle_from_dict(o, f"obstacles[{i}]") for i, o in enumerate(obstacles)),
            self_collision=data.get("self_collision", False),
            meshes=data.get("meshes", "capsule"),
        )

    @classmethod
    def from_json(cls, text: str, source: str | None = None) -> Scene:
        """The scene of a JSON text (``source``: where it came from, for messages).

        Raises:
            SceneError: Not JSON (the message gives the line and column), or a
                malformed scene. NaN and infinities are refused, as are
                repeated keys.
        """
        try:
            data = json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_no_constant)
        except json.JSONDecodeError as exc:
            raise SceneError(
                f"not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})", source
            ) from exc
        except SceneError as exc:
            raise SceneError(exc.reason, source) from exc
        return cls.from_dict(data, source)

    @classmethod
    def load(cls, path: str | Path) -> Scene:
        """Read and validate a scene file (see the module docstring for the format).

        Raises:
            SceneError: Missing, too large (over :data:`MAX_FILE_BYTES`), not
                UTF-8 JSON, or a malformed scene; the message names the file
                and the problem.
        """
        path = Path(path)
        source = str(path)
        if not path.is_file():
            raise SceneError("no such file; check the path", source)
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise SceneError(f"{size} bytes; a scene file is at most {MAX_FILE_BYTES} bytes", source)
        try:
            text = path.read_bytes().decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise SceneError(f"cannot read it as UTF-8 text ({exc})", source) from exc
        return cls.from_json(text, source)

    def save(self, path: str | Path) -> Path:
        """Write the scene as JSON, atomically (a reader never sees half a file).

        Returns:
            The path written.
        """
        return write_text_atomically(path, json.dumps(self.to_dict(), indent=2) + "\n")


def _unique_keys(items: list[tuple[str, Any]]) -> dict[str, Any]:
    keys = [key for key, _ in items]
    repeated = sorted({key for key in keys if keys.count(key) > 1})
    if repeated:
        raise SceneError(f"repeated keys {repeated} in one JSON object")
    return dict(items)


def _no_constant(name: str) -> float:
    raise SceneError(f"{name} is not a number a scene can hold; give finite numbers")

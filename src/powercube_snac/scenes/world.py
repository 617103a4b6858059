"""A robot in a scene: every pair to check, their signed distances, witness points and gradients.

:class:`CollisionWorld` puts the robot's shapes
(:class:`~powercube_snac.robots.collision.RobotGeometry`) and the scene's
obstacles (on the world, joint 0) into one Pinocchio ``GeometryModel`` whose
collision pairs are

* each moving robot shape with each obstacle (shapes on the fixed base are
  part of the world: no motion changes their distance to an obstacle), and
* the robot's self pairs, if the scene has ``self_collision``.

One query (:meth:`CollisionWorld.distances`) runs Pinocchio's forward
kinematics, places the shapes and asks coal for every pair's signed distance
d (negative in penetration: the depth, for primitives, capsules and convex
hulls; triangle meshes give the distance to their surface, see
:mod:`powercube_snac.robots.collision`), the witness points p1 on the first
shape and p2 on the second, and the unit normal n from the first to the
second, so that d = n . (p2 - p1).

The gradient of d with the points held fixed on their bodies is

    dd/dtheta = n^T (J_p2 - J_p1),    J_p = J_v + [p]_x^T J_w,

with J_v, J_w the world-frame Jacobian rows of the body carrying the point
(``pin.getJointJacobian(..., pin.WORLD)``: the velocity of the body point at
the world origin and the angular velocity), i.e. n^T J_p = n^T J_v +
(p x n)^T J_w. It is exact wherever the nearest features do not switch
(a vertex, edge or face of a box; the rim or side of a cylinder).
"""

from __future__ import annotations

import functools
import math
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from ..exceptions import CollisionModelError, InvalidInputError
from ..robots.collision import RobotGeometry, new_geometry_data, robot_geometry
from ..validation import is_real_number

if TYPE_CHECKING:
    from ..robots.robot import Robot
    from .scene import Scene

#: Worlds kept by :func:`collision_world` (least recently used dropped first).
CACHED_WORLDS = 64
#: EPA tolerances [m] a pair is queried again at where coal found no penetration depth (-DBL_MAX).
EPA_RETRY_TOLERANCES = (1e-6, 1e-5, 1e-4)
#: What coal reports for a depth EPA did not find: -DBL_MAX (anything at or below it, or NaN, counts).
_EPA_FAILED = -0.5 * float(np.finfo(float).max)
#: Prefix of the obstacles' names inside the geometry model (they may reuse a link's name).
_OBSTACLE_PREFIX = "obstacle:"


class Pair(NamedTuple):
    """One pair of shapes whose distance is checked.

    Attributes:
        first: A robot shape (``<link>_<k>``, as Pinocchio names the URDF's collision elements).
        second: An obstacle's name, or a robot shape for a self pair.
        kind: ``"obstacle"`` or ``"self"``.
    """

    first: str
    second: str
    kind: str


@dataclass(frozen=True)
class Distances:
    """Every pair's signed distance at one configuration, in the world frame.

    Attributes:
        pairs: The pairs, in :attr:`CollisionWorld.pairs` order.
        index: Their indices in :attr:`CollisionWorld.pairs`, ``(P,)``.
        distance: Signed distances [m], ``(P,)``; negative in penetration.
        point_first: Witness points on the first shapes [m], ``(P, 3)``.
        point_second: Witness points on the second shapes [m], ``(P, 3)``.
        normal: Unit normals from the first shape to the second, ``(P, 3)``:
            ``distance = normal . (point_second - point_first)``.
        gradient: dd/dtheta [m/rad], ``(P, nq)``, if asked for, else ``None``.
    """

    pairs: tuple[Pair, ...]
    index: np.ndarray
    distance: np.ndarray
    point_first: np.ndarray
    point_second: np.ndarray
    normal: np.ndarray
    gradient: np.ndarray | None

    @property
    def closest(self) -> int | None:
        """Index of the pair with the smallest distance (``None`` without pairs)."""
        return int(np.argmin(self.distance)) if len(self.distance) else None

    @property
    def minimum(self) -> float:
        """The clearance: the smallest signed distance [m] (``inf`` without pairs)."""
        return float(self.distance.min()) if len(self.distance) else float("inf")


class CollisionWorld:
    """A robot's shapes and a scene's obstacles, with the pairs to check (see the module docstring).

    Get one with :func:`collision_world` (or ``scene.world(robot)``), which
    caches it. Safe to share between threads: each thread queries in its own
    ``pin.GeometryData`` and the robot's per-thread ``pin.Data``.

    Attributes:
        robot: The robot.
        scene: The scene.
        geometry: The robot's shapes and self pairs.
        model: The ``pin.GeometryModel`` of robot shapes then obstacles, whose
            ``collisionPairs`` are :attr:`pairs`.
        pairs: The checked pairs, self pairs first.
        pair_joints: The joints of ``robot.model`` carrying each pair's two shapes,
            ``(P, 2)`` (0 for an obstacle: it sits on the world).
    """

    def __init__(self, robot: Robot, scene: Scene) -> None:
        """Combine ``robot``'s shapes (in the scene's mesh mode) with the scene's obstacles.

        Raises:
            CollisionModelError: The robot's shapes cannot be built (see
                :class:`~powercube_snac.robots.collision.RobotGeometry`).
        """
        self.robot, self.scene = robot, scene
        self.geometry: RobotGeometry = robot_geometry(robot, scene.meshes)
        self.model = self.geometry.model.copy()
        self.model.removeAllCollisionPairs()
        for obstacle in scene.obstacles:
            coal_shape, placement = obstacle.shape()
            self.model.addGeometryObject(
                pin.GeometryObject(_OBSTACLE_PREFIX + obstacle.name, 0, 0, placement, coal_shape)
            )
        indices: list[tuple[int, int]] = list(self.geometry.self_pairs) if scene.self_collision else []
        first_obstacle = len(self.geometry.names)
        indices += [
            (shape, first_obstacle + k) for k in range(len(scene.obstacles)) for shape in self.geometry.moving
        ]
        for i, j in indices:
            self.model.addCollisionPair(pin.CollisionPair(int(i), int(j)))
        names = [*self.geometry.names, *(o.name for o in scene.obstacles)]
        self.pairs = tuple(
            Pair(names[i], names[j], "self" if j < first_obstacle else "obstacle") for i, j in indices
        )
        joints = np.concatenate([self.geometry.joints, np.zeros(len(scene.obstacles), dtype=int)])
        self.pair_joints = np.array([(joints[i], joints[j]) for i, j in indices], dtype=int).reshape(-1, 2)
        self._joint_first, self._joint_second = self.pair_joints[:, 0], self.pair_joints[:, 1]
        self._local = threading.local()

    def __getstate__(self) -> dict[str, object]:
        """Pickle as the robot and the scene (the geometry is rebuilt)."""
        return {"robot": self.robot, "scene": self.scene}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__init__(state["robot"], state["scene"])  # type: ignore[misc]

    @property
    def geometry_data(self) -> pin.GeometryData:
        """The calling thread's distance workspace (made on the thread's first use)."""
        try:
            return self._local.data
        except AttributeError:
            data = self._local.data = new_geometry_data(self.model)
            return data

    def distances(
        self, q: object, *, gradient: bool = False, within: float | None = None, check: bool = True
    ) -> Distances:
        """Pairs' signed distances, witness points and normals at ``q``, and their gradients.

        Args:
            q: Joint configuration, shape ``(nq,)`` [rad].
            gradient: Also compute dd/dtheta of every pair returned.
            within: Return only the pairs closer than this [m] (an influence
                distance); reading witness points and gradients is most of a
                query's time. ``None``: every pair.
            check: Validate ``q`` (pass ``False`` only for a checked float vector).

        Returns:
            The :class:`Distances` (its ``index`` says which of :attr:`pairs`).
        """
        robot = self.robot
        if check:
            q = robot.check_configuration(q)
            if within is not None and not (is_real_number(within) and not math.isnan(float(within))):
                raise InvalidInputError(f"within must be a distance [m] or None, got {within!r}")
        model, data, geometry_data = robot.model, robot.data, self.geometry_data
        if gradient:
            pin.computeJointJacobians(model, data, q)
        else:
            pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, self.model, geometry_data)
        pin.computeDistances(self.model, geometry_data)
        results = geometry_data.distanceResults
        distance = np.fromiter((r.min_distance for r in results), float, len(self.pairs))
        _retry_failed(self.model, geometry_data, distance)
        index = np.arange(len(distance)) if within is None else np.flatnonzero(distance < within)
        chosen = [results[int(k)] for k in index]
        count = len(chosen)
        first = np.array([r.getNearestPoint1() for r in chosen]).reshape(count, 3)
        second = np.array([r.getNearestPoint2() for r in chosen]).reshape(count, 3)
        normal = np.array([r.normal for r in chosen]).reshape(count, 3)
        rows = None
        if gradient:
            J = np.stack([pin.getJointJacobian(model, data, j, pin.WORLD) for j in range(model.njoints)])
            rows = _point_rows(J, self._joint_second[index], second, normal) - _point_rows(
                J, self._joint_first[index], first, normal
            )
        pairs = tuple(self.pairs[int(k)] for k in index)
        return Distances(pairs, index, distance[index], first, second, normal, rows)

    def clearance(self, q: object) -> float:
        """The smallest signed distance over all pairs [m] at ``q`` [rad] (``inf`` without pairs)."""
        if not self.pairs:
            return float("inf")
        q = self.robot.check_configuration(q)
        geometry_data = self.geometry_data
        closest = pin.computeDistances(self.robot.model, self.robot.data, self.model, geometry_data, q)
        lowest = float(geometry_data.distanceResults[closest].min_distance)
        if lowest > _EPA_FAILED:
            return lowest
        results = geometry_data.distanceResults
        distance = np.fromiter((r.min_distance for r in results), float, len(self.pairs))
        return float(_retry_failed(self.model, geometry_data, distance).min())

    def clearance_gradient(self, q: object) -> np.ndarray:
        """d(clearance)/dtheta [m/rad] at ``q``: the gradient of the closest pair (zeros without pairs)."""
        found = self.distances(q, gradient=True)
        if found.closest is None or found.gradient is None:
            return np.zeros(self.robot.nq)
        return found.gradient[found.closest].copy()


def _retry_failed(
    model: pin.GeometryModel, geometry_data: pin.GeometryData, distance: np.ndarray
) -> np.ndarray:
    """``distance`` with the pairs whose penetration depth coal's EPA did not find queried again.

    In deep penetration EPA can stop short of its tolerance and report -DBL_MAX
    (e.g. a link's cylinder 17 mm into a box). Such a pair is queried again at
    the looser tolerances of :data:`EPA_RETRY_TOLERANCES` (the depth is then
    good to that tolerance, the witness points and normal are the retry's), the
    pair's own tolerance restored after.

    Raises:
        CollisionModelError: A pair's depth stays unknown at every retry tolerance.
    """
    for k in np.flatnonzero(~(distance > _EPA_FAILED)):
        request = geometry_data.distanceRequests[int(k)]
        own = request.epa_tolerance
        try:
            for tolerance in EPA_RETRY_TOLERANCES:
                request.epa_tolerance = tolerance
                distance[k] = pin.computeDistance(model, geometry_data, int(k)).min_distance
                if distance[k] > _EPA_FAILED:
                    break
        finally:
            request.epa_tolerance = own
        if not distance[k] > _EPA_FAILED:
            pair = model.collisionPairs[int(k)]
            names = [model.geometryObjects[i].name for i in (pair.first, pair.second)]
            raise CollisionModelError(
                f"coal found no penetration depth of {names[0]} in {names[1]} at EPA tolerances up to "
                f"{EPA_RETRY_TOLERANCES[-1]:g} m; report the robot, scene and configuration"
            )
    return distance


def _point_rows(J: np.ndarray, joints: np.ndarray, points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """n^T J_p for points fixed on the bodies of ``joints``: n^T J_v + (p x n)^T J_w, ``(P, nq)``."""
    if not len(joints):
        return np.zeros((0, J.shape[2]))
    body = J[joints]
    return np.einsum("pi,pij->pj", normal, body[:, :3]) + np.einsum(
        "pi,pij->pj", np.cross(points, normal), body[:, 3:]
    )


@functools.lru_cache(maxsize=CACHED_WORLDS)
def collision_world(robot: Robot, scene: Scene) -> CollisionWorld:
    """The :class:`CollisionWorld` of ``robot`` in ``scene``, built on first use and cached.

    The cache keeps the last :data:`CACHED_WORLDS` (robot, scene) pairs alive.
    """
    return CollisionWorld(robot, scene)

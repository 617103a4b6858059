"""Seeded scenes: obstacles on the path the arm takes without them, or an arm folding onto itself.

Each scene of a family is a tracked path of the seeded path family
(:func:`~.paths.path_family`: ellipses, segments and splines in the box), its
start (:func:`~.paths.path_start`) and the obstacles (or the self-collision)
that make it a test:

1. The arm's unobstructed path is the plain inverse kinematics along the tip
   path: each instant's Newton solution (``Robot.solve_position``) from the
   previous one. No controller of the comparison runs.
2. Obstacles (a sphere, a capsule or a box, 30-60 mm, one or two per scene)
   are centred near a point of a link (neither the first moving body nor the
   last) at a random instant of that path, then moved on along that point's
   way from the start until the start is 20 mm clear of them.
3. The scene is kept only if the start is at least 20 mm clear, the
   unobstructed path does collide, and every 5th target and the last one have
   a collision-free inverse-kinematics solution inside the joint bounds (at
   least d_s clear, from the 8 nearest seeded configurations and the
   unobstructed solution), each target on its own: the decision runs no
   controller either.

The self-collision family keeps the paths whose unobstructed path makes the
arm touch itself, under the same start and target rules.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from .. import paper
from ..exceptions import WorkspaceError
from ..robots.collision import new_geometry_data, robot_geometry
from ..robots.robot import Robot
from ..scenes import Box, Capsule, Obstacle, Scene, Sphere
from ..scenes.damper import SAFETY_DISTANCE
from ..validation import as_box
from .clearance import SceneCase, clearances
from .paths import TrackedPath, path_family, path_start
from .positioning import START_CLEARANCE

#: Instants of a family path (half a cycle of the paper's ellipse).
INSTANTS = 63
#: Obstacle sizes [m]: a sphere's or capsule's radius, half a box's edge, drawn uniformly.
SIZES = (0.03, 0.06)
#: An obstacle's steps along its link point's way [m], and how far it may go (:func:`_make_scene`).
PUSH_STEP, PUSH_REACH = 0.005, 0.2
#: Every how many instants a target's collision-free IK is checked (and the last one).
CHECK_EVERY = 5


def unobstructed_path(robot: Robot, points: np.ndarray, q0: np.ndarray) -> np.ndarray | None:
    """The arm along ``points`` without obstacles: Newton from the last solution; ``None`` if one fails."""
    path = [np.asarray(q0, dtype=float)]
    for point in points[1:]:
        try:
            path.append(robot.solve_position(point, path[-1]))
        except WorkspaceError:
            return None
    return np.array(path)


def _link_points(
    robot: Robot, q: np.ndarray, q0: np.ndarray, rng: np.random.Generator
) -> list[tuple[np.ndarray, np.ndarray]]:
    """A random point on the core of each link (not the first or last moving body): at ``q`` and ``q0``."""
    geometry = robot_geometry(robot)
    moving = [int(k) for k in geometry.moving if geometry.joints[k] not in (1, geometry.joints.max())]
    local = []
    for k in moving:
        half = float(getattr(geometry.model.geometryObjects[k].geometry, "halfLength", 0.0))
        local.append(np.array([0.0, 0.0, rng.uniform(-half, half)]))
    placed = []
    for configuration in (q, q0):
        data = new_geometry_data(geometry.model)
        pin.forwardKinematics(robot.model, robot.data, configuration)
        pin.updateGeometryPlacements(robot.model, robot.data, geometry.model, data)
        placed.append([data.oMg[k].act(p) for k, p in zip(moving, local)])
    return list(zip(*placed))


def _obstacle(rng: np.random.Generator, name: str) -> Callable[[np.ndarray], Obstacle]:
    """A sphere, capsule or box of :data:`SIZES`, drawn now, placed within its size of a point later."""
    size = rng.uniform(*SIZES)
    direction = rng.normal(size=3)
    shift = direction * rng.uniform(0.0, size) / np.linalg.norm(direction)
    kind = rng.integers(3)
    axis = rng.normal(size=3)
    axis *= rng.uniform(0.03, 0.1) / np.linalg.norm(axis)
    edges, rpy = tuple(2.0 * size * rng.uniform(0.6, 1.0, 3)), tuple(rng.uniform(-3, 3, 3))

    def at(centre: np.ndarray) -> Obstacle:
        middle = centre + shift
        if kind == 0:
            return Sphere(center=tuple(middle), radius=size, name=name)
        if kind == 1:
            return Capsule(start=tuple(middle - axis), end=tuple(middle + axis), radius=0.8 * size, name=name)
        return Box(center=tuple(middle), size=edges, rpy=rpy, name=name)

    return at


def _collision_free_ik(
    robot: Robot, scene: Scene, point: np.ndarray, seeds: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> bool:
    """Whether a Newton solution at ``point`` from one of ``seeds`` is inside the bounds and d_s clear."""
    world = scene.world(robot)
    for seed in seeds:
        try:
            q = robot.solve_position(point, seed)
        except WorkspaceError:
            continue
        if np.all((q > lower) & (q < upper)) and world.clearance(q) >= SAFETY_DISTANCE:
            return True
    return False


def targets_clear(
    robot: Robot,
    scene: Scene,
    path: TrackedPath,
    reference: np.ndarray,
    pool: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
) -> bool:
    """Every :data:`CHECK_EVERY`-th target and the last have a collision-free IK (no controller runs)."""
    tips = robot.positions(pool)
    checked = sorted({*range(CHECK_EVERY, len(path.points), CHECK_EVERY), len(path.points) - 1})
    for index in checked:
        point = path.points[index]
        nearest = pool[np.argsort(np.linalg.norm(tips - point, axis=1), kind="stable")[:8]]
        if not _collision_free_ik(robot, scene, point, np.vstack([reference[index], nearest]), *bounds):
            return False
    return True


def _make_scene(robot: Robot, reference: np.ndarray, rng: np.random.Generator, obstacles: bool) -> Scene:
    """Obstacles cutting the unobstructed path ``reference`` (one or two), or self-collision alone.

    Each is drawn on a link point at a random instant of the second half of the
    path (or later), then moved on along that point's way from the start in
    steps of :data:`PUSH_STEP` until the start is 20 mm clear of it.
    """
    if not obstacles:
        return Scene((), self_collision=True)
    placed = []
    for i in range(int(rng.integers(1, 3))):
        instant = int(rng.integers(len(reference) // 4, len(reference)))
        points = _link_points(robot, reference[instant], reference[0], rng)
        there, then = points[int(rng.integers(len(points)))]
        at, way = _obstacle(rng, f"obstacle{i}"), there - then
        unit = way / max(float(np.linalg.norm(way)), 1e-12)
        for offset in np.arange(0.0, PUSH_REACH, PUSH_STEP):
            obstacle = at(there + offset * unit)
            if clearances(robot, Scene((obstacle,)), reference[:1])[0] >= START_CLEARANCE:
                break
        placed.append(obstacle)
    return Scene(tuple(placed))


def _case_maker(
    robot: Robot, bounds: tuple[np.ndarray, np.ndarray], pool: np.ndarray, seed: int, obstacles: bool
) -> tuple[Callable[[TrackedPath], bool], list[SceneCase]]:
    """The accept rule of :func:`path_family` for a scene family, and the cases it keeps."""
    rng = np.random.default_rng([seed, 3])
    cases: list[SceneCase] = []

    def accept(path: TrackedPath) -> bool:
        start = path_start(robot, path, pool, *bounds)
        reference = None if start is None else unobstructed_path(robot, path.points, start)
        if start is None or reference is None:
            return False
        scene = _make_scene(robot, reference, rng, obstacles)
        along = clearances(robot, scene, reference)
        if along[0] < START_CLEARANCE or along.min() >= 0.0:
            return False
        if not targets_clear(robot, scene, path, reference, pool, bounds):
            return False
        cases.append(SceneCase(scene, start, path.points, f"{path.kind} {len(cases)}"))
        return True

    return accept, cases


@functools.lru_cache(maxsize=8)
def _family(
    robot: Robot,
    count: int,
    seed: int,
    box: tuple[tuple[float, ...], ...],
    bounds: tuple[tuple[float, ...], ...],
    obstacles: bool,
) -> tuple[SceneCase, ...]:
    lower, upper = (np.array(b) for b in bounds)
    pool = robot.sample_configurations(512, *box, seed=seed, joint_lower=lower, joint_upper=upper)
    accept, cases = _case_maker(robot, (lower, upper), pool, seed, obstacles)
    path_family(count, seed=seed, box=(box[0], box[1]), instants=INSTANTS, accept=accept)
    return tuple(cases)


def scene_family(
    robot: Robot,
    *,
    count: int = 50,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
    obstacles: bool = True,
) -> tuple[SceneCase, ...]:
    """``count`` seeded scenes (module docstring), the same for every controller and cost (cached).

    Args:
        robot: The robot.
        count: Scenes in the family.
        seed: Seed of the paths, starts and obstacles.
        box: Box the paths lie in [m].
        bounds: Joint bounds of the starts and the IK checks [rad] (the robot's limits by default).
        obstacles: Obstacles on the unobstructed path; ``False``: no obstacles, the paths
            on which the unobstructed arm touches itself (self-collision scenes).

    Raises:
        WorkspaceError: Too few drawn paths make a scene (20 paths drawn per scene asked for).
    """
    lower, upper = (robot.lower, robot.upper) if bounds is None else bounds
    corners = tuple(tuple(float(v) for v in corner) for corner in as_box(*box))
    limits = (tuple(float(v) for v in lower), tuple(float(v) for v in upper))
    return _family(robot, int(count), int(seed), corners, limits, bool(obstacles))

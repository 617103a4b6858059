"""Experiments with scenes of their own: obstacles on the paper's ellipse, a shelf, seeded scene families.

Each runs the row's controller in scenes it brings (:class:`~.clearance.SceneCase`),
the controller built for the row's cost in each scene (``Settings.controller_for``:
a clearance-aware controller keeps clear of that scene, the others do not know
it is there), and measures every run in its scene (:mod:`.clearance`):

* ``ellipse-obstacle``: the paper's ellipse with a 50 mm ball where the elbow
  goes without it (the plain inverse kinematics along the path, no controller),
  at the instant the elbow is farthest from where it starts;
* ``shelf``: reaching into a shelf (five boards) from seeded collision-free
  starts outside it, to three targets inside (positioning);
* ``scene-family``: :func:`~.scene_family.scene_family`'s seeded scenes, obstacles
  on each path the arm takes without them;
* ``self-collision``: the seeded paths on which the unobstructed arm touches
  itself (an arm that can fold: the Panda, ``--robot panda``).

None runs in a comparison unless named (``--experiments``); their starts and IK
checks keep the setup's scene bounds (``Settings.scene_bounds``) for every cost.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..columns import Column, Figure, JointRange, Quantile
from ..controller import Controller
from ..costs import Cost
from ..exceptions import WorkspaceError
from ..robots.admissible import sample_admissible
from ..robots.robot import Robot
from ..scenes import Box, Scene, Sphere
from ..tasks import Task
from ..validation import as_box
from .clearance import SceneCase, clearance_columns, clearance_fields, clearances, counters
from .experiment import Experiment, Runner, SceneSource
from .families import MAX_ERROR_BAR_MM, PathRun, quantiles, track_path, tracking_family_metrics
from .metrics import SceneFamilyMetrics
from .paths import TrackedPath, ellipse_start
from .positioning import START_CLEARANCE, positioning_metrics, run_positioning
from .records import ExperimentResult
from .scene_family import scene_family, targets_clear, unobstructed_path

if TYPE_CHECKING:
    from .settings import Settings

#: Radius of the ball on the elbow's path [m].
BALL_RADIUS = 0.05


def _bounds(robot_lower: np.ndarray, robot_upper: np.ndarray, s: Settings) -> tuple[np.ndarray, np.ndarray]:
    return (robot_lower, robot_upper) if s.scene_bounds is None else s.scene_bounds


def _in_scene(controller: Controller, cost: Cost, scene: Scene, s: Settings) -> tuple[Controller, Cost]:
    """The row's cost in ``scene``, and the row's controller built for it (as given without a builder)."""
    here = cost.in_scene(scene)
    return (controller if s.controller_for is None else s.controller_for(here)), here


def track_cases(
    controller: Controller, cost: Cost, s: Settings, cases: Sequence[SceneCase], name: str
) -> ExperimentResult:
    """Each case's path tracked from its start in its scene (Section VI-A's iteration), as one row."""
    runs: list[PathRun] = []
    used: list[Controller] = []
    for case in cases:
        here, in_scene = _in_scene(controller, cost, case.scene, s)
        runs.append(track_path(here, in_scene, TrackedPath("scene", case.points), case.start))
        used.append(here)
    values = tracking_family_metrics(used[-1], cost, runs)
    trajectories = [r.trajectory for r in runs]
    lowest = np.array([clearances(controller.robot, c.scene, t.q).min() for c, t in zip(cases, trajectories)])
    worst = np.array([r.tracking_error_mm.max() if r.tracking_error_mm.size else np.inf for r in runs])
    clear = lowest >= 0.0
    values.update(
        counters(used),
        **clearance_fields(controller.robot, [c.scene for c in cases], trajectories),
        scenes=len(cases),
        scenes_collision_free=float(clear.mean()),
        scenes_tracked=float(np.mean(clear & (worst <= MAX_ERROR_BAR_MM))),
        scene_min_clearance_mm=quantiles(1e3 * lowest),
    )
    metrics = SceneFamilyMetrics(**values)  # type: ignore[arg-type]
    return ExperimentResult.of_runs(name, controller, cost, trajectories, metrics)


def _elbow(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The origin of the chain's middle joint (the elbow, theta_4's of a 7-joint arm) at ``q`` [m]."""
    pin.forwardKinematics(robot.model, robot.data, q)
    return np.array(robot.data.oMi[(robot.nq - 1) // 2 + 1].translation)


def elbow_ball(
    robot: Robot,
    points: np.ndarray,
    start: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
    box: tuple[object, object],
) -> SceneCase:
    """The ellipse case: a ball of :data:`BALL_RADIUS` where the elbow goes along ``points`` without it.

    The elbow is the chain's middle joint (theta_4's of a 7-joint arm). Along
    the unobstructed path (Newton IK instant after instant), the instants are
    tried from the one where the elbow is farthest from its start. The ball
    starts on the elbow there and moves on along the elbow's way (from its
    start to that instant) in steps of :data:`BALL_STEP` until the start is 20 mm
    clear of it; it is kept if the unobstructed path still runs into it, it
    keeps 30 mm from the tip's path and every 5th target has a collision-free
    IK. No controller runs.

    Raises:
        WorkspaceError: The path is out of reach, or no instant gives such a ball.
    """
    reference = unobstructed_path(robot, points, start)
    if reference is None:
        raise WorkspaceError(
            f"the plain inverse kinematics of {robot.name} cannot follow the path from its start"
        )
    spots = np.array([_elbow(robot, q) for q in reference])
    travel = np.linalg.norm(spots - spots[0], axis=1)
    pool = robot.sample_configurations(512, *box, seed=0, joint_lower=bounds[0], joint_upper=bounds[1])
    for instant in np.argsort(-travel, kind="stable")[:BALL_INSTANTS]:
        if travel[instant] == 0.0:
            break
        ball = _ball_on_way(robot, spots[instant], spots[instant] - spots[0], start, reference)
        if ball is None or np.min(np.linalg.norm(points - ball.center, axis=1)) < BALL_RADIUS + 0.03:
            continue
        scene = Scene((ball,))
        if targets_clear(robot, scene, TrackedPath("ellipse", points), reference, pool, bounds):
            return SceneCase(scene, start, points, f"ball at instant {int(instant)}")
    raise WorkspaceError(
        f"no instant of the path puts a ball on the elbow of {robot.name} that leaves the path free"
    )


#: Instants :func:`elbow_ball` tries, the elbow's farthest first.
BALL_INSTANTS = 20
#: The ball's steps along the elbow's way [m], and how far it may go.
BALL_STEP, BALL_REACH = 0.005, 0.3


def _ball_on_way(
    robot: Robot, spot: np.ndarray, way: np.ndarray, start: np.ndarray, reference: np.ndarray
) -> Sphere | None:
    """The first ball from ``spot`` on along ``way`` the start is 20 mm clear of, if ``reference`` hits it."""
    unit = way / np.linalg.norm(way)
    for offset in np.arange(0.0, BALL_REACH, BALL_STEP):
        ball = Sphere(center=tuple(spot + offset * unit), radius=BALL_RADIUS, name="ball")
        if clearances(robot, Scene((ball,)), start[None])[0] >= START_CLEARANCE:
            return ball if clearances(robot, Scene((ball,)), reference).min() < 0.0 else None
    return None


#: The shelf in the box's own units: the inner space's corners, as shares of the box's extent.
SHELF_INSIDE = ((0.5, 0.2, 0.2), (1.05, 0.8, 0.8))
#: Board thickness, as a share of the box's smallest extent.
SHELF_BOARD = 0.07
#: The targets inside the shelf, as shares of the box's extent.
SHELF_TARGETS = ((0.75, 0.5, 0.5), (0.75, 0.3, 0.4), (0.75, 0.7, 0.6))


def shelf(box: tuple[object, object]) -> tuple[Scene, np.ndarray]:
    """A shelf opening toward the robot (toward -x) in ``box``: five boards, and three targets inside [m].

    The inner space spans :data:`SHELF_INSIDE` of the box (its back beyond the
    box's far face); the bottom, top, two sides and back are boxes of
    :data:`SHELF_BOARD` thickness around it. In the paper's cube: 0.45-0.725 m
    deep, 0.2 m wide, 0.18 m high.
    """
    lo, hi = as_box(*box)
    extent = hi - lo
    inner_lo, inner_hi = lo + np.array(SHELF_INSIDE[0]) * extent, lo + np.array(SHELF_INSIDE[1]) * extent
    board = SHELF_BOARD * float(extent.min())
    outer_lo, outer_hi = inner_lo - board, inner_hi + board
    centre, size = (inner_lo + inner_hi) / 2, inner_hi - inner_lo
    _, y0, z0 = outer_lo
    x1, y1, z1 = outer_hi
    depth = x1 - inner_lo[0]
    boards = [
        ("bottom", (inner_lo[0] + depth / 2, centre[1], z0 + board / 2), (depth, y1 - y0, board)),
        ("top", (inner_lo[0] + depth / 2, centre[1], z1 - board / 2), (depth, y1 - y0, board)),
        ("left", (inner_lo[0] + depth / 2, y0 + board / 2, centre[2]), (depth, board, size[2])),
        ("right", (inner_lo[0] + depth / 2, y1 - board / 2, centre[2]), (depth, board, size[2])),
        ("back", (x1 - board / 2, centre[1], centre[2]), (board, size[1], size[2])),
    ]
    scene = Scene(tuple(Box(center=c, size=e, name=n) for n, c, e in boards))
    return scene, np.array([lo + np.array(t) * extent for t in SHELF_TARGETS])


def shelf_cases(robot: Robot, s: Settings) -> list[SceneCase]:
    """``s.runs`` seeded collision-free starts, the tip in the box in front of the shelf; targets in turn."""
    scene, targets = shelf(s.box)
    lo, hi = as_box(*s.box)
    front = (lo, np.array([lo[0] + SHELF_INSIDE[0][0] * (hi - lo)[0] - 0.05, hi[1], hi[2]]))
    lower, upper = _bounds(robot.lower, robot.upper, s)
    starts = sample_admissible(
        robot,
        s.runs,
        *front,
        seed=np.random.default_rng([s.seed, 4]),
        joint_lower=lower,
        joint_upper=upper,
        admissible=lambda Q: clearances(robot, scene, Q) >= START_CLEARANCE,
    )
    return [
        SceneCase(scene, q, targets[k % len(targets)][None], f"target {k % len(targets)}")
        for k, q in enumerate(starts)
    ]


def _run_shelf(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    cases = shelf_cases(controller.robot, s)
    here, in_scene = _in_scene(controller, cost, cases[0].scene, s)
    trajectories = [run_positioning(here, in_scene, c.start, c.points[0], steps=s.steps) for c in cases]
    fields = clearance_fields(controller.robot, [c.scene for c in cases], trajectories)
    metrics = dataclasses.replace(positioning_metrics(here, in_scene, trajectories, s.steps), **fields)
    return ExperimentResult.of_runs("shelf", controller, cost, trajectories, metrics)


def _ellipse_cases(robot: Robot, s: Settings) -> list[SceneCase]:
    points = s.ellipse.point(np.arange(s.cycles * s.ellipse.instants_per_cycle + 1))
    start = ellipse_start(robot, s.ellipse) if s.ellipse_start is None else s.ellipse_start
    return [elbow_ball(robot, points, start, _bounds(robot.lower, robot.upper, s), s.box)]


def _family_cases(robot: Robot, s: Settings, obstacles: bool = True) -> Sequence[SceneCase]:
    bounds = _bounds(robot.lower, robot.upper, s)
    return scene_family(
        robot, count=s.scene_count, seed=s.seed, box=s.box, bounds=bounds, obstacles=obstacles
    )


def _self_cases(robot: Robot, s: Settings) -> Sequence[SceneCase]:
    return _family_cases(robot, s, obstacles=False)


def _tracking(cases: Callable[[Robot, Settings], Sequence[SceneCase]], name: str) -> Runner:
    """The runner that tracks each of ``cases``' paths in its scene, as the rows of ``name``."""

    def run(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
        return track_cases(controller, cost, s, cases(controller.robot, s), name)

    return run


def _scenes(cases: Callable[[Robot, Settings], Sequence[SceneCase]]) -> SceneSource:
    """The scene of each run of an experiment whose runs are ``cases``."""
    return lambda robot, s: [case.scene for case in cases(robot, s)]


def scene_columns(task: Task) -> list[Column]:
    """Scenes crossed clear, tracked within the bar, the clearance, the errors, the iterations."""
    return [
        Figure("scenes", "scenes"),
        Figure("clear", "scenes_collision_free"),
        Figure(f"clear, max <= {MAX_ERROR_BAR_MM:g} mm", "scenes_tracked"),
        *clearance_columns(),
        Quantile("scene min clearance [mm] median", "scene_min_clearance_mm", "median"),
        Quantile("path max [mm] median", "path_max_error_mm", "median"),
        Quantile("p95", "path_max_error_mm", "p95"),
        Quantile("worst", "path_max_error_mm", "max"),
        Figure("iterations/instant", "iterations_per_instant_mean", 2),
        JointRange("{joint} range [rad]"),
        Figure("violations", "limit_violations"),
        Figure("guarded steps", "clearance_safeguard_activations"),
        Figure("step [us]", "step_us_median", 1),
    ]


def shelf_columns(task: Task) -> list[Column]:
    """The positioning kind's accuracy and the collisions."""
    return [
        *task.positioning_columns(),
        *clearance_columns(),
        Figure("integral cost", "integral_cost", 4),
        JointRange("{joint} range [rad]"),
        Figure("violations", "limit_violations"),
        Figure("guarded steps", "clearance_safeguard_activations"),
        Figure("step [us]", "step_us_median", 1),
    ]


_SCENES = "a controller built per scene for the row's cost (clearance-aware under the clearance cost); "
#: The paper's ellipse with a ball on the elbow's unobstructed path.
ELLIPSE_OBSTACLE = Experiment(
    "ellipse-obstacle",
    _tracking(_ellipse_cases, "ellipse-obstacle"),
    scene_columns,
    tasks=("position",),
    captions={"position": "the paper's ellipse from its start, a 50 mm ball where the elbow goes without it"},
    by_default=False,
    scenes=_scenes(_ellipse_cases),
)
#: Reaching into a shelf from seeded starts in front of it.
SHELF = Experiment(
    "shelf",
    _run_shelf,
    shelf_columns,
    tasks=("position",),
    captions={
        "position": "three targets inside a five-board shelf, seeded collision-free starts in front of it"
    },
    by_default=False,
    scenes=_scenes(shelf_cases),
)
#: Seeded scenes, obstacles on the path the arm takes without them.
SCENE_FAMILY = Experiment(
    "scene-family",
    _tracking(_family_cases, "scene-family"),
    scene_columns,
    tasks=("position",),
    captions={"position": _SCENES + "obstacles cut each path's unobstructed arm (experiments.scene_family)"},
    by_default=False,
    scenes=_scenes(_family_cases),
)
#: Seeded paths on which the unobstructed arm touches itself.
SELF_COLLISION = Experiment(
    "self-collision",
    _tracking(_self_cases, "self-collision"),
    scene_columns,
    tasks=("position",),
    captions={"position": _SCENES + "paths on which the unobstructed arm touches itself"},
    by_default=False,
    scenes=_scenes(_self_cases),
)

"""Tracking a seeded family of paths in the box with the Section VI-A rule.

The paper tracks one ellipse. This experiment tracks many paths anywhere in
the critic's box: ellipses of random centre, semi-axes, height and tilt,
straight segments out and back, and splines through random waypoints. Every
path advances a fixed arc length per instant (the paper's ellipse: 7.5 mm).
Each instant is iterated on the model as on the ellipse (``iterate_instant``),
and the experiment also watches the predicted error *within* an instant: an
instant where it grows from one iteration to the next is one where the
controller oscillates instead of converging.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import paper
from ..controller import Controller
from ..costs import Cost
from ..exceptions import InvalidInputError, WorkspaceError
from ..robots.robot import Robot
from ..validation import as_box
from .common import common_metrics, make_metrics
from .ellipse import check_tracking, track_points
from .records import ExperimentResult, Trajectory

#: Kinds of path in the family, in the order they are dealt out.
KINDS = ("ellipse", "segment", "spline")
#: Arc length per instant [m]: the paper's ellipse, 0.15 m x 0.05 rad.
STEP_LENGTH = paper.ELLIPSE_RADIUS * paper.ELLIPSE_RATE
#: An instant's error "grew" if one iteration ends this much further than the one before [m].
GROWTH_TOLERANCE = 1e-6
#: The issue's bar on a path's largest tracking error [mm].
MAX_ERROR_BAR_MM = 12.0


@dataclass(frozen=True)
class TrackedPath:
    """One path of the family: its desired tip positions instant by instant.

    Attributes:
        kind: ``"ellipse"``, ``"segment"`` or ``"spline"``.
        points: x_d(t_0), ..., x_d(t_T) [m], ``(T + 1, 3)``.
    """

    kind: str
    points: np.ndarray

    @property
    def instants(self) -> int:
        """Instants to track (the start point excluded)."""
        return len(self.points) - 1


def _resample(dense: np.ndarray, step: float, instants: int) -> np.ndarray:
    """Points every ``step`` [m] of arc length along a dense polyline, at most ``instants + 1``."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    s = np.arange(0.0, arc[-1] + 1e-12, step)[: instants + 1]
    return np.stack([np.interp(s, arc, dense[:, j]) for j in range(3)], axis=1)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about a unit ``axis`` by ``angle`` [rad] (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * k @ k


def _ellipse(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A dense closed ellipse: random semi-axes, yaw, tilt up to 30 deg, centre in the box."""
    a, b = rng.uniform(0.05, 0.15, size=2)
    yaw, tilt = rng.uniform(0.0, np.pi), rng.uniform(0.0, np.pi / 6.0)
    heading = rng.uniform(0.0, 2.0 * np.pi)
    tilt_axis = np.array([np.cos(heading), np.sin(heading), 0.0])
    rotation = _rotation(tilt_axis, tilt) @ _rotation(np.array([0.0, 0.0, 1.0]), yaw)
    angle = np.linspace(0.0, 2.0 * np.pi, 2001)
    local = np.stack([a * np.cos(angle), b * np.sin(angle), np.zeros_like(angle)], axis=1) @ rotation.T
    reach = np.abs(local).max(axis=0)
    centre = rng.uniform(lo + reach, np.maximum(hi - reach, lo + reach))
    return centre + local


def _segment(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A straight segment at least 0.15 m long, out and back (a reversal mid-path)."""
    while True:
        a, b = rng.uniform(lo, hi, size=(2, 3))
        if np.linalg.norm(b - a) >= 0.15:
            t = np.linspace(0.0, 1.0, 1001)[:, None]
            return np.concatenate([a + t * (b - a), b + t[1:] * (a - b)])


def _spline(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A Catmull-Rom spline through 5 random waypoints in the box (clipped to it)."""
    waypoints = rng.uniform(lo, hi, size=(5, 3))
    padded = np.concatenate([waypoints[:1], waypoints, waypoints[-1:]])
    t = np.linspace(0.0, 1.0, 401)[:-1, None]
    pieces = []
    for p0, p1, p2, p3 in zip(padded, padded[1:], padded[2:], padded[3:]):
        pieces.append(
            0.5
            * (
                2.0 * p1
                + (p2 - p0) * t
                + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t**2
                + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t**3
            )
        )
    return np.clip(np.concatenate([*pieces, waypoints[-1:]]), lo, hi)


_MAKERS = {"ellipse": _ellipse, "segment": _segment, "spline": _spline}


def path_family(
    count: int = 50,
    *,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
    margin: float = 0.02,
    step: float = STEP_LENGTH,
    instants: int = paper.INSTANTS_PER_CYCLE,
    accept: Callable[[TrackedPath], bool] | None = None,
) -> list[TrackedPath]:
    """``count`` seeded paths inside ``box`` shrunk by ``margin`` [m], kinds dealt in turn.

    Args:
        count: Number of paths (ellipses, segments and splines in turn).
        seed: Seed of every draw; the same seed gives the same family.
        box: ``(lower, upper)`` corners [m].
        margin: Clearance from the box faces [m].
        step: Arc length per instant [m].
        instants: Cap of instants per path (one paper cycle by default).
        accept: Keeps a drawn path if it returns true (e.g. the arm can follow it);
            a refused path is drawn again.

    Raises:
        InvalidInputError: A non-positive count, step or cap, or a margin that empties the box.
        WorkspaceError: ``accept`` refused 20 paths for every one asked.
    """
    lo, hi = as_box(*box)
    lo, hi = lo + margin, hi - margin
    if int(count) != count or count < 1 or not step > 0.0 or int(instants) != instants or instants < 1:
        raise InvalidInputError(
            f"count and instants must be positive integers and step positive; got {count!r}, "
            f"{instants!r}, {step!r}"
        )
    if not np.all(lo < hi):
        raise InvalidInputError(f"a margin of {margin} m leaves no room in the box; use a smaller one")
    rng = np.random.default_rng(seed)
    out: list[TrackedPath] = []
    for _ in range(20 * int(count)):
        kind = KINDS[len(out) % len(KINDS)]
        path = TrackedPath(kind, _resample(_MAKERS[kind](rng, lo, hi), step, int(instants)))
        if accept is None or accept(path):
            out.append(path)
            if len(out) == count:
                return out
    raise WorkspaceError(
        f"only {len(out)} of {20 * int(count)} drawn paths were accepted; the box "
        f"{lo.tolist()} .. {hi.tolist()} [m] is largely out of reach: shrink or move it"
    )


def _solution_inside(
    robot: Robot,
    point: np.ndarray,
    pool: np.ndarray,
    tips: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    attempts: int,
) -> np.ndarray | None:
    """Newton steps to ``point`` from the ``attempts`` pool configurations nearest it; the first inside."""
    for index in np.argsort(np.linalg.norm(tips - point, axis=1), kind="stable")[:attempts]:
        try:
            q = robot.solve_position(point, pool[index])
        except WorkspaceError:
            continue
        if np.all((q > lower) & (q < upper)):
            return q
    return None


def path_start(
    robot: Robot,
    path: TrackedPath,
    pool: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    clearance: float = 0.02,
) -> np.ndarray | None:
    """A start on the path's first point, if the whole path is in reach inside the bounds.

    The start is a Newton solution (``Robot.solve_position``) from one of the
    32 pool configurations nearest the first point, with every joint
    ``clearance`` of its range inside ``(lower, upper)``. The path is in reach
    if every 5th point has a solution strictly inside the bounds from one of
    the 8 pool configurations nearest it, each point on its own: no
    controller and no continuation decides which paths are kept.
    ``None`` if either fails.
    """
    tips = robot.positions(pool)
    span = upper - lower
    start = _solution_inside(
        robot, path.points[0], pool, tips, lower + clearance * span, upper - clearance * span, 32
    )
    if start is None:
        return None
    for point in path.points[5::5]:
        if _solution_inside(robot, point, pool, tips, lower, upper, 8) is None:
            return None
    return start


@dataclass(frozen=True)
class PathRun:
    """One tracked path: the trajectory and what happened inside each instant.

    Attributes:
        path: The path.
        trajectory: One row per instant.
        converged: Per instant, whether the predicted error fell below epsilon_max.
        grew: Per instant, whether the predicted error grew between two iterations.
        largest_increase: Per instant, the largest growth between two iterations [m].
    """

    path: TrackedPath
    trajectory: Trajectory
    converged: np.ndarray
    grew: np.ndarray
    largest_increase: np.ndarray

    @property
    def tracking_error_mm(self) -> np.ndarray:
        """||x_d(t_k) - x(t_k)|| after each instant [mm]."""
        return self.trajectory.error_norm[1:] * 1e3


def track_path(
    controller: Controller,
    cost: Cost,
    path: TrackedPath,
    q0: np.ndarray,
    *,
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> PathRun:
    """Track ``path`` from ``q0``, iterating each instant on the model (Section VI-A)."""
    check_tracking(1, epsilon_max, max_iterations)
    run = track_points(
        controller,
        cost,
        q0,
        path.points,
        epsilon_max=epsilon_max,
        max_iterations=max_iterations,
        growth_tolerance=GROWTH_TOLERANCE,
    )
    return PathRun(path, *run)


def _quantiles(values: np.ndarray) -> dict[str, float]:
    return {
        "min": float(values.min()),
        "median": float(np.median(values)),
        "p95": float(np.quantile(values, 0.95)),
        "max": float(values.max()),
    }


def tracking_family_metrics(controller: Controller, cost: Cost, runs: list[PathRun]) -> dict[str, object]:
    """SPEC section 8 tracking metrics over the family, and per-path distributions.

    ``tracking_error_mm_max`` and ``_rms`` pool every instant of every path;
    ``path_max_error_mm`` and ``path_rms_error_mm`` are the distributions
    (min, median, 95th percentile, max) of each path's own max and rms.
    """
    per_max = np.array([r.tracking_error_mm.max() if r.tracking_error_mm.size else np.inf for r in runs])
    per_rms = np.array([np.sqrt(np.mean(r.tracking_error_mm**2)) if r.grew.size else np.inf for r in runs])
    errors = np.concatenate([r.tracking_error_mm for r in runs])
    iterations = np.concatenate([np.asarray(r.trajectory.iterations, dtype=float) for r in runs])
    converged = np.concatenate([r.converged for r in runs])
    lower, upper = cost.joint_bounds(controller.robot)
    return {
        "tracking_error_mm_max": float(errors.max()) if errors.size else None,
        "tracking_error_mm_rms": float(np.sqrt(np.mean(errors**2))) if errors.size else None,
        "iterations_per_instant_mean": float(iterations.mean()) if iterations.size else None,
        "iterations_per_instant_max": int(iterations.max()) if iterations.size else None,
        "success_rate": float(converged.mean()) if converged.size else 0.0,
        "paths": len(runs),
        "paths_within_12mm": float(np.mean(per_max <= MAX_ERROR_BAR_MM)),
        "path_max_error_mm": _quantiles(per_max),
        "path_rms_error_mm": _quantiles(per_rms),
        "instants_error_grew": int(sum(int(r.grew.sum()) for r in runs)),
        "paths_error_grew": int(sum(bool(r.grew.any()) for r in runs)),
        **common_metrics([r.trajectory for r in runs], lower, upper, controller),
    }


def family_starts(
    robot: Robot,
    cost: Cost,
    *,
    paths: int = 50,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
) -> list[tuple[TrackedPath, np.ndarray]]:
    """The family's paths in reach under the cost's joint bounds, each with its start (:func:`path_start`)."""
    lower, upper = cost.joint_bounds(robot)
    pool = robot.sample_configurations(512, *box, seed=seed, joint_lower=lower, joint_upper=upper)
    starts: dict[int, np.ndarray] = {}

    def reachable(path: TrackedPath) -> bool:
        start = path_start(robot, path, pool, lower, upper)
        if start is not None:
            starts[id(path)] = start
        return start is not None

    return [(path, starts[id(path)]) for path in path_family(paths, seed=seed, box=box, accept=reachable)]


def tracking_family(
    controller: Controller,
    cost: Cost,
    *,
    paths: int = 50,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> ExperimentResult:
    """The tracking experiment: every path of :func:`path_family` from a seeded start.

    Starts respect the cost's joint bounds (theta_4 in (-1.25, 1.25) for the
    paper's joint-limit cost) and are the same for every controller.

    Args:
        controller: Any controller.
        cost: Cost of the runs (its bounds also bound the starts).
        paths: Paths in the family.
        seed: Seed of the paths and of the starts.
        box: Box the paths lie in [m].
        epsilon_max: Predicted-error tolerance of the iteration [m].
        max_iterations: Cap of iterations per instant.
    """
    family = family_starts(controller.robot, cost, paths=paths, seed=seed, box=box)
    runs = [
        track_path(controller, cost, path, q0, epsilon_max=epsilon_max, max_iterations=max_iterations)
        for path, q0 in family
    ]
    metrics = make_metrics(**tracking_family_metrics(controller, cost, runs))
    return ExperimentResult(
        "tracking", cost.name, controller.name, tuple(r.trajectory for r in runs), metrics
    )

"""Tracking many times: the ellipse from many seeded starts, and a seeded family of paths.

Both are the tracking kind (:mod:`.tracking`) run over starts and paths chosen
before any controller runs (:mod:`.paths`); their rows give distributions over
the starts or paths beside the pooled tracking metrics. The family also watches
the predicted error *within* an instant: an instant where it grows from one
iteration to the next is one where the controller oscillates instead of
converging.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .. import paper
from ..columns import Column, Figure, JointRange, Quantile
from ..controller import Controller
from ..costs import Cost
from ..tasks import Task
from .common import common_metrics
from .experiment import Experiment, row_name
from .metrics import FamilyMetrics, StartsMetrics
from .paths import STARTS, EllipsePath, TrackedPath, ellipse_starts, family_starts
from .records import ExperimentResult, Trajectory
from .tracking import check_tracking, max_or_none, rms_or_none, run_ellipse, track_targets

if TYPE_CHECKING:
    from .settings import Settings

#: An instant's error "grew" if one iteration ends this much further than the one before [m].
GROWTH_TOLERANCE = 1e-6
#: The bar on a path's largest tracking error [mm].
MAX_ERROR_BAR_MM = 12.0


def _per_start(trajectories: list[Trajectory], lower: np.ndarray, upper: np.ndarray) -> dict[str, np.ndarray]:
    """Per start: max and rms tracking error [mm], iterations per instant, violations, cost."""
    errors = [t.error_norm[1:] * 1e3 for t in trajectories]
    return {
        "tracking_error_mm_max": np.array([max_or_none(e) or 0.0 for e in errors]),
        "tracking_error_mm_rms": np.array([rms_or_none(e) or 0.0 for e in errors]),
        "iterations_per_instant": np.array(
            [float(np.mean(t.iterations)) if t.iterations is not None else np.nan for t in trajectories]
        ),
        "limit_violations": np.array(
            [int(np.any((lower >= t.q) | (upper <= t.q), axis=1).sum()) for t in trajectories]
        ),
        "integral_cost": np.array([t.cost for t in trajectories]),
    }


def spread_metrics(trajectories: list[Trajectory], lower: np.ndarray, upper: np.ndarray) -> dict[str, object]:
    """Median and worst over the starts of each per-start figure (worst: the largest)."""
    per_start = _per_start(trajectories, lower, upper)
    out: dict[str, object] = {}
    for name, values in per_start.items():
        # An infinite joint-limit cost is the worst case; the median may still be finite.
        median, worst = float(np.median(values)), float(np.max(values))
        out[f"{name}_median"] = median if np.isfinite(median) else None
        out[f"{name}_worst"] = worst if np.isfinite(worst) else None
    out["starts_with_violations"] = int(np.sum(per_start["limit_violations"] > 0))
    return out


def ellipse_from_starts(
    controller: Controller,
    cost: Cost,
    *,
    path: EllipsePath | None = None,
    starts: int = STARTS,
    seed: int = 0,
    cycles: int = 1,
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> ExperimentResult:
    """The ellipse (Section VI-A's iteration) from ``starts`` seeded starts, as one result.

    The SPEC section 8 fields pool every start: ``tracking_error_mm_max`` is the worst
    instant of any start, ``tracking_error_mm_rms`` the rms over all instants,
    ``iterations_per_instant_mean`` the mean over all instants. The ``*_median`` and
    ``*_worst`` fields give the spread over the starts.

    Args:
        controller: Any controller.
        cost: Cost of the run; its joint bounds bound the starts.
        path: The ellipse, eq. (18) by default.
        starts: Number of starts (:func:`ellipse_starts`).
        seed: Seed of the starts; every controller gets the same ones.
        cycles: Cycles of the ellipse per start.
        epsilon_max: Predicted-error tolerance of the iteration [m].
        max_iterations: Cap of iterations per instant.
    """
    robot = controller.robot
    path = path or EllipsePath()
    lower, upper = cost.joint_bounds(robot)
    q0s = ellipse_starts(robot, lower, upper, path, count=starts, seed=seed)
    tracking = {"path": path, "cycles": cycles, "epsilon_max": epsilon_max, "max_iterations": max_iterations}
    runs = [run_ellipse(controller, cost, q0, **tracking) for q0 in q0s]  # type: ignore[arg-type]
    trajectories = [t for t, _ in runs]
    errors = np.concatenate([t.error_norm[1:] for t in trajectories]) * 1e3
    iterations = np.concatenate([t.iterations for t in trajectories if t.iterations is not None])
    converged = np.concatenate([c for _, c in runs])
    values = {
        "tracking_error_mm_max": max_or_none(errors),
        "tracking_error_mm_rms": rms_or_none(errors),
        "iterations_per_instant_mean": float(iterations.mean()) if iterations.size else None,
        "success_rate": float(converged.mean()) if converged.size else 0.0,
        "steps_budget": max_iterations,
        **common_metrics(trajectories, lower, upper, controller),
        **spread_metrics(trajectories, lower, upper),
    }
    metrics = StartsMetrics(**values)  # type: ignore[arg-type]
    return ExperimentResult(
        row_name(controller.task, "ellipse-starts"),
        cost.name,
        controller.name,
        tuple(trajectories),
        metrics,
        task=controller.task,
    )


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
    task = controller.task
    points = path.points
    targets = [
        task.check_target(t) for t in task.path_targets(controller.robot, points, q0, np.zeros(len(points)))
    ]
    run = track_targets(
        controller,
        cost,
        q0,
        targets,
        epsilon_max=epsilon_max,
        max_iterations=max_iterations,
        growth_tolerance=GROWTH_TOLERANCE,
    )
    return PathRun(path, *run)


def quantiles(values: np.ndarray) -> dict[str, float]:
    """min, median, 95th percentile and max of ``values``."""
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
        "path_max_error_mm": quantiles(per_max),
        "path_rms_error_mm": quantiles(per_rms),
        "instants_error_grew": int(sum(int(r.grew.sum()) for r in runs)),
        "paths_error_grew": int(sum(bool(r.grew.any()) for r in runs)),
        **common_metrics([r.trajectory for r in runs], lower, upper, controller),
    }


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
    family = family_starts(
        controller.robot, cost.joint_bounds(controller.robot), paths=paths, seed=seed, box=box
    )
    runs = [
        track_path(controller, cost, path, q0, epsilon_max=epsilon_max, max_iterations=max_iterations)
        for path, q0 in family
    ]
    metrics = FamilyMetrics(**tracking_family_metrics(controller, cost, runs))  # type: ignore[arg-type]
    return ExperimentResult(
        row_name(controller.task, "tracking"),
        cost.name,
        controller.name,
        tuple(r.trajectory for r in runs),
        metrics,
        task=controller.task,
    )


def starts_columns(task: Task) -> list[Column]:
    """Median / worst over the starts of each start's figures."""

    def spread(header: str, name: str, digits: int = 2) -> Column:
        return Figure(header, (f"{name}_median", f"{name}_worst"), digits)

    return [
        spread("max err [mm] med/worst", "tracking_error_mm_max"),
        spread("rms [mm] med/worst", "tracking_error_mm_rms"),
        spread("iter/instant med/worst", "iterations_per_instant", 3),
        spread("violating instants med/worst", "limit_violations", 0),
        Figure("starts violating", "starts_with_violations"),
        spread("cost med/worst", "integral_cost", 4),
        Figure("step [us]", "step_us_median", 1),
    ]


def family_columns(task: Task) -> list[Column]:
    """The distribution over paths of each path's max and rms error, iterations, growth."""
    return [
        Figure("paths", "paths"),
        Figure("max <= 12 mm", "paths_within_12mm"),
        Quantile("path max [mm] median", "path_max_error_mm", "median"),
        Quantile("p95", "path_max_error_mm", "p95"),
        Quantile("worst", "path_max_error_mm", "max"),
        Quantile("path rms [mm] median", "path_rms_error_mm", "median"),
        Figure("iterations/instant", "iterations_per_instant_mean", 2),
        Figure("max", "iterations_per_instant_max"),
        Figure("instants error grew", "instants_error_grew"),
        JointRange("{joint} range [rad]"),
        Figure("violations", "limit_violations"),
        Figure("step [us]", "step_us_median", 1),
    ]


def _run_starts(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return ellipse_from_starts(
        controller, cost, path=s.ellipse, starts=s.ellipse_starts, seed=s.seed, cycles=s.cycles
    )


def _run_family(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return tracking_family(controller, cost, paths=s.runs, seed=s.seed, box=s.box)


#: The ellipse from seeded starts, chosen without running any controller.
ELLIPSE_STARTS = Experiment(
    "ellipse-starts",
    _run_starts,
    starts_columns,
    tasks=("position",),
    captions={
        "position": "seeded starts on x_d(t_0) inside the experiment's bounds, chosen without running any "
        "controller; median / worst over the starts"
    },
    tuned_on="ellipse-starts",
)
#: A seeded family of ellipses, segments and splines in the box.
TRACKING = Experiment("tracking", _run_family, family_columns, tasks=("position",))

"""The ellipse from many seeded starts, chosen without running any controller.

One start decides little: the paper-like start of :data:`.ellipse.POWERCUBE_START`
was picked on the quadratic SNAC's own run (its theta_4 range, Fig. 19), so every
controller scored from it is scored on SNAC's ground. Here the starts are drawn
before any controller runs: seeded uniform joint configurations inside the
experiment's joint bounds, each moved by Newton steps onto x_d(t_0), kept if every
joint ends a ``clearance`` share of its range inside those bounds. Every controller
tracks the ellipse from every start; the metrics give medians and worst cases over
the starts.
"""

from __future__ import annotations

import numpy as np

from .. import paper
from ..controller import Controller
from ..costs import Cost
from ..exceptions import InvalidInputError, WorkspaceError
from ..robots.robot import Robot
from .common import common_metrics, make_metrics
from .ellipse import EllipsePath, max_or_none, rms_or_none, run_ellipse
from .records import ExperimentResult, Trajectory

#: Starts of the ``ellipse-starts`` experiment.
STARTS = 20
#: Share of each joint's range a start keeps from the experiment's bounds.
CLEARANCE = 0.05


def ellipse_starts(
    robot: Robot,
    lower: object,
    upper: object,
    path: EllipsePath | None = None,
    *,
    count: int = STARTS,
    seed: int = 0,
    clearance: float = CLEARANCE,
    attempts: int = 100,
) -> np.ndarray:
    """``count`` configurations with the tip at x_d(t_0), each well inside ``[lower, upper]``.

    Args:
        robot: The robot.
        lower: Lower joint bounds of the experiment [rad].
        upper: Upper joint bounds [rad].
        path: The ellipse, eq. (18) by default.
        count: Starts wanted.
        seed: Seed of the random joint seeds; the same seed gives the same starts.
        clearance: Share of each joint's range a start keeps from ``lower`` and ``upper``.
        attempts: Random joint seeds tried per start wanted.

    Returns:
        ``(count, nq)`` starts, in the order they were found.

    Raises:
        InvalidInputError: ``count`` is not a positive integer or ``clearance`` is outside [0, 0.5).
        WorkspaceError: Fewer than ``count`` seeds reached x_d(t_0) with that clearance.
    """
    if int(count) != count or count < 1:
        raise InvalidInputError(f"count must be a positive integer, got {count!r}")
    if not 0.0 <= clearance < 0.5:
        raise InvalidInputError(f"clearance is a share of the joint range in [0, 0.5), got {clearance!r}")
    lo = np.broadcast_to(np.asarray(lower, dtype=float), (robot.nq,))
    hi = np.broadcast_to(np.asarray(upper, dtype=float), (robot.nq,))
    inner_lo, inner_hi = lo + clearance * (hi - lo), hi - clearance * (hi - lo)
    target = (path or EllipsePath()).point(0)
    rng = np.random.default_rng([seed, 2])
    found: list[np.ndarray] = []
    for _ in range(int(count) * attempts):
        try:
            q = robot.solve_position(target, rng.uniform(inner_lo, inner_hi))
        except WorkspaceError:
            continue
        if np.all((q > inner_lo) & (q < inner_hi)):
            found.append(q)
            if len(found) == count:
                return np.array(found)
    raise WorkspaceError(
        f"only {len(found)} of {int(count) * attempts} random seeds put the tip of {robot.name} at the "
        f"ellipse's first point {np.round(target, 4).tolist()} [m] with every joint {100 * clearance:.0f} % "
        f"of its range inside the bounds; ask for fewer than {count} starts, a smaller clearance, or "
        "fit the ellipse inside the reachable workspace"
    )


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
    metrics = make_metrics(**values)
    return ExperimentResult("ellipse-starts", cost.name, controller.name, tuple(trajectories), metrics)

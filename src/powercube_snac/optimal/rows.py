"""The ``optimal`` row of a comparison, and every controller's cost ratio to it.

After the positioning experiments ran, each (experiment, cost) gets one more
result, ``controller: "optimal"``: for every run (same start, same target,
same horizon, same ``Cost.trajectory_cost``) the best path of
:func:`.reference.optimal_run`, warm-started from the best controller's run.
Each controller's metrics then carry ``cost_ratio_to_optimal_*`` (its cost
over the reference's, run by run).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Protocol

import numpy as np

from .. import paper
from ..costs import Cost
from ..exceptions import InvalidInputError
from ..experiments import PositioningMetrics, find_experiment
from ..experiments.records import ExperimentResult, Trajectory, finite_or_none
from ..robots.robot import Robot
from ..tasks import Task
from .reference import OptimalRun, optimal_run


class Comparison(Protocol):
    """What the rows need of a comparison (:class:`powercube_snac.comparison.Comparison`)."""

    results: list[ExperimentResult]

    def find(self, experiment: str, cost: str, controller: str) -> ExperimentResult | None:
        """The result of one experiment x cost x controller, if it was run."""


#: Name of the reference row.
NAME = "optimal"
#: Relative slack of "a controller beats the reference" (solver and round-off tolerance).
TOLERANCE = 1e-9


def _ratios(results: Sequence[ExperimentResult], reference: np.ndarray) -> list[np.ndarray]:
    return [np.array([t.cost for t in r.trajectories]) / reference for r in results]


def cost_ratios(comparison: Comparison, experiment: str, cost: str) -> dict[str, np.ndarray]:
    """Run-by-run cost / optimal cost of every controller (``inf`` past a joint bound).

    Empty if the comparison has no optimal row for ``experiment`` x ``cost``.
    """
    reference = comparison.find(experiment, cost, NAME)
    if reference is None:
        return {}
    optimum = np.array([t.cost for t in reference.trajectories])
    results = [r for r in comparison.results if (r.experiment, r.cost) == (experiment, cost)]
    results = [r for r in results if r.controller != NAME]
    return {r.label: ratio for r, ratio in zip(results, _ratios(results, optimum))}


def _summary(values: np.ndarray) -> tuple[float | None, float | None, float | None, float | None]:
    """Mean, median, max and min over the finite entries."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return None, None, None, None
    return float(finite.mean()), float(np.median(finite)), float(finite.max()), float(finite.min())


def _shared_runs(results: Sequence[ExperimentResult]) -> int:
    """Number of runs, after checking every controller ran the same starts and targets."""
    first = results[0].trajectories
    for result in results[1:]:
        same = len(result.trajectories) == len(first) and all(
            np.array_equal(a.q[0], b.q[0]) and np.array_equal(a.task_target, b.task_target)
            for a, b in zip(result.trajectories, first)
        )
        if not same:
            raise InvalidInputError(
                f"{result.controller} and {results[0].controller} did not run the same starts and "
                f"targets in {result.experiment} / {result.cost}; run them with one Settings"
            )
    return len(first)


def reference_runs(
    robot: Robot, cost: Cost, results: Sequence[ExperimentResult], horizon: int, *, warm: bool = True
) -> list[OptimalRun]:
    """The optimal run of every start and target the controllers ran.

    Args:
        robot: The robot.
        cost: The cost of the results.
        results: One experiment x cost, one result per controller (same starts).
        horizon: Steps of the reference (the runs' steps).
        warm: Also start from the best controller's run (lowest finite cost).
    """
    runs = []
    for i in range(_shared_runs(results)):
        trajectories = {r.label: r.trajectories[i] for r in results}
        first = next(iter(trajectories.values()))
        finite = {name: t for name, t in trajectories.items() if math.isfinite(t.cost)}
        guesses = {}
        if warm and finite:
            name = min(finite, key=lambda n: finite[n].cost)
            guesses[name] = finite[name].q
        target, task = first.task_target, results[0].task
        runs.append(optimal_run(robot, cost, first.q[0], target, horizon=horizon, guesses=guesses, task=task))
    return runs


def optimal_result(
    robot: Robot, cost: Cost, experiment: str, runs: Sequence[OptimalRun], results: Sequence[ExperimentResult]
) -> ExperimentResult:
    """The ``optimal`` row: the reference paths as trajectories, with the positioning metrics.

    Args:
        robot: The robot.
        cost: The cost.
        experiment: Experiment name.
        runs: The reference of every run.
        results: The controllers' results it was computed for (targets, notes).
    """
    task = results[0].task
    trajectories = [
        Trajectory(
            q=run.q,
            x=robot.positions(run.q),
            x_d=np.broadcast_to(source.x_d[0], (len(run.q), 3)).copy(),
            dq=np.diff(run.q, axis=0),
            step_us=np.array([]),
            cost=run.cost,
            # The reference carries what the controllers' runs carry.
            task_errors=_task_errors(task, robot, run.q, source),
            target=source.target,
        )
        for run, source in zip(runs, results[0].trajectories)
    ]
    horizon = len(runs[0].q) - 1
    reached = [t.first_step_below(paper.ACCURACY) for t in trajectories]
    steps_to = np.array([np.inf if r is None else r for r in reached], dtype=float)
    lower, upper = cost.joint_bounds(robot)
    Q = np.concatenate([t.q for t in trajectories])
    costs = np.array([run.cost for run in runs])
    bounds = [run.lower_bound for run in runs if run.lower_bound is not None]
    task_fields = task.positioning_fields(trajectories)
    metrics = PositioningMetrics(
        steps_to_accuracy_median=finite_or_none(np.median(steps_to)),
        steps_to_accuracy_max=finite_or_none(steps_to.max()),
        success_rate=task_fields.pop("success_rate"),
        task_fields=task_fields,
        steps_budget=horizon,
        joint_min_rad=Q.min(axis=0).tolist(),
        joint_max_rad=Q.max(axis=0).tolist(),
        limit_violations=int(np.any((lower >= Q) | (upper <= Q), axis=1).sum()),
        integral_cost=finite_or_none(costs.mean()),
        integral_cost_finite_runs=int(np.isfinite(costs).sum()),
        runs=len(runs),
        cost_ratio_to_optimal_mean=1.0,
        cost_ratio_to_optimal_median=1.0,
        cost_ratio_to_optimal_max=1.0,
        cost_ratio_to_optimal_min=1.0,
        integral_cost_lower_bound=float(np.mean(bounds)) if bounds else None,
        notes=_notes(cost, runs, results),
    )
    return ExperimentResult(
        experiment, cost.name, NAME, tuple(trajectories), metrics, settings=None, task=task
    )


def _task_errors(task: Task, robot: Robot, Q: np.ndarray, source: Trajectory) -> dict[str, np.ndarray]:
    """The task's errors beside the tip's at every configuration of the reference path."""
    if not source.task_errors:
        return {}
    table = task.error_table(robot, Q, task.check_target(source.task_target))
    return {name: table[name] for name in source.task_errors}


def _notes(cost: Cost, runs: Sequence[OptimalRun], results: Sequence[ExperimentResult]) -> list[str]:
    costs = np.array([run.cost for run in runs])
    cold = np.array([run.cold_cost for run in runs])
    gap = cold / costs - 1.0
    # The check that can fail: controllers against the reference found without them.
    below = [np.array([t.cost for t in r.trajectories]) / cold for r in results]
    beaten = [int(np.sum(b < 1.0 - TOLERANCE)) for b in below]
    margin = max((float(1.0 - b.min()) for b in below), default=0.0)
    notes = [
        f"reference: J_c minimised over all {len(runs[0].q) - 1} steps (projected Gauss-Newton on "
        "theta_1..theta_H); starts: local LQR policy"
        + (", relaxed optimum, zig-zags" if cost.switching else "")
        + " and the best controller's run",
        f"controller-free starts alone reach the reference within {TOLERANCE:g} in "
        f"{int(np.sum(gap <= TOLERANCE))} of {len(runs)} runs (worst {100 * float(gap.max()):+.3g} %); "
        f"controller runs cheaper than that controller-free reference: {sum(beaten)}"
        + (f" (by up to {100 * margin:.3g} %)" if sum(beaten) else ""),
    ]
    if cost.switching:
        bounds = np.array([run.lower_bound for run in runs], dtype=float)
        notes.append(
            f"{cost.name} cost: the reference is the true cost (eq. 16, exact rule) of a feasible path, an "
            "upper bound U on the optimum; the relaxed cost (R = 1 after step 0), solved locally, gives L "
            "(a lower bound only if that non-convex solve is global: not certified); "
            f"L/U median {float(np.median(bounds / costs)):.3f}, min {float(np.min(bounds / costs)):.3f}"
        )
        plain = np.array([min(v for k, v in run.costs.items() if not k.startswith("zigzag")) for run in runs])
        notes.append(
            f"zig-zag paths (a tiny step toward mid-range buys R = 1 for the next move, eq. 16) give the "
            f"reference in {int(np.sum(costs < plain * (1 - TOLERANCE)))} of {len(runs)} runs; the best "
            f"path without them costs {100 * float(np.mean(plain / costs - 1)):.3g} % more on average"
        )
    else:
        converged = sum(run.converged for run in runs)
        notes.append(
            f"{converged} of {len(runs)} reference solves met the projected-gradient tolerance; tail "
            f"beyond the horizon (1/2 e_H^T P e_H) <= {max(run.tail for run in runs):.1e}"
        )
    return notes


def with_ratios(result: ExperimentResult, ratios: np.ndarray, bounds: np.ndarray | None) -> ExperimentResult:
    """``result`` with its ``cost_ratio_*`` fields set from run-by-run ratios."""
    mean, median, worst, best = _summary(ratios)
    notes = list(result.metrics.notes)
    finite = int(np.isfinite(ratios).sum())
    if finite < len(ratios):
        notes.append(f"cost_ratio_to_optimal over the {finite} of {len(ratios)} runs with a finite cost")
    if best is not None and best < 1.0 - TOLERANCE:
        notes.append(
            f"beats the optimal reference by {100 * (1 - best):.3g} % in a run: the reference is wrong"
        )
    to_bound = None
    if bounds is not None:
        costs = np.array([t.cost for t in result.trajectories])
        to_bound = _summary(costs / bounds)[0]
    positioning: PositioningMetrics = result.metrics  # type: ignore[assignment]  # an optimal experiment's
    metrics = replace(
        positioning,
        cost_ratio_to_optimal_mean=mean,
        cost_ratio_to_optimal_median=median,
        cost_ratio_to_optimal_max=worst,
        cost_ratio_to_optimal_min=best,
        cost_ratio_to_lower_bound_mean=to_bound,
        notes=notes,
    )
    return replace(result, metrics=metrics)


def add_optimal_reference(
    comparison: Comparison,
    robot: Robot,
    costs: Sequence[Cost],
    *,
    warm: bool = True,
    progress: Callable[[str], None] | None = None,
) -> None:
    """Add the ``optimal`` row after each positioning experiment x cost, and the ratios to it.

    Args:
        comparison: A comparison whose positioning experiments ran (modified in place).
        robot: Its robot.
        costs: Its costs (by name, as in the results).
        warm: Also start each reference from the best controller's run.
        progress: Called with a label after each reference row.
    """
    by_name = {cost.name: cost for cost in costs}
    groups = dict.fromkeys(
        (r.experiment, r.cost)
        for r in comparison.results
        if r.controller != NAME and find_experiment(r.experiment, r.task).optimal
    )
    for experiment, cost_name in groups:
        indices = [
            i
            for i, r in enumerate(comparison.results)
            if (r.experiment, r.cost) == (experiment, cost_name) and r.controller != NAME
        ]
        results = [comparison.results[i] for i in indices]
        cost = by_name[cost_name]
        horizon = max(len(t.dq) for r in results for t in r.trajectories)
        runs = reference_runs(robot, cost, results, horizon, warm=warm)
        reference = optimal_result(robot, cost, experiment, runs, results)
        optimum = np.array([run.cost for run in runs])
        bounds = None
        if cost.switching:
            bounds = np.array([run.lower_bound for run in runs], dtype=float)
        for i, ratio in zip(indices, _ratios(results, optimum)):
            comparison.results[i] = with_ratios(comparison.results[i], ratio, bounds)
        comparison.results.insert(indices[-1] + 1, reference)
        if progress is not None:
            progress(f"{experiment} / {cost_name} / {NAME}")

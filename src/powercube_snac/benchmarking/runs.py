"""One benchmark run: a controller from a seeded start toward a seeded reachable target, to tolerance.

A run ends at the first step where every error measure of the task is within its
tolerance (0.1 mm, 0.1 mrad), at the horizon, or where the controller fails. What
it reports (:class:`RunRecord`) is read at that end, so that a run of the optimum's
subsample, which takes the whole horizon for its integral cost, reports the same
numbers as the run stopped at its tolerance: the same steps, the same prefix.

The draws are per block of :data:`~.grid.BLOCK` targets: block ``b`` draws its starts
from ``[seed, b, 0]`` and its targets from ``[seed, b, 1]`` (NumPy's seed sequences),
so target ``i`` is the same whatever the number of targets or workers.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..controller import Controller
from ..costs import Cost
from ..exceptions import StepFailure
from ..experiments.common import move, timed_step
from ..robots.robot import Robot
from ..tasks import Task


@dataclass(frozen=True)
class Block:
    """Which of the seeded targets a job runs.

    Attributes:
        seed: The benchmark's seed.
        index: The block: targets ``index * size`` to ``index * size + size - 1``.
        size: Targets drawn per block (:data:`~.grid.BLOCK`).
        count: Targets of the block that run (the first ``count``; fewer in a last block).
        full: The first ``full`` runs take the whole horizon (the optimum's subsample).
        steps: The horizon.
    """

    seed: int
    index: int
    size: int
    count: int
    full: int
    steps: int


@dataclass(frozen=True)
class RunRecord:
    """What one run reports, read at its end (module docstring).

    Attributes:
        reached: The first step with every measure within tolerance (``None``: never).
        steps: Steps the run took to its end.
        errors: Each measure's error at the end [SI: m, rad], by measure name.
        touched_limit: A configuration up to the end at or past the cost's joint bounds.
        failure: What the controller raised, if it did (the run ends there).
        step_us: Median wall time of the run's controller calls [us] (``None``: no call).
        cost: The integral cost over the whole horizon (runs of the optimum's subsample that
            took it; ``None`` for the others, and for a run whose controller failed).
        path: theta_0..theta_H of such a run (the optimum's warm start).
        target: Its target as the controller took it (a tip position, a 4 x 4 transform).
    """

    reached: int | None
    steps: int
    errors: Mapping[str, float]
    touched_limit: bool
    failure: str | None = None
    step_us: float | None = None
    cost: float | None = None
    path: np.ndarray | None = None
    target: np.ndarray | None = None


def block_draws(
    robot: Robot, task: Task, cost: Cost, box: tuple[np.ndarray, np.ndarray], seed: int, index: int, size: int
) -> tuple[np.ndarray, Sequence[Any] | np.ndarray]:
    """The ``size`` starts and reachable targets of block ``index`` (inside the cost's joint bounds)."""
    bounds = cost.joint_bounds(robot)
    starts = robot.sample_configurations(
        size, *box, seed=np.random.default_rng([seed, index, 0]), joint_lower=bounds[0], joint_upper=bounds[1]
    )
    targets = task.reachable_targets(robot, size, np.random.default_rng([seed, index, 1]), box, bounds)
    return starts, targets


def _within(task: Task, errors: Mapping[str, float]) -> bool:
    return all(errors[m.name] < m.tolerance for m in task.measures)


def run_to_tolerance(
    controller: Controller, cost: Cost, q0: np.ndarray, target: object, steps: int, *, full: bool = False
) -> RunRecord:
    """Drive the tool from ``q0`` toward ``target`` until it is within tolerance, at most ``steps`` steps.

    ``full`` runs on to the horizon after the tolerance is met and adds the integral
    cost (realised steps, as every run of ``compare``) and the path; what the record
    reads at the run's end is the same either way.
    """
    robot, task = controller.robot, controller.task
    goal = task.check_target(target)
    stepped = task.step_target(goal)
    controller.reset()
    q = np.array(q0, dtype=float)
    path, times = [q], list[float]()
    errors = task.errors(robot, q, goal)
    reached = 0 if _within(task, errors) else None
    failure = None
    for k in range(steps):
        if reached is not None and not full:
            break
        try:
            dq = timed_step(controller, q, stepped, times)
        except StepFailure as exc:
            failure = str(exc)
            break
        q = move(robot, q, dq)
        path.append(q)
        if reached is None:
            errors = task.errors(robot, q, goal)
            reached = k + 1 if _within(task, errors) else None
    Q = np.array(path)
    end = reached if reached is not None else len(Q) - 1
    lower, upper = cost.joint_bounds(robot)
    record = RunRecord(
        reached=reached,
        steps=end,
        errors=dict(errors),
        touched_limit=bool(np.any((Q[: end + 1] <= lower) | (Q[: end + 1] >= upper))),
        failure=failure if reached is None else None,
        step_us=float(np.median(times[:end])) if end and times else None,
    )
    if not full or failure is not None:  # a failed run has no whole-horizon cost
        return record
    realised = np.diff(Q, axis=0)
    e = task.error_batch(robot, Q[:-1], goal)
    cost_value = float(cost.trajectory_cost(Q[:-1], e, realised))
    return replace(record, cost=cost_value, path=Q, target=np.asarray(stepped, dtype=float))


def run_block(
    controller: Controller,
    cost: Cost,
    box: tuple[np.ndarray, np.ndarray],
    block: Block,
    draws: tuple[np.ndarray, Sequence[Any] | np.ndarray] | None = None,
) -> list[RunRecord]:
    """The runs of ``block`` (its first ``block.full`` to the horizon); ``draws``: its draws, if made."""
    starts, targets = draws or block_draws(
        controller.robot, controller.task, cost, box, block.seed, block.index, block.size
    )
    return [
        run_to_tolerance(controller, cost, starts[i], targets[i], block.steps, full=i < block.full)
        for i in range(block.count)
    ]

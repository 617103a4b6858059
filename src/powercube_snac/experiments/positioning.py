"""Closed-loop positioning: fixed target and random targets from random starts (Section VI)."""

from __future__ import annotations

from collections import Counter

import numpy as np

from .. import paper
from ..controller import Controller
from ..costs import Cost
from ..exceptions import InvalidInputError, StepFailure
from ..validation import as_box, as_vector
from .common import common_metrics, make_metrics, move, timed_step
from .records import ExperimentResult, Trajectory, finite_or_none
from .status import run_status

#: Steps a positioning run may take.
STEPS = 150


def run_positioning(
    controller: Controller, cost: Cost, q0: np.ndarray, x_d: np.ndarray, *, steps: int = STEPS
) -> Trajectory:
    """Drive the tip from ``q0`` toward ``x_d`` [m] for ``steps`` steps.

    The run always takes all ``steps`` (so integral costs compare like with
    like); a target out of reach simply never gets close. A controller error
    ends the run early and is recorded in ``failure``. The run's cost charges
    the realised steps; the commanded ones are kept beside them.
    """
    if int(steps) != steps or steps < 1:
        raise InvalidInputError(f"steps must be a positive integer, got {steps}")
    robot = controller.robot
    controller.reset()
    q = np.array(q0, dtype=float)
    Q, X = [q], [robot.position(q)]
    DQ: list[np.ndarray] = []
    times: list[float] = []
    failure = None
    for _ in range(steps):
        try:
            dq = timed_step(controller, q, x_d, times)
        except StepFailure as exc:
            failure = str(exc)
            break
        q = move(robot, q, dq)
        DQ.append(dq)
        Q.append(q)
        X.append(robot.position(q))
    q_arr, x_arr = np.array(Q), np.array(X)
    commanded = np.array(DQ).reshape(-1, robot.nq)
    realised = np.diff(q_arr, axis=0)
    e = x_d - x_arr
    return Trajectory(
        q=q_arr,
        x=x_arr,
        x_d=np.broadcast_to(x_d, x_arr.shape).copy(),
        dq=realised,
        step_us=np.array(times),
        # One accounting: every run and the optimum pay for the step the arm made.
        cost=cost.trajectory_cost(q_arr[:-1], e[:-1], realised),
        failure=failure,
        dq_commanded=commanded,
        commanded_cost=cost.trajectory_cost(q_arr[:-1], e[:-1], commanded),
    )


def positioning_metrics(
    name: str, controller: Controller, cost: Cost, trajectories: list[Trajectory], steps: int
) -> ExperimentResult:
    """Summarise positioning runs as SPEC section 8 metrics."""
    reached = [t.first_step_below(paper.ACCURACY) for t in trajectories]
    steps_to = np.array([np.inf if r is None else r for r in reached], dtype=float)

    def error_after(k: int) -> float | None:
        errors = [t.error_norm[min(k, len(t.error_norm) - 1)] for t in trajectories]
        return float(np.median(errors) * 1e3)

    lower, upper = cost.joint_bounds(controller.robot)
    metrics = make_metrics(
        steps_to_accuracy_median=finite_or_none(np.median(steps_to)),
        steps_to_accuracy_max=finite_or_none(steps_to.max()),
        error_after_10_steps_mm_median=error_after(10),
        error_after_20_steps_mm_median=error_after(20),
        success_rate=float(np.isfinite(steps_to).mean()),
        steps_budget=steps,
        run_statuses=dict(
            Counter(run_status(t, controller.robot, lower, upper).status.value for t in trajectories)
        ),
        **common_metrics(trajectories, lower, upper, controller),
    )
    return ExperimentResult(name, cost.name, controller.name, tuple(trajectories), metrics)


def fixed_target(
    controller: Controller,
    cost: Cost,
    *,
    target: object = paper.FIXED_TARGET,
    starts: int = 50,
    steps: int = STEPS,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
) -> ExperimentResult:
    """One target, seeded random starts whose tip lies in ``box`` (Figs. 3 and 11).

    Args:
        controller: Any controller.
        cost: Cost of the run (integral cost, joint bounds of the starts).
        target: Tip target [m], (0.4, 0.1, 0.2) by default.
        starts: Number of random starts.
        steps: Steps per run.
        seed: Seed of the starts; the same seed gives every controller the same starts.
        box: Box the starting tips lie in [m].
    """
    x_d = as_vector(target, 3, "target")
    starts_q = starts_in_box(controller, cost, starts, seed, box)
    runs = [run_positioning(controller, cost, q0, x_d, steps=steps) for q0 in starts_q]
    return positioning_metrics("fixed-target", controller, cost, runs, steps)


def random_targets(
    controller: Controller,
    cost: Cost,
    *,
    runs: int = 50,
    steps: int = STEPS,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
) -> ExperimentResult:
    """Targets uniform in ``box``, each from its own random start (Figs. 5 and 13)."""
    lower, upper = as_box(*box)
    starts_q = starts_in_box(controller, cost, runs, seed, box)
    targets = np.random.default_rng([seed, 1]).uniform(lower, upper, size=(runs, 3))
    trajectories = [
        run_positioning(controller, cost, q0, x_d, steps=steps) for q0, x_d in zip(starts_q, targets)
    ]
    return positioning_metrics("random-targets", controller, cost, trajectories, steps)


def starts_in_box(
    controller: Controller, cost: Cost, n: int, seed: int, box: tuple[object, object]
) -> np.ndarray:
    """Seeded starts inside the experiment's joint bounds whose tip lies in ``box``."""
    lower, upper = cost.joint_bounds(controller.robot)
    return controller.robot.sample_configurations(
        n, *box, seed=np.random.default_rng([seed, 0]), joint_lower=lower, joint_upper=upper
    )

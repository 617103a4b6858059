"""The positioning kind: reach a fixed target or random targets from random starts (Section VI).

Written once for any task: the task gives the targets (the paper's tip position,
or a reachable pose at it; random reachable ones) and its own metrics and
columns beside the kind's (steps to 0.1 mm, statuses, integral costs, the ratios
to the optimum, which these experiments get).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import paper
from ..columns import Column, Figure, JointRange, Ratio
from ..controller import Controller
from ..costs import Cost
from ..exceptions import StepFailure
from ..tasks import Task
from ..validation import as_count
from .common import common_metrics, move, timed_step
from .experiment import Experiment, row_name
from .metrics import PositioningMetrics
from .records import ExperimentResult, Trajectory, finite_or_none
from .status import run_status

if TYPE_CHECKING:
    from .settings import Settings

#: Steps a positioning run may take.
STEPS = 150


def run_positioning(
    controller: Controller, cost: Cost, q0: np.ndarray, target: object, *, steps: int = STEPS
) -> Trajectory:
    """Drive the tool from ``q0`` toward ``target`` (a target of the controller's task) for ``steps`` steps.

    The run always takes all ``steps`` (so integral costs compare like with
    like); a target out of reach simply never gets close. A controller error
    ends the run early and is recorded in ``failure``. The run's cost charges
    the realised steps with the task's error e; the commanded ones are kept
    beside them.

    Raises:
        InvalidInputError: ``steps`` is not a positive integer, or a target the task does not take.
    """
    steps = as_count(steps, "steps")
    robot, task = controller.robot, controller.task
    goal = task.check_target(target)
    stepped = task.step_target(goal)
    controller.reset()
    q = np.array(q0, dtype=float)
    Q, DQ = [q], []
    times: list[float] = []
    failure = None
    for _ in range(steps):
        try:
            dq = timed_step(controller, q, stepped, times)
        except StepFailure as exc:
            failure = str(exc)
            break
        q = move(robot, q, dq)
        DQ.append(dq)
        Q.append(q)
    q_arr = np.array(Q)
    commanded = np.array(DQ).reshape(-1, robot.nq)
    realised = np.diff(q_arr, axis=0)
    e = task.error_batch(robot, q_arr[:-1], goal)
    x_arr = robot.positions(q_arr)
    table = task.error_table(robot, q_arr, goal) if len(task.measures) > 1 else {}  # beside the tip's
    return Trajectory(
        q=q_arr,
        x=x_arr,
        x_d=np.broadcast_to(task.target_position(goal), x_arr.shape).copy(),
        dq=realised,
        step_us=np.array(times),
        # One accounting: every run and the optimum pay for the step the arm made.
        cost=cost.trajectory_cost(q_arr[:-1], e, realised),
        failure=failure,
        dq_commanded=commanded,
        commanded_cost=cost.trajectory_cost(q_arr[:-1], e, commanded),
        task_errors={m.name: table[m.name] for m in task.measures[1:]},
        target=stepped,
    )


def positioning_metrics(
    controller: Controller, cost: Cost, trajectories: Sequence[Trajectory], steps: int
) -> PositioningMetrics:
    """The kind's metrics of positioning runs, the task's beside them."""
    reached = [t.first_step_below(paper.ACCURACY) for t in trajectories]
    steps_to = np.array([np.inf if r is None else r for r in reached], dtype=float)
    lower, upper = cost.joint_bounds(controller.robot)
    task_fields = controller.task.positioning_fields(trajectories)
    return PositioningMetrics(
        steps_to_accuracy_median=finite_or_none(np.median(steps_to)),
        steps_to_accuracy_max=finite_or_none(steps_to.max()),
        steps_budget=steps,
        success_rate=task_fields.pop("success_rate"),
        run_statuses=dict(
            Counter(run_status(t, controller.robot, lower, upper).status.value for t in trajectories)
        ),
        task_fields=task_fields,
        **common_metrics(list(trajectories), lower, upper, controller),  # type: ignore[arg-type]
    )


def positioning_result(
    name: str, controller: Controller, cost: Cost, trajectories: list[Trajectory], steps: int
) -> ExperimentResult:
    """Positioning runs as one row of experiment ``name`` (its task's prefix added)."""
    metrics = positioning_metrics(controller, cost, trajectories, steps)
    return ExperimentResult(
        row_name(controller.task, name),
        cost.name,
        controller.name,
        tuple(trajectories),
        metrics,
        task=controller.task,
    )


def starts_in_box(
    controller: Controller, cost: Cost, n: int, seed: int, box: tuple[object, object]
) -> np.ndarray:
    """Seeded starts inside the experiment's joint bounds whose tip lies in ``box``."""
    lower, upper = cost.joint_bounds(controller.robot)
    return controller.robot.sample_configurations(
        n, *box, seed=np.random.default_rng([seed, 0]), joint_lower=lower, joint_upper=upper
    )


def fixed_target(
    controller: Controller,
    cost: Cost,
    *,
    target: object = None,
    position: object = paper.FIXED_TARGET,
    starts: int = 50,
    steps: int = STEPS,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
) -> ExperimentResult:
    """One target, seeded random starts whose tip lies in ``box`` (Figs. 3 and 11).

    Args:
        controller: Any controller.
        cost: Cost of the run (integral cost, joint bounds of the starts).
        target: The target, of the controller's task; by default the task's fixed
            target at ``position`` (:meth:`Task.fixed_target
            <powercube_snac.tasks.Task.fixed_target>`: the point itself, or the pose
            of the IK solution with the most clearance inside the cost's bounds).
        position: Tip position of the default target [m], (0.4, 0.1, 0.2) by default.
        starts: Number of random starts.
        steps: Steps per run.
        seed: Seed of the starts; the same seed gives every controller the same starts.
        box: Box the starting tips lie in [m].
    """
    robot = controller.robot
    if target is None:
        target = controller.task.fixed_target(robot, position, cost.joint_bounds(robot), box)  # type: ignore[arg-type]
    starts_q = starts_in_box(controller, cost, starts, seed, box)
    runs = [run_positioning(controller, cost, q0, target, steps=steps) for q0 in starts_q]
    return positioning_result("fixed-target", controller, cost, runs, steps)


def random_targets(
    controller: Controller,
    cost: Cost,
    *,
    runs: int = 50,
    steps: int = STEPS,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
) -> ExperimentResult:
    """Random targets of the task whose tip lies in ``box``, each from its own start (Figs. 5 and 13)."""
    robot = controller.robot
    starts_q = starts_in_box(controller, cost, runs, seed, box)
    targets = controller.task.random_targets(
        robot, runs, np.random.default_rng([seed, 1]), box, cost.joint_bounds(robot)
    )
    trajectories = [
        run_positioning(controller, cost, q0, target, steps=steps) for q0, target in zip(starts_q, targets)
    ]
    return positioning_result("random-targets", controller, cost, trajectories, steps)


def positioning_columns(task: Task) -> list[Column]:
    """The task's columns, then the integral costs, the ratio to the optimum, the watched joint."""
    return [
        *task.positioning_columns(),
        Figure("integral cost", "integral_cost", 4),
        Figure("commanded-step cost", "integral_cost_commanded", 4),
        Ratio("cost/best-found mean (max)"),
        JointRange("{joint} range [rad]"),
        Figure("violations", "limit_violations"),
        Figure("step [us]", "step_us_median", 1),
    ]


def _run_fixed(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return fixed_target(
        controller, cost, position=s.fixed_target, starts=s.runs, steps=s.steps, seed=s.seed, box=s.box
    )


def _run_random(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return random_targets(controller, cost, runs=s.runs, steps=s.steps, seed=s.seed, box=s.box)


_POSE_NOTE = "errors median / max over the runs; integral cost of the 6-D pose error (orientation weighted "
_CAPTIONS: dict[str, Any] = {
    "fixed-target": {
        "position": "integral cost: realised steps q(k+1) - q(k); commanded-step cost beside it; "
        "cost/best-found: over the optimal row, the best local optimum found (not certified)",
        "pose": "one reachable pose per cost (the tool placement of the IK solution at the fixed target "
        "with the most clearance inside the cost's bounds) from seeded starts; "
        + _POSE_NOTE
        + "by the task's length); cost/best-found as fixed-target",
    },
    "random-targets": {
        "position": "as fixed-target",
        "pose": "reachable poses (tool placements of seeded configurations 5 % of each range inside the "
        "cost's bounds, tip in the box) from seeded starts; as pose-fixed-target",
    },
}

#: The fixed-target experiment (Figs. 3 and 11).
FIXED_TARGET = Experiment(
    "fixed-target",
    _run_fixed,
    positioning_columns,
    captions=_CAPTIONS["fixed-target"],
    plots=("positioning-errors",),
    optimal=True,
    tuned_on="fixed-target",
)
#: The random-targets experiment (Figs. 5 and 13).
RANDOM_TARGETS = Experiment(
    "random-targets",
    _run_random,
    positioning_columns,
    captions=_CAPTIONS["random-targets"],
    plots=("positioning-errors",),
    optimal=True,
    tuned_on="random-targets",
)

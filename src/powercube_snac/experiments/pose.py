"""Pose experiments: reach and track position and orientation of the tool (issue 15).

Every run drives a controller of the pose task (``Controller(task="pose")``,
:class:`~powercube_snac.tasks.PoseTask`) through ``step(q, T_d)`` with a 4 x 4
target, exactly as the position experiments drive the tip:

* :func:`pose_fixed_target`: one reachable pose from seeded random starts;
* :func:`pose_random_targets`: reachable poses (:func:`~powercube_snac.tasks.pose_targets`),
  each from its own seeded start;
* :func:`pose_ellipse`: the paper's ellipse (eq. 18) with the tool's orientation
  held at the start's, or turning about the vertical along it (``turn``).

Runs record the tip position as the position experiments do, plus the
orientation error ||log3(R_d R^T)|| [rad] at every instant; the integral cost
charges the pose error e of the controller's task (both costs).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .. import paper
from ..controller import Controller
from ..costs import Cost
from ..exceptions import ExperimentNotApplicable, InvalidInputError, StepFailure, WorkspaceError
from ..tasks import Task, pose_targets
from ..validation import as_vector
from .common import common_metrics, make_metrics, move, timed_step
from .ellipse import EllipsePath, check_tracking, ellipse_start, max_or_none, rms_or_none
from .positioning import STEPS, starts_in_box
from .records import ExperimentResult, Trajectory, finite_or_none
from .status import run_status

#: Orientation tolerance of "reached" [rad] (0.1 mrad, beside the paper's 0.1 mm).
ORIENTATION_ACCURACY = 0.1e-3
#: Predicted orientation-error tolerance of the ellipse's per-instant iteration [rad]
#: (10 mrad, the value of the paper's epsilon_max = 10 mm).
ORIENTATION_EPSILON_MAX = 0.01
#: Steps after which the errors are reported.
REPORTED_STEPS = (30, 60)
#: Pose targets come from configurations this share of each joint's range inside the cost's
#: bounds: with one degree of redundancy a pose pins the arm down, and a target whose only
#: solutions graze a bound is one the joint-limit cost makes (rightly) not worth reaching.
TARGET_MARGIN = 0.05
#: Seeded configurations the inverse kinematics of the fixed pose starts from.
FIXED_POSE_SEEDS = 32


def _pose_task(controller: Controller) -> Task:
    """The controller's task, if its targets are poses; else why the pose experiments cannot run it."""
    task = controller.task
    try:
        task.check_target(np.eye(4))
    except InvalidInputError as exc:
        raise ExperimentNotApplicable(
            f"{controller.name} solves the {task.name!r} task; the pose experiments need a controller "
            "built with task='pose'"
        ) from exc
    return task


def _orientation_errors(controller: Controller, Q: np.ndarray, goal: pin.SE3) -> np.ndarray:
    """||log3(R_d R^T)|| [rad] at every configuration of ``Q``."""
    return np.array([controller.task.errors(controller.robot, q, goal)["orientation"] for q in Q])


def run_pose_positioning(
    controller: Controller, cost: Cost, q0: np.ndarray, target: object, *, steps: int = STEPS
) -> Trajectory:
    """Drive the tool from ``q0`` toward the pose ``target`` (4 x 4 or SE3) for ``steps`` steps.

    As :func:`~powercube_snac.experiments.positioning.run_positioning`: all
    ``steps`` are taken, a controller error ends the run early (``failure``), the
    cost charges the realised steps with the task's error e (6-D), the commanded
    ones beside them.

    Raises:
        ExperimentNotApplicable: The controller's task does not take pose targets.
        InvalidInputError: ``steps`` is not a positive integer, or a bad target.
    """
    if int(steps) != steps or steps < 1:
        raise InvalidInputError(f"steps must be a positive integer, got {steps}")
    task, robot = _pose_task(controller), controller.robot
    goal: Any = task.check_target(target)
    homogeneous = np.array(goal.homogeneous)
    controller.reset()
    q = np.array(q0, dtype=float)
    Q: list[np.ndarray] = [q]
    DQ: list[np.ndarray] = []
    times: list[float] = []
    failure = None
    for _ in range(steps):
        try:
            dq = timed_step(controller, q, homogeneous, times)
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
    return Trajectory(
        q=q_arr,
        x=x_arr,
        x_d=np.broadcast_to(task.target_position(goal), x_arr.shape).copy(),
        dq=realised,
        step_us=np.array(times),
        cost=cost.trajectory_cost(q_arr[:-1], e, realised),
        failure=failure,
        dq_commanded=commanded,
        commanded_cost=cost.trajectory_cost(q_arr[:-1], e, commanded),
        orientation_error=_orientation_errors(controller, q_arr, goal),
        target=homogeneous,
    )


def pose_metric_values(trajectories: Sequence[Trajectory]) -> dict[str, Any]:
    """The pose fields of :class:`Metrics` from positioning runs; ``{}`` if a run has no orientation errors.

    Median and max over the runs of the position [mm] and orientation [mrad]
    errors after each of :data:`REPORTED_STEPS` (the last instant of a shorter
    run), the steps until both are below 0.1 mm and 0.1 mrad, and the share of
    runs that got there (``success_rate``).
    """
    if not trajectories or any(t.orientation_error is None for t in trajectories):
        return {}
    values: dict[str, Any] = {}
    for k in REPORTED_STEPS:
        position = np.array([t.error_norm[min(k, len(t.error_norm) - 1)] for t in trajectories]) * 1e3
        rotation = np.array([t.orientation_error[min(k, len(t.q) - 1)] for t in trajectories]) * 1e3  # type: ignore[index]
        values[f"position_error_after_{k}_steps_mm_median"] = float(np.median(position))
        values[f"position_error_after_{k}_steps_mm_max"] = float(position.max())
        values[f"orientation_error_after_{k}_steps_mrad_median"] = float(np.median(rotation))
        values[f"orientation_error_after_{k}_steps_mrad_max"] = float(rotation.max())
    reached = [t.first_step_within(paper.ACCURACY, ORIENTATION_ACCURACY) for t in trajectories]
    steps_to = np.array([np.inf if r is None else r for r in reached], dtype=float)
    values["steps_to_pose_tolerance_median"] = finite_or_none(np.median(steps_to))
    values["steps_to_pose_tolerance_max"] = finite_or_none(steps_to.max())
    values["success_rate"] = float(np.isfinite(steps_to).mean())
    return values


def pose_positioning_metrics(
    name: str, controller: Controller, cost: Cost, trajectories: list[Trajectory], steps: int
) -> ExperimentResult:
    """Summarise pose positioning runs: the position metrics and the pose ones."""
    reached = [t.first_step_below(paper.ACCURACY) for t in trajectories]
    steps_to = np.array([np.inf if r is None else r for r in reached], dtype=float)
    lower, upper = cost.joint_bounds(controller.robot)
    metrics = make_metrics(
        steps_to_accuracy_median=finite_or_none(np.median(steps_to)),
        steps_to_accuracy_max=finite_or_none(steps_to.max()),
        steps_budget=steps,
        run_statuses=dict(
            Counter(run_status(t, controller.robot, lower, upper).status.value for t in trajectories)
        ),
        **common_metrics(trajectories, lower, upper, controller),
        **pose_metric_values(trajectories),
    )
    return ExperimentResult(
        name, cost.name, controller.name, tuple(trajectories), metrics, task=controller.task
    )


def target_bounds(controller: Controller, cost: Cost) -> tuple[np.ndarray, np.ndarray]:
    """The joint box pose targets are taken from: the cost's bounds, :data:`TARGET_MARGIN` inside."""
    lower, upper = cost.joint_bounds(controller.robot)
    margin = TARGET_MARGIN * (upper - lower)
    return lower + margin, upper - margin


def fixed_pose(
    controller: Controller,
    cost: Cost,
    position: object,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
) -> np.ndarray:
    """A reachable pose at ``position`` [m]: the tool placement of the IK solution with the most clearance.

    The inverse kinematics of the position starts from the :data:`FIXED_POSE_SEEDS`
    seeded configurations inside the cost's bounds whose tips (in ``box`` [m]) lie
    nearest; of the solutions inside the bounds, the one whose closest joint is
    farthest (as a share of its range) from a bound gives the pose. Deterministic
    (no seed to choose).

    Raises:
        WorkspaceError: No solution inside the bounds.
    """
    robot = controller.robot
    lower, upper = cost.joint_bounds(robot)
    point = as_vector(position, 3, "position")
    seeds = robot.sample_configurations(
        4 * FIXED_POSE_SEEDS, *box, seed=0, joint_lower=lower, joint_upper=upper
    )
    nearest = np.argsort(np.linalg.norm(robot.positions(seeds) - point, axis=1), kind="stable")
    best, clearance = None, 0.0
    for seed in seeds[nearest[:FIXED_POSE_SEEDS]]:
        try:
            q = robot.solve_position(point, seed)
        except WorkspaceError:
            continue
        margin = float(np.min(np.minimum(q - lower, upper - q) / (upper - lower)))
        if margin > clearance:
            best, clearance = q, margin
    if best is None:
        raise WorkspaceError(
            f"no configuration of {robot.name} puts the tip at {np.round(point, 4).tolist()} [m] inside the "
            f"{cost.name} cost's joint bounds; pass a reachable pose as target"
        )
    return np.array(robot.pose_kinematics(best)[0].homogeneous)


def pose_fixed_target(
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
    """One pose target, seeded random starts whose tip lies in ``box``.

    Args:
        controller: Any controller of the pose task.
        cost: Cost of the run (integral cost, joint bounds of the starts).
        target: The pose (4 x 4 or SE3); by default :func:`fixed_pose` at ``position``
            (one per cost: inside its bounds).
        position: Tip position of the default pose [m]; the paper's fixed target
            (0.4, 0.1, 0.2) m by default.
        starts: Number of random starts.
        steps: Steps per run.
        seed: Seed of the starts (the same as the position experiment's for a seed).
        box: Box the starting tips lie in [m].
    """
    _pose_task(controller)
    goal = fixed_pose(controller, cost, position, box) if target is None else target
    starts_q = starts_in_box(controller, cost, starts, seed, box)
    runs = [run_pose_positioning(controller, cost, q0, goal, steps=steps) for q0 in starts_q]
    return pose_positioning_metrics("pose-fixed-target", controller, cost, runs, steps)


def pose_random_targets(
    controller: Controller,
    cost: Cost,
    *,
    runs: int = 50,
    steps: int = STEPS,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
) -> ExperimentResult:
    """Reachable poses (the tool placement of seeded configurations, tip in ``box``), each from its own start.

    The target configurations are drawn inside :func:`target_bounds`, so each
    target has a solution well inside the cost's joint bounds.
    """
    _pose_task(controller)
    lower, upper = target_bounds(controller, cost)
    starts_q = starts_in_box(controller, cost, runs, seed, box)
    targets = pose_targets(
        controller.robot,
        runs,
        *box,
        seed=np.random.default_rng([seed, 1]),
        joint_lower=lower,
        joint_upper=upper,
    )
    trajectories = [
        run_pose_positioning(controller, cost, q0, goal, steps=steps) for q0, goal in zip(starts_q, targets)
    ]
    return pose_positioning_metrics("pose-random-targets", controller, cost, trajectories, steps)


def ellipse_poses(path: EllipsePath, start: pin.SE3, instants: int, turn: float) -> list[pin.SE3]:
    """The poses of instants 0..``instants``: the ellipse's points, the start's orientation turned.

    The orientation turns about the world's vertical by ``turn`` [rad] per cycle,
    in proportion to the instant (0: held fixed at the start's).
    """
    points = path.point(np.arange(instants + 1))
    angles = turn * np.arange(instants + 1) / path.instants_per_cycle
    return [pin.SE3(pin.exp3(np.array([0.0, 0.0, a])) @ start.rotation, p) for a, p in zip(angles, points)]


def pose_ellipse(
    controller: Controller,
    cost: Cost,
    *,
    path: EllipsePath | None = None,
    start: object = None,
    turn: float = 0.0,
    cycles: int = 1,
    epsilon_max: float = paper.EPSILON_MAX,
    orientation_epsilon_max: float = ORIENTATION_EPSILON_MAX,
    max_iterations: int = 50,
) -> ExperimentResult:
    """Track the ellipse with the tool's orientation held (``turn=0``) or turning about the vertical.

    Each instant is iterated on the model toward the next pose until the predicted
    position error is below ``epsilon_max`` [m] and the orientation error below
    ``orientation_epsilon_max`` [rad] (Section VI-A's iteration, both errors), and
    the arm ends where the model predicted. The integral cost charges each
    instant's step with the pose error it corrects.

    On the PowerCube no controller can track the paper's ellipse with the
    orientation held: the pose task's one degree of redundancy never moves
    theta_4 (the elbow angle is set by the shoulder-wrist distance, so the
    self-motion direction has a zero 4th entry, tested), and from the paper's
    start the held-orientation path needs theta_4 up to about 2.2 rad, past
    the 1.57 rad hardware limit, from instant 25 on. The rows measure what each
    controller does there; pass a smaller ``path`` to track one within reach.

    Args:
        controller: Any controller of the pose task.
        cost: Cost of the run.
        path: The ellipse; eq. (18) by default.
        start: Start configuration (tip at x_d(t_0)); :func:`ellipse_start` by default. The
            orientation of the path is the start's.
        turn: Turn of the orientation about the world's z axis per cycle [rad].
        cycles: Cycles of ``path.instants_per_cycle`` instants.
        epsilon_max: Predicted position-error tolerance [m].
        orientation_epsilon_max: Predicted orientation-error tolerance [rad].
        max_iterations: Cap of iterations per instant.

    Raises:
        ExperimentNotApplicable: The controller's task does not take pose targets.
        InvalidInputError: Bad tracking settings or a non-finite ``turn``.
    """
    task, robot = _pose_task(controller), controller.robot
    check_tracking(cycles, epsilon_max, max_iterations)
    if not np.isfinite(turn) or not orientation_epsilon_max > 0.0:
        raise InvalidInputError(
            "turn must be finite and orientation_epsilon_max positive, got "
            f"{turn!r}, {orientation_epsilon_max!r}"
        )
    path = path or EllipsePath()
    q0 = ellipse_start(robot, path) if start is None else robot.check_configuration(start)
    instants = int(cycles) * path.instants_per_cycle
    goals = ellipse_poses(path, robot.pose_kinematics(q0)[0], instants, turn)
    controller.reset()
    q = np.array(q0, dtype=float)
    Q: list[np.ndarray] = [q]
    DQ: list[np.ndarray] = []
    times: list[float] = []
    iterations: list[int] = []
    converged: list[bool] = []
    failure = None
    for goal in goals[1:]:
        homogeneous = np.array(goal.homogeneous)
        theta, count, ok = q, 0, False
        try:
            while count < max_iterations and not ok:
                theta = move(robot, theta, timed_step(controller, theta, homogeneous, times))
                count += 1
                errors = task.errors(robot, theta, goal)
                position_error, orientation_error = errors["position"], errors["orientation"]
                ok = position_error < epsilon_max and orientation_error < orientation_epsilon_max
        except StepFailure as exc:
            failure = str(exc)
            break
        DQ.append(theta - q)
        q = theta
        Q.append(q)
        iterations.append(count)
        converged.append(ok)
    q_arr = np.array(Q)
    dq_arr = np.array(DQ).reshape(-1, robot.nq)
    done = len(dq_arr)
    acted_on = np.array([task.error_batch(robot, q_arr[k : k + 1], goals[k + 1])[0] for k in range(done)])
    trajectory = Trajectory(
        q=q_arr,
        x=robot.positions(q_arr),
        x_d=np.array([goal.translation for goal in goals[: done + 1]]),
        dq=dq_arr,
        step_us=np.array(times),
        cost=cost.trajectory_cost(q_arr[:done], acted_on.reshape(done, task.dim), dq_arr),
        iterations=np.array(iterations, dtype=int),
        failure=failure,
        orientation_error=np.array(
            [task.errors(robot, q_k, goal)["orientation"] for q_k, goal in zip(q_arr, goals)]
        ),
    )
    lower, upper = cost.joint_bounds(robot)
    tracking = trajectory.error_norm[1:] * 1e3
    rotation = trajectory.orientation_error[1:] * 1e3  # type: ignore[index]
    iteration_counts = np.asarray(iterations, dtype=float)
    metrics = make_metrics(
        tracking_error_mm_max=max_or_none(tracking),
        tracking_error_mm_rms=rms_or_none(tracking),
        tracking_orientation_error_mrad_max=max_or_none(rotation),
        tracking_orientation_error_mrad_rms=rms_or_none(rotation),
        iterations_per_instant_mean=float(iteration_counts.mean()) if iteration_counts.size else None,
        success_rate=float(np.mean(converged)) if converged else 0.0,
        steps_budget=max_iterations,
        **common_metrics([trajectory], lower, upper, controller),
    )
    name = "pose-ellipse" if turn == 0.0 else "pose-ellipse-turning"
    return ExperimentResult(name, cost.name, controller.name, (trajectory,), metrics, task=task)

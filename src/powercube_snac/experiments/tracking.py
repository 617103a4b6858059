"""The tracking kind: follow a path with the per-instant iteration of Section VI-A, for any task.

At each instant t_k the target is fixed at the path's target of t_{k+1}; the
controller is iterated on the kinematic model from theta(t_k) until the
predicted errors are below their tolerances (at least one iteration: the
position's epsilon_max, and each other measure's of the task), and the
accumulated dtheta(t_k) = theta(k) - theta(0) is applied to the arm. The task
turns the path's tip positions into its targets (:meth:`Task.path_targets
<powercube_snac.tasks.Task.path_targets>`: the pose task holds the start's
orientation, or turns it about the vertical).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .. import paper
from ..columns import Column, Figure, JointRange, Paper
from ..controller import Controller
from ..costs import Cost
from ..exceptions import InvalidInputError, StepFailure
from ..tasks import Task
from .common import common_metrics, move, timed_step
from .experiment import Experiment, row_name
from .metrics import TrackingMetrics
from .paths import PAPER_ELLIPSE, EllipsePath, ellipse_start
from .records import ExperimentResult, Trajectory

if TYPE_CHECKING:
    from .settings import Settings

#: Turn of the turning ellipse's orientation about the vertical over one cycle [rad] (a quarter turn).
ELLIPSE_TURN = 0.5 * np.pi


def iterate_instant(
    controller: Controller,
    q: np.ndarray,
    target: object,
    *,
    epsilon_max: float,
    max_iterations: int,
    times: list[float],
    errors: list[float] | None = None,
) -> tuple[np.ndarray, int, bool]:
    """Steps 1-3 of Section VI-A: iterate on the model from ``q`` toward the checked ``target``.

    The iteration stops once every predicted error of the task is below its
    tolerance (:meth:`Task.tracking_tolerances
    <powercube_snac.tasks.Task.tracking_tolerances>`: ``epsilon_max`` [m] for the
    tip position). ``errors``, if given, gets the predicted tip position error [m]
    after every iteration appended.

    Returns:
        ``(theta, iterations, converged)``: the configuration to apply, the
        iterations it took, and whether the errors fell below their tolerances
        within ``max_iterations``.
    """
    robot, task = controller.robot, controller.task
    tolerances = task.tracking_tolerances(epsilon_max)
    stepped = task.step_target(target)
    theta = q
    for iteration in range(1, max_iterations + 1):
        theta = move(robot, theta, timed_step(controller, theta, stepped, times))
        predicted = task.errors(robot, theta, target)
        if errors is not None:
            errors.append(predicted["position"])
        if all(predicted[name] < tolerance for name, tolerance in tolerances.items()):
            return theta, iteration, True
    return theta, max_iterations, False


def check_tracking(cycles: int, epsilon_max: float, max_iterations: int) -> None:
    """Refuse tracking settings that make no run: cycles and the cap >= 1, a positive tolerance.

    Raises:
        InvalidInputError: Naming what to change.
    """
    if int(cycles) != cycles or cycles < 1 or max_iterations < 1 or not epsilon_max > 0.0:
        raise InvalidInputError(
            f"cycles and max_iterations must be positive integers, epsilon_max positive; got "
            f"cycles={cycles!r}, max_iterations={max_iterations!r}, epsilon_max={epsilon_max!r}"
        )


class TrackedRun(NamedTuple):
    """A tracking run and what happened inside each instant.

    Attributes:
        trajectory: One row per instant.
        converged: Per instant, whether the predicted errors fell below their tolerances.
        grew: Per instant, whether the predicted tip error grew by more than
            ``growth_tolerance`` from one iteration to the next (the first
            compared with the error before iterating).
        largest_increase: Per instant, the largest such growth [m] (0 if none).
    """

    trajectory: Trajectory
    converged: np.ndarray
    grew: np.ndarray
    largest_increase: np.ndarray


def track_targets(
    controller: Controller,
    cost: Cost,
    q0: np.ndarray,
    targets: Sequence[object],
    *,
    epsilon_max: float,
    max_iterations: int,
    growth_tolerance: float = 1e-6,
) -> TrackedRun:
    """Track the checked task ``targets`` (row k: instant t_k) from ``q0``, at ``targets[0]``.

    Each instant is iterated on the model toward ``targets[k + 1]`` (steps 1-5 of
    Section VI-A) and the arm ends where the model predicted.
    """
    robot, task = controller.robot, controller.task
    controller.reset()
    q = np.array(q0, dtype=float)
    Q, X = [q], [robot.position(q)]
    DQ: list[np.ndarray] = []
    iterations: list[int] = []
    converged: list[bool] = []
    increase: list[float] = []
    times: list[float] = []
    failure = None
    for target in targets[1:]:
        errors = [float(np.linalg.norm(task.target_position(target) - X[-1]))]
        try:
            theta, count, ok = iterate_instant(
                controller,
                q,
                target,
                epsilon_max=epsilon_max,
                max_iterations=max_iterations,
                times=times,
                errors=errors,
            )
        except StepFailure as exc:
            failure = str(exc)
            break
        DQ.append(theta - q)
        q = theta  # the model is exact here, so the arm ends where the model predicted
        Q.append(q)
        X.append(robot.position(q))
        iterations.append(count)
        converged.append(ok)
        increase.append(max(0.0, float(np.max(np.diff(errors)))))
    trajectory = Trajectory(
        **task_tracking_record(controller, cost, Q, X, DQ, targets, times, iterations, failure)
    )
    largest = np.array(increase)
    return TrackedRun(trajectory, np.array(converged, dtype=bool), largest > growth_tolerance, largest)


def tracking_record(
    cost: Cost,
    Q: list[np.ndarray],
    X: list[np.ndarray],
    DQ: list[np.ndarray],
    x_d: np.ndarray,
    times: list[float],
    iterations: list[int],
    failure: str | None,
    acted_on: np.ndarray | None = None,
) -> dict[str, Any]:
    """The :class:`Trajectory` fields of a tracking run, one row per instant.

    The integral cost charges each instant's applied step with the error it
    corrects: ``acted_on`` (the task's error at theta(t_k) toward the target of
    t_{k+1}), by default the tip's, x_d(t_{k+1}) - x(t_k).
    """
    q_arr, x_arr = np.array(Q), np.array(X)
    dq_arr = np.array(DQ).reshape(-1, q_arr.shape[1])
    steps = len(dq_arr)
    if acted_on is None:
        acted_on = x_d[1 : steps + 1] - x_arr[:steps]
    return {
        "q": q_arr,
        "x": x_arr,
        "x_d": x_d[: steps + 1],
        "dq": dq_arr,
        "step_us": np.array(times),
        "cost": cost.trajectory_cost(q_arr[:steps], acted_on, dq_arr),
        "iterations": np.array(iterations, dtype=int),
        "failure": failure,
    }


def task_tracking_record(
    controller: Controller,
    cost: Cost,
    Q: list[np.ndarray],
    X: list[np.ndarray],
    DQ: list[np.ndarray],
    targets: Sequence[object],
    times: list[float],
    iterations: list[int],
    failure: str | None,
) -> dict[str, Any]:
    """:func:`tracking_record` charged with the task's errors, with the task's other measures per instant."""
    robot, task = controller.robot, controller.task
    steps = len(DQ)
    acted_on = np.array([task.error_batch(robot, Q[k][None], targets[k + 1])[0] for k in range(steps)])
    x_d = np.array([task.target_position(target) for target in targets[: steps + 1]])
    record = tracking_record(
        cost, Q, X, DQ, x_d, times, iterations, failure, acted_on.reshape(steps, task.dim)
    )
    if len(task.measures) > 1:
        rows = [task.errors(robot, q, target) for q, target in zip(Q, targets)]
        record["task_errors"] = {m.name: np.array([row[m.name] for row in rows]) for m in task.measures[1:]}
    return record


def max_or_none(values: np.ndarray) -> float | None:
    """The largest value, None for none."""
    return float(values.max()) if values.size else None


def rms_or_none(values: np.ndarray) -> float | None:
    """The root mean square, None for no values."""
    return float(np.sqrt(np.mean(values**2))) if values.size else None


def tracking_values(
    controller: Controller, cost: Cost, trajectory: Trajectory, converged: np.ndarray, max_iterations: int
) -> dict[str, Any]:
    """Metrics of a tracking run: error to the true tip [mm], iterations, the task's, the common ones."""
    tracking = trajectory.error_norm[1:] * 1e3
    iterations = (
        np.zeros(0) if trajectory.iterations is None else np.asarray(trajectory.iterations, dtype=float)
    )
    lower, upper = cost.joint_bounds(controller.robot)
    return {
        "tracking_error_mm_max": max_or_none(tracking),
        "tracking_error_mm_rms": rms_or_none(tracking),
        "iterations_per_instant_mean": float(iterations.mean()) if iterations.size else None,
        "success_rate": float(converged.mean()) if converged.size else 0.0,
        "steps_budget": max_iterations,
        "task_fields": controller.task.tracking_fields(trajectory),
        **common_metrics([trajectory], lower, upper, controller),
    }


def run_ellipse(
    controller: Controller,
    cost: Cost,
    q0: np.ndarray,
    *,
    path: EllipsePath = PAPER_ELLIPSE,
    cycles: int = 1,
    turn: float = 0.0,
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> tuple[Trajectory, np.ndarray]:
    """Track ``cycles`` cycles of the ellipse from ``q0``, the task's targets along it.

    ``turn`` [rad per cycle] turns what the task asks besides the tip (the pose's
    orientation) about the vertical, in proportion to the instant.

    Returns:
        The trajectory (one row per instant) and, per instant, whether the
        iteration converged.
    """
    check_tracking(cycles, epsilon_max, max_iterations)
    if not np.isfinite(turn):
        raise InvalidInputError(f"turn must be finite [rad], got {turn!r}")
    instants = int(cycles) * path.instants_per_cycle
    angles = turn * np.arange(instants + 1) / path.instants_per_cycle
    points = path.point(np.arange(instants + 1))
    task = controller.task
    targets = [task.check_target(t) for t in task.path_targets(controller.robot, points, q0, angles)]
    run = track_targets(controller, cost, q0, targets, epsilon_max=epsilon_max, max_iterations=max_iterations)
    return run.trajectory, run.converged


def ellipse(
    controller: Controller,
    cost: Cost,
    *,
    path: EllipsePath = PAPER_ELLIPSE,
    start: object = None,
    cycles: int = 1,
    turn: float = 0.0,
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> ExperimentResult:
    """The ellipse experiment (Figs. 7-10, 15-19): its row is ``ellipse``, or ``ellipse-turning`` with a turn.

    On the PowerCube no controller can track the paper's ellipse with the pose
    held: the pose task's one degree of redundancy never moves theta_4 (the
    elbow angle is set by the shoulder-wrist distance, tested), and from the
    paper's start the held-orientation path needs theta_4 up to about 2.2 rad,
    past the 1.57 rad hardware limit, from instant 25 on. The rows measure what
    each controller does there; pass a smaller ``path`` to track one within reach.

    Args:
        controller: Any controller.
        cost: Cost of the run.
        path: The ellipse, eq. (18) by default.
        start: Start configuration (tip at x_d(t_0)); :func:`ellipse_start` by default.
        cycles: Cycles of 126 instants.
        turn: Turn about the world's vertical per cycle of what the task asks besides
            the tip [rad] (the pose's orientation; 0: held at the start's).
        epsilon_max: Predicted tip error tolerance of the iteration [m].
        max_iterations: Cap of iterations per instant.
    """
    robot = controller.robot
    q0 = ellipse_start(robot, path) if start is None else robot.check_configuration(start)
    trajectory, converged = run_ellipse(
        controller,
        cost,
        q0,
        path=path,
        cycles=cycles,
        turn=turn,
        epsilon_max=epsilon_max,
        max_iterations=max_iterations,
    )
    metrics = TrackingMetrics(**tracking_values(controller, cost, trajectory, converged, max_iterations))
    name = "ellipse" if turn == 0.0 else "ellipse-turning"
    return ExperimentResult(
        row_name(controller.task, name),
        cost.name,
        controller.name,
        (trajectory,),
        metrics,
        task=controller.task,
    )


def tracking_columns(task: Task) -> list[Column]:
    """The tip's tracking error beside the paper's, the task's, iterations, the watched joint."""
    return [
        Figure("tracking max [mm]", "tracking_error_mm_max", 2),
        Paper("paper", "tracking_error_mm_max", 1),
        Figure("rms [mm]", "tracking_error_mm_rms", 2),
        *task.tracking_columns(),
        Figure("iterations/instant", "iterations_per_instant_mean", 3),
        Paper("paper", "iterations_per_instant_mean", 3),
        Figure("converged", "success_rate", 2),
        JointRange("{joint} range [rad]"),
        Paper("paper", "theta4_range_rad"),
        Figure("violations", "limit_violations"),
        Figure("integral cost", "integral_cost", 4),
        Figure("step [us]", "step_us_median", 1),
    ]


def _run_ellipse(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return ellipse(controller, cost, path=s.ellipse, start=s.ellipse_start, cycles=s.cycles)


def _run_turning(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return ellipse(
        controller, cost, path=s.ellipse, start=s.ellipse_start, cycles=s.cycles, turn=ELLIPSE_TURN
    )


#: The ellipse of eq. (18) (Figs. 7-10, 15-19); the pose task holds the start's orientation.
ELLIPSE = Experiment(
    "ellipse",
    _run_ellipse,
    tracking_columns,
    captions={
        "position": "from the paper-like start (chosen on the quadratic SNAC's theta_4 range: SNAC's "
        "ground; see ellipse-starts for seeded starts)",
        "pose": "the ellipse with the tool's orientation held at the start's; each instant iterated until "
        "the predicted errors are below 10 mm and 10 mrad; on the PowerCube the pose fixes theta_4, "
        "which this path drives past its hardware limit (experiments.tracking.ellipse)",
    },
    plots=("ellipse-tracking", "watched-joint"),
    tuned_on="ellipse-starts",
)
#: The ellipse with the orientation turning a quarter turn about the vertical over the cycle.
ELLIPSE_TURNING = Experiment(
    "ellipse-turning",
    _run_turning,
    tracking_columns,
    tasks=("pose",),
    captions={
        "pose": "as pose-ellipse, the orientation turning about the vertical by a quarter turn over the cycle"
    },
)

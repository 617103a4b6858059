"""Tracking the ellipse of eq. (18) with the per-instant iteration of Section VI-A.

At each instant t_k the target is fixed at x_d(t_{k+1}); the controller is
iterated on the kinematic model from theta(t_k) until the predicted error is
below epsilon_max (at least one iteration), and the accumulated
dtheta(t_k) = theta(k) - theta(0) is applied to the arm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from .. import paper
from ..controller import Controller
from ..costs import Cost
from ..exceptions import InvalidInputError, StepFailure, WorkspaceError
from ..robots.robot import Robot
from ..validation import as_box
from .common import common_metrics, make_metrics, move, timed_step
from .records import ExperimentResult, Trajectory

#: Start of the PowerCube on the ellipse (tip at x_d(t_0)), printed by
#: ``python -m powercube_snac.experiments.start_search``: the quadratic SNAC's
#: theta_4 then spans (1.042, 1.541) rad, near the paper's (1.04, 1.53) (Fig. 19),
#: leaving (-1.25, 1.25) as in the paper, and no joint touches a hardware
#: limit; every joint starts inside the joint-limit bounds.
POWERCUBE_START = np.array([2.562996, -1.271759, -2.142655, 1.042215, -0.533277, 1.128925, 5.129447])


@dataclass(frozen=True)
class EllipsePath:
    """x_d(t_k) = centre + (a cos(rate k), b sin(rate k), 0), eq. (18).

    Attributes:
        centre: Centre [m].
        radii: Semi-axes (a, b) along x and y [m].
        rate: Angle per instant [rad].
        instants_per_cycle: Instants in one cycle.
        start_seed: Joint configuration [rad] the IK of the start x_d(t_0) begins
            from (:func:`ellipse_start`); the paper's ellipse carries
            :data:`POWERCUBE_START`, a fitted one none.
    """

    centre: tuple[float, float, float] = (paper.ELLIPSE_CENTRE_X, 0.0, paper.ELLIPSE_Z)
    radii: tuple[float, float] = (paper.ELLIPSE_RADIUS, paper.ELLIPSE_RADIUS)
    rate: float = paper.ELLIPSE_RATE
    instants_per_cycle: int = paper.INSTANTS_PER_CYCLE
    start_seed: tuple[float, ...] | None = tuple(POWERCUBE_START.tolist())

    def point(self, k: int | np.ndarray) -> np.ndarray:
        """Desired tip position(s) at instant(s) ``k`` [m]."""
        angle = self.rate * np.asarray(k, dtype=float)
        cx, cy, cz = self.centre
        a, b = self.radii
        return np.stack([cx + a * np.cos(angle), cy + b * np.sin(angle), np.full_like(angle, cz)], axis=-1)

    @classmethod
    def fitted(cls, lower: object, upper: object) -> EllipsePath:
        """The paper's ellipse scaled into another box.

        In the paper's cube the ellipse is centred, with semi-axes 0.3 of the
        box's x and y extents; this keeps those proportions for any box.
        """
        lo, hi = as_box(lower, upper)
        centre = (lo + hi) / 2.0
        extent = hi - lo
        return cls(
            centre=(float(centre[0]), float(centre[1]), float(centre[2])),
            radii=(0.3 * float(extent[0]), 0.3 * float(extent[1])),
            start_seed=None,
        )


def ellipse_start(
    robot: Robot,
    path: EllipsePath = EllipsePath(),
    seed_configuration: object = None,
    *,
    clearance: float = 0.02,
    candidates: int = 4096,
    attempts: int = 32,
    seed: int = 0,
) -> np.ndarray:
    """A configuration whose tip is at the ellipse's first point x_d(t_0).

    With a ``seed_configuration``, Newton steps from it; else from the path's
    ``start_seed`` if it has one for this many joints (the paper's ellipse:
    :data:`POWERCUBE_START`). Otherwise from the middle of the joint range, kept if every
    joint ends ``clearance`` of its range inside its limits (a start on a limit
    stalls that joint and makes the joint-limit cost infinite). Failing that,
    from the ``attempts`` of ``candidates`` seeded uniform configurations whose
    tips lie nearest x_d(t_0), taking the solution that keeps the most
    clearance.

    Raises:
        WorkspaceError: No seed reaches x_d(t_0) inside the limits.
    """
    target = path.point(0)
    if seed_configuration is not None:
        return robot.solve_position(target, seed_configuration)
    if path.start_seed is not None and len(path.start_seed) == robot.nq:
        try:
            return robot.solve_position(target, np.array(path.start_seed))
        except WorkspaceError:
            pass  # a seed for another arm or place: search as for any path
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)

    def margin(q: np.ndarray) -> float:
        return float(np.min(np.minimum(q - lower, upper - q) / (upper - lower)))

    try:
        q = robot.solve_position(target, (lower + upper) / 2.0)
        if margin(q) >= clearance:
            return q
    except WorkspaceError:
        pass
    seeds = np.random.default_rng(seed).uniform(lower, upper, size=(candidates, robot.nq))
    nearest = np.argsort(np.linalg.norm(robot.positions(seeds) - target, axis=1), kind="stable")
    best, best_margin = None, clearance
    for index in nearest[:attempts]:
        try:
            q = robot.solve_position(target, seeds[index])
        except WorkspaceError:
            continue
        if margin(q) >= best_margin:
            best, best_margin = q, margin(q)
    if best is None:
        raise WorkspaceError(
            f"no configuration of {robot.name} puts the tip at the ellipse's first point "
            f"{np.round(target, 4).tolist()} [m] with every joint {100 * clearance:.0f} % of its range "
            "inside its limits; fit the ellipse inside the reachable workspace "
            "(EllipsePath.fitted(*workspace_box(robot))) or pass a start configuration"
        )
    return best


def iterate_instant(
    controller: Controller,
    q: np.ndarray,
    x_desired: np.ndarray,
    *,
    epsilon_max: float,
    max_iterations: int,
    times: list[float],
    errors: list[float] | None = None,
) -> tuple[np.ndarray, int, bool]:
    """Steps 1-3 of Section VI-A: iterate on the model from ``q`` toward ``x_desired``.

    ``errors``, if given, gets the predicted error [m] after every iteration appended.

    Returns:
        ``(theta, iterations, converged)``: the configuration to apply, the
        iterations it took, and whether the predicted error fell below
        ``epsilon_max`` within ``max_iterations``.
    """
    robot = controller.robot
    theta = q
    for iteration in range(1, max_iterations + 1):
        theta = move(robot, theta, timed_step(controller, theta, x_desired, times))
        error = float(np.linalg.norm(x_desired - robot.position(theta)))
        if errors is not None:
            errors.append(error)
        if error < epsilon_max:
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


def run_ellipse(
    controller: Controller,
    cost: Cost,
    q0: np.ndarray,
    *,
    path: EllipsePath = EllipsePath(),
    cycles: int = 1,
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> tuple[Trajectory, np.ndarray]:
    """Track ``cycles`` cycles of the ellipse from ``q0``.

    Returns:
        The trajectory (one row per instant) and, per instant, whether the
        iteration converged.
    """
    check_tracking(cycles, epsilon_max, max_iterations)
    instants = int(cycles) * path.instants_per_cycle
    run = track_points(
        controller,
        cost,
        q0,
        path.point(np.arange(instants + 1)),
        epsilon_max=epsilon_max,
        max_iterations=max_iterations,
    )
    return run.trajectory, run.converged


class TrackedRun(NamedTuple):
    """A tracking run and what happened inside each instant.

    Attributes:
        trajectory: One row per instant.
        converged: Per instant, whether the predicted error fell below epsilon_max.
        grew: Per instant, whether the predicted error grew by more than
            ``growth_tolerance`` from one iteration to the next (the first
            compared with the error before iterating).
        largest_increase: Per instant, the largest such growth [m] (0 if none).
    """

    trajectory: Trajectory
    converged: np.ndarray
    grew: np.ndarray
    largest_increase: np.ndarray


def track_points(
    controller: Controller,
    cost: Cost,
    q0: np.ndarray,
    x_d: np.ndarray,
    *,
    epsilon_max: float,
    max_iterations: int,
    growth_tolerance: float = 1e-6,
) -> TrackedRun:
    """Track the desired positions ``x_d`` [m] (row k: instant t_k) from ``q0``, tip at ``x_d[0]``.

    Each instant is iterated on the model toward ``x_d[k + 1]`` (steps 1-5 of
    Section VI-A) and the arm ends where the model predicted.
    """
    robot = controller.robot
    controller.reset()
    q = np.array(q0, dtype=float)
    Q, X = [q], [robot.position(q)]
    DQ: list[np.ndarray] = []
    iterations: list[int] = []
    converged: list[bool] = []
    increase: list[float] = []
    times: list[float] = []
    failure = None
    for target in x_d[1:]:
        errors = [float(np.linalg.norm(target - X[-1]))]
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
    trajectory = Trajectory(**tracking_record(cost, Q, X, DQ, x_d, times, iterations, failure))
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
) -> dict[str, Any]:
    """The :class:`Trajectory` fields of a tracking run, one row per instant.

    The integral cost charges each instant's applied step with the error it
    corrects, x_d(t_{k+1}) - x(t_k).
    """
    q_arr, x_arr = np.array(Q), np.array(X)
    dq_arr = np.array(DQ).reshape(-1, q_arr.shape[1])
    steps = len(dq_arr)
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


def max_or_none(values: np.ndarray) -> float | None:
    """The largest value, None for none."""
    return float(values.max()) if values.size else None


def rms_or_none(values: np.ndarray) -> float | None:
    """The root mean square, None for no values."""
    return float(np.sqrt(np.mean(values**2))) if values.size else None


def tracking_metrics(
    controller: Controller, cost: Cost, trajectory: Trajectory, converged: np.ndarray, max_iterations: int
) -> dict[str, object]:
    """SPEC section 8 metrics of a tracking run: error to the true tip [mm], iterations, the common ones."""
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
        **common_metrics([trajectory], lower, upper, controller),
    }


def ellipse(
    controller: Controller,
    cost: Cost,
    *,
    path: EllipsePath = EllipsePath(),
    start: object = None,
    cycles: int = 1,
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> ExperimentResult:
    """The ellipse experiment (Figs. 7-10, 15-19) as SPEC section 8 metrics.

    Args:
        controller: Any controller.
        cost: Cost of the run.
        path: The ellipse, eq. (18) by default.
        start: Start configuration (tip at x_d(t_0)); :func:`ellipse_start` by default.
        cycles: Cycles of 126 instants.
        epsilon_max: Predicted-error tolerance of the iteration [m].
        max_iterations: Cap of iterations per instant.
    """
    robot = controller.robot
    q0 = ellipse_start(robot, path) if start is None else robot.check_configuration(start)
    trajectory, converged = run_ellipse(
        controller, cost, q0, path=path, cycles=cycles, epsilon_max=epsilon_max, max_iterations=max_iterations
    )
    metrics = make_metrics(**tracking_metrics(controller, cost, trajectory, converged, max_iterations))
    return ExperimentResult("ellipse", cost.name, controller.name, (trajectory,), metrics)

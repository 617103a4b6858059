"""A positioning run as a finite-horizon optimal control problem (eqs. 7, 17, 19).

Minimise, over the whole sequence of joint increments, the integral cost the
controllers are scored with::

    J_c = 1/2 sum_{k<H} (e_k^T e_k + dtheta_k^T R_k dtheta_k),  e_k = x_d - x(theta_k),
    theta_{k+1} = theta_k + dtheta_k

with the nonlinear kinematics of the robot (Pinocchio). ``e`` is the task's
error (:mod:`powercube_snac.tasks`): the tip position error (3-D) or the pose
error ``[p_d - p, l log3(R_d R^T)]`` (6-D), with its exact derivative
(``Task.error_jacobian_batch``). The unknowns are the
configurations theta_1..theta_H, so joint bounds are box bounds and every term
touches at most three neighbouring configurations. J_c is written as a sum of
squared residuals: the errors e_k and sqrt(R_k) * dtheta_k.

R_k is constant for the quadratic cost. For the joint-limit cost (eq. 16)
R_k,i = 1 + |dH/dtheta_i(theta_k)| while the joint's |dH/dtheta_i| grows, else
1: a step in theta, so J_c jumps. Here R is modelled smoothly: pessimistic
(an upper bound), relaxed (a lower bound) or a sigmoid switch of a chosen
width; :mod:`.reference` narrows the width and scores every path with the
exact rule (:func:`true_cost`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..costs import Cost
from ..costs.joint_limit import PESSIMISTIC
from ..exceptions import InvalidInputError
from ..robots.robot import Robot
from ..tasks import Task, as_task

#: Model of R_k for k >= 1 (a switching cost): a switch width [rad], ``PESSIMISTIC`` or ``RELAXED``.
Switch = float | str

#: Joint-limit bounds are kept this share of each joint's range away (R is infinite at a bound).
BOUND_MARGIN = 1e-6


@dataclass(frozen=True)
class PositioningProblem:
    """One start, one target, one cost, one horizon, one task.

    Attributes:
        robot: The robot.
        cost: Quadratic or joint-limit cost.
        q0: Start configuration theta_0 [rad].
        x_d: The checked target: the tip position [m] (position task) or a
            ``pinocchio.SE3`` (pose task).
        horizon: H, the number of steps (the cost sums k = 0..H-1).
        lower: Box of theta_1..theta_H, lower [rad], ``(nq,)``.
        upper: Box of theta_1..theta_H, upper [rad], ``(nq,)``.
        task: The task whose error ``e`` the cost charges.
    """

    robot: Robot
    cost: Cost
    q0: np.ndarray
    x_d: Any
    horizon: int
    lower: np.ndarray
    upper: np.ndarray
    task: Task = field(default_factory=as_task)

    def path(self, z: np.ndarray) -> np.ndarray:
        """theta_0..theta_H, ``(H+1, nq)``, from the unknowns ``z`` (theta_1..theta_H flattened)."""
        return np.vstack([self.q0, np.reshape(z, (self.horizon, self.robot.nq))])


def positioning_problem(
    robot: Robot, cost: Cost, q0: object, x_d: object, horizon: int, *, task: object = "position"
) -> PositioningProblem:
    """Build and check the problem of one positioning run.

    ``task`` (a name or a :class:`~powercube_snac.tasks.Task`) says what
    ``x_d`` is: a tip position [m], or for ``"pose"`` a 4 x 4 transform or a
    ``pinocchio.SE3``. The box of the unknowns is the robot's limits (where the simulated arm
    stops) and, for the joint-limit cost, its bounds moved
    :data:`BOUND_MARGIN` of the range inward (the cost is infinite at them).

    Raises:
        InvalidInputError: A horizon below 2, a start outside the box, or a
            target the task does not take.
        UnknownNameError: An unknown task name.
    """
    if int(horizon) != horizon or horizon < 2:
        raise InvalidInputError(f"horizon must be an integer >= 2, got {horizon}")
    q_start = robot.check_configuration(q0)
    checked_task = as_task(task)
    target = checked_task.check_target(x_d)
    lower, upper = np.array(robot.lower), np.array(robot.upper)
    if cost.bounded:
        cost_lower, cost_upper = cost.joint_bounds(robot)
        margin = BOUND_MARGIN * (cost_upper - cost_lower)
        lower, upper = np.maximum(lower, cost_lower + margin), np.minimum(upper, cost_upper - margin)
    if not np.all((lower <= q_start) & (q_start <= upper)):
        raise InvalidInputError(
            f"start {q_start.tolist()} is outside the joint box {lower.tolist()} .. {upper.tolist()} "
            "of the cost; start inside the bounds"
        )
    return PositioningProblem(robot, cost, q_start, target, int(horizon), lower, upper, checked_task)


def switching_pattern(problem: PositioningProblem, Q: np.ndarray) -> np.ndarray | None:
    """Where a switching cost raises R_k on a path theta_0..theta_H, ``(H, nq)`` bool.

    ``None`` for a cost without a switching rule (the quadratic cost).
    """
    return problem.cost.switching_pattern(Q[: problem.horizon])


def _sqrt_weights(
    problem: PositioningProblem, Q: np.ndarray, switch: Switch
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """sqrt(R_k) and its derivatives with respect to theta_k and theta_{k-1}, each ``(H, nq)``.

    The cost's own smooth model (:meth:`Cost.smooth_weights`) at theta_0..theta_{H-1}
    held inside the problem's box.
    """
    return problem.cost.smooth_weights(np.clip(Q[: problem.horizon], problem.lower, problem.upper), switch)


@dataclass(frozen=True)
class Evaluation:
    """J_c at some unknowns, its gradient and the pieces of its Gauss-Newton matrix.

    The step residual r_k = sqrt(R_k) dtheta_k touches theta_{k+1}, theta_k and
    (through the smooth switch) theta_{k-1}; each derivative is diagonal.

    Attributes:
        value: J_c of the model (with the constant 1/2 e_0^T e_0).
        gradient: dJ_c/dz, ``(H * nq,)``.
        J: Error Jacobians, negated (-de/dtheta; the tip Jacobians for the position task)
            at theta_1..theta_{H-1}, ``(H-1, m, nq)``.
        d_next: dr_k/dtheta_{k+1}, ``(H, nq)``.
        d_this: dr_k/dtheta_k, ``(H, nq)`` (row 0 unused: theta_0 is fixed).
        d_prev: dr_k/dtheta_{k-1}, ``(H, nq)`` (rows 0 and 1 unused).
    """

    value: float
    gradient: np.ndarray
    J: np.ndarray
    d_next: np.ndarray
    d_this: np.ndarray
    d_prev: np.ndarray


def residuals(problem: PositioningProblem, z: np.ndarray, switch: Switch = PESSIMISTIC) -> np.ndarray:
    """The residuals r whose 1/2 ||r||^2 is J_c minus its constant 1/2 e_0^T e_0.

    e_1..e_{H-1} [m] (flattened), then sqrt(R_k) dtheta_k for k = 0..H-1 (flattened).
    """
    Q = problem.path(z)
    e = problem.task.error_batch(problem.robot, Q[1 : problem.horizon], problem.x_d)
    sqrt_R, _, _ = _sqrt_weights(problem, Q, switch)
    return np.concatenate([e.ravel(), (sqrt_R * np.diff(Q, axis=0)).ravel()])


def value(problem: PositioningProblem, z: np.ndarray, switch: Switch = PESSIMISTIC) -> float:
    """J_c of the model at the unknowns ``z`` (no derivatives)."""
    r = residuals(problem, z, switch)
    e0 = _start_error(problem)
    return 0.5 * float(e0 @ e0 + r @ r)


def evaluate(problem: PositioningProblem, z: np.ndarray, switch: Switch = PESSIMISTIC) -> Evaluation:
    """J_c of the model, its exact gradient and Gauss-Newton pieces.

    The gradient is the sum over residuals of (residual Jacobian)^T residual;
    the error terms need only the error Jacobians (the tip Jacobians J(theta_k)
    for the position task) from Pinocchio.

    Args:
        problem: The problem.
        z: Unknowns theta_1..theta_H, flattened.
        switch: Joint-limit cost only: the model of R (see :func:`_sqrt_weights`); the
            quadratic cost ignores it.
    """
    H = problem.horizon
    Q = problem.path(z)
    e, J = problem.task.error_jacobian_batch(problem.robot, Q[1:H], problem.x_d)
    e0 = _start_error(problem)
    sqrt_R, d_this_R, d_prev_R = _sqrt_weights(problem, Q, switch)
    dq = np.diff(Q, axis=0)
    step = sqrt_R * dq
    d_this = d_this_R * dq - sqrt_R
    d_prev = d_prev_R * dq
    gradient = sqrt_R * step  # through theta_{k+1} of step k
    gradient[:-1] += d_this[1:] * step[1:]  # through theta_k of step k
    gradient[:-2] += d_prev[2:] * step[2:]  # through theta_{k-1} of step k
    gradient[:-1] -= np.einsum("kij,ki->kj", J, e)
    total = float(e0 @ e0 + np.sum(e * e) + np.sum(step * step))
    return Evaluation(0.5 * total, gradient.ravel(), J, sqrt_R, d_this, d_prev)


def true_cost(problem: PositioningProblem, Q: np.ndarray) -> float:
    """The cost of the path theta_0..theta_H as the runs score it (``Cost.trajectory_cost``).

    Joint-limit R(theta) with the controllers' exact switching rule, infinite
    at or past a bound.
    """
    Q = np.asarray(Q, dtype=float)
    H = problem.horizon
    e = problem.task.error_batch(problem.robot, Q[:H], problem.x_d)
    return problem.cost.trajectory_cost(Q[:H], e, np.diff(Q, axis=0))


def _start_error(problem: PositioningProblem) -> np.ndarray:
    """e_0, the constant term's error at the fixed theta_0."""
    return problem.task.error_batch(problem.robot, problem.q0[None], problem.x_d)[0]

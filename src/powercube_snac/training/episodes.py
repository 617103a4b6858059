"""Training episodes advanced in lock step: one transition of eq. (9), and the held-out measure.

``batch`` episodes advance in lock step; :func:`transition` is steps 3-7 of
Section V-C for all of them at once (the critic's step, the move, the costate
target lambda_d(k+1) = e(k+1) + lambda_hat(k+2)), and :func:`held_out_episodes`
runs the critic's closed loop on a fixed held-out set without learning.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..costs import Cost
from ..critic import Firing, FuzzyCritic
from ..exceptions import TrainingDivergedError
from ..kernels import numpy_ as numpy_kernel
from ..robots.robot import Robot
from ..tasks import TrainingSpace, as_task

#: Numerical floor of the NLMS normaliser.
_NLMS_FLOOR = 1e-18


class Batch:
    """Episodes advanced in lock step: configurations, goals, kinematics, state, steps taken."""

    def __init__(self, robot: Robot, cost: Cost, size: int, space: TrainingSpace) -> None:
        self.robot, self.cost, self.space = robot, cost, space
        m = space.dim
        self.q = np.zeros((size, robot.nq))
        self.goal = np.zeros((size, *space.goal_shape))
        self.x_d = np.zeros((size, m))
        self.x = np.zeros((size, m))
        self.J = np.zeros((size, m, robot.nq))
        self.k = np.zeros(size, dtype=int)
        self.pass_id = np.full(size, -1)
        self.active = np.zeros(size, dtype=bool)
        self.state = cost.initial_state((size,))

    def start(self, slots: np.ndarray, q0: np.ndarray, goals: np.ndarray, pass_id: int) -> None:
        """Start episodes from ``q0`` toward ``goals`` in the free ``slots``, as pass ``pass_id``'s."""
        self.q[slots], self.goal[slots] = q0, goals
        self.k[slots] = 0
        self.pass_id[slots] = pass_id
        self.active[slots] = True
        if self.state is not None:
            self.state[slots] = np.nan
        X, J = np.empty((len(slots), self.space.dim)), np.empty((len(slots), self.space.dim, self.robot.nq))
        self.x_d[slots] = self.space.kinematics_into(q0, goals, X, J)
        self.x[slots], self.J[slots] = X, J

    def advance(self, live: np.ndarray, t: Transition) -> None:
        """Move the ``live`` episodes to where the transition ``t`` took them."""
        self.q[live], self.x[live], self.J[live] = t.q_next, t.x_next, t.J_next
        self.x_d[live] = t.x_d_next
        if self.state is not None:
            self.state[live] = t.state
        self.k[live] += 1


def _weighted_steps(cost: Cost, q: np.ndarray, u: np.ndarray, state: Any) -> tuple[np.ndarray, Any]:
    """Dtheta = R^-1 u for the unweighted steps u = J^T lambda_hat, and the cost's next state."""
    R, new_state = cost.step_weights(q, state, u)  # costs that ignore the direction: input_weights
    return u / np.broadcast_to(R, q.shape), new_state


def nlms_step(learning_rate: float, weights: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Normalised step lr / ||d lambda_hat / d W||^2 = lr / (sum_r w_r^2 ||s||^2), per sample."""
    return learning_rate / np.maximum(np.sum(weights**2, axis=1) * np.sum(s**2, axis=1), _NLMS_FLOOR)


@dataclass
class Transition:
    """One lock step of a batch of episodes: steps 3-7 of Section V-C."""

    firing: Firing
    e: np.ndarray
    lam: np.ndarray
    q_next: np.ndarray
    x_next: np.ndarray
    J_next: np.ndarray
    x_d_next: np.ndarray
    e_next: np.ndarray
    lam_d: np.ndarray
    state: Any


def transition(
    robot: Robot,
    critic: FuzzyCritic,
    cost: Cost,
    q: np.ndarray,
    x: np.ndarray,
    J: np.ndarray,
    x_d: np.ndarray,
    goal: np.ndarray,
    state: Any,
    space: TrainingSpace,
    guard: np.ndarray | None = None,
) -> Transition:
    """One lock step of the episodes at ``q``: the critic's step, the move, the costate target (eq. 9).

    ``guard`` (the ``LimitSafeguard`` bounds) clips the steps as the controller does.
    The critic's batched work and the task's go through ``space.kernel``.

    Raises:
        TrainingDivergedError: A step is not finite (the weights blew up).
    """
    kernel = space.kernel
    e = x_d - x
    firing, lam = critic.firing_and_costate(x, e, kernel)
    dq, state = _weighted_steps(cost, q, np.einsum("bij,bi->bj", J, lam), state)
    if guard is not None:
        dq = numpy_kernel.clip_step(guard, 0.5, q, dq)
    q_next = np.clip(q + dq, robot.lower, robot.upper)
    if not np.isfinite(q_next).all():
        raise TrainingDivergedError(
            "the critic's weights blew up (non-finite steps); lower the learning rate or use normalized=True"
        )
    x_next, J_next = np.empty_like(x), np.empty_like(J)
    x_d_next = space.kinematics_into(q_next, goal, x_next, J_next)
    e_next = x_d_next - x_next
    next_firing, lam_next = critic.firing_and_costate(x_next, e_next, kernel)
    critic.clamped_count += int(np.count_nonzero(next_firing.clamped))
    lam_d = e_next + lam_next  # eq. (9) with A = I, Q = I
    return Transition(firing, e, lam, q_next, x_next, J_next, x_d_next, e_next, lam_d, state)


@dataclass(frozen=True)
class HeldOut:
    """What the critic's closed loop did on held-out episodes.

    Attributes:
        residual: Relative costate residual sum ||lambda_d - lambda_hat|| / sum ||lambda_d||.
        start_error: Median ||e|| at the episodes' starts.
        final_error: Median ||e|| where the episodes ended (epsilon_e or n_max steps).
    """

    residual: float
    start_error: float
    final_error: float


def held_out_episodes(
    robot: Robot,
    critic: FuzzyCritic,
    cost: Cost,
    q0: np.ndarray,
    x_d: np.ndarray,
    *,
    epsilon_e: float,
    n_max: int,
    guard: np.ndarray | None = None,
    space: TrainingSpace | None = None,
) -> HeldOut:
    """The critic's closed loop on held-out episodes: costate residual and errors.

    From each start ``q0`` toward its target, the critic's own closed loop runs
    (without learning) until epsilon_e or n_max steps, as in training; the
    residual of every step counts. This is the residual of the costate
    equation (9) along the controller's path, which training drives down.

    ``x_d`` holds the goals of ``space`` (default: the critic's task's; target
    tip positions ``(n, 3)`` for the position task, 4 x 4 transforms for the pose).
    """
    space = critic.task.training_space(robot) if space is None else space
    q = np.array(q0, dtype=float)
    goals = np.asarray(x_d, dtype=float)
    x, J = np.empty((len(q), space.dim)), np.empty((len(q), space.dim, robot.nq))
    targets = space.kinematics_into(q, goals, x, J).copy()
    state = cost.initial_state((len(q),))
    active = np.ones(len(q), dtype=bool)
    residual = target = 0.0
    start = np.linalg.norm(targets - x, axis=1)
    final = start.copy()
    for _ in range(n_max):
        live = np.flatnonzero(active)
        if not live.size:
            break
        sub_state = None if state is None else state[live]
        x_d_live, goal_live = targets[live], goals[live]
        t = transition(
            robot, critic, cost, q[live], x[live], J[live], x_d_live, goal_live, sub_state, space, guard
        )
        residual += float(np.linalg.norm(t.lam_d - t.lam, axis=1).sum())
        target += float(np.linalg.norm(t.lam_d, axis=1).sum())
        q[live], x[live], J[live], targets[live] = t.q_next, t.x_next, t.J_next, t.x_d_next
        if state is not None:
            state[live] = t.state
        final[live] = np.linalg.norm(t.e_next, axis=1)
        active[live] = final[live] >= epsilon_e
    return HeldOut(residual / max(target, 1e-300), float(np.median(start)), float(np.median(final)))


def held_out_set(
    robot: Robot,
    lower: np.ndarray,
    upper: np.ndarray,
    cost: Cost,
    n: int,
    *,
    space: TrainingSpace | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """A fixed set of (start, goal) pairs in the box, the same for every training seed.

    The goals are those of ``space`` (default: target tip positions).
    """
    space = as_task("position").training_space(robot) if space is None else space
    rng = np.random.default_rng(20_240_611)
    q_lo, q_hi = cost.joint_bounds(robot)
    q = robot.sample_configurations(n, lower, upper, seed=rng, joint_lower=q_lo, joint_upper=q_hi)
    return q, space.held_out_targets(rng, n, lower, upper, q_lo, q_hi)

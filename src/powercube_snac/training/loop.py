"""Training the SNAC critic (Section V-C), vectorised across episodes.

The paper's rule, per step k of an episode toward target x_d:

1. lambda_hat(k+1) = critic(x_c(k), K e(k));  dtheta(k) = R^-1 J^T lambda_hat(k+1)
2. move, then lambda_d(k+1) = Q e(k+1) + critic(x_c(k+1), K e(k+1))   (eq. 9, A = I)
3. a gradient step on the firing W_i toward lambda_d(k+1)

An episode ends at ||e|| < epsilon_e = 0.5 mm or after N_max = 50 steps; targets
come from growing balls S_i around x_f0, and training moves to S_{i+1} when the
relative costate residual of a pass of N_D targets is below epsilon_lambda.

The same loop trains a pose critic (``task="pose"``): e is then the 6-D error
``[p_d - p, l log3(R_d R^T)]`` of :mod:`powercube_snac.tasks`, so epsilon_e
bounds its norm, sqrt(||p_d - p||^2 + l^2 theta^2) [m] (0.5 mm and 0.5 mrad
together at l = 1 m); the targets are reachable placements whose tip lies in
the ball (:mod:`powercube_snac.tasks.pose_space`): placements of the random start configurations.

Batching: ``batch`` episodes advance in lock step and the updates of one step
are summed zone by zone before they are applied, so an episode sees the
weights as of the previous lock step. With ``batch=1`` this is the paper's
sequential rule exactly; for small learning rates the sum is the same update
to first order.
"""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from tqdm import tqdm

from .. import paper
from ..controllers.snac import SNAC
from ..costs import Cost, make_cost
from ..critic import Firing, FuzzyCritic
from ..environment import describe_environment
from ..exceptions import (
    InvalidInputError,
    NotRedundantError,
    TrainingDivergedError,
    TrainingWarning,
)
from ..kernels import numpy_ as numpy_kernel
from ..robots.robot import Robot
from ..robots.workspace import check_box, workspace_box
from ..tasks import Task, TrainingSpace, as_task
from ..validation import as_box, is_real_number
from .config import TrainingConfig, TrainingReport
from .start import initial_critic

#: Numerical floor of the NLMS normaliser.
_NLMS_FLOOR = 1e-18


class _Batch:
    """Episodes advanced in lock step: configurations, goals, kinematics, state."""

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
        self.q[slots], self.goal[slots] = q0, goals
        self.k[slots] = 0
        self.pass_id[slots] = pass_id
        self.active[slots] = True
        if self.state is not None:
            self.state[slots] = np.nan
        X, J = np.empty((len(slots), self.space.dim)), np.empty((len(slots), self.space.dim, self.robot.nq))
        self.x_d[slots] = self.space.kinematics_into(q0, goals, X, J)
        self.x[slots], self.J[slots] = X, J


def _weighted_steps(cost: Cost, q: np.ndarray, u: np.ndarray, state: Any) -> tuple[np.ndarray, Any]:
    """Dtheta = R^-1 u for the unweighted steps u = J^T lambda_hat, and the cost's next state."""
    R, new_state = cost.step_weights(q, state, u)  # costs that ignore the direction: input_weights
    return u / np.broadcast_to(R, q.shape), new_state


def nlms_step(learning_rate: float, weights: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Normalised step lr / ||d lambda_hat / d W||^2 = lr / (sum_r w_r^2 ||s||^2), per sample."""
    return learning_rate / np.maximum(np.sum(weights**2, axis=1) * np.sum(s**2, axis=1), _NLMS_FLOOR)


@dataclass
class _Transition:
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


def _transition(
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
) -> _Transition:
    e = x_d - x
    firing = critic.firing(x)
    lam = critic.costate_from_firing(firing, e)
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
    lam_d = e_next + critic.costate(x_next, e_next)  # eq. (9) with A = I, Q = I
    return _Transition(firing, e, lam, q_next, x_next, J_next, x_d_next, e_next, lam_d, state)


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
        t = _transition(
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


def train(
    robot: Robot,
    cost: str | Cost = "quadratic",
    *,
    task: str | Task | dict[str, Any] = "position",
    cube: tuple[object, object] | None = None,
    targets: int = paper.TRAINING_TARGETS,
    seed: int = 0,
    grid: int = paper.GRID,
    K: float | None = None,
    progress: bool | None = None,
    callback: Callable[[int, int], None] | None = None,
    **settings: Any,
) -> SNAC:
    """Train a SNAC controller for any robot (Section V-C).

    Args:
        robot: The robot (``powercube()`` or ``Robot.from_urdf``).
        cost: A name of :data:`powercube_snac.costs.COSTS` (built for the robot's own
            limits) or a :class:`Cost` (e.g. ``paper_setup().cost(robot, "joint-limit")``
            for the paper's theta_4 bound).
        task: ``"position"`` (the tip, 3-D, the default), ``"pose"`` (position
            and orientation, 6-D: 6 x 6 zone weights, the Riccati start of the
            6 x nq linearisation, reachable pose targets; epsilon_e bounds the
            norm of the 6-D error, see the module docstring) or a
            :class:`~powercube_snac.tasks.Task` (``PoseTask(length=...)``).
        cube: Box ``(lower, upper)`` [m] of the critic's zones, targets and
            starts, checked to be in reach
            (:func:`powercube_snac.robots.check_box`). ``None``: a box
            sampled inside the arm's workspace
            (:func:`powercube_snac.robots.workspace_box`); the paper's cube
            is ``powercube_snac.experiments.paper_setup().box``.
        targets: Random targets to train on (the paper: 500 000).
        seed: Seed; the same seed gives the same weights, bit for bit.
        grid: Gaussian centres per axis.
        K: Feedback gain; 0.5 (quadratic) or 0.1 (joint-limit) by default.
        progress: Show a progress bar (default: when stderr is a terminal).
        callback: Called as ``callback(done, total)`` after each finished target.
        **settings: Further :class:`TrainingConfig` fields.

    Returns:
        The trained controller (for the critic's task); ``snac.critic.info["training"]``
        holds the :class:`TrainingReport`.

    Raises:
        NotRedundantError: Fewer than 4 joints.
        UnknownNameError: An unknown task name.
        InvalidInputError: A non-positive budget or another bad setting.
        WorkspaceError: The box is (partly) outside the reachable workspace.
    """
    if robot.nq < 4:
        raise NotRedundantError(robot.nq)
    space = as_task(task).training_space(robot)
    try:
        config = TrainingConfig(targets=targets, seed=seed, **settings)
    except TypeError as exc:  # an unknown keyword
        valid = sorted(set(TrainingConfig.__dataclass_fields__) - {"targets", "seed"})
        raise InvalidInputError(f"{exc}; the settings train() takes are {valid}") from exc
    config.check()
    config = replace(
        config, safeguard=space.safeguard if config.safeguard is None else bool(config.safeguard)
    )
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise InvalidInputError(f"grid must be an integer >= 2, got {grid!r}")
    if K is not None and not (is_real_number(K) and 0.0 < K <= 1.0):
        raise InvalidInputError(f"feedback gain K must be a number in (0, 1], got {K!r}")
    the_cost = make_cost(robot, cost, **({} if K is None else {"feedback_gain": K}))
    if the_cost.nq != robot.nq:
        raise InvalidInputError(f"the cost is for {the_cost.nq} joints, {robot.name} has {robot.nq}")
    q_lo, q_hi = the_cost.joint_bounds(robot)
    lower, upper = _training_box(robot, cube, seed, q_lo, q_hi)
    started = time.perf_counter()
    rng = np.random.default_rng(config.seed)
    pool = robot.sample_configurations(
        min(config.pool, config.targets), lower, upper, seed=rng, joint_lower=q_lo, joint_upper=q_hi
    )
    space.prepare(pool)
    held_q, held_xd = held_out_set(robot, lower, upper, the_cost, config.held_out, space=space)
    # A small budget makes a small pool; the held-out starts give the IK more seeds then.
    seeds = pool if len(pool) >= 512 else np.concatenate([pool, held_q])
    critic = initial_critic(
        robot,
        the_cost,
        lower,
        upper,
        grid=int(grid),
        starts=seeds,
        linearisation=config.linearisation,
        space=space,
    )
    guard = _guard(robot, the_cost) if config.safeguard else None

    def measure() -> HeldOut:
        return held_out_episodes(
            robot,
            critic,
            the_cost,
            held_q,
            held_xd,
            epsilon_e=config.epsilon_e,
            n_max=config.n_max,
            guard=guard,
            space=space,
        )

    before = measure()
    stats = _run(robot, critic, the_cost, config, pool, rng, lower, upper, progress, callback, space, guard)
    after = measure()
    report = TrainingReport(
        config=config,
        residual_before=before.residual,
        residual_after=after.residual,
        held_out_start_error=before.start_error,
        held_out_error_before=before.final_error,
        held_out_error_after=after.final_error,
        seconds=time.perf_counter() - started,
        **stats,
    )
    if after.final_error > after.start_error:
        clip = "safeguard=True, " if guard is None and the_cost.bounded else ""
        warnings.warn(
            f"the trained {the_cost.name} critic ends its median held-out episode farther from the "
            f"target ({after.final_error:.3g}) than it starts ({after.start_error:.3g}): its closed loop "
            f"runs away; train with {clip}a lower learning_rate or fewer targets, and check "
            "snac.critic.info['training']",
            TrainingWarning,
            stacklevel=2,
        )
    critic.info["training"] = report.to_json()
    critic.info["box"] = {"lower": lower.tolist(), "upper": upper.tolist()}
    critic.info["environment"] = describe_environment()
    return SNAC(robot, critic, the_cost)


def _guard(robot: Robot, cost: Cost) -> np.ndarray | None:
    """The ``LimitSafeguard`` bounds (1 mrad inside) of a cost with joint bounds, else ``None``."""
    if not cost.bounded:
        return None
    lower, upper = cost.joint_bounds(robot)
    return np.stack([lower + 1e-3, upper - 1e-3])


def _training_box(
    robot: Robot, cube: tuple[object, object] | None, seed: int, q_lower: np.ndarray, q_upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The box of the critic: ``cube`` (checked to be in reach), else one sampled in the workspace."""
    if cube is None:
        return workspace_box(robot, seed=seed)
    try:
        corners = tuple(cube)
    except TypeError:
        corners = ()
    if len(corners) != 2:
        raise InvalidInputError(f"cube must be a pair (lower, upper) of 3-vectors [m], got {cube!r}")
    lower, upper = as_box(*corners, name="training cube")
    # Fail in a second rather than after millions of rejected start draws.
    check_box(robot, lower, upper, seed=seed, joint_lower=q_lower, joint_upper=q_upper)
    return lower, upper


def _run(
    robot: Robot,
    critic: FuzzyCritic,
    cost: Cost,
    config: TrainingConfig,
    pool: np.ndarray,
    rng: np.random.Generator,
    lower: np.ndarray,
    upper: np.ndarray,
    progress: bool | None,
    callback: Callable[[int, int], None] | None,
    space: TrainingSpace,
    guard: np.ndarray | None = None,
) -> dict[str, Any]:
    """The training loop; returns the counters of :class:`TrainingReport`."""
    centre = np.asarray(critic.info["x_f0"])
    corners = np.array(
        [[lo if bit == 0 else hi for bit, lo, hi in zip(b, lower, upper)] for b in np.ndindex(2, 2, 2)]
    )
    radius_max = float(np.max(np.linalg.norm(corners - centre, axis=1))) * (1.0 + 1e-9)
    radii = [radius_max * (i + 1) / config.zones for i in range(config.zones)]
    # A ball other than the last may use at most this many targets before moving on.
    zone_cap = max(config.targets_per_pass, config.targets // (2 * max(config.zones - 1, 1)))
    batch = _Batch(robot, cost, min(config.batch, config.targets), space)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = tqdm(total=config.targets, unit="target", disable=not progress, desc=f"training {cost.name}")
    zone, zone_used, issued, done, steps, reached = 0, 0, 0, 0, 0, 0
    pass_id, pass_issued = 0, 0
    pass_targets = space.ball_targets(rng, config.targets_per_pass, lower, upper, centre, radii[0])
    residual_sum: dict[int, float] = {0: 0.0}
    target_sum: dict[int, float] = {0: 0.0}
    finished: dict[int, list[int]] = {0: [0, 0]}  # pass -> [episodes, reached]
    passes: list[dict[str, float]] = []
    K = critic.feedback_gain
    lr = config.step_size(K) * (1.0 if config.learning_rate is not None else space.learning_rate_scale)
    q_lower, q_upper = cost.joint_bounds(robot)
    outside = 0
    while done < config.targets:
        free = np.flatnonzero(~batch.active)
        room = min(len(free), config.targets - issued, config.targets_per_pass - pass_issued)
        if room > 0:
            slots = free[:room]
            starts = pool[rng.integers(0, len(pool), size=room)]
            batch.start(slots, starts, pass_targets[pass_issued : pass_issued + room], pass_id)
            issued += room
            pass_issued += room
        live = np.flatnonzero(batch.active)
        sub_state = None if batch.state is None else batch.state[live]
        t = _transition(
            robot,
            critic,
            cost,
            batch.q[live],
            batch.x[live],
            batch.J[live],
            batch.x_d[live],
            batch.goal[live],
            sub_state,
            space,
            guard,
        )
        residual = t.lam_d - t.lam
        step = nlms_step(lr, t.firing.weights, K * t.e) if config.normalized else np.full(len(live), lr)
        critic.update(t.firing, t.e, residual, step)
        steps += len(live)
        outside += int(np.any((t.q_next <= q_lower) | (t.q_next >= q_upper), axis=1).sum())
        ids = batch.pass_id[live]
        for p in np.unique(ids):
            sel = ids == p
            residual_sum[p] += float(np.linalg.norm(residual[sel], axis=1).sum())
            target_sum[p] += float(np.linalg.norm(t.lam_d[sel], axis=1).sum())
        batch.q[live], batch.x[live], batch.J[live] = t.q_next, t.x_next, t.J_next
        batch.x_d[live] = t.x_d_next
        if batch.state is not None:
            batch.state[live] = t.state
        batch.k[live] += 1
        ok = np.linalg.norm(t.e_next, axis=1) < config.epsilon_e
        end = ok | (batch.k[live] >= config.n_max)
        if end.any():
            ended = live[end]
            batch.active[ended] = False
            for p, good in zip(batch.pass_id[ended], ok[end]):
                finished[p][0] += 1
                finished[p][1] += int(good)
            count = int(end.sum())
            done += count
            reached += int(ok[end].sum())
            bar.update(count)
            if callback is not None:
                callback(done, config.targets)
        # A pass is over when all its targets finished: judge it, pick the next ball.
        if pass_issued == config.targets_per_pass and finished[pass_id][0] == config.targets_per_pass:
            res = residual_sum[pass_id] / max(target_sum[pass_id], 1e-300)
            passes.append(
                {
                    "zone": zone + 1,
                    "radius": radii[zone],
                    "targets": config.targets_per_pass,
                    "residual": res,
                    "reached": finished[pass_id][1] / config.targets_per_pass,
                }
            )
            bar.set_postfix(zone=f"{zone + 1}/{config.zones}", residual=f"{res:.3f}")
            zone_used += config.targets_per_pass
            if zone < config.zones - 1 and (res < config.epsilon_lambda or zone_used >= zone_cap):
                zone, zone_used = zone + 1, 0
            pass_id += 1
            pass_issued = 0
            residual_sum[pass_id], target_sum[pass_id], finished[pass_id] = 0.0, 0.0, [0, 0]
            pass_targets = space.ball_targets(rng, config.targets_per_pass, lower, upper, centre, radii[zone])
    bar.close()
    return {
        "episodes": done,
        "learning_rate": lr,
        "steps": steps,
        "outside_bounds": outside / max(steps, 1),
        "reached": reached / max(done, 1),
        "passes": passes,
    }

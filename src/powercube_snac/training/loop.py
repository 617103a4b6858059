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
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from tqdm import tqdm

from .. import paper
from ..controllers.snac import SNAC
from ..costs import Cost, make_cost
from ..critic import FuzzyCritic
from ..critic_file import MAX_GRID
from ..environment import describe_environment
from ..exceptions import InvalidInputError, NotRedundantError, TrainingWarning
from ..kernels import make_kernel
from ..robots.robot import Robot
from ..robots.workspace import check_box, workspace_box
from ..tasks import Task, TrainingSpace, as_task
from ..validation import as_box, is_real_number
from .config import TrainingConfig, TrainingReport
from .episodes import Batch, HeldOut, admitted_starts, held_out_episodes, held_out_set, nlms_step, transition
from .rpc_fit import fit_of
from .start import initial_critic


def train(
    robot: Robot,
    cost: str | Cost = "quadratic",
    *,
    task: str | Task | dict[str, Any] = "position",
    critic: str | None = None,
    cube: tuple[object, object] | None = None,
    targets: int | None = None,
    seed: int = 0,
    grid: int | None = None,
    K: float | None = None,
    progress: bool | None = None,
    callback: Callable[[int, int], None] | None = None,
    **settings: Any,
) -> SNAC:
    """Train a SNAC controller for any robot (Section V-C), or fit the rpc critic's.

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
        critic: ``"zone"`` (the paper's critic, eq. 9), ``"rpc"`` (fitted in seconds,
            :mod:`.rpc_fit`: it takes cube, targets, seed, progress, callback only) or
            ``None``: the task's ``default_critic`` (position: zone, pose: rpc).
        cube: Box ``(lower, upper)`` [m] of the critic's zones, targets and
            starts, checked to be in reach
            (:func:`powercube_snac.robots.check_box`). ``None``: a box
            sampled inside the arm's workspace
            (:func:`powercube_snac.robots.workspace_box`); the paper's cube
            is ``powercube_snac.experiments.paper_setup().box``.
        targets: Random targets to train on (the paper: 500 000, the default); for
            the rpc critic the configurations whose spectrum the fit weighs (2000).
        seed: Seed; the same seed gives the same weights, bit for bit.
        grid: Gaussian centres per axis, 2 to :data:`MAX_GRID` (default 5).
        K: Feedback gain; 0.5 (quadratic) or 0.1 (joint-limit) by default.
        progress: Show a progress bar (default: when stderr is a terminal).
        callback: Called as ``callback(done, total)`` after each finished target
            (rpc: after each zone's fit).
        **settings: Further :class:`TrainingConfig` fields.

    Returns:
        The trained controller (for the critic's task); ``snac.critic.info["training"]``
        holds the :class:`TrainingReport`.

    Raises:
        NotRedundantError: Fewer than 4 joints.
        UnknownNameError: An unknown task name or critic kind.
        InvalidInputError: A bad budget or setting, or one of the zone critic's for the rpc critic.
        WorkspaceError: The box is (partly) outside the reachable workspace.
    """
    _check_call(robot, callback)
    space = as_task(task).training_space(robot)
    fit = fit_of(space.task, critic, {"grid": grid, "K": K, **settings}, targets, seed)
    if fit is not None:
        the_cost = _training_cost(robot, cost, paper.GRID, None)
        box = _training_box(robot, cube, seed, *the_cost.joint_bounds(robot))
        return fit(
            robot, the_cost, space, box, samples=targets, seed=seed, progress=progress, callback=callback
        )
    grid = paper.GRID if grid is None else grid
    config = _config(space, paper.TRAINING_TARGETS if targets is None else targets, seed, settings)
    the_cost = _training_cost(robot, cost, grid, K)
    q_lo, q_hi = the_cost.joint_bounds(robot)
    box = _training_box(robot, cube, seed, q_lo, q_hi)
    return _train_zone(robot, the_cost, config, space, box, int(grid), progress, callback)


def _train_zone(
    robot: Robot,
    the_cost: Cost,
    config: TrainingConfig,
    space: TrainingSpace,
    box: tuple[np.ndarray, np.ndarray],
    grid: int,
    progress: bool | None,
    callback: Callable[[int, int], None] | None,
) -> SNAC:
    """The zone critic trained by eq. (9) (Section V-C) in the box, and its SNAC."""
    lower, upper = box
    started = time.perf_counter()
    rng = np.random.default_rng(config.seed)
    run = _prepare(robot, the_cost, config, space, lower, upper, rng, grid)
    before = run.measure()
    stats = _run(run, rng, progress, callback)
    after = run.measure()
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
    _warn_if_running_away(run, after)
    trained = run.critic
    trained.info["training"] = report.to_json()
    trained.info["box"] = {"lower": lower.tolist(), "upper": upper.tolist()}
    trained.info["environment"] = describe_environment()
    return SNAC(robot, trained, the_cost)


def _check_call(robot: object, callback: object) -> None:
    """Refuse what :func:`train` cannot train on or report to."""
    if not isinstance(robot, Robot):
        raise InvalidInputError(f"train needs a powercube_snac.Robot, got {type(robot).__name__}")
    if robot.nq < 4:
        raise NotRedundantError(robot.nq)
    if callback is not None and not callable(callback):
        raise InvalidInputError(f"callback must be callable as callback(done, total), got {callback!r}")


def _warn_if_running_away(run: _Run, after: HeldOut) -> None:
    """A :class:`TrainingWarning` where the trained critic's held-out episodes end farther than they start."""
    if after.final_error > after.start_error:
        clip = "safeguard=True, " if run.guard is None and run.cost.bounded else ""
        warnings.warn(
            f"the trained {run.cost.name} critic ends its median held-out episode farther from the "
            f"target ({after.final_error:.3g}) than it starts ({after.start_error:.3g}): its closed loop "
            f"runs away; train with {clip}a lower learning_rate or fewer targets, and check "
            "snac.critic.info['training']",
            TrainingWarning,
            stacklevel=3,
        )


def _config(space: TrainingSpace, targets: int, seed: int, settings: Mapping[str, Any]) -> TrainingConfig:
    """The checked settings of a run; the safeguard left to the task (``None``) becomes its choice.

    Raises:
        InvalidInputError: An unknown or bad setting.
    """
    try:
        config = TrainingConfig(targets=targets, seed=seed, **settings)
    except TypeError as exc:  # an unknown keyword
        valid = sorted(set(TrainingConfig.__dataclass_fields__) - {"targets", "seed"})
        raise InvalidInputError(f"{exc}; the settings train() takes are {valid}") from exc
    config.check()
    return replace(config, safeguard=space.safeguard if config.safeguard is None else bool(config.safeguard))


def _training_cost(robot: Robot, cost: str | Cost, grid: object, K: float | None) -> Cost:
    """The cost trained for, K set if given; the grid and K checked.

    Raises:
        InvalidInputError: A grid that is not an integer >= 2, a K outside (0, 1], or a
            cost for another number of joints.
    """
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or not 2 <= grid <= MAX_GRID:
        raise InvalidInputError(
            f"grid must be an integer in [2, {MAX_GRID}] (centres per axis), got {grid!r}"
        )
    if K is not None and not (is_real_number(K) and 0.0 < K <= 1.0):
        raise InvalidInputError(f"feedback gain K must be a number in (0, 1], got {K!r}")
    the_cost = make_cost(robot, cost, **({} if K is None else {"feedback_gain": K}))
    if the_cost.nq != robot.nq:
        raise InvalidInputError(f"the cost is for {the_cost.nq} joints, {robot.name} has {robot.nq}")
    return the_cost


@dataclass
class _Run:
    """What a training run works on: its robot, cost, settings, box, starts, held-out set and critic."""

    robot: Robot
    cost: Cost
    config: TrainingConfig
    space: TrainingSpace
    lower: np.ndarray
    upper: np.ndarray
    pool: np.ndarray
    held_q: np.ndarray
    held_goals: np.ndarray
    critic: FuzzyCritic
    guard: np.ndarray | None

    def measure(self) -> HeldOut:
        """The critic's closed loop on the held-out set (:func:`.episodes.held_out_episodes`)."""
        return held_out_episodes(
            self.robot,
            self.critic,
            self.cost,
            self.held_q,
            self.held_goals,
            epsilon_e=self.config.epsilon_e,
            n_max=self.config.n_max,
            guard=self.guard,
            space=self.space,
        )


def _prepare(
    robot: Robot,
    cost: Cost,
    config: TrainingConfig,
    space: TrainingSpace,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    grid: int,
) -> _Run:
    """The start pool (drawn from ``rng``), the held-out set, the Riccati-initialised critic."""
    space.kernel = make_kernel(config.kernel, dim=space.dim)
    # Starts the cost admits (collision-free for a cost with a scene); the same draws otherwise.
    pool = admitted_starts(robot, cost, min(config.pool, config.targets), lower, upper, rng)
    space.prepare(pool)
    held_q, held_goals = held_out_set(robot, lower, upper, cost, config.held_out, space=space)
    # A small budget makes a small pool; the held-out starts give the IK more seeds then.
    seeds = pool if len(pool) >= 512 else np.concatenate([pool, held_q])
    critic = initial_critic(
        robot, cost, lower, upper, grid=grid, starts=seeds, linearisation=config.linearisation, space=space
    )
    guard = _guard(robot, cost) if config.safeguard else None
    return _Run(robot, cost, config, space, lower, upper, pool, held_q, held_goals, critic, guard)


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


class _Curriculum:
    """The balls S_i of Section V-C and the passes of N_D targets over them.

    Training stays in a ball until a pass's relative costate residual is below
    epsilon_lambda (or the ball has used its share of the budget), then moves
    to the next; the last ball covers the whole box.
    """

    def __init__(self, run: _Run, rng: np.random.Generator) -> None:
        config, lower, upper = run.config, run.lower, run.upper
        self.centre = np.asarray(run.critic.info["x_f0"])
        corners = np.array(
            [[lo if bit == 0 else hi for bit, lo, hi in zip(b, lower, upper)] for b in np.ndindex(2, 2, 2)]
        )
        radius_max = float(np.max(np.linalg.norm(corners - self.centre, axis=1))) * (1.0 + 1e-9)
        self.radii = [radius_max * (i + 1) / config.zones for i in range(config.zones)]
        # A ball other than the last may use at most this many targets before moving on.
        self.zone_cap = max(config.targets_per_pass, config.targets // (2 * max(config.zones - 1, 1)))
        self.run, self.rng = run, rng
        self.zone = self.zone_used = self.pass_id = self.issued = 0
        self.passes: list[dict[str, float]] = []
        self.residual = self.target = 0.0
        self.finished = self.reached = 0
        self.targets = self._draw()

    def _draw(self) -> np.ndarray:
        run = self.run
        n = run.config.targets_per_pass
        return run.space.ball_targets(self.rng, n, run.lower, run.upper, self.centre, self.radii[self.zone])

    def room(self) -> int:
        """Targets of the current pass not issued yet."""
        return self.run.config.targets_per_pass - self.issued

    def issue(self, n: int) -> np.ndarray:
        """The next ``n`` goals of the current pass."""
        goals = self.targets[self.issued : self.issued + n]
        self.issued += n
        return goals

    def count(self, ids: np.ndarray, residual: np.ndarray, lam_d: np.ndarray) -> None:
        """Add one lock step's residuals of the current pass's episodes (``ids``: their passes)."""
        sel = ids == self.pass_id
        if sel.any():
            self.residual += float(np.linalg.norm(residual[sel], axis=1).sum())
            self.target += float(np.linalg.norm(lam_d[sel], axis=1).sum())

    def end(self, ids: np.ndarray, good: np.ndarray) -> None:
        """Count the episodes that ended (``ids``: their passes, ``good``: reached epsilon_e)."""
        mine = ids == self.pass_id
        self.finished += int(mine.sum())
        self.reached += int(good[mine].sum())

    def next_pass(self) -> dict[str, float] | None:
        """Judge the pass and pick the next ball if every target of the pass finished, else ``None``."""
        config = self.run.config
        if self.issued < config.targets_per_pass or self.finished < config.targets_per_pass:
            return None
        res = self.residual / max(self.target, 1e-300)
        record = {
            "zone": self.zone + 1,
            "radius": self.radii[self.zone],
            "targets": config.targets_per_pass,
            "residual": res,
            "reached": self.reached / config.targets_per_pass,
        }
        self.passes.append(record)
        self.zone_used += config.targets_per_pass
        if self.zone < config.zones - 1 and (res < config.epsilon_lambda or self.zone_used >= self.zone_cap):
            self.zone, self.zone_used = self.zone + 1, 0
        self.pass_id += 1
        self.issued, self.residual, self.target, self.finished, self.reached = 0, 0.0, 0.0, 0, 0
        self.targets = self._draw()
        return record


def _run(
    run: _Run,
    rng: np.random.Generator,
    progress: bool | None,
    callback: Callable[[int, int], None] | None,
) -> dict[str, Any]:
    """The training loop; returns the counters of :class:`TrainingReport`."""
    robot, critic, cost, config, space = run.robot, run.critic, run.cost, run.config, run.space
    curriculum = _Curriculum(run, rng)
    batch = Batch(robot, cost, min(config.batch, config.targets), space)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = tqdm(total=config.targets, unit="target", disable=not progress, desc=f"training {cost.name}")
    issued = done = steps = reached = outside = 0
    K = critic.feedback_gain
    lr = config.step_size(K) * (1.0 if config.learning_rate is not None else space.learning_rate_scale)
    q_lower, q_upper = cost.joint_bounds(robot)
    while done < config.targets:
        free = np.flatnonzero(~batch.active)
        room = min(len(free), config.targets - issued, curriculum.room())
        if room > 0:
            starts = run.pool[rng.integers(0, len(run.pool), size=room)]
            batch.start(free[:room], starts, curriculum.issue(room), curriculum.pass_id)
            issued += room
        live = np.flatnonzero(batch.active)
        sub_state = None if batch.state is None else batch.state[live]
        t = transition(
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
            run.guard,
        )
        residual = t.lam_d - t.lam
        step = nlms_step(lr, t.firing.weights, K * t.e) if config.normalized else np.full(len(live), lr)
        critic.update(t.firing, t.e, residual, step, space.kernel)
        steps += len(live)
        outside += int(np.any((t.q_next <= q_lower) | (t.q_next >= q_upper), axis=1).sum())
        curriculum.count(batch.pass_id[live], residual, t.lam_d)
        batch.advance(live, t)
        ok = np.linalg.norm(t.e_next, axis=1) < config.epsilon_e
        end = ok | (batch.k[live] >= config.n_max)
        if end.any():
            ended = live[end]
            batch.active[ended] = False
            curriculum.end(batch.pass_id[ended], ok[end])
            done += int(end.sum())
            reached += int(ok[end].sum())
            bar.update(int(end.sum()))
            if callback is not None:
                callback(done, config.targets)
        # A pass is over when all its targets finished: judge it, pick the next ball.
        record = curriculum.next_pass()
        if record is not None:
            bar.set_postfix(zone=f"{record['zone']}/{config.zones}", residual=f"{record['residual']:.3f}")
    bar.close()
    return {
        "episodes": done,
        "learning_rate": lr,
        "steps": steps,
        "outside_bounds": outside / max(steps, 1),
        "reached": reached / max(done, 1),
        "passes": curriculum.passes,
    }

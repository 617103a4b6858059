"""The best path of one positioning run over several starts (the ``optimal`` reference).

Quadratic cost: the problem is smooth; every start is solved to a stationary
point and the lowest cost wins.

Joint-limit cost: eq. (16) switches R_k,i between 1 + |dH/dtheta_i| and 1 by
whether |dH/dtheta_i| grew since the previous step, so J_c jumps where a joint
turns around and no gradient method applies to it as such. The reference
minimises smooth models of it (:mod:`.problem`): a sigmoid switch of narrow
width in place of the step, which keeps a path's pattern of cheap steps (a
step after a move toward mid-range costs R = 1) while it polishes the path,
and sharpens toward eq. (16) over a few widths. Polished are

1. every start (the local LQR policy, the relaxed optimum, the best controller run);
2. and, because eq. (16) can be gamed, zig-zag paths (:func:`zigzag`): a tiny
   step toward mid-range before every move makes that move cost R = 1.
   Zig-zag versions of the relaxed optimum and of the best path so far.

Every path on the way is scored with the controllers' exact rule
(``Cost.trajectory_cost``) and the lowest score wins. The reference is
therefore the true cost of a feasible path: an **upper bound** on the true
optimum. A **lower bound** comes free: R >= 1 after the first step (and the
first step's R is fixed by theta_0), so no path costs less than the optimum of
that relaxed cost inside the same joint bounds.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg

from ..costs import Cost
from ..costs.joint_limit import PESSIMISTIC, RELAXED
from ..exceptions import InvalidInputError
from ..robots.robot import Robot
from .problem import PositioningProblem, Switch, positioning_problem, true_cost
from .solver import solve

#: Widths of the smooth switch [rad] that polish a start, widest first (a continuation toward
#: the step of eq. 16; narrow, so that the start's own pattern of cheap steps is kept).
SWITCH_WIDTHS = (1e-3, 3e-5)
#: Inward step of a zig-zag start's odd steps [rad].
ZIGZAG_STEP = 1e-5
#: Joint-limit starts are pulled this share of each joint's range inside its bounds.
START_MARGIN = 1e-3
#: Gauss-Newton iterations per model.
MAX_ITERATIONS = 50


@dataclass(frozen=True)
class OptimalRun:
    """The best path found for one start and target.

    Attributes:
        q: theta_0..theta_H [rad], ``(H+1, nq)``.
        cost: Its cost with the controllers' exact rule.
        start: Name of the start (or zig-zag of a start) it came from.
        costs: Best cost reached from each start.
        cold_cost: Best cost reached from starts no controller gave (``inf`` without them):
            the check that the reference does not need the controllers to be found.
        converged: Whether the solve that produced ``q`` met the gradient tolerance
            (``False`` also when a start itself was never improved on).
        projected_gradient: Largest projected-gradient entry of that solve (of its model).
        lower_bound: Joint-limit cost: the optimum of the relaxed cost (R = 1 after the first
            step) inside the same joint bounds, which no path undercuts if it is the relaxed
            problem's global optimum (``None`` for the quadratic cost).
        tail: 1/2 e_H^T P e_H, the linearised optimal cost beyond the horizon (P from the
            Riccati equation at theta_H): what a longer horizon would add, to first order.
    """

    q: np.ndarray
    cost: float
    start: str
    costs: dict[str, float] = field(default_factory=dict)
    cold_cost: float = np.inf
    converged: bool = True
    projected_gradient: float = 0.0
    lower_bound: float | None = None
    tail: float = 0.0


def riccati_rollout(problem: PositioningProblem, *, linear_below: float = 1e-6) -> np.ndarray:
    """A cold start no controller of the comparison gives: the local LQR policy.

    At every step the linearised problem e(k+1) = e(k) - J dtheta is solved to
    infinite horizon (``scipy.linalg.solve_discrete_are`` with A = I, B = -J,
    Q = I and the cost's R at theta_k) and its first step is applied, clipped
    to the box. Once ||e|| < ``linear_below`` [m] the last P is kept: J hardly
    changes over the sub-micrometre motion left.

    Returns:
        theta_0..theta_H, ``(H+1, nq)``.
    """
    robot, cost, H = problem.robot, problem.cost, problem.horizon
    Q = np.empty((H + 1, robot.nq))
    Q[0] = q = problem.q0
    state = cost.initial_state()
    m = problem.task.dim
    P = np.eye(m)
    for k in range(H):
        e, J = _linearisation(problem, q)
        R, state = cost.input_weights(q, state)
        R = np.asarray(R, dtype=float)
        error = float(np.linalg.norm(e))
        if error >= linear_below or k == 0:
            P = riccati_cost(J, R)
        if error > 1e-13:
            step = np.linalg.solve(np.diag(R) + J.T @ P @ J, J.T @ P @ e)
            q = np.clip(q + step, problem.lower, problem.upper)
        Q[k + 1] = q
    return Q


#: Smallest eigenvalue of J R^-1 J^T, relative to the largest, the closed-form Riccati cost keeps.
_SINGULAR_FLOOR = 1e-12


def riccati_cost(J: np.ndarray, R: np.ndarray) -> np.ndarray:
    """P of the DARE for A = I, B = -J, Q = I and R = diag(``R``), the cost-to-go of the linearised task.

    ``scipy.linalg.solve_discrete_are``; where J loses rank (a singular pose
    Jacobian: the task has a direction no joint moves, so no stabilising P exists
    and scipy fails), the closed form instead: P commutes with M = J R^-1 J^T and
    has the eigenvalue p = (1 + sqrt(1 + 4 / mu)) / 2 for each eigenvalue mu of M,
    mu floored at :data:`_SINGULAR_FLOOR` times the largest (a finite, steep cost
    in the direction nothing reduces).
    """
    m = J.shape[0]
    try:
        return scipy.linalg.solve_discrete_are(np.eye(m), -J, np.eye(m), np.diag(R))
    except (np.linalg.LinAlgError, ValueError):
        mu, V = np.linalg.eigh((J / R) @ J.T)
        mu = np.maximum(mu, _SINGULAR_FLOOR * max(float(mu.max()), 1e-300))
        return (V * (0.5 * (1.0 + np.sqrt(1.0 + 4.0 / mu)))) @ V.T


def _linearisation(problem: PositioningProblem, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The task error ``e`` at ``q`` and the task's Jacobian ``J`` (e shrinks by ``J dtheta``)."""
    x, J, x_d = problem.task.kinematics(problem.robot, q, problem.x_d)
    return x_d - x, J


def _tail(problem: PositioningProblem, q_end: np.ndarray) -> float:
    """1/2 e_H^T P e_H with P of the Riccati equation at theta_H (R pessimistic)."""
    e, J = _linearisation(problem, q_end)
    R = problem.cost.input_weights(q_end, None).R
    return 0.5 * float(e @ riccati_cost(J, np.asarray(R, dtype=float)) @ e)


@dataclass
class _Best:
    q: np.ndarray | None = None
    cost: float = np.inf
    start: str = ""
    converged: bool = False
    projected_gradient: float = np.inf

    def offer(
        self, q: np.ndarray, cost: float, start: str, converged: bool, projected_gradient: float
    ) -> None:
        if cost < self.cost:
            self.q, self.cost, self.start = q, cost, start
            self.converged, self.projected_gradient = converged, projected_gradient


def _start_box(problem: PositioningProblem) -> tuple[np.ndarray, np.ndarray]:
    """Where starts are pulled into: for the joint-limit cost, START_MARGIN of the range inside.

    1 + |dH/dtheta| grows like 1/distance^2 toward a bound (~1e10 at the box's edge), so a
    start pressed against a bound (a clipped run) would begin where the problem is hopelessly
    stiff; the solver may still move back out toward the edge if that pays.
    """
    if not problem.cost.bounded:
        return problem.lower, problem.upper
    cost_lower, cost_upper = problem.cost.joint_bounds(problem.robot)
    margin = START_MARGIN * (cost_upper - cost_lower)
    return np.maximum(problem.lower, cost_lower + margin), np.minimum(problem.upper, cost_upper - margin)


def zigzag(problem: PositioningProblem, Q: np.ndarray, step: float = ZIGZAG_STEP) -> np.ndarray:
    """A path that buys R = 1 for its moves: the joint-limit rule's loophole (eq. 16).

    On odd steps every joint moves ``step`` [rad] toward mid-range; on even
    steps the path rejoins ``Q``. Every big move then follows a move that made
    |dH/dtheta| shrink, so eq. (16) weighs it with R = 1, whichever way it goes,
    and the tiny inward moves cost almost nothing. The moves come half as
    often, so the errors are paid longer: a start, to be polished.
    """
    lower, upper = problem.cost.joint_bounds(problem.robot)
    centre = 0.5 * (lower + upper)
    P = np.array(Q, dtype=float)
    for k in range(1, len(P), 2):
        P[k] = P[k - 1] - step * np.sign(P[k - 1] - centre)
    return np.clip(P, problem.lower, problem.upper)


def _chain(
    problem: PositioningProblem,
    name: str,
    Q0: np.ndarray,
    switches: tuple[Switch, ...],
    best: _Best,
) -> float:
    """Minimise the models ``switches`` in turn from ``Q0``; offer every path to ``best``.

    Returns:
        The lowest true cost reached, the start's own included.
    """
    raw = np.clip(Q0, problem.lower, problem.upper)
    raw[0] = problem.q0
    reached = true_cost(problem, raw)  # the start itself competes as it is
    best.offer(raw, reached, name, False, np.inf)
    start = np.clip(raw, *_start_box(problem))
    start[0] = problem.q0
    z = start[1:].ravel()
    for switch in switches:
        result = solve(problem, z, switch, max_iterations=MAX_ITERATIONS)
        cost = true_cost(problem, problem.path(result.z))
        reached = min(reached, cost)
        best.offer(problem.path(result.z), cost, name, result.converged, result.projected_gradient)
        z = result.z
    return reached


def optimal_run(
    robot: Robot,
    cost: Cost,
    q0: object,
    x_d: object,
    *,
    horizon: int,
    guesses: Mapping[str, np.ndarray] | None = None,
    cold: bool = True,
    task: object = "position",
) -> OptimalRun:
    """The lowest-cost path found for one positioning run.

    Quadratic cost: each start is solved once. Joint-limit cost: each start,
    then zig-zag versions (:func:`zigzag`) of the relaxed optimum and of the
    best path so far, are polished with the smooth switches :data:`SWITCH_WIDTHS`.

    Args:
        robot: The robot.
        cost: Quadratic or joint-limit cost.
        q0: Start [rad].
        x_d: Target: a tip position [m], or for the pose task a 4 x 4 transform or a
            ``pinocchio.SE3``.
        horizon: Steps H (150 like the controllers' runs).
        guesses: Named warm starts theta_0..theta_H (e.g. the best controller's path;
            shorter paths are held at their last configuration).
        cold: Also start from paths no controller gives: the local LQR policy and, for the
            joint-limit cost, the optimum of the relaxed cost (the lower bound's path).
        task: ``"position"`` (default), ``"pose"`` or a :class:`~powercube_snac.tasks.Task`:
            the error the cost charges.

    Returns:
        The best path and how it was found. Deterministic: no random numbers.

    Raises:
        InvalidInputError: No start at all (``cold=False`` and no guesses), or a bad problem.
    """
    problem = positioning_problem(robot, cost, q0, x_d, horizon, task=task)
    if not cold and not guesses:
        raise InvalidInputError("optimal_run needs a start: pass guesses or cold=True")
    starts, relaxed_path, lower_bound = _cold_starts(problem, cold)
    cold_names = set(starts)
    for name, path in (guesses or {}).items():
        starts[name] = _padded(np.asarray(path, dtype=float), horizon)
    best = _Best()
    # Quadratic: one smooth solve. Joint-limit: narrow switches keep a start's own pattern
    # (steps toward mid-range stay cheap, the others pay 1 + |dH/dtheta|) while they polish it.
    switches = SWITCH_WIDTHS if cost.switching else (PESSIMISTIC,)
    costs = {name: _chain(problem, name, path, switches, best) for name, path in starts.items()}
    if cost.switching and best.q is not None:
        bases: list[tuple[str, np.ndarray | None]] = [("relaxed-optimum", relaxed_path if cold else None)]
        bases.append((f"best: {best.start}", best.q))
        from_cold = {"relaxed-optimum": True, f"best: {best.start}": best.start in cold_names}
        for base, base_path in bases:
            if base_path is None:
                continue
            zig_name = f"zigzag({base})"
            costs[zig_name] = _chain(problem, zig_name, zigzag(problem, base_path), SWITCH_WIDTHS, best)
            if from_cold[base]:
                cold_names.add(zig_name)
    if best.q is None:  # every start ended past a bound (infinite cost)
        best.q = starts[next(iter(starts))]
    return OptimalRun(
        q=best.q,
        cost=best.cost,
        start=best.start,
        costs=costs,
        cold_cost=min((costs[name] for name in cold_names), default=np.inf),
        converged=best.converged,
        projected_gradient=best.projected_gradient,
        lower_bound=lower_bound,
        tail=_tail(problem, best.q[-1]),
    )


def _cold_starts(
    problem: PositioningProblem, cold: bool
) -> tuple[dict[str, np.ndarray], np.ndarray | None, float | None]:
    """The starts no controller gives, the relaxed optimum's path and its value (the lower bound).

    The local LQR policy (:func:`riccati_rollout`) and, for a switching cost, the
    optimum of the relaxed cost (R = 1 after the first step, inside the closed
    joint bounds: below every path's true cost), solved from it. The relaxed
    optimum is computed for the bound even when ``cold`` is false.
    """
    robot, cost = problem.robot, problem.cost
    starts: dict[str, np.ndarray] = {}
    riccati = riccati_rollout(problem)
    if cold:
        starts["riccati"] = riccati
    if not cost.switching:
        return starts, None, None
    cost_lower, cost_upper = cost.joint_bounds(robot)
    closed = replace(
        problem, lower=np.maximum(robot.lower, cost_lower), upper=np.minimum(robot.upper, cost_upper)
    )
    relaxed = solve(closed, riccati[1:], RELAXED)
    relaxed_path = closed.path(relaxed.z)
    if cold:
        starts["relaxed-optimum"] = relaxed_path
    return starts, relaxed_path, relaxed.value


def _padded(path: np.ndarray, horizon: int) -> np.ndarray:
    """theta_0..theta_H from a path that may be shorter (a run that stopped early) or longer."""
    if len(path) >= horizon + 1:
        return path[: horizon + 1].copy()
    return np.vstack([path, np.repeat(path[-1:], horizon + 1 - len(path), axis=0)])

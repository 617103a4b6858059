"""The critic before training: every zone at the Riccati optimum of the centre zone, eq. (10)."""

from __future__ import annotations

import numpy as np

from ..costs import Cost
from ..critic import FuzzyCritic, riccati_weights
from ..exceptions import WorkspaceError
from ..robots.robot import Robot
from ..tasks import TrainingSpace, as_task


def initial_critic(
    robot: Robot,
    cost: Cost,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    grid: int,
    starts: np.ndarray,
    centre: np.ndarray | None = None,
    linearisation: str = "nearest",
    space: TrainingSpace | None = None,
) -> FuzzyCritic:
    """The critic with every zone at the Riccati optimum of the centre zone, eq. (10).

    The linearisation point theta_f0 puts the tip at ``centre`` (the box centre
    by default): the pool start nearest to it, moved onto it by Newton steps
    (``linearisation="nearest"``), or of the solutions from the 16 nearest
    starts the one whose R has the smallest sum (``"mid-range"``). The critic
    is for the task of ``space`` (default: the position); W solves the
    Riccati equation of its m x nq Jacobian at theta_f0 with Q = I_m (the pose
    task's orientation at theta_f0 is whatever the tip placement gives).
    """
    space = as_task("position").training_space(robot) if space is None else space
    x_f0 = (lower + upper) / 2.0 if centre is None else np.asarray(centre, dtype=float)
    if linearisation == "mid-range":
        theta_f0 = _mid_range_tip(robot, cost, x_f0, starts[:512])
    else:
        theta_f0 = _place_tip(robot, x_f0, starts[:512])
    J = space.jacobian(theta_f0)
    R, _ = cost.input_weights(theta_f0, cost.initial_state())
    W = riccati_weights(J, np.asarray(R))
    return FuzzyCritic.uniform(
        W,
        grid=grid,
        lower=lower,
        upper=upper,
        feedback_gain=cost.feedback_gain,
        cost={"name": cost.name, "params": cost.params()},
        robot_identity=robot.identity,
        robot_name=robot.name,
        info={"theta_f0": theta_f0.tolist(), "x_f0": x_f0.tolist()},
        task=space.task,
    )


def _place_tip(robot: Robot, x: np.ndarray, seeds: np.ndarray, attempts: int = 16) -> np.ndarray:
    """Newton steps from the seed whose tip is nearest ``x``, else from the next nearest.

    One seed can stall at a joint limit short of ``x``; the next one rarely does.
    """
    order = np.argsort(np.linalg.norm(robot.positions(seeds) - x, axis=1), kind="stable")
    for index in order[:attempts]:
        try:
            return robot.solve_position(x, seeds[index])
        except WorkspaceError:
            continue
    raise WorkspaceError(
        f"could not place the tip of {robot.name} at the box centre {np.round(x, 4).tolist()} [m] from "
        f"the {min(attempts, len(seeds))} nearest random starts; move the box (or its centre) "
        "further inside the reachable workspace"
    )


def _mid_range_tip(robot: Robot, cost: Cost, x: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Of the IK solutions at ``x`` from the 16 seeds nearest it, the one with the smallest sum(R)."""
    order = np.argsort(np.linalg.norm(robot.positions(seeds) - x, axis=1), kind="stable")
    best, best_weight = None, np.inf
    lower, upper = cost.joint_bounds(robot)
    for index in order[:16]:
        try:
            q = robot.solve_position(x, seeds[index])
        except WorkspaceError:
            continue
        if not np.all((q > lower) & (q < upper)):
            continue
        weight = float(np.sum(cost.input_weights(q, cost.initial_state()).R))
        if weight < best_weight:
            best, best_weight = q, weight
    return _place_tip(robot, x, seeds) if best is None else best

"""The joint-limit machinery the limit-aware baselines share."""

from __future__ import annotations

import numpy as np

from powercube_snac.costs import JointLimitCost
from powercube_snac.robots.robot import Robot
from powercube_snac.safeguard import LimitSafeguard


def limit_cost_and_safeguard(
    robot: Robot, lower: np.ndarray | None, upper: np.ndarray | None, kernel: str = "auto"
) -> tuple[JointLimitCost, LimitSafeguard]:
    """Zghal's cost on the given bounds (the robot's by default) and a safeguard on the same bounds.

    The safeguard clips through the backend ``kernel``, the controller's own.
    """
    cost = JointLimitCost(robot.lower if lower is None else lower, robot.upper if upper is None else upper)
    return cost, LimitSafeguard(cost.lower, cost.upper, kernel=kernel)

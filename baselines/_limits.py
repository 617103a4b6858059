"""The joint-limit and clearance machinery the limit-aware baselines share."""

from __future__ import annotations

import numpy as np

from powercube_snac.costs import ClearanceCost, Cost, JointLimitCost
from powercube_snac.exceptions import InvalidInputError
from powercube_snac.robots.robot import Robot
from powercube_snac.safeguard import ClearanceSafeguard, LimitSafeguard
from powercube_snac.scenes import Damper, Scene


def limit_cost_and_safeguard(
    robot: Robot, lower: np.ndarray | None, upper: np.ndarray | None, kernel: str = "auto"
) -> tuple[JointLimitCost, LimitSafeguard]:
    """Zghal's cost on the given bounds (the robot's by default) and a safeguard on the same bounds.

    The safeguard clips through the backend ``kernel``, the controller's own.
    """
    cost = JointLimitCost(robot.lower if lower is None else lower, robot.upper if upper is None else upper)
    return cost, LimitSafeguard(cost.lower, cost.upper, kernel=kernel)


def clearance_cost(
    robot: Robot,
    scene: Scene | None,
    clearance: Cost | None,
    lower: np.ndarray,
    upper: np.ndarray,
) -> Cost | None:
    """The cost with a scene a clearance-aware baseline keeps clear of, or ``None`` without one.

    ``clearance`` is used as it is (``make_controller`` passes the comparison's cost);
    ``scene`` builds the clearance cost with its defaults on ``lower``/``upper``.

    Raises:
        InvalidInputError: Both given, or a ``clearance`` cost without a scene.
    """
    if scene is not None and clearance is not None:
        raise InvalidInputError("pass scene= or clearance= (a cost with a scene), not both")
    if clearance is not None:
        if clearance.scene is None:
            raise InvalidInputError(
                f"clearance= needs a cost with a scene, e.g. make_cost(robot, 'clearance', scene=...); "
                f"the {clearance.name!r} cost has none"
            )
        return clearance
    if scene is None:
        return None
    return ClearanceCost(robot, scene, lower=lower, upper=upper)


def scene_safeguard(
    robot: Robot,
    cost: Cost | None,
    damper: Damper | None,
    enabled: bool = True,
    limits: LimitSafeguard | None = None,
) -> ClearanceSafeguard | None:
    """The clearance safeguard in ``cost``'s scene, with ``limits``' rows, if it has one and ``enabled``."""
    if cost is None or cost.scene is None or not enabled:
        return None
    return ClearanceSafeguard(cost.scene.world(robot), damper, limits=limits)

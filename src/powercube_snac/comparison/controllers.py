"""Every controller of the comparison, built by name for a robot and a cost.

The SNAC needs a critic trained for the robot and cost; the caller passes a
``snac`` factory (the shipped critics for the PowerCube, a file or a fresh
training run for another arm). The baselines get the joint bounds of the
joint-limit cost where they use bounds, and the quadratic cost's K otherwise.
"""

from __future__ import annotations

from collections.abc import Callable

from .. import paper
from ..baselines import QP, DampedLeastSquares, MinimumNorm, NullspaceGradient, WeightedLeastNorm
from ..controllers.controller import Controller
from ..controllers.online import OnlineSNAC
from ..controllers.snac import SNAC
from ..costs import Cost
from ..exceptions import UnknownNameError
from ..robots.robot import Robot

#: Builds the SNAC for a cost.
SnacFactory = Callable[[Cost], SNAC]


def _bounds(robot: Robot, cost: Cost) -> dict[str, object]:
    lower, upper = cost.joint_bounds(robot)
    return {"lower": lower, "upper": upper}


_BUILDERS: dict[str, Callable[[Robot, Cost], Controller]] = {
    MinimumNorm.name: lambda robot, cost: MinimumNorm(robot, gain=paper.K_QUADRATIC),
    DampedLeastSquares.name: lambda robot, cost: DampedLeastSquares(robot, gain=paper.K_QUADRATIC),
    NullspaceGradient.name: lambda robot, cost: NullspaceGradient(
        robot,
        gain=paper.K_QUADRATIC,
        **_bounds(robot, cost),
    ),
    WeightedLeastNorm.name: lambda robot, cost: WeightedLeastNorm(
        robot,
        gain=paper.K_QUADRATIC,
        **_bounds(robot, cost),
    ),
    QP.name: lambda robot, cost: QP(robot, gain=paper.K_QUADRATIC, **_bounds(robot, cost)),
}

#: The SNAC as the paper runs it, beside the shipped one where they differ (the joint-limit
#: critic's overshoot guard, README "Tracking any path").
SNAC_PAPER = "snac-paper"


class PaperSNAC(SNAC):
    """The shipped SNAC's critic run as the paper runs it (no overshoot guard), under its own name."""

    name = SNAC_PAPER


#: Names of the controllers, in report order.
CONTROLLER_NAMES: tuple[str, ...] = (SNAC.name, SNAC_PAPER, OnlineSNAC.name, *_BUILDERS)


def build_controller(name: str, robot: Robot, cost: Cost, snac: SnacFactory | None = None) -> Controller:
    """The controller ``name`` for ``robot`` under ``cost``.

    Raises:
        UnknownNameError: ``name`` is not one of :data:`CONTROLLER_NAMES` (or a SNAC without ``snac``).
    """
    if name in (SNAC.name, SNAC_PAPER, OnlineSNAC.name):
        if snac is None:
            raise UnknownNameError("controller", name, _BUILDERS)
        shipped = snac(cost)
        if name == SNAC_PAPER:
            return PaperSNAC(robot, shipped.critic, shipped.cost, safeguard=shipped.safeguard is not None)
        # snac-online learns on a copy of the critic: the factory's SNAC is never changed.
        return shipped if name == SNAC.name else OnlineSNAC.from_snac(shipped)
    if name not in _BUILDERS:
        raise UnknownNameError("controller", name, CONTROLLER_NAMES)
    return _BUILDERS[name](robot, cost)


def repeats(name: str, cost: Cost, snac: SnacFactory | None) -> str | None:
    """Why the run of ``name`` under ``cost`` would repeat another controller's, else ``None``.

    ``snac-paper`` is ``snac`` itself where the shipped SNAC has no overshoot guard.
    """
    if name == SNAC_PAPER and snac is not None and not snac(cost).overshoot_guard:
        return f"{SNAC_PAPER} is the same controller as {SNAC.name} here"
    return None

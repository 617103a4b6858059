"""Every controller, found through one registry: the SNAC family, the baselines, the peers.

:data:`CONTROLLERS` names each controller class; a class declares its paper
setting, its tuning grid and how it is built from a cost and a task
(:class:`~powercube_snac.Controller`), so the comparison, the tuning and the
commands build any of them by name with :func:`make_controller`. Adding a
controller is its own module (a baseline in the top-level ``baselines/``
folder) and one line here (``tests/test_baseline_extension.py`` adds one from
the test file). The peers' libraries are optional: :func:`available_controllers`
lists what runs here.
"""

from __future__ import annotations

from collections.abc import Mapping

from ..baselines import QP, DampedLeastSquares, MinimumNorm, NullspaceGradient, WeightedLeastNorm
from ..controller import Controller, CriticSource
from ..costs import Cost
from ..exceptions import UnknownNameError
from ..robots.robot import Robot
from ..tasks import Task, as_task
from .online import OnlineLearner, OnlineSNAC
from .peers import PEERS, MinkController, PeerController, PinkController
from .shipped import PRETRAINED, SHIPPED, pretrained, shipped_for
from .snac import SNAC, PaperSNAC

#: Every controller class by name, in report order.
CONTROLLERS: dict[str, type[Controller]] = {
    cls.name: cls
    for cls in (
        SNAC,
        PaperSNAC,
        OnlineSNAC,
        MinimumNorm,
        DampedLeastSquares,
        NullspaceGradient,
        WeightedLeastNorm,
        QP,
        PinkController,
        MinkController,
    )
}


def available_controllers() -> list[str]:
    """Names of the controllers whose dependencies are installed here, in report order."""
    return [name for name, cls in CONTROLLERS.items() if cls.available()]


def controller_class(name: str) -> type[Controller]:
    """The controller class registered as ``name``.

    Raises:
        UnknownNameError: No controller has that name (the message lists them).
    """
    if not isinstance(name, str) or name not in CONTROLLERS:
        raise UnknownNameError("controller", str(name), CONTROLLERS)
    return CONTROLLERS[name]


def make_controller(
    name: str,
    robot: Robot,
    cost: Cost,
    *,
    task: str | Task = "position",
    critics: CriticSource | None = None,
    params: Mapping[str, float] | None = None,
) -> Controller:
    """The controller ``name`` for ``robot`` under ``cost`` on ``task`` (:meth:`Controller.build`).

    Args:
        name: A name of :data:`CONTROLLERS` (the peers need the ``bench`` extra, else
            :class:`~powercube_snac.PeerDependencyError`).
        robot: The robot.
        cost: The cost (the SNAC's, and the bounds of the limit-aware controllers).
        task: ``"position"`` (the default), ``"pose"`` or a :class:`~powercube_snac.tasks.Task`.
        critics: Builds the SNAC for a cost (the SNAC family needs it).
        params: Gains to change from the paper's setting (:attr:`Controller.paper_params`).

    Raises:
        UnknownNameError: An unknown name.
        InvalidInputError: A gain the controller does not have, or a SNAC family
            controller without critics or with critics of another task.
    """
    return controller_class(name).build(robot, cost, task=task, critics=critics, params=params)


def default_controllers(task: str | Task = "position") -> list[str]:
    """The controllers a comparison of ``task`` runs by default: all, the peers where the task asks."""
    peers = as_task(task).peers_by_default
    return [name for name, cls in CONTROLLERS.items() if peers or not cls.peer]


__all__ = [
    "CONTROLLERS",
    "PEERS",
    "PRETRAINED",
    "SHIPPED",
    "SNAC",
    "Controller",
    "CriticSource",
    "MinkController",
    "OnlineLearner",
    "OnlineSNAC",
    "PaperSNAC",
    "PeerController",
    "PinkController",
    "available_controllers",
    "controller_class",
    "default_controllers",
    "make_controller",
    "pretrained",
    "shipped_for",
]

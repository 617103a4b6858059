"""Every controller of the comparison, built by name for a robot and a cost.

The SNAC needs a critic trained for the robot and cost; the caller passes a
``snac`` factory (the shipped critics for the PowerCube, a file or a fresh
training run for another arm). The baselines get the joint bounds of the
joint-limit cost where they use bounds, and their gains from ``params``: the
paper's setting (:data:`PAPER_PARAMS`, K = 0.5 as the quadratic SNAC) by default,
or the tuned ones of :mod:`.tuning`. Every controller steps on one task: the tip
position (the default, the paper's) or the pose (:mod:`powercube_snac.tasks`);
the baselines get it as their ``task`` argument, a SNAC has its critic's.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from .. import paper
from ..baselines import QP, DampedLeastSquares, MinimumNorm, NullspaceGradient, WeightedLeastNorm
from ..controllers.controller import Controller
from ..controllers.online import OnlineSNAC
from ..controllers.snac import SNAC
from ..costs import Cost
from ..exceptions import InvalidInputError, UnknownNameError
from ..robots.robot import Robot
from ..tasks import Task, as_task
from .peers import PEERS, POSTURE_COST

#: Builds the SNAC for a cost.
SnacFactory = Callable[[Cost], SNAC]


def _bounds(robot: Robot, cost: Cost) -> dict[str, object]:
    lower, upper = cost.joint_bounds(robot)
    return {"lower": lower, "upper": upper}


#: The paper's setting of every baseline: the quadratic SNAC's K = 0.5, the classes' other defaults.
PAPER_PARAMS: dict[str, dict[str, float]] = {
    MinimumNorm.name: {"gain": paper.K_QUADRATIC},
    DampedLeastSquares.name: {"gain": paper.K_QUADRATIC, "damping": 0.05},
    NullspaceGradient.name: {"gain": paper.K_QUADRATIC, "k0": 0.01},
    WeightedLeastNorm.name: {"gain": paper.K_QUADRATIC},
    QP.name: {"gain": paper.K_QUADRATIC, "regularization": 1e-3},
}

#: The peers' setting (:mod:`.peers`, ``bench`` extra): K = 0.5 as the baselines, the light posture task.
PEER_PARAMS: dict[str, dict[str, float]] = {
    name: {"gain": paper.K_QUADRATIC, "posture_cost": POSTURE_COST} for name in PEERS
}

#: The peers :func:`build_controller` builds too; not in :data:`CONTROLLER_NAMES`, so a
#: comparison runs them only where asked to.
PEER_NAMES: tuple[str, ...] = tuple(PEERS)

#: Build a baseline from ``(robot, cost, task=..., **gains)``.
_BUILDERS: dict[str, Callable[..., Controller]] = {
    MinimumNorm.name: lambda robot, cost, **params: MinimumNorm(robot, **params),
    DampedLeastSquares.name: lambda robot, cost, **params: DampedLeastSquares(robot, **params),
    NullspaceGradient.name: lambda robot, cost, **params: NullspaceGradient(
        robot, **_bounds(robot, cost), **params
    ),
    WeightedLeastNorm.name: lambda robot, cost, **params: WeightedLeastNorm(
        robot, **_bounds(robot, cost), **params
    ),
    QP.name: lambda robot, cost, **params: QP(robot, **_bounds(robot, cost), **params),
}

#: The SNAC as the paper runs it, beside the shipped one where they differ (the joint-limit
#: critic's overshoot guard, README "Tracking any path").
SNAC_PAPER = "snac-paper"


class PaperSNAC(SNAC):
    """The shipped SNAC's critic run as the paper runs it (no overshoot guard), under its own name."""

    name = SNAC_PAPER


#: Names of the controllers, in report order.
CONTROLLER_NAMES: tuple[str, ...] = (SNAC.name, SNAC_PAPER, OnlineSNAC.name, *_BUILDERS)


def build_controller(
    name: str,
    robot: Robot,
    cost: Cost,
    snac: SnacFactory | None = None,
    *,
    params: Mapping[str, float] | None = None,
    task: str | Task = "position",
) -> Controller:
    """The controller ``name`` for ``robot`` under ``cost``.

    Args:
        name: One of :data:`CONTROLLER_NAMES` or :data:`PEER_NAMES` (Pink, mink: the
            ``bench`` extra, else :class:`~powercube_snac.PeerDependencyError`).
        robot: The robot.
        cost: The cost (the SNAC's, and the bounds of the limit-aware baselines).
        snac: Builds the SNAC for a cost.
        params: A baseline's gains (``gain``, ``damping``, ``k0``, ``regularization``);
            :data:`PAPER_PARAMS` by default (:data:`PEER_PARAMS` for a peer). The SNAC takes none.
        task: The task the controller steps on: ``"position"`` (the default),
            ``"pose"`` or a :class:`~powercube_snac.tasks.Task`. A baseline is built
            for it; a SNAC must come out of ``snac`` with a critic of that task.

    Raises:
        UnknownNameError: ``name`` is not one of :data:`CONTROLLER_NAMES` (or a SNAC without ``snac``).
        InvalidInputError: ``params`` names a gain the controller does not have, or
            ``snac`` built a SNAC for another task.
    """
    wanted = as_task(task)
    if name in (SNAC.name, SNAC_PAPER, OnlineSNAC.name):
        if snac is None:
            raise UnknownNameError("controller", name, _BUILDERS)
        if params:
            raise InvalidInputError(f"{name} takes no params (its gains are its cost's), got {dict(params)}")
        shipped = snac(cost)
        if shipped.task != wanted:
            raise InvalidInputError(
                f"the snac factory built a SNAC for the {shipped.task.name!r} task, but the "
                f"{wanted.name!r} task was asked for; give a factory of critics trained for it"
            )
        if name == SNAC_PAPER:
            return PaperSNAC(robot, shipped.critic, shipped.cost, safeguard=shipped.safeguard is not None)
        # snac-online learns on a copy of the critic: the factory's SNAC is never changed.
        return shipped if name == SNAC.name else OnlineSNAC.from_snac(shipped)
    if name in PEERS:
        gains = _chosen(name, PEER_PARAMS[name], params)
        lower, upper = cost.joint_bounds(robot)
        return PEERS[name](
            robot,
            task=wanted,
            gain=gains["gain"],
            posture_cost=gains["posture_cost"],
            lower=lower,
            upper=upper,
        )
    if name not in _BUILDERS:
        raise UnknownNameError("controller", name, (*CONTROLLER_NAMES, *PEER_NAMES))
    return _BUILDERS[name](robot, cost, task=wanted, **_chosen(name, PAPER_PARAMS[name], params))


def _chosen(name: str, defaults: Mapping[str, float], params: Mapping[str, float] | None) -> dict[str, float]:
    """``defaults`` updated by ``params``, or :class:`InvalidInputError` for a gain not in ``defaults``."""
    unknown = set(params or {}) - set(defaults)
    if unknown:
        raise InvalidInputError(f"{name} has no gain(s) {sorted(unknown)}; it takes {sorted(defaults)}")
    return {**defaults, **(params or {})}


def controller_params(name: str, cost: Cost, params: Mapping[str, float] | None = None) -> dict[str, Any]:
    """The gains a controller built by :func:`build_controller` runs with (for the report)."""
    if name in (SNAC.name, SNAC_PAPER, OnlineSNAC.name):
        shape = {k: v for k, v in cost.params().items() if k not in ("lower", "upper", "feedback_gain")}
        return {"K": cost.feedback_gain, **shape}
    return {**PAPER_PARAMS.get(name, PEER_PARAMS.get(name, {})), **(params or {})}


def repeats(name: str, cost: Cost, snac: SnacFactory | None) -> str | None:
    """Why the run of ``name`` under ``cost`` would repeat another controller's, else ``None``.

    ``snac-paper`` is ``snac`` itself where the shipped SNAC has no overshoot guard.
    """
    if name == SNAC_PAPER and snac is not None and not snac(cost).overshoot_guard:
        return f"{SNAC_PAPER} is the same controller as {SNAC.name} here"
    return None

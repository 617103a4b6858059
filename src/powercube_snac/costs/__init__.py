"""Integral costs: the additional task expressed as the input weight R.

One registry, :data:`COSTS`, names every cost; the commands' choices, the
error messages and the reports read it. Adding a cost is one module here and
one line in the registry.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..exceptions import InvalidInputError, UnknownNameError
from .clearance import ClearanceCost
from .cost import Cost, InputWeights, SmoothWeights, WeightsFunction
from .joint_limit import JointLimitCost
from .quadratic import QuadraticCost

if TYPE_CHECKING:
    from ..robots.robot import Robot

#: Cost classes by their report name, in report order.
COSTS: dict[str, type[Cost]] = {
    QuadraticCost.name: QuadraticCost,
    JointLimitCost.name: JointLimitCost,
    ClearanceCost.name: ClearanceCost,
}


def available_costs() -> list[str]:
    """Names of the registered costs (every one runs here: none has an optional dependency)."""
    return list(COSTS)


def cost_class(name: str) -> type[Cost]:
    """The cost class registered as ``name``.

    Raises:
        UnknownNameError: No cost has that name (the message lists them).
    """
    if not isinstance(name, str) or name not in COSTS:  # a list or dict would not even hash
        raise UnknownNameError("cost", repr(name) if not isinstance(name, str) else name, COSTS)
    return COSTS[name]


def make_cost(robot: Robot, cost: str | Cost, **params: Any) -> Cost:
    """The cost ``cost`` for ``robot`` (a name of :data:`COSTS`, or a cost, returned as is).

    Parameters not given keep the paper's values; bounds default to the
    robot's own limits (the paper's theta_4 bound is passed by the PowerCube's
    setup, :func:`powercube_snac.experiments.paper_setup`).

    Raises:
        UnknownNameError: An unknown cost name.
        InvalidInputError: A parameter the cost does not take, or a bad value.
    """
    if isinstance(cost, Cost):
        return cost
    cls = cost_class(cost)
    try:
        return cls.for_robot(robot, **params)
    except TypeError as exc:  # a parameter the cost does not take
        raise InvalidInputError(f"the {cls.name!r} cost does not take {sorted(params)}: {exc}") from exc


def cost_from_params(name: str, nq: int, params: dict[str, Any]) -> Cost:
    """Rebuild a cost saved with :meth:`Cost.params` (with a trained critic).

    Raises:
        UnknownNameError: An unknown cost name.
        InvalidInputError: Parameters missing, of the wrong type, or bad values.
    """
    cls = cost_class(name)
    if not isinstance(params, dict):
        raise InvalidInputError(f"the {name!r} cost's saved parameters must be a mapping, got {params!r}")
    try:
        return cls.from_params(nq, params)
    except (KeyError, TypeError, ValueError) as exc:  # a parameter missing, of another type, or refused
        if isinstance(exc, InvalidInputError):
            raise
        raise InvalidInputError(
            f"the {name!r} cost cannot be rebuilt from its saved parameters {params!r}: {exc!r}"
        ) from exc


__all__ = [
    "COSTS",
    "ClearanceCost",
    "Cost",
    "InputWeights",
    "JointLimitCost",
    "QuadraticCost",
    "SmoothWeights",
    "WeightsFunction",
    "available_costs",
    "cost_class",
    "cost_from_params",
    "make_cost",
]

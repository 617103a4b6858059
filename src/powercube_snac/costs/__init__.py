"""Integral costs: the additional task expressed as the input weight R."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..exceptions import UnknownNameError
from .cost import Cost, InputWeights
from .joint_limit import JointLimitCost
from .quadratic import QuadraticCost

#: Cost classes by their report name.
COSTS: dict[str, type[Cost]] = {QuadraticCost.name: QuadraticCost, JointLimitCost.name: JointLimitCost}


def cost_from_params(name: str, nq: int, params: dict[str, Any]) -> Cost:
    """Rebuild a cost saved with :meth:`Cost.params`."""
    if name == QuadraticCost.name:
        return QuadraticCost(nq, **params)
    if name == JointLimitCost.name:
        # Files saved before the rule existed hold the paper's ("previous").
        return JointLimitCost(
            np.asarray(params["lower"]),
            np.asarray(params["upper"]),
            feedback_gain=params["feedback_gain"],
            rule=params.get("rule", "previous"),
        )
    raise UnknownNameError("cost", name, COSTS)


__all__ = ["COSTS", "Cost", "InputWeights", "JointLimitCost", "QuadraticCost", "cost_from_params"]

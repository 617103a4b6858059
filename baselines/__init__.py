"""Classic redundancy-resolution baselines, shipped as ``powercube_snac.baselines``.

Each is a :class:`powercube_snac.controller.Controller`: robot first, then
keyword parameters, and ``step(q, x_d) -> dtheta``.
"""

from __future__ import annotations

from .damped_least_squares import DampedLeastSquares
from .minimum_norm import MinimumNorm
from .nullspace_gradient import NullspaceGradient
from .qp import QP
from .weighted_least_norm import WeightedLeastNorm

#: Baseline classes by report name.
BASELINES = {
    cls.name: cls for cls in (MinimumNorm, DampedLeastSquares, NullspaceGradient, WeightedLeastNorm, QP)
}

__all__ = ["BASELINES", "QP", "DampedLeastSquares", "MinimumNorm", "NullspaceGradient", "WeightedLeastNorm"]

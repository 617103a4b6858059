"""Classic redundancy-resolution baselines, shipped as ``powercube_snac.baselines``.

Each is a :class:`powercube_snac.Controller`: robot first, then keyword
parameters, and ``step(q, x_d) -> dtheta``; each class declares its paper
setting, its tuning grid and how it is built from a cost
(:class:`powercube_snac.Controller`). The comparison finds them by name in the
one controller registry, :data:`powercube_snac.controllers.CONTROLLERS`.
"""

from __future__ import annotations

from .damped_least_squares import DampedLeastSquares
from .minimum_norm import MinimumNorm
from .nullspace_gradient import NullspaceGradient
from .qp import QP
from .weighted_least_norm import WeightedLeastNorm

__all__ = ["QP", "DampedLeastSquares", "MinimumNorm", "NullspaceGradient", "WeightedLeastNorm"]

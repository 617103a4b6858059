"""The limit safeguard of the limit-aware controllers: a step may cover only part of its way to a bound."""

from __future__ import annotations

import numpy as np

from .exceptions import InvalidInputError
from .kernels import make_kernel


class LimitSafeguard:
    """Clip each joint's step to ``fraction`` of its remaining way to a bound.

    A joint can then approach a bound but never reach it, while the other
    joints keep the step the law gave them. Joint-limit methods whose
    weighting can let one step through (the first step after a joint turns
    back toward a limit, or a large gradient step) use it.

    Attributes:
        lower: Lower joint bounds plus the margin [rad].
        upper: Upper joint bounds minus the margin [rad].
        bounds: ``lower`` and ``upper`` stacked, ``(2, nq)`` (what the kernels read).
        fraction: Share of the remaining distance a step may cover, in (0, 1).
        kernel: The hot-path backend that clips (``powercube_snac.kernels``).
        activations: Steps it had to clip so far.
    """

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        fraction: float = 0.5,
        margin: float = 1e-3,
        *,
        kernel: str = "auto",
    ) -> None:
        """Create the safeguard for the bounds ``lower + margin < q < upper - margin``.

        Args:
            lower: Lower joint bounds [rad].
            upper: Upper joint bounds [rad].
            fraction: Share of the remaining way a step may cover, in (0, 1).
            margin: Clearance kept from the bounds [rad], so that a joint that
                keeps pressing never touches a bound in floating point.
            kernel: Backend name (``"auto"``: the compiled one if built).
        """
        if not 0.0 < fraction < 1.0 or margin < 0.0:
            raise InvalidInputError(f"need 0 < fraction < 1 and margin >= 0, got {fraction}, {margin}")
        self.lower = np.asarray(lower, dtype=float) + margin
        self.upper = np.asarray(upper, dtype=float) - margin
        if not np.all(self.lower < self.upper):
            raise InvalidInputError("the safeguard's margin leaves no room between the bounds")
        self.bounds = np.stack([self.lower, self.upper])
        self.bounds.setflags(write=False)
        self.fraction = float(fraction)
        self.kernel = make_kernel(kernel)
        self._clip = self.kernel.clip_step
        self.activations = 0

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Return ``dq``, or a clipped copy that keeps ``q + dq`` strictly inside the bounds.

        A joint already outside may only move back inside.
        """
        out = self._clip(self.bounds, self.fraction, q, dq)
        if out is not dq:
            self.activations += 1
        return out

"""Joint-limit avoidance: R(theta) from Zghal's criterion (Section V-B2, eqs. 14-16)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import kernels, paper
from ..exceptions import InvalidInputError
from ..kernels import numpy_ as numpy_kernel
from .cost import Cost, InputWeights

#: Joints at or past a limit are evaluated this fraction of their range inside it.
_EDGE = 1e-9


class JointLimitCost(Cost):
    """R_i = 1 + |dH/dtheta_i| while |dH/dtheta_i| grows, else 1 (eq. 16).

    H is Zghal's criterion (eq. 14). Whether |dH/dtheta_i| grows compares the
    current configuration with the previous one, so the cost carries a state:
    the previous |dH/dtheta| (``NaN`` before the first step, when every joint
    counts as growing, the cautious choice).

    Attributes:
        lower: Lower joint bounds theta_min [rad].
        upper: Upper joint bounds theta_max [rad].
        kernel_table: Read-only ``(6, nq)`` rows the kernels' helpers read:
            lower, upper, (upper - lower)^2 / 4, upper + lower, and the bounds
            a hair inside, where joints at or past a limit are evaluated.
    """

    name = "joint-limit"

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        *,
        feedback_gain: float = paper.K_JOINT_LIMIT,
    ) -> None:
        """Create the cost.

        Args:
            lower: Lower joint bounds [rad] (for the paper's runs see
                :func:`powercube_snac.powercube.joint_limit_bounds`).
            upper: Upper joint bounds [rad].
            feedback_gain: K (0.1 in the paper).
        """
        lower = np.array(lower, dtype=float)
        upper = np.array(upper, dtype=float)
        if lower.ndim != 1 or lower.shape != upper.shape:
            raise InvalidInputError(
                f"lower and upper must be vectors of one shape, got {lower.shape}, {upper.shape}"
            )
        if not (np.isfinite(lower).all() and np.isfinite(upper).all() and np.all(lower < upper)):
            raise InvalidInputError("joint-limit cost needs finite bounds with lower < upper on every joint")
        super().__init__(len(lower), feedback_gain)
        self.lower, self.upper = lower, upper
        self.lower.setflags(write=False)
        self.upper.setflags(write=False)
        span = upper - lower
        self._quarter_span_sq = 0.25 * span**2
        # Rows read by the kernels' joint-limit helpers (see kernel_table).
        self.kernel_table = np.stack(
            [lower, upper, self._quarter_span_sq, upper + lower, lower + _EDGE * span, upper - _EDGE * span]
        )
        self.kernel_table.setflags(write=False)

    def criterion(self, q: np.ndarray) -> np.ndarray:
        """Zghal's H(theta), eq. (14), summed over the last axis (``inf`` past a limit)."""
        q = np.asarray(q, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            H = np.sum(self._quarter_span_sq / ((self.upper - q) * (q - self.lower)), axis=-1)
        return np.where(self.within_limits(q), H, np.inf)

    def gradient(self, q: np.ndarray) -> np.ndarray:
        """dH/dtheta, shape of ``q``; joints at or past a limit are taken just inside it.

        One configuration goes through the fastest built kernel
        (``powercube_snac.kernels.DEFAULT``), shared by every joint-limit method.
        """
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:
            return kernels.DEFAULT.joint_limit_gradient(self.kernel_table, q)
        return numpy_kernel.joint_limit_gradient(self.kernel_table, q)

    def initial_state(self, batch: tuple[int, ...] = ()) -> np.ndarray:
        """No previous step yet: ``NaN`` for every joint."""
        return np.full((*batch, self.nq), np.nan)

    def input_weights(self, q: np.ndarray, state: Any) -> InputWeights:
        """R(theta) of eq. (16) and the |dH/dtheta| the next step compares against.

        ``state`` is the previous |dH/dtheta| (or ``None``); a joint whose
        |dH/dtheta| did not shrink is penalised, so the first step penalises all.
        """
        q = np.asarray(q, dtype=float)
        kernel = kernels.DEFAULT if q.ndim == 1 else numpy_kernel
        return InputWeights(*kernel.joint_limit_weights(self.kernel_table, q, state))

    def within_limits(self, q: np.ndarray) -> np.ndarray:
        """Whether every joint is strictly inside (lower, upper), over the last axis."""
        return np.all((q > self.lower) & (q < self.upper), axis=-1)

    def trajectory_cost(self, q: np.ndarray, e: np.ndarray, dq: np.ndarray) -> float:
        """Integral cost of eq. (19); ``inf`` if the run ever touches or passes a limit.

        H is infinite at the limits, so a run that reaches one has no finite cost.
        """
        if len(q) and not bool(np.all(self.within_limits(np.asarray(q)))):
            return float("inf")
        return super().trajectory_cost(q, e, dq)

    def params(self) -> dict[str, Any]:
        """Parameters that rebuild this cost."""
        return {
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "feedback_gain": self.feedback_gain,
        }

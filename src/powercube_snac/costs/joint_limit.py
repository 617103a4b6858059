"""Joint-limit avoidance: R(theta) from Zghal's criterion (Section V-B2, eqs. 14-16)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import kernels, paper
from ..exceptions import InvalidInputError, UnknownNameError
from ..kernels import numpy_ as numpy_kernel
from .cost import Cost, InputWeights

#: Joints at or past a limit are evaluated this fraction of their range inside it.
_EDGE = 1e-9
#: Rules deciding which joints eq. (16) penalises (see :class:`JointLimitCost`).
RULES = ("previous", "direction", "always")


class JointLimitCost(Cost):
    """R_i = 1 + |dH/dtheta_i| while |dH/dtheta_i| grows, else 1 (eq. 16).

    H is Zghal's criterion (eq. 14). Two rules decide "grows":

    * ``"previous"`` (the paper's reading, the default): |dH/dtheta_i| at this
      configuration against the previous one, so the cost carries a state:
      the previous |dH/dtheta| (``NaN`` before the first step, when every
      joint counts as growing, the cautious choice). A joint that turns back
      toward a limit gets one unpenalised step, then a tiny one: the rule can
      chatter.
    * ``"direction"``: whether the step being taken raises |dH/dtheta_i|,
      i.e. sign(dtheta_i dH/dtheta_i) > 0. Stateless; it needs the step's
      direction (``input_weights(..., direction=)``), which for eq. (13) is
      that of J^T lambda_hat since R > 0. Routed through the numpy kernel only.
    * ``"always"``: every joint counts as growing, R_i = 1 + |dH/dtheta_i|
      (stateless, continuous in theta; a joint is slowed near a limit in both
      directions).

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
        rule: str = "previous",
    ) -> None:
        """Create the cost.

        Args:
            lower: Lower joint bounds [rad] (for the paper's runs see
                :func:`powercube_snac.powercube.joint_limit_bounds`).
            upper: Upper joint bounds [rad].
            feedback_gain: K (0.1 in the paper).
            rule: What "|dH/dtheta_i| grows" compares, one of :data:`RULES`.

        Raises:
            InvalidInputError: Bounds that are not finite vectors with lower < upper.
            UnknownNameError: ``rule`` is not one of :data:`RULES`.
        """
        if rule not in RULES:
            raise UnknownNameError("joint-limit rule", str(rule), RULES)
        lower = np.array(lower, dtype=float)
        upper = np.array(upper, dtype=float)
        if lower.ndim != 1 or lower.shape != upper.shape:
            raise InvalidInputError(
                f"lower and upper must be vectors of one shape, got {lower.shape}, {upper.shape}"
            )
        if not (np.isfinite(lower).all() and np.isfinite(upper).all() and np.all(lower < upper)):
            raise InvalidInputError("joint-limit cost needs finite bounds with lower < upper on every joint")
        super().__init__(len(lower), feedback_gain)
        self.rule = rule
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

    @property
    def needs_direction(self) -> bool:
        """Whether :meth:`input_weights` needs the step's direction (the ``"direction"`` rule)."""
        return self.rule == "direction"

    def initial_state(self, batch: tuple[int, ...] = ()) -> np.ndarray | None:
        """No previous step yet: ``NaN`` for every joint (``None`` for the stateless direction rule)."""
        if self.rule != "previous":
            return None
        return np.full((*batch, self.nq), np.nan)

    def input_weights(self, q: np.ndarray, state: Any, direction: np.ndarray | None = None) -> InputWeights:
        """R(theta) of eq. (16) and the state the next step needs.

        ``"previous"`` rule: ``state`` is the previous |dH/dtheta| (or ``None``);
        a joint whose |dH/dtheta| did not shrink is penalised, so the first step
        penalises all. ``"direction"`` rule: a joint is penalised where
        ``direction`` (the step, or J^T lambda_hat, same shape as ``q``) raises
        H; without a direction every joint is (the cautious choice, used for
        the Riccati start).
        """
        q = np.asarray(q, dtype=float)
        if self.rule == "always":
            return InputWeights(1.0 + np.abs(self.gradient(q)), None)
        if self.needs_direction:
            if direction is None:
                return InputWeights(1.0 + np.abs(self.gradient(q)), None)
            return InputWeights(
                numpy_kernel.joint_limit_direction_weights(self.kernel_table, q, direction), None
            )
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
        if self.rule != "direction":
            return super().trajectory_cost(q, e, dq)
        return sum(
            (
                self.stage_cost(e_k, dq_k, self.input_weights(q_k, None, dq_k).R)
                for q_k, e_k, dq_k in zip(q, e, dq)
            ),
            0.0,
        )

    def params(self) -> dict[str, Any]:
        """Parameters that rebuild this cost."""
        return {
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "feedback_gain": self.feedback_gain,
            "rule": self.rule,
        }

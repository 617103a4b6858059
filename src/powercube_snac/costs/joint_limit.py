"""Joint-limit avoidance: R(theta) from Zghal's criterion (Section V-B2, eqs. 14-16)."""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import kernels, paper
from ..exceptions import InvalidInputError, UnknownNameError
from ..kernels import Kernel
from ..kernels import numpy_ as numpy_kernel
from .cost import Cost, InputWeights, SmoothWeights, WeightsFunction

if TYPE_CHECKING:
    from ..robots.robot import Robot

#: Model of R_k for k >= 1 in the optimum: R_k,i = 1 + |dH/dtheta_i| at every step (an upper bound).
PESSIMISTIC = "pessimistic"
#: R_k,i = 1 after the first step: a lower bound on the true cost.
RELAXED = "relaxed"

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
    bounded = True
    switching = True
    kernel_table: np.ndarray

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
        self.needs_direction = rule == "direction"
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

    @classmethod
    def for_robot(cls, robot: Robot, **params: Any) -> JointLimitCost:
        """The cost on ``lower``/``upper`` if given, else on the robot's own limits."""
        lower = params.pop("lower", robot.lower)
        upper = params.pop("upper", robot.upper)
        return cls(lower, upper, **params)

    @classmethod
    def from_params(cls, nq: int, params: dict[str, Any]) -> JointLimitCost:
        """Rebuild a cost saved with :meth:`params`."""
        rest = {k: v for k, v in params.items() if k not in ("lower", "upper")}
        cost = cls(np.asarray(params["lower"]), np.asarray(params["upper"]), **rest)
        if cost.nq != nq:
            raise InvalidInputError(f"saved joint-limit cost has {cost.nq} joints, expected {nq}")
        return cost

    def joint_bounds(self, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
        """The cost's own bounds (theta_4 in (-1.25, 1.25) in the paper's runs)."""
        return np.asarray(self.lower), np.asarray(self.upper)

    def weights_function(self, kernel: Kernel) -> WeightsFunction:
        """``kernel.joint_limit_weights`` on this cost's table: eq. (16) in the backend's code.

        The other rules go through :meth:`input_weights` (numpy only).
        """
        if self.rule != "previous":
            return self.input_weights
        return partial(kernel.joint_limit_weights, self.kernel_table)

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

    def step_weights(self, q: np.ndarray, state: Any, direction: np.ndarray) -> InputWeights:
        """R for a step along ``direction``: the direction rule's weights, else :meth:`input_weights`."""
        return self.input_weights(q, state, direction)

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

    def switching_pattern(self, Q: np.ndarray) -> np.ndarray:
        """Where R_k,i = 1 + |dH/dtheta_i| on theta_0..theta_{H-1}, ``(H, nq)`` bool (eq. 16).

        The rule of :meth:`input_weights`: |dH/dtheta| not smaller than at the
        previous step, and every joint at k = 0.
        """
        self._paper_rule_only()
        magnitude = np.abs(self.gradient(Q))
        growing = np.ones_like(magnitude, dtype=bool)
        growing[1:] = ~(magnitude[1:] < magnitude[:-1])
        return growing

    def smooth_weights(self, Q: np.ndarray, switch: float | str) -> SmoothWeights:
        """sqrt(R_k) with R_k = 1 + |dH/dtheta(theta_k)| w_k, w_0 = 1 (the rule's first step).

        For k >= 1:

        * :data:`PESSIMISTIC`: w_k = 1, never below the true cost;
        * :data:`RELAXED`: w_k = 0, never above it;
        * a width [rad]: the smooth switch w_k = sigmoid((rho_k - rho_{k-1}) / width),
          rho = |theta - centre| the distance from mid-range, whose growth is exactly
          the growth of |dH/dtheta| (even in theta - centre, increasing in rho). As
          the width goes to 0, w_k tends to the step of eq. (16).
        """
        self._paper_rule_only()
        H, n = Q.shape
        zeros = np.zeros((H, n))
        if switch == RELAXED:
            sqrt_R = np.ones((H, n))
            sqrt_R[0] = np.sqrt(1.0 + np.abs(self.gradient(Q[0])))
            return SmoothWeights(sqrt_R, zeros, zeros.copy())
        if not (switch == PESSIMISTIC or (isinstance(switch, float) and switch > 0.0)):
            raise InvalidInputError(
                f"switch must be {PESSIMISTIC!r}, {RELAXED!r} or a positive width [rad], got {switch!r}"
            )
        centre = 0.5 * (self.upper + self.lower)
        gradient = self.gradient(Q)
        # d/dq of dH/dq = span^2/4 (2/p^2 + 2 (2q - l - u)^2 / p^3), p = (u - q)(q - l): always > 0.
        product = (self.upper - Q) * (Q - self.lower)
        curvature = self._quarter_span_sq * (2.0 / product**2 + 8.0 * (Q - centre) ** 2 / product**3)
        magnitude, d_magnitude = np.abs(gradient), np.sign(gradient) * curvature
        w, d_w_this, d_w_prev = np.ones((H, n)), zeros.copy(), zeros.copy()
        if isinstance(switch, float) and H > 1:
            side = np.sign(Q - centre)
            rho = np.abs(Q - centre)
            w[1:] = _sigmoid((rho[1:] - rho[:-1]) / switch)
            slope = w[1:] * (1.0 - w[1:]) / switch
            d_w_this[1:] = slope * side[1:]
            d_w_prev[1:] = -slope * side[:-1]
        sqrt_R = np.sqrt(1.0 + magnitude * w)
        half = 0.5 / sqrt_R
        d_this = half * (d_magnitude * w + magnitude * d_w_this)
        return SmoothWeights(sqrt_R, d_this, half * magnitude * d_w_prev)

    def _paper_rule_only(self) -> None:
        """The optimum models eq. (16) as the paper reads it; refuse the other rules."""
        if self.rule != "previous":
            raise InvalidInputError(
                f"the optimum models the 'previous' rule of eq. (16) only, not {self.rule!r}; "
                "score runs with JointLimitCost(..., rule='previous')"
            )


def _sigmoid(u: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * u))

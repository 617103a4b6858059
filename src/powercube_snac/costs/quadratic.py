"""Quadratic cost minimisation: R = R_gain I (Section V-B1)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import paper
from ..exceptions import InvalidInputError
from .cost import Cost, InputWeights


class QuadraticCost(Cost):
    """Minimum joint motion: every joint weighed by the same ``R_gain``.

    Attributes:
        R_gain: The constant diagonal of R.
    """

    name = "quadratic"

    def __init__(
        self, nq: int, *, R_gain: float = paper.R_GAIN, feedback_gain: float = paper.K_QUADRATIC
    ) -> None:
        """Create the cost.

        Args:
            nq: Number of joints.
            R_gain: Diagonal of R (1 in the paper).
            feedback_gain: K (0.5 in the paper).
        """
        super().__init__(nq, feedback_gain)
        if not R_gain > 0.0:
            raise InvalidInputError(f"R_gain must be positive, got {R_gain}")
        self.R_gain = float(R_gain)
        self._R = np.full(self.nq, self.R_gain)
        self._R.setflags(write=False)

    @property
    def constant_R(self) -> np.ndarray:
        """R_gain on every joint."""
        return self._R

    def input_weights(self, q: np.ndarray, state: Any) -> InputWeights:
        """Constant R; ``q`` only sets the batch shape."""
        if np.ndim(q) == 1:
            return InputWeights(self._R, None)
        return InputWeights(np.broadcast_to(self._R, np.shape(q)), None)

    def params(self) -> dict[str, Any]:
        """Parameters that rebuild this cost."""
        return {"R_gain": self.R_gain, "feedback_gain": self.feedback_gain}

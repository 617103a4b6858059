"""Moore-Penrose minimum-norm motion: dtheta = J^+ K e (SPEC section 5)."""

from __future__ import annotations

import numpy as np

from powercube_snac import paper
from powercube_snac.controllers.controller import Controller
from powercube_snac.exceptions import InvalidInputError
from powercube_snac.robots.robot import Robot

from ._linear_algebra import pinv_solve


def check_gain(gain: float) -> float:
    """Return the feedback gain K if it lies in (0, 1]."""
    if not 0.0 < gain <= 1.0:
        raise InvalidInputError(f"gain K must be in (0, 1], got {gain}")
    return float(gain)


class MinimumNorm(Controller):
    """The smallest joint step that moves the tip by K e (SVD pseudoinverse).

    Attributes:
        gain: K, the share of the error corrected per step.
        rcond: Relative cutoff of small singular values.
    """

    name = "minimum-norm"

    def __init__(self, robot: Robot, *, gain: float = paper.K_QUADRATIC, rcond: float = 1e-10) -> None:
        """Create the controller.

        Args:
            robot: Robot model.
            gain: K in (0, 1]; 0.5 like the quadratic SNAC.
            rcond: Singular values below ``rcond * sigma_max`` are ignored.
        """
        super().__init__(robot)
        self.gain = check_gain(gain)
        self.rcond = float(rcond)

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta = J^+ K e."""
        return pinv_solve(J, self.gain * (x_d - x), self.rcond)

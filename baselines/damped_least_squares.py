"""Damped least squares: dtheta = J^T (J J^T + d^2 I)^-1 K e (Wampler, Nakamura)."""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from powercube_snac import paper
from powercube_snac.controllers.controller import Controller
from powercube_snac.exceptions import InvalidInputError
from powercube_snac.robots.robot import Robot

from .minimum_norm import check_gain


class DampedLeastSquares(Controller):
    """Minimum of ||J dtheta - K e||^2 + d^2 ||dtheta||^2: robust near singularities.

    Attributes:
        gain: K.
        damping: d [m]; the step shrinks where a singular value of J nears d.
    """

    name = "damped-least-squares"

    def __init__(self, robot: Robot, *, gain: float = paper.K_QUADRATIC, damping: float = 0.05) -> None:
        """Create the controller.

        Args:
            robot: Robot model.
            gain: K in (0, 1].
            damping: Damping factor d > 0 [m].
        """
        super().__init__(robot)
        self.gain = check_gain(gain)
        if not damping > 0.0:
            raise InvalidInputError(f"damping must be positive, got {damping}")
        self.damping = float(damping)
        self._damping_sq = np.eye(3) * self.damping**2

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Cholesky solve of the 3 x 3 damped normal equations (LAPACK posv)."""
        _, y, info = lapack.dposv(J @ J.T + self._damping_sq, self.gain * (x_d - x))
        if info != 0:  # cannot happen for d > 0; keep the general solver as a fallback
            y = np.linalg.solve(J @ J.T + self._damping_sq, self.gain * (x_d - x))
        return y @ J

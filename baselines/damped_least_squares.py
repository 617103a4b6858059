"""Damped least squares: dtheta = J^T (J J^T + d^2 I)^-1 K e (Wampler, Nakamura)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from powercube_snac import paper
from powercube_snac.controller import Controller
from powercube_snac.exceptions import InvalidInputError
from powercube_snac.robots.robot import Robot
from powercube_snac.tasks import Task

from .minimum_norm import TUNING_GAINS, check_gain


class DampedLeastSquares(Controller):
    """Minimum of ||J dtheta - K e||^2 + d^2 ||dtheta||^2: robust near singularities.

    The m x m damped normal equations (m = 3 for the position task, 6 for the
    pose task) are solved by Cholesky: LAPACK's ``dposv`` in the numpy kernel,
    the compiled kernel's own m x m solve.

    Attributes:
        gain: K.
        damping: d [m]; the step shrinks where a singular value of J nears d.
    """

    name = "damped-least-squares"
    paper_params: ClassVar[Mapping[str, float]] = {"gain": paper.K_QUADRATIC, "damping": 0.05}
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {
        "gain": TUNING_GAINS,
        "damping": (0.01, 0.02, 0.05, 0.1),
    }
    pose_tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {
        "gain": TUNING_GAINS,
        "damping": (0.005, 0.01, 0.02, 0.05, 0.1, 0.2),
    }

    def __init__(
        self,
        robot: Robot,
        *,
        gain: float = paper.K_QUADRATIC,
        damping: float = 0.05,
        kernel: str = "auto",
        task: str | Task = "position",
    ) -> None:
        """Create the controller.

        Args:
            robot: Robot model.
            gain: K in (0, 1].
            damping: Damping factor d > 0 [m].
            kernel: Backend: ``"auto"`` (compiled if built), ``"numpy"`` or ``"compiled"``.
            task: ``"position"`` (the tip position, the default), ``"pose"`` (position and
                orientation, 6-D) or a :class:`~powercube_snac.tasks.Task`; the law runs on
                its error ``x_d - x`` and Jacobian, in either kernel.
        """
        super().__init__(robot, kernel=kernel, task=task)
        self.gain = check_gain(gain)
        if not damping > 0.0:
            raise InvalidInputError(f"damping must be positive, got {damping}")
        self.damping = float(damping)
        self._damping_sq = self.damping**2
        self._task = self.kernel.task_step

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta = J^T (J J^T + d^2 I)^-1 K e, by Cholesky."""
        return self._task(x, x_d, self.gain, J, None, self._damping_sq, 1e-10, True)

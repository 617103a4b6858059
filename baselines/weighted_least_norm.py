"""Chan and Dubey's weighted least norm: dtheta = W^-1 J^T (J W^-1 J^T)^-1 K e."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from powercube_snac import paper
from powercube_snac.controller import Controller
from powercube_snac.robots.robot import Robot
from powercube_snac.tasks import Task

from ._limits import limit_cost_and_safeguard
from .minimum_norm import TUNING_GAINS, check_gain, check_method


class WeightedLeastNorm(Controller):
    """The classic joint-limit method, with W = R(theta) of eq. (16) (same H as SNAC).

    w_i = 1 + |dH/dtheta_i| while |dH/dtheta_i| grows, else 1; the weighted
    minimum-norm step is ``W^-1/2 (J W^-1/2)^+ K e`` (SVD), or
    ``W^-1 J^T (J W^-1 J^T)^-1 K e`` by Cholesky (``method="cholesky"``). A
    :class:`LimitSafeguard` covers the one unweighted step after a joint turns
    back toward a limit.

    Attributes:
        gain: K.
        method: ``"svd"`` or ``"cholesky"`` (see :class:`MinimumNorm`).
        cost: The joint-limit cost giving W and the bounds.
        safeguard: The step limiter.
    """

    name = "weighted-least-norm"
    paper_params: ClassVar[Mapping[str, float]] = {"gain": paper.K_QUADRATIC}
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {"gain": TUNING_GAINS}
    keeps_joint_bounds = True

    def __init__(
        self,
        robot: Robot,
        *,
        gain: float = paper.K_QUADRATIC,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
        rcond: float = 1e-10,
        method: str = "svd",
        kernel: str = "auto",
        task: str | Task = "position",
    ) -> None:
        """Create the controller.

        Args:
            robot: Robot model.
            gain: K in (0, 1].
            lower: Lower joint bounds [rad], the robot's by default.
            upper: Upper joint bounds [rad].
            rcond: Singular-value cutoff of the pseudoinverse.
            method: ``"svd"`` (default) or ``"cholesky"``.
            kernel: Backend: ``"auto"`` (compiled if built), ``"numpy"`` or ``"compiled"``.
            task: ``"position"`` (the tip position, the default), ``"pose"`` (position and
                orientation, 6-D) or a :class:`~powercube_snac.tasks.Task`; the law runs on
                its error ``x_d - x`` and Jacobian, in either kernel.
        """
        super().__init__(robot, kernel=kernel, task=task)
        self.gain = check_gain(gain)
        self.rcond = float(rcond)
        self.method = method
        self._cholesky = check_method(method)
        self.cost, self.safeguard = limit_cost_and_safeguard(robot, lower, upper, self.kernel.name)
        self._weights = self.cost.weights_function(self.kernel)
        self._task = self.kernel.task_step
        self._state: Any = None
        self.reset()

    def reset(self) -> None:
        """Forget the previous |dH/dtheta| (start of a run)."""
        self._state = self.cost.initial_state()

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta = W^-1/2 (J W^-1/2)^+ K e, then the safeguard."""
        W, self._state = self._weights(q, self._state)
        dq = self._task(x, x_d, self.gain, J, W, 0.0, self.rcond, self._cholesky)
        return self.safeguard(q, dq)

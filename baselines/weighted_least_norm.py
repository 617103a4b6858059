"""Chan and Dubey's weighted least norm: dtheta = W^-1 J^T (J W^-1 J^T)^-1 K e."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from powercube_snac import paper
from powercube_snac.controller import Controller
from powercube_snac.costs import Cost
from powercube_snac.robots.robot import Robot
from powercube_snac.safeguard import ClearanceSafeguard
from powercube_snac.scenes import Damper, Scene
from powercube_snac.tasks import Task

from ._limits import clearance_cost, limit_cost_and_safeguard, scene_safeguard
from .minimum_norm import TUNING_GAINS, check_gain, check_method


class WeightedLeastNorm(Controller):
    """The classic joint-limit method, with W = R(theta) of eq. (16) (same H as SNAC).

    w_i = 1 + |dH/dtheta_i| while |dH/dtheta_i| grows, else 1; the weighted
    minimum-norm step is ``W^-1/2 (J W^-1/2)^+ K e`` (SVD), or
    ``W^-1 J^T (J W^-1 J^T)^-1 K e`` by Cholesky (``method="cholesky"``). A
    :class:`LimitSafeguard` covers the one unweighted step after a joint turns
    back toward a limit. In a scene (``scene=`` or ``clearance=``) W is the
    clearance cost's R (the same rule on Zghal's H plus the barrier in the
    pairs' distances) and a :class:`~powercube_snac.safeguard.ClearanceSafeguard`
    keeps every close pair's velocity damper.

    Attributes:
        gain: K.
        method: ``"svd"`` or ``"cholesky"`` (see :class:`MinimumNorm`).
        cost: The cost giving W (Zghal's on the bounds, or the clearance cost).
        safeguard: The step limiter.
        clearance_safeguard: The damper safeguard in a scene, else ``None``.
    """

    name = "weighted-least-norm"
    paper_params: ClassVar[Mapping[str, float]] = {"gain": paper.K_QUADRATIC}
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {"gain": TUNING_GAINS}
    pose_tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {"gain": TUNING_GAINS}
    keeps_joint_bounds = True
    keeps_clearance = True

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
        scene: Scene | None = None,
        clearance: Cost | None = None,
        damper: Damper | None = None,
        clearance_safeguard: bool = True,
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
            scene: Obstacles (and self-collision) whose clearance W weighs.
            clearance: A cost with a scene giving W instead (what ``make_controller``
                passes); give ``scene`` or ``clearance``, not both.
            damper: d_s, d_d and xi of the clearance safeguard.
            clearance_safeguard: In a scene, shorten steps to keep the dampers.
        """
        super().__init__(robot, kernel=kernel, task=task)
        self.gain = check_gain(gain)
        self.rcond = float(rcond)
        self.method = method
        self._cholesky = check_method(method)
        limits, self.safeguard = limit_cost_and_safeguard(robot, lower, upper, self.kernel.name)
        kept = clearance_cost(robot, scene, clearance, limits.lower, limits.upper)
        self.cost: Cost = limits if kept is None else kept
        self.clearance_safeguard: ClearanceSafeguard | None = scene_safeguard(
            robot, kept, damper, clearance_safeguard, self.safeguard
        )
        self._weights = self.cost.weights_function(self.kernel)
        self._task = self.kernel.task_step
        self._state: Any = None
        self.reset()

    def reset(self) -> None:
        """Forget the previous |dH/dtheta| (start of a run)."""
        self._state = self.cost.initial_state()

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta = W^-1/2 (J W^-1/2)^+ K e, then the safeguards."""
        W, self._state = self._weights(q, self._state)
        dq = self.safeguard(q, self._task(x, x_d, self.gain, J, W, 0.0, self.rcond, self._cholesky))
        return dq if self.clearance_safeguard is None else self.clearance_safeguard(q, dq)

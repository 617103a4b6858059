"""Liegeois' gradient projection: dtheta = J^+ K e + (I - J^+ J) k0 (-grad H)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from powercube_snac import paper
from powercube_snac.controller import Controller
from powercube_snac.exceptions import InvalidInputError
from powercube_snac.robots.robot import Robot
from powercube_snac.tasks import Task

from ._limits import limit_cost_and_safeguard
from .minimum_norm import TUNING_GAINS, check_gain, check_method


class NullspaceGradient(Controller):
    """Minimum-norm motion plus self-motion down Zghal's H(theta) (the paper's Table IV peer).

    The self-motion ``z = -k0 grad H`` (saturated at ``max_self_motion`` per
    joint, since grad H grows without bound at a limit) is projected onto the
    null space of J without forming the n x n projector:
    ``J^+ K e + z - J^+ J z = z + J^+ (K e - J z)``, one solve per step (SVD,
    or Cholesky of the normal equations: ``method``). A
    :class:`LimitSafeguard` shortens a step that would cover more than half the
    way to a bound.

    Attributes:
        gain: K.
        k0: Step size of the self-motion [rad^2].
        max_self_motion: Largest self-motion of one joint per step [rad].
        method: ``"svd"`` or ``"cholesky"`` (see :class:`MinimumNorm`).
        cost: The joint-limit cost supplying grad H and the bounds.
        safeguard: The step limiter; ``safeguard.activations`` counts its use.
    """

    name = "nullspace-gradient"
    paper_params: ClassVar[Mapping[str, float]] = {"gain": paper.K_QUADRATIC, "k0": 0.01}
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {
        "gain": TUNING_GAINS,
        "k0": (0.001, 0.01, 0.1, 1.0),
    }
    keeps_joint_bounds = True

    def __init__(
        self,
        robot: Robot,
        *,
        gain: float = paper.K_QUADRATIC,
        k0: float = 0.01,
        max_self_motion: float = 0.05,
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
            k0: Self-motion step size, positive.
            max_self_motion: Saturation of the self-motion per joint [rad], positive.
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
        if not k0 > 0.0 or not max_self_motion > 0.0:
            raise InvalidInputError(f"k0 and max_self_motion must be positive, got {k0}, {max_self_motion}")
        self.k0 = float(k0)
        self.max_self_motion = float(max_self_motion)
        self.rcond = float(rcond)
        self.method = method
        self._cholesky = check_method(method)
        self.cost, self.safeguard = limit_cost_and_safeguard(robot, lower, upper, self.kernel.name)
        self._table = self.cost.kernel_table
        self._nullspace = self.kernel.nullspace_step

    def self_motion(self, q: np.ndarray) -> np.ndarray:
        """The unprojected self-motion z = -k0 grad H(q) [rad], saturated per joint."""
        z = -self.k0 * self.cost.gradient(q)
        largest = float(np.max(np.abs(z)))
        return z if largest <= self.max_self_motion else z * (self.max_self_motion / largest)

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta = z + J^+ (K e - J z) with z = :meth:`self_motion`, then the safeguard."""
        dq = self._nullspace(
            x, x_d, self.gain, J, self._table, q, self.k0, self.max_self_motion, self.rcond, self._cholesky
        )
        return self.safeguard(q, dq)

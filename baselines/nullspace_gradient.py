"""Liegeois' gradient projection: dtheta = J^+ K e + (I - J^+ J) k0 (-grad H)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from powercube_snac import paper
from powercube_snac.controller import Controller
from powercube_snac.costs import Cost
from powercube_snac.exceptions import InvalidInputError
from powercube_snac.robots.robot import Robot
from powercube_snac.safeguard import ClearanceSafeguard
from powercube_snac.scenes import Damper, Scene
from powercube_snac.tasks import Task

from ._limits import clearance_cost, limit_cost_and_safeguard, scene_safeguard
from .minimum_norm import TUNING_GAINS, check_gain, check_method


class NullspaceGradient(Controller):
    """Minimum-norm motion plus self-motion down Zghal's H(theta) (the paper's Table IV peer).

    The self-motion ``z = -k0 grad H`` (saturated at ``max_self_motion`` per
    joint, since grad H grows without bound at a limit) is projected onto the
    null space of J without forming the n x n projector:
    ``J^+ K e + z - J^+ J z = z + J^+ (K e - J z)``, one solve per step (SVD,
    or Cholesky of the normal equations: ``method``). A
    :class:`LimitSafeguard` shortens a step that would cover more than half the
    way to a bound. In a scene (``scene=`` or ``clearance=``) H is the clearance
    cost's (Zghal's H plus the barrier in the pairs' distances,
    :class:`~powercube_snac.costs.ClearanceCost`) and a
    :class:`~powercube_snac.safeguard.ClearanceSafeguard` keeps every close
    pair's velocity damper.

    Attributes:
        gain: K.
        k0: Step size of the self-motion [rad^2].
        max_self_motion: Largest self-motion of one joint per step [rad].
        method: ``"svd"`` or ``"cholesky"`` (see :class:`MinimumNorm`).
        cost: The cost supplying grad H (Zghal's on the bounds, or the clearance cost).
        safeguard: The step limiter; ``safeguard.activations`` counts its use.
        clearance_safeguard: The damper safeguard in a scene, else ``None``.
    """

    name = "nullspace-gradient"
    paper_params: ClassVar[Mapping[str, float]] = {"gain": paper.K_QUADRATIC, "k0": 0.01}
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {
        "gain": TUNING_GAINS,
        "k0": (0.001, 0.01, 0.1, 1.0),
    }
    pose_tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {
        "gain": TUNING_GAINS,
        "k0": (1e-4, 0.001, 0.01, 0.1, 1.0),
    }
    keeps_joint_bounds = True
    keeps_clearance = True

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
        scene: Scene | None = None,
        clearance: Cost | None = None,
        damper: Damper | None = None,
        clearance_safeguard: bool = True,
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
            scene: Obstacles (and self-collision) whose clearance H includes.
            clearance: A cost with a scene supplying H instead (what ``make_controller``
                passes); give ``scene`` or ``clearance``, not both.
            damper: d_s, d_d and xi of the clearance safeguard.
            clearance_safeguard: In a scene, shorten steps to keep the dampers.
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
        limits, self.safeguard = limit_cost_and_safeguard(robot, lower, upper, self.kernel.name)
        kept = clearance_cost(robot, scene, clearance, limits.lower, limits.upper)
        self.cost: Cost = limits if kept is None else kept
        self.clearance_safeguard: ClearanceSafeguard | None = scene_safeguard(
            robot, kept, damper, clearance_safeguard, self.safeguard
        )
        self._table = self.cost.kernel_table
        self._nullspace = self.kernel.nullspace_step
        self._task = self.kernel.task_step

    def self_motion(self, q: np.ndarray) -> np.ndarray:
        """The unprojected self-motion z = -k0 grad H(q) [rad], saturated per joint."""
        z = -self.k0 * self.cost.gradient(q)
        largest = float(np.max(np.abs(z)))
        return z if largest <= self.max_self_motion else z * (self.max_self_motion / largest)

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta = z + J^+ (K e - J z) with z = :meth:`self_motion`, then the safeguards.

        Zghal's H runs in the kernel; another criterion's gradient (the clearance
        cost's) is taken here and projected by the kernel's task step:
        J^+ (K e - J z) = J^+ K (x_d - J z / K - x).
        """
        if self._table is not None:
            dq = self._nullspace(
                x,
                x_d,
                self.gain,
                J,
                self._table,
                q,
                self.k0,
                self.max_self_motion,
                self.rcond,
                self._cholesky,
            )
        else:
            z = self.self_motion(q)
            shifted = x_d - (J @ z) / self.gain
            dq = z + self._task(x, shifted, self.gain, J, None, 0.0, self.rcond, self._cholesky)
        dq = self.safeguard(q, dq)
        return dq if self.clearance_safeguard is None else self.clearance_safeguard(q, dq)

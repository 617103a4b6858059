"""The tip position, 3-D: the paper's task and the default.

``(x, J, x_d)`` are the tip position, its 3 x nq world-aligned Jacobian and the
target itself. Training draws targets uniform in the box intersected with the
curriculum's ball, as in the paper (:class:`PositionSpace`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..columns import Column, Figure, Paper
from ..validation import as_box, as_vector
from .space import TrainingSpace
from .task import POSITION, ErrorRecord, Stepper, Task, steps_summary

if TYPE_CHECKING:
    from ..kernels import Kernel
    from ..robots.robot import Robot

#: Steps after which the position task reports the median error [mm].
REPORTED_STEPS = (10, 20)


class PositionTask(Task):
    """The tip position, 3-D (the paper's task, the default)."""

    name = "position"
    dim = 3

    def check_target(self, target: object) -> np.ndarray:
        """The target as a finite 3-vector [m]."""
        return as_vector(target, 3, "target x_d", finite_norm=True)

    def fixed_target(
        self, robot: Robot, position: np.ndarray, bounds: tuple[np.ndarray, np.ndarray], box: tuple[Any, Any]
    ) -> np.ndarray:
        """The tip position itself."""
        return as_vector(position, 3, "target")

    def random_targets(
        self,
        robot: Robot,
        n: int,
        rng: np.random.Generator,
        box: tuple[Any, Any],
        bounds: tuple[np.ndarray, np.ndarray],
    ) -> np.ndarray:
        """Tip positions uniform in the box (Figs. 5 and 13), ``(n, 3)``."""
        lower, upper = as_box(*box)
        return rng.uniform(lower, upper, size=(n, 3))

    def reachable_targets(
        self,
        robot: Robot,
        n: int,
        rng: np.random.Generator,
        box: tuple[Any, Any],
        bounds: tuple[np.ndarray, np.ndarray],
    ) -> np.ndarray:
        """Tips of configurations uniform inside ``bounds`` whose tip lies in ``box``, ``(n, 3)`` [m]."""
        lower, upper = bounds
        Q = robot.sample_configurations(n, *box, seed=rng, joint_lower=lower, joint_upper=upper)
        return robot.positions(Q)

    def path_targets(
        self, robot: Robot, points: np.ndarray, q0: np.ndarray, angles: np.ndarray
    ) -> np.ndarray:
        """The path's tip positions themselves."""
        return points

    def kinematics(
        self, robot: Robot, q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tip position, its 3 x nq Jacobian and the target."""
        x, J = robot.kinematics(q, check=False)
        return x, J, target  # type: ignore[return-value]

    def stepper(self, robot: Robot, kernel: Kernel) -> Stepper:
        """The target checked by the kernel's fast vector check (the validator otherwise), then one pass."""
        check, kinematics = kernel.check_vector, robot.kinematics

        def step_inputs(q: np.ndarray, target: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            checked = check(target, 3)
            if checked is None:
                checked = as_vector(target, 3, "target x_d", finite_norm=True)
            x, J = kinematics(q, check=False)
            return x, J, checked

        return step_inputs

    def frame_costs(self) -> tuple[float, float]:
        """Position cost 1, orientation cost 0 (a frame task whose target keeps the current orientation)."""
        return 1.0, 0.0

    def frame_target(self, target: object, placement: Callable[[], pin.SE3]) -> pin.SE3:
        """The target position with the tool's current orientation."""
        return pin.SE3(placement().rotation, target)

    def target_from_values(self, robot: Robot, q: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """``x_d`` itself."""
        return x_d

    def errors(self, robot: Robot, q: object, target: object) -> dict[str, float]:
        """``{"position": ||x_d - x||}`` [m]."""
        return {"position": float(np.linalg.norm(self.check_target(target) - robot.position(q)))}

    def error_batch(self, robot: Robot, Q: np.ndarray, target: object) -> np.ndarray:
        """``x_d - x`` at ``Q`` (one batched Pinocchio pass per configuration, no Jacobians)."""
        return target - robot.positions(Q)  # type: ignore[operator,no-any-return,unused-ignore]

    def error_jacobian_batch(
        self, robot: Robot, Q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray]:
        """``x_d - x`` and the tip Jacobians at ``Q`` (the derivative of ``x``, exactly)."""
        X, J = robot.kinematics_batch(Q)
        return target - X, J  # type: ignore[operator,unused-ignore]

    def positioning_fields(self, runs: Sequence[ErrorRecord]) -> dict[str, Any]:
        """The median error after 10 and 20 steps [mm] and the share of runs reaching 0.1 mm."""
        out: dict[str, Any] = {}
        for k in REPORTED_STEPS:
            errors = [run.errors["position"][min(k, len(run.errors["position"]) - 1)] for run in runs]
            out[f"error_after_{k}_steps_mm_median"] = float(np.median(errors) * 1e3)
        out["success_rate"] = float(np.isfinite(steps_summary(runs, (POSITION,))).mean())
        return out

    def positioning_columns(self) -> list[Column]:
        """Steps to 0.1 mm beside the paper's, the error after 10 steps beside the paper's, success."""
        return [
            Figure("steps to 0.1 mm (median)", "steps_to_0.1mm_median", 1),
            Paper("paper", "steps_to_0.1mm_median", 0),
            Figure("max", "steps_to_0.1mm_max", 0),
            Figure("error @10 [mm]", "error_after_10_steps_mm_median", 3),
            Paper("paper", "error_after_10_steps_mm_median", text="< 1"),
            Figure("success", "success_rate", 2),
        ]

    def training_space(self, robot: Robot) -> PositionSpace:
        """Targets uniform in the box and the curriculum's ball (the paper's training)."""
        return PositionSpace(self, robot)


class PositionSpace(TrainingSpace):
    """The tip position (the paper's training, unchanged)."""

    goal_shape = (3,)

    def ball_targets(
        self,
        rng: np.random.Generator,
        n: int,
        lower: np.ndarray,
        upper: np.ndarray,
        centre: np.ndarray,
        radius: float,
    ) -> np.ndarray:
        """``n`` targets uniform in the box intersected with the ball S_i (rejection)."""
        out: list[np.ndarray] = []
        found = 0
        while found < n:
            points = rng.uniform(lower, upper, size=(4 * n, 3))
            keep = points[np.linalg.norm(points - centre, axis=1) < radius]
            out.append(keep)
            found += len(keep)
        return np.concatenate(out)[:n]

    def held_out_targets(
        self,
        rng: np.random.Generator,
        n: int,
        lower: np.ndarray,
        upper: np.ndarray,
        joint_lower: np.ndarray,
        joint_upper: np.ndarray,
    ) -> np.ndarray:
        """Targets uniform in the box."""
        return rng.uniform(lower, upper, size=(n, 3))

    def kinematics_into(self, Q: np.ndarray, goals: np.ndarray, X: np.ndarray, J: np.ndarray) -> np.ndarray:
        """``Robot.kinematics_into``; ``x_d`` is the goal itself."""
        self.robot.kinematics_into(Q, X, J)
        return goals

    def current_goals(self, Q: np.ndarray) -> np.ndarray:
        """The tip positions."""
        return self.robot.positions(Q)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The positional Jacobian ``Robot.kinematics`` gives."""
        return self.robot.kinematics(q)[1]

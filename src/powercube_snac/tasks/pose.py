"""Position and orientation of the tool frame, 6-D.

* ``x = [p, 0, 0, 0]`` and ``x_d = [p_d, l * log3(R_d R^T)]``, so that
  ``e = x_d - x = [p_d - p, l * log3(R_d R^T)]`` exactly: the position error
  in the world frame [m] beside the orientation error, a rotation vector in
  the world frame (Pinocchio's ``log3``) times the characteristic length
  ``l`` [m], which makes radians comparable with metres;
* ``J = [J_v; l * J_w]``, the 6 x nq world-aligned Jacobian of the tool frame
  from one Pinocchio pass, its angular rows scaled alike.

``J_w`` is the plain world-aligned angular Jacobian, as Pink and mink use it:
the first-order change of the rotation vector is ``Jlog3 J_w dtheta``, but
``Jlog3`` maps the rotation axis to itself, so the *norm* of the error changes
by ``-e^T J dtheta / ||e||`` to first order exactly, at any error (tested), and
the vector too as the error goes to 0.

With ``l = 1 m`` (the default) a radian of orientation error weighs as much as
a metre of position error, as the unit position and orientation costs of
Pink's and mink's ``FrameTask`` do. The tip position stays the first three
entries of ``x``, so a critic can keep its zones over it.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..columns import Column, Figure
from ..exceptions import InvalidInputError, WorkspaceError
from ..validation import as_real_array, as_vector, is_real_number
from .pose_space import PoseSpace
from .task import POSITION, ErrorMeasure, ErrorRecord, Stepper, Task, steps_summary

if TYPE_CHECKING:
    from ..kernels import Kernel
    from ..robots.robot import Robot

#: Largest deviation of R^T R from the identity (and of det R from 1) a target may have.
ROTATION_TOLERANCE = 1e-6
#: The orientation error ||log3(R_d R^T)|| [rad]: reached below 0.1 mrad (beside the paper's
#: 0.1 mm); the ellipse's per-instant iteration stops below 10 mrad (the value of the paper's
#: epsilon_max = 10 mm).
ORIENTATION = ErrorMeasure("orientation", "mrad", 1e3, 0.1e-3, 0.01)
#: Steps after which the pose task reports its errors.
REPORTED_STEPS = (30, 60)
#: Random pose targets come from configurations this share of each joint's range inside the
#: cost's bounds: with one degree of redundancy a pose pins the arm down, and a target whose only
#: solutions graze a bound is one the joint-limit cost makes (rightly) not worth reaching.
TARGET_MARGIN = 0.05
#: ``(value, tolerance) -> value or None``: a kernel's ``check_pose``.
PoseCheck = Callable[[object, float], "np.ndarray | None"]
#: Seeded configurations the inverse kinematics of the fixed pose starts from.
FIXED_POSE_SEEDS = 32


class PoseTask(Task):
    """Position and orientation of the tool frame, 6-D.

    Attributes:
        length: The characteristic length l [m] weighing orientation errors
            [rad] against position errors [m] (module docstring).
    """

    name = "pose"
    dim = 6
    measures = (POSITION, ORIENTATION)
    experiment_prefix = "pose-"
    peers_by_default = True
    tuning_grid_attribute = "pose_tuning_grid"
    default_critic = "rpc"

    def __init__(self, length: float = 1.0) -> None:
        """Create the task.

        Args:
            length: Characteristic length l > 0 [m]: an orientation error of
                theta rad counts as l * theta m of position error.

        Raises:
            InvalidInputError: ``length`` is not a positive finite number.
        """
        if not is_real_number(length) or not (0.0 < float(length) < math.inf):
            raise InvalidInputError(
                f"the pose task's length must be a positive number of metres, got {length!r}"
            )
        self.length = float(length)

    def params(self) -> dict[str, object]:
        """``{"name": "pose", "length": l}``."""
        return {"name": self.name, "length": self.length}

    # -- targets ------------------------------------------------------------------
    def check_target(self, target: object) -> pin.SE3:
        """The target as a ``pinocchio.SE3``: from an SE3 or a 4 x 4 homogeneous transform.

        Raises:
            InvalidInputError: Not 4 x 4, not finite, a last row other than
                ``[0, 0, 0, 1]``, or a rotation block that is not a rotation
                (``R^T R`` or ``det R`` off by more than :data:`ROTATION_TOLERANCE`).
        """
        if isinstance(target, pin.SE3):
            matrix = np.asarray(target.homogeneous)
        else:
            matrix = as_real_array(
                target, "a pose target must be a 4 x 4 homogeneous transform or a pinocchio.SE3", "target"
            )
        if matrix.shape != (4, 4):
            raise InvalidInputError(
                f"a pose target must be a 4 x 4 homogeneous transform or a pinocchio.SE3, got shape "
                f"{matrix.shape}; for a position target use task='position'"
            )
        if not np.isfinite(matrix).all() or np.abs(matrix[:3, 3]).max() > 1e150:
            raise InvalidInputError("a pose target must be finite, in metres")
        if not np.array_equal(matrix[3], [0.0, 0.0, 0.0, 1.0]):
            raise InvalidInputError(
                f"a pose target's last row must be [0, 0, 0, 1], got {matrix[3].tolist()}"
            )
        rotation = matrix[:3, :3]
        drift = float(np.abs(rotation.T @ rotation - np.eye(3)).max())
        if drift > ROTATION_TOLERANCE or abs(float(np.linalg.det(rotation)) - 1.0) > ROTATION_TOLERANCE:
            raise InvalidInputError(
                f"a pose target's upper-left 3 x 3 block is not a rotation (|R^T R - I| = {drift:.2e}, "
                f"det R = {float(np.linalg.det(rotation)):.6f}); orthonormalise it first"
            )
        return pin.SE3(rotation.copy(), matrix[:3, 3].copy())

    def step_target(self, target: object) -> np.ndarray:
        """The checked placement as the 4 x 4 transform a controller's ``step`` takes."""
        goal: pin.SE3 = target  # type: ignore[assignment,unused-ignore]
        return np.array(goal.homogeneous)

    def target_position(self, target: object) -> np.ndarray:
        """The checked target's translation [m]."""
        goal: pin.SE3 = target  # type: ignore[assignment,unused-ignore]
        return np.array(goal.translation)

    def fixed_target(
        self, robot: Robot, position: np.ndarray, bounds: tuple[np.ndarray, np.ndarray], box: tuple[Any, Any]
    ) -> np.ndarray:
        """A reachable pose at ``position`` [m]: the tool placement of the IK solution with most clearance.

        The inverse kinematics of the position starts from the :data:`FIXED_POSE_SEEDS`
        seeded configurations inside ``bounds`` whose tips (in ``box`` [m]) lie
        nearest; of the solutions inside the bounds, the one whose closest joint is
        farthest (as a share of its range) from a bound gives the pose.
        Deterministic (no seed to choose).

        Raises:
            WorkspaceError: No solution inside the bounds.
        """
        lower, upper = bounds
        point = as_vector(position, 3, "position")
        seeds = robot.sample_configurations(
            4 * FIXED_POSE_SEEDS, *box, seed=0, joint_lower=lower, joint_upper=upper
        )
        nearest = np.argsort(np.linalg.norm(robot.positions(seeds) - point, axis=1), kind="stable")
        best, clearance = None, 0.0
        for seed in seeds[nearest[:FIXED_POSE_SEEDS]]:
            try:
                q = robot.solve_position(point, seed)
            except WorkspaceError:
                continue
            margin = float(np.min(np.minimum(q - lower, upper - q) / (upper - lower)))
            if margin > clearance:
                best, clearance = q, margin
        if best is None:
            raise WorkspaceError(
                f"no configuration of {robot.name} puts the tip at {np.round(point, 4).tolist()} [m] inside "
                "the cost's joint bounds; pass a reachable pose as target"
            )
        return np.array(robot.pose_kinematics(best)[0].homogeneous)

    def random_targets(
        self,
        robot: Robot,
        n: int,
        rng: np.random.Generator,
        box: tuple[Any, Any],
        bounds: tuple[np.ndarray, np.ndarray],
    ) -> list[pin.SE3]:
        """Reachable poses: tool placements of configurations :data:`TARGET_MARGIN` inside ``bounds``."""
        lower, upper = bounds
        margin = TARGET_MARGIN * (upper - lower)
        return pose_targets(robot, n, *box, seed=rng, joint_lower=lower + margin, joint_upper=upper - margin)

    def path_targets(
        self, robot: Robot, points: np.ndarray, q0: np.ndarray, angles: np.ndarray
    ) -> list[pin.SE3]:
        """The path's points, the start's orientation turned about the world's vertical by ``angles`` [rad].

        ``angles[k]`` is the turn at point k (all zero: the orientation held at the start's).
        """
        start = robot.pose_kinematics(q0)[0]
        return [
            pin.SE3(pin.exp3(np.array([0.0, 0.0, a])) @ start.rotation, p) for a, p in zip(angles, points)
        ]

    # -- kinematics ---------------------------------------------------------------
    def kinematics(
        self, robot: Robot, q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``x = [p, 0]``, ``J = [J_v; l J_w]``, ``x_d = [p_d, l log3(R_d R^T)]``."""
        placement, J6 = robot.pose_kinematics(q, check=False)
        goal: pin.SE3 = target  # type: ignore[assignment,unused-ignore]
        x = np.zeros(6)
        x[:3] = placement.translation
        x_d = np.empty(6)
        x_d[:3] = goal.translation
        x_d[3:] = self.length * pin.log3(goal.rotation @ placement.rotation.T)
        J6[3:] *= self.length
        return x, J6, x_d

    def stepper(self, robot: Robot, kernel: Kernel) -> Stepper:
        """The target checked in one kernel call, one Pinocchio pass, the inputs in another.

        A float64 4 x 4 array is checked by ``kernel.check_pose`` at every step
        and read where it is (no copy and no cache: a target changed in place is
        used with its new values); a ``pinocchio.SE3`` is checked through its
        matrix; anything else goes to :meth:`check_target`, which converts it or
        says what is wrong. The pass is the calling thread's
        (:meth:`Robot.pose_pass <powercube_snac.robots.Robot.pose_pass>`, its
        :meth:`~powercube_snac.robots.pose_pass.PosePass.runner` kept per thread):
        the arrays returned are its buffers, valid until the thread's next step.
        """
        check, length, pose_pass = kernel.check_pose, self.length, robot.pose_pass
        slow, se3, local = self._target_matrix, pin.SE3, threading.local()

        def step_inputs(q: np.ndarray, target: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            matrix = check(target.homogeneous if isinstance(target, se3) else target, ROTATION_TOLERANCE)
            if matrix is None:
                matrix = slow(target, check)
            try:
                run = local.run
            except AttributeError:  # the thread's first step: its pass's runner
                run = local.run = pose_pass().runner(kernel, length)
            return run(q, matrix)

        return step_inputs

    def target_checker(self, kernel: Kernel) -> Callable[[object], object]:
        """:meth:`check_target` with the matrix checked in one ``kernel.check_pose`` call first.

        A ``pinocchio.SE3`` whose matrix passes is returned as it is (checked
        again at every call: no cache); an array that passes becomes a new SE3.
        """
        check = kernel.check_pose

        def checked(target: object) -> pin.SE3:
            if isinstance(target, pin.SE3):
                if check(target.homogeneous, ROTATION_TOLERANCE) is not None:
                    return target
                return self.check_target(target)
            matrix = check(target, ROTATION_TOLERANCE)
            if matrix is None:
                return self.check_target(target)
            return pin.SE3(matrix[:3, :3].copy(), matrix[:3, 3].copy())

        return checked

    def _target_matrix(self, target: object, check: PoseCheck) -> np.ndarray:
        """The checked 4 x 4 matrix of a target ``check`` did not take as it is (an SE3, a list, ...)."""
        if isinstance(target, pin.SE3):
            matrix: np.ndarray = target.homogeneous
            if check(matrix, ROTATION_TOLERANCE) is not None:
                return matrix
        return self.step_target(self.check_target(target))

    def error_batch(self, robot: Robot, Q: np.ndarray, target: object) -> np.ndarray:
        """``e = x_d - x`` at ``Q`` for the checked target: one forward pass per row, no Jacobians."""
        goal: pin.SE3 = target  # type: ignore[assignment,unused-ignore]
        goal_rotation, goal_translation, length = goal.rotation, goal.translation, self.length
        placement = robot.pose_pass().placement
        out = np.empty((len(Q), 6))
        for i, q in enumerate(robot.check_configurations(Q)):
            rotation, translation = placement(q)
            out[i, :3] = goal_translation - translation
            out[i, 3:] = length * pin.log3(goal_rotation @ rotation.T)
        return out

    def error_jacobian_batch(
        self, robot: Robot, Q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray]:
        """The errors and ``-de/dtheta`` exactly: ``[J_v; l Jlog3(R_d R^T) J_w]``.

        ``R`` moves by ``exp(J_w dtheta) R``, so ``R_d R^T`` moves by
        ``exp(-J_w dtheta)`` on the right, where Pinocchio's ``Jlog3`` is the
        derivative of ``log3`` (tested against finite differences).
        """
        goal: pin.SE3 = target  # type: ignore[assignment,unused-ignore]
        E, G = np.empty((len(Q), 6)), np.empty((len(Q), 6, robot.nq))
        for i, q in enumerate(Q):
            placement, J6 = robot.pose_kinematics(q, check=False)
            relative = goal.rotation @ placement.rotation.T
            E[i, :3] = goal.translation - placement.translation
            E[i, 3:] = self.length * pin.log3(relative)
            G[i, :3] = J6[:3]
            G[i, 3:] = self.length * (pin.Jlog3(relative) @ J6[3:])
        return E, G

    # -- what a frame-task peer asks ---------------------------------------------------
    def frame_costs(self) -> tuple[float, float]:
        """Position cost 1 and orientation cost l: the peer's weighted error is the task's."""
        return 1.0, self.length

    def frame_target(self, target: object, placement: Callable[[], pin.SE3]) -> pin.SE3:
        """The checked placement itself."""
        return target

    def target_from_values(self, robot: Robot, q: np.ndarray, x_d: np.ndarray) -> pin.SE3:
        """The placement ``[p_d, R_d]`` with ``R_d = exp3(x_d[3:] / l) R(q)``."""
        placement, _ = robot.pose_kinematics(q, check=False)
        rotation = pin.exp3(x_d[3:] / self.length) @ placement.rotation
        return pin.SE3(rotation, x_d[:3].copy())

    # -- errors, metrics, columns -----------------------------------------------------
    def errors(self, robot: Robot, q: object, target: object) -> dict[str, float]:
        """``{"position": ||p_d - p|| [m], "orientation": ||log3(R_d R^T)|| [rad]}``."""
        table = self.error_table(robot, np.asarray(robot.check_configuration(q))[None], target)
        return {name: float(values[0]) for name, values in table.items()}

    def error_table(self, robot: Robot, Q: np.ndarray, target: object) -> dict[str, np.ndarray]:
        """:meth:`errors` at every row of ``Q`` ``(n, nq)``: the target checked once, one pass per row."""
        goal = self.check_target(target)
        goal_rotation, goal_translation = goal.rotation, goal.translation
        placement, norm, log3 = robot.pose_pass().placement, np.linalg.norm, pin.log3
        position, orientation = np.empty(len(Q)), np.empty(len(Q))
        for i, q in enumerate(robot.check_configurations(Q)):
            rotation, translation = placement(q)
            position[i] = norm(goal_translation - translation)
            orientation[i] = norm(log3(goal_rotation @ rotation.T))
        return {"position": position, "orientation": orientation}

    def positioning_fields(self, runs: Sequence[ErrorRecord]) -> dict[str, Any]:
        """Median and max of the position [mm] and orientation [mrad] errors after 30 and 60 steps.

        Also the steps until both are below 0.1 mm and 0.1 mrad and the share of
        runs that got there (``success_rate``). A run shorter than a reported step
        counts with its last instant.
        """
        values: dict[str, Any] = {}
        for k in REPORTED_STEPS:
            for measure in self.measures:
                errors = np.array(
                    [run.errors[measure.name][min(k, len(run.errors[measure.name]) - 1)] for run in runs]
                )
                errors = errors * measure.scale
                name = f"{measure.name}_error_after_{k}_steps_{measure.unit}"
                values[f"{name}_median"] = float(np.median(errors))
                values[f"{name}_max"] = float(errors.max())
        steps_to = steps_summary(runs, self.measures)
        values["steps_to_0.1mm_0.1mrad_median"] = _finite_or_none(np.median(steps_to))
        values["steps_to_0.1mm_0.1mrad_max"] = _finite_or_none(steps_to.max())
        values["success_rate"] = float(np.isfinite(steps_to).mean())
        return values

    def positioning_columns(self) -> list[Column]:
        """Steps to 0.1 mm + 0.1 mrad, success, and both errors after 30 and 60 steps (median / max)."""
        pair = ("median", "max")
        columns: list[Column] = [
            Figure(
                "steps to 0.1 mm+0.1 mrad med/max",
                tuple(f"steps_to_0.1mm_0.1mrad_{s}" for s in pair),
                0,
            ),
            Figure("success", "success_rate", 2),
        ]
        for k in REPORTED_STEPS:
            for measure, short in zip(self.measures, ("pos", "rot")):
                name = f"{measure.name}_error_after_{k}_steps_{measure.unit}"
                columns.append(
                    Figure(f"{short} @{k} [{measure.unit}] med/max", tuple(f"{name}_{s}" for s in pair), 3)
                )
        return columns

    def training_space(self, robot: Robot) -> PoseSpace:
        """Reachable placements of the run's start pool as targets (:class:`.PoseSpace`)."""
        return PoseSpace(self, robot)


def _finite_or_none(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def pose_targets(
    robot: Robot,
    count: int,
    lower: object,
    upper: object,
    *,
    seed: int | np.random.Generator = 0,
    **kwargs: object,
) -> list[pin.SE3]:
    """``count`` reachable pose targets: the tool placement of seeded configurations in a box.

    The configurations come from :meth:`Robot.sample_configurations` (tip
    inside ``lower .. upper`` [m]; ``kwargs`` such as joint bounds are passed on),
    so each target has at least one solution and its orientation is one the
    arm can take there.
    """
    Q = robot.sample_configurations(count, lower, upper, seed=seed, **kwargs)  # type: ignore[arg-type]
    return [robot.pose_kinematics(q)[0] for q in Q]

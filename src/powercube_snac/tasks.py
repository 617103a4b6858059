"""What the tool must do: reach a position (3-D, the paper's task) or a pose (6-D).

A task turns a configuration and a target into the three things every
controller law reads, ``(x, J, x_d)``, such that ``x_d - x`` is the task
error ``e`` and ``J`` its Jacobian (``e`` shrinks by ``J dtheta`` to first
order). For the position task these are the tip position, its 3 x nq
world-aligned Jacobian and the target itself. For the pose task:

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

import abc
import math
from typing import ClassVar

import numpy as np
import pinocchio as pin

from .exceptions import InvalidInputError, UnknownNameError
from .robots.robot import Robot
from .validation import as_vector, is_real_number

#: Largest deviation of R^T R from the identity (and of det R from 1) a target may have.
ROTATION_TOLERANCE = 1e-6


class Task(abc.ABC):
    """A task space: its dimension, its targets and ``(x, J, x_d)`` at a configuration."""

    #: Name in reports, files and commands: ``"position"`` or ``"pose"``.
    name: ClassVar[str]
    #: Dimension m of the error e.
    dim: ClassVar[int]

    @abc.abstractmethod
    def check_target(self, target: object) -> object:
        """The target in the form :meth:`kinematics` reads, or :class:`InvalidInputError`."""

    @abc.abstractmethod
    def kinematics(
        self, robot: Robot, q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, J, x_d)`` at the checked configuration ``q`` for the checked ``target``."""

    @abc.abstractmethod
    def errors(self, robot: Robot, q: object, target: object) -> tuple[float, float]:
        """``(position error [m], orientation error [rad])`` of ``q`` against ``target``.

        The orientation error is 0 for the position task.
        """

    def params(self) -> dict[str, object]:
        """What rebuilds the task with :func:`as_task` (saved with critics and results)."""
        return {"name": self.name}

    def target_position(self, target: object) -> np.ndarray:
        """The tip position [m] the checked ``target`` asks for, ``(3,)``."""
        return np.asarray(target, dtype=float)[:3]

    def error_batch(self, robot: Robot, Q: np.ndarray, target: object) -> np.ndarray:
        """The errors ``e = x_d - x`` at configurations ``Q`` ``(n, nq)``, ``(n, m)`` (the optimum's)."""
        out = np.empty((len(Q), self.dim))
        for i, q in enumerate(Q):
            x, _, x_d = self.kinematics(robot, q, target)
            out[i] = x_d - x
        return out

    def error_jacobian_batch(
        self, robot: Robot, Q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray]:
        """The errors at ``Q`` and their exact Jacobians, negated: ``(n, m)`` and ``(n, m, nq)``.

        ``G_k = -de/dtheta`` at theta_k, so that ``e`` shrinks by ``G dtheta`` to
        first order. The default is the task's ``J``, exact where ``J`` is the
        derivative of ``x - x_d``; tasks whose ``J`` is only first-order at zero
        error (the pose task) override it.
        """
        E, G = np.empty((len(Q), self.dim)), np.empty((len(Q), self.dim, robot.nq))
        for i, q in enumerate(Q):
            x, G[i], x_d = self.kinematics(robot, q, target)
            E[i] = x_d - x
        return E, G

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Task) and self.params() == other.params()

    def __hash__(self) -> int:
        return hash(tuple(sorted(self.params().items())))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params().items() if k != "name")
        return f"{type(self).__name__}({args})"


class PositionTask(Task):
    """The tip position, 3-D (the paper's task, the default)."""

    name = "position"
    dim = 3

    def check_target(self, target: object) -> np.ndarray:
        """The target as a finite 3-vector [m]."""
        return as_vector(target, 3, "target x_d", finite_norm=True)

    def kinematics(
        self, robot: Robot, q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tip position, its 3 x nq Jacobian and the target."""
        x, J = robot.kinematics(q, check=False)
        return x, J, target  # type: ignore[return-value]

    def errors(self, robot: Robot, q: object, target: object) -> tuple[float, float]:
        """``(||x_d - x||, 0)``."""
        return float(np.linalg.norm(self.check_target(target) - robot.position(q))), 0.0

    def error_batch(self, robot: Robot, Q: np.ndarray, target: object) -> np.ndarray:
        """``x_d - x`` at ``Q`` (one batched Pinocchio pass per configuration, no Jacobians)."""
        return target - robot.positions(Q)  # type: ignore[operator,no-any-return,unused-ignore]

    def error_jacobian_batch(
        self, robot: Robot, Q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray]:
        """``x_d - x`` and the tip Jacobians at ``Q`` (the derivative of ``x``, exactly)."""
        X, J = robot.kinematics_batch(Q)
        return target - X, J  # type: ignore[operator,unused-ignore]


class PoseTask(Task):
    """Position and orientation of the tool frame, 6-D.

    Attributes:
        length: The characteristic length l [m] weighing orientation errors
            [rad] against position errors [m] (module docstring).
    """

    name = "pose"
    dim = 6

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
            if np.iscomplexobj(target):  # type: ignore[arg-type]
                raise InvalidInputError("a pose target must be real, got complex numbers")
            try:
                matrix = np.asarray(target, dtype=float)
            except (TypeError, ValueError, OverflowError) as exc:
                raise InvalidInputError(
                    "a pose target must be a 4 x 4 homogeneous transform or a pinocchio.SE3"
                ) from exc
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

    def target_position(self, target: object) -> np.ndarray:
        """The checked target's translation [m]."""
        goal: pin.SE3 = target  # type: ignore[assignment,unused-ignore]
        return np.array(goal.translation)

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

    def errors(self, robot: Robot, q: object, target: object) -> tuple[float, float]:
        """``(||p_d - p|| [m], ||log3(R_d R^T)|| [rad])``."""
        goal = self.check_target(target)
        placement, _ = robot.pose_kinematics(q)
        return (
            float(np.linalg.norm(goal.translation - placement.translation)),
            float(np.linalg.norm(pin.log3(goal.rotation @ placement.rotation.T))),
        )


#: The tasks by name.
TASKS: dict[str, type[Task]] = {"position": PositionTask, "pose": PoseTask}


def as_task(task: object = "position", **params: object) -> Task:
    """A :class:`Task` from a task, a name (``"position"``, ``"pose"``) or a ``params()`` dict.

    Raises:
        UnknownNameError: An unknown name.
        InvalidInputError: Parameters the task does not take, or bad values.
    """
    if isinstance(task, Task):
        return task
    if isinstance(task, dict):
        params = {**{k: v for k, v in task.items() if k != "name"}, **params}
        task = task.get("name")
    if not isinstance(task, str) or task not in TASKS:
        raise UnknownNameError("task", str(task), TASKS)
    try:
        return TASKS[task](**params)  # type: ignore[arg-type,unused-ignore]
    except TypeError as exc:
        raise InvalidInputError(f"the {task!r} task takes no parameters {sorted(params)}") from exc


def pose_targets(
    robot: Robot, count: int, lower: object, upper: object, *, seed: int = 0, **kwargs: object
) -> list[pin.SE3]:
    """``count`` reachable pose targets: the tool placement of seeded configurations in a box.

    The configurations come from :meth:`Robot.sample_configurations` (tip
    inside ``lower .. upper`` [m]; ``kwargs`` such as joint bounds are passed on),
    so each target has at least one solution and its orientation is one the
    arm can take there.
    """
    Q = robot.sample_configurations(count, lower, upper, seed=seed, **kwargs)  # type: ignore[arg-type]
    return [robot.pose_kinematics(q)[0] for q in Q]

"""The interface every redundancy-resolution controller shares: ``step(q, x_d) -> dtheta``."""

from __future__ import annotations

import abc
from typing import ClassVar

import numpy as np

from ..exceptions import InvalidInputError
from ..kernels import get_kernel
from ..robots.robot import Robot
from ..tasks import Task, as_task


class Controller(abc.ABC):
    """One step of closed-loop tip positioning, dtheta(k) from theta(k) and x_d.

    Subclasses implement :meth:`control_law`, the law given the kinematics;
    :meth:`step` validates the input, asks the robot for ``(x, J)`` in one
    Pinocchio pass and applies the law. Experiments only ever call
    :meth:`reset` and :meth:`step`. Every controller takes the same
    :meth:`step` path: one kernel call checks each input (a float64 vector of
    the right length with finite entries passes as is; anything else goes to
    the validators, which convert it or say what is wrong).

    Attributes:
        robot: The robot model the controller plans on.
        kernel: The hot-path backend (``powercube_snac.kernels``) of the input
            checks and, for the controllers that use it, of the law.
    """

    #: Name of the controller in reports ("snac", "minimum-norm", ...).
    name: ClassVar[str]

    def __init__(self, robot: Robot, *, kernel: str = "auto", task: str | Task = "position") -> None:
        """Attach the controller to a robot model.

        Args:
            robot: Robot model.
            kernel: Backend name: ``"auto"`` (the compiled one if built),
                ``"numpy"`` or ``"compiled"``.
            task: ``"position"`` (the tip position, 3-D, the default), ``"pose"``
                (position and orientation, 6-D, :class:`~powercube_snac.tasks.PoseTask`)
                or a :class:`~powercube_snac.tasks.Task`. Other tasks than the position
                run in the numpy kernel (``"auto"`` picks it).

        Raises:
            UnknownNameError: ``kernel`` is not a backend name.
            KernelNotBuiltError: ``kernel="compiled"`` but the extension was not built.
        """
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot must be a powercube_snac.Robot, got {type(robot).__name__}")
        self.robot = robot
        self.task = as_task(task)
        if self.task.dim != 3 and kernel != "numpy":
            if kernel == "compiled":
                raise InvalidInputError(
                    f"the compiled kernel solves 3-D position tasks only; use kernel='numpy' (or "
                    f"'auto') for the {self.task.name!r} task"
                )
            kernel = "numpy" if kernel == "auto" else kernel  # an unknown name is refused below
        self.kernel = get_kernel(kernel)
        self._check = self.kernel.check_vector
        self._nq = robot.nq
        self._inputs = self.task.stepper(robot, self.kernel)

    def reset(self) -> None:  # noqa: B027 - a hook: stateless controllers keep nothing
        """Forget what previous steps left behind (call before each new run)."""

    @abc.abstractmethod
    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """dtheta(k) given the kinematics at theta(k).

        The task error is ``e = x_d - x`` and ``J`` its Jacobian (see
        :mod:`powercube_snac.tasks`); ``m`` is the task's dimension.

        Args:
            q: Configuration theta(k) [rad], shape ``(nq,)``.
            x: Task value at ``q``: the tip position x_c(k) in the world frame [m]
                (its first 3 entries for the pose task), shape ``(m,)``.
            J: Task Jacobian at ``q``, shape ``(m, nq)``.
            x_d: Task target [m], shape ``(m,)``.

        Returns:
            The joint increment dtheta(k) [rad], shape ``(nq,)``.
        """

    def step(self, q: object, x_d: object) -> np.ndarray:
        """dtheta(k) at configuration ``q`` [rad] toward the target ``x_d``.

        The target is a tip position [m] for the position task, a 4 x 4
        homogeneous transform or a ``pinocchio.SE3`` for the pose task. A
        position whose squared norm overflows (beyond about 1.3e154 m) is refused,
        as the kernels' check sends it to the validator: the laws' arithmetic on
        the error would overflow too.
        """
        configuration = self._check(q, self._nq)
        if configuration is None:
            configuration = self.robot.check_configuration(q)
        x, J, target = self._inputs(configuration, x_d)
        return self.control_law(configuration, x, J, target)

    def __repr__(self) -> str:
        """Show the controller and its robot."""
        task = "" if self.task == as_task() else f", task={self.task.name!r}"
        return f"{type(self).__name__}(robot={self.robot.name!r}{task})"


class LimitSafeguard:
    """Clip each joint's step to ``fraction`` of its remaining way to a bound.

    A joint can then approach a bound but never reach it, while the other
    joints keep the step the law gave them. Joint-limit methods whose
    weighting can let one step through (the first step after a joint turns
    back toward a limit, or a large gradient step) use it.

    Attributes:
        lower: Lower joint bounds plus the margin [rad].
        upper: Upper joint bounds minus the margin [rad].
        bounds: ``lower`` and ``upper`` stacked, ``(2, nq)`` (what the kernels read).
        fraction: Share of the remaining distance a step may cover, in (0, 1).
        kernel: The hot-path backend that clips (``powercube_snac.kernels``).
        activations: Steps it had to clip so far.
    """

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        fraction: float = 0.5,
        margin: float = 1e-3,
        *,
        kernel: str = "auto",
    ) -> None:
        """Create the safeguard for the bounds ``lower + margin < q < upper - margin``.

        Args:
            lower: Lower joint bounds [rad].
            upper: Upper joint bounds [rad].
            fraction: Share of the remaining way a step may cover, in (0, 1).
            margin: Clearance kept from the bounds [rad], so that a joint that
                keeps pressing never touches a bound in floating point.
            kernel: Backend name (``"auto"``: the compiled one if built).
        """
        if not 0.0 < fraction < 1.0 or margin < 0.0:
            raise InvalidInputError(f"need 0 < fraction < 1 and margin >= 0, got {fraction}, {margin}")
        self.lower = np.asarray(lower, dtype=float) + margin
        self.upper = np.asarray(upper, dtype=float) - margin
        if not np.all(self.lower < self.upper):
            raise InvalidInputError("the safeguard's margin leaves no room between the bounds")
        self.bounds = np.stack([self.lower, self.upper])
        self.bounds.setflags(write=False)
        self.fraction = float(fraction)
        self.kernel = get_kernel(kernel)
        self._clip = self.kernel.clip_step
        self.activations = 0

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Return ``dq``, or a clipped copy that keeps ``q + dq`` strictly inside the bounds.

        A joint already outside may only move back inside.
        """
        out = self._clip(self.bounds, self.fraction, q, dq)
        if out is not dq:
            self.activations += 1
        return out

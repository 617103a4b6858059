"""The interface every redundancy-resolution controller shares: ``step(q, x_d) -> dtheta``.

Besides the step, a controller class declares what generic code needs to
build and report it (:meth:`Controller.build`, :attr:`Controller.paper_params`,
:attr:`Controller.tuning_grid`, ...), so that the comparison, the tuning and
the commands find every controller through one registry
(:data:`powercube_snac.controllers.CONTROLLERS`) and never ask which one they hold.
"""

from __future__ import annotations

import abc
import functools
import threading
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .exceptions import ConcurrentUseError, InvalidInputError
from .kernels import make_kernel
from .robots.robot import Robot
from .tasks import Task, as_task

if TYPE_CHECKING:
    from .controllers.snac import SNAC
    from .costs import Cost

#: Builds the SNAC (a controller with a trained critic) for a cost: the comparison's critics.
CriticSource = Callable[["Cost"], "SNAC"]

#: Serialises claims and resets of controllers by threads (not their steps); reentrant, as a
#: subclass's reset may call its base's.
_CLAIM = threading.RLock()
_thread_id = threading.get_ident


def _releasing(reset: Callable[[Controller], None]) -> Callable[[Controller], None]:
    """``reset`` refused while another thread holds the controller, freeing it when done."""

    @functools.wraps(reset)
    def wrapper(self: Controller) -> None:
        with _CLAIM:
            self._check_owner()
            reset(self)
            self._owner = None

    return wrapper


class Controller(abc.ABC):
    """One step of closed-loop tip positioning, dtheta(k) from theta(k) and x_d.

    Subclasses implement :meth:`control_law`, the law given the kinematics;
    :meth:`step` validates the input, asks the robot for ``(x, J)`` in one
    Pinocchio pass and applies the law. Experiments only ever call
    :meth:`reset` and :meth:`step`. A controller belongs to the thread that
    steps it first after construction or :meth:`reset` (it keeps per-run state);
    a step from another thread raises
    :class:`~powercube_snac.exceptions.ConcurrentUseError` instead of mixing two
    runs. Every controller takes the same
    :meth:`step` path: one kernel call checks each input (a float64 vector of
    the right length with finite entries passes as is; anything else goes to
    the validators, which convert it or say what is wrong).

    Attributes:
        robot: The robot model the controller plans on.
        kernel: The hot-path backend (``powercube_snac.kernels``) of the input
            checks and, for the controllers that use it, of the law.
    """

    #: Name of the controller in reports and the registry ("snac", "minimum-norm", ...).
    name: ClassVar[str]
    #: The paper's setting of the controller's gains, what its ``paper`` rows run (K = 0.5,
    #: the quadratic SNAC's); empty for controllers whose gains are their cost's.
    paper_params: ClassVar[Mapping[str, float]] = {}
    #: The gains the tuning search tries on the position task (parameter -> values); empty: not tuned.
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {}
    #: The gains it tries on the pose task (the 6-D error weighs a radian as ``l`` metres, so the
    #: damping-like gains get their own ranges); empty: not tuned on the pose task.
    pose_tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {}
    #: Built with the cost's joint bounds (``lower``, ``upper``): the limit-aware controllers.
    keeps_joint_bounds: ClassVar[bool] = False
    #: Built with a cost that has a scene as ``clearance=cost``: the controllers that keep clear of it.
    keeps_clearance: ClassVar[bool] = False
    #: Learns from measured transitions: runs only in experiments that feed it measurements.
    learns_online: ClassVar[bool] = False
    #: A peer library's controller (Pink, mink): in a comparison by default only where the
    #: task asks for the peers (``Task.peers_by_default``).
    peer: ClassVar[bool] = False
    #: Its rows stand for the paper's method: the reports put the paper's figures beside them.
    reproduces_paper: ClassVar[bool] = False
    #: Built from trained critics (the SNAC family), not from gains.
    needs_critic: ClassVar[bool] = False
    #: The thread whose run holds the controller (``threading.get_ident()``), ``None``: free.
    _owner: int | None = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Make a subclass's :meth:`reset` free the controller, as the base's does."""
        super().__init_subclass__(**kwargs)
        if "reset" in cls.__dict__:
            cls.reset = _releasing(cls.__dict__["reset"])  # type: ignore[method-assign,assignment]

    def __init__(self, robot: Robot, *, kernel: str = "auto", task: str | Task = "position") -> None:
        """Attach the controller to a robot model.

        Args:
            robot: Robot model.
            kernel: Backend name: ``"auto"`` (the compiled one if built),
                ``"numpy"`` or ``"compiled"``.
            task: ``"position"`` (the tip position, 3-D, the default), ``"pose"``
                (position and orientation, 6-D, :class:`~powercube_snac.tasks.PoseTask`)
                or a :class:`~powercube_snac.tasks.Task`. Both kernels solve both; a
                task larger than the compiled kernel's laws take (6-D) runs in the
                numpy kernel (``"auto"`` picks it).

        Raises:
            UnknownNameError: ``kernel`` is not a backend name.
            KernelNotBuiltError: ``kernel="compiled"`` but the extension was not built.
            InvalidInputError: ``kernel="compiled"`` for a task larger than its laws take.
        """
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot must be a powercube_snac.Robot, got {type(robot).__name__}")
        self.robot = robot
        self.task = as_task(task)
        self.kernel = make_kernel(kernel, dim=self.task.dim)
        self._check = self.kernel.check_vector
        self._nq = robot.nq
        self._inputs = self.task.stepper(robot, self.kernel)

    # -- what the registry asks ----------------------------------------------------
    @classmethod
    def available(cls) -> bool:
        """Whether the controller's dependencies are installed (the peers' are optional)."""
        return True

    @classmethod
    def gains(cls, params: Mapping[str, float] | None = None) -> dict[str, float]:
        """:attr:`paper_params` updated by ``params``.

        Raises:
            InvalidInputError: ``params`` names a gain the controller does not have.
        """
        unknown = set(params or {}) - set(cls.paper_params)
        if unknown:
            raise InvalidInputError(
                f"{cls.name} has no gain(s) {sorted(unknown)}; it takes {sorted(cls.paper_params)}"
            )
        return {**cls.paper_params, **(params or {})}

    @classmethod
    def build(
        cls,
        robot: Robot,
        cost: Cost,
        *,
        task: str | Task = "position",
        critics: CriticSource | None = None,
        params: Mapping[str, float] | None = None,
    ) -> Controller:
        """The controller for ``robot`` under ``cost`` on ``task``: its paper setting updated by ``params``.

        ``critics`` serves the controllers that need a trained critic; the others
        ignore it. Limit-aware controllers get the cost's joint bounds, and the
        clearance-aware ones a cost with a scene as ``clearance=`` (its scene and criterion).

        Raises:
            InvalidInputError: A gain the controller does not have.
        """
        bounds: dict[str, Any] = (
            dict(zip(("lower", "upper"), cost.joint_bounds(robot))) if cls.keeps_joint_bounds else {}
        )
        if cls.keeps_clearance and cost.scene is not None:
            bounds["clearance"] = cost
        return cls(robot, task=task, **bounds, **cls.gains(params))  # type: ignore[arg-type]

    @classmethod
    def report_params(cls, cost: Cost, params: Mapping[str, float] | None = None) -> dict[str, Any]:
        """The gains a controller built by :meth:`build` runs with (for the report)."""
        return cls.gains(params)

    @classmethod
    def duplicate_of(cls, cost: Cost, critics: CriticSource | None) -> str | None:
        """Why its run under ``cost`` would repeat another controller's, else ``None``."""
        return None

    # -- the step -----------------------------------------------------------------
    def reset(self) -> None:
        """Forget what previous steps left behind (call before each new run).

        It also frees the controller: the next thread to step it takes it.

        Raises:
            ConcurrentUseError: Another thread holds the controller (its run is not done).
        """
        with _CLAIM:
            self._check_owner()
            self._owner = None

    def _check_owner(self) -> None:
        owner = self._owner
        if owner is not None and owner != threading.get_ident():
            raise ConcurrentUseError(repr(self))

    def __getstate__(self) -> dict[str, Any]:
        """Copy the controller free: a copy belongs to no thread yet."""
        state = dict(self.__dict__)
        state.pop("_owner", None)
        return state

    def claim(self) -> None:
        """Hold the controller for the calling thread's run (every :meth:`step` calls it).

        Raises:
            ConcurrentUseError: Another thread's run holds it (see :meth:`reset`).
        """
        if self._owner == threading.get_ident():
            return
        with _CLAIM:
            self._check_owner()
            self._owner = threading.get_ident()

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
        if self._owner != _thread_id():
            self.claim()
        configuration = self._check(q, self._nq)
        if configuration is None:
            configuration = self.robot.check_configuration(q)
        x, J, target = self._inputs(configuration, x_d)
        return self.control_law(configuration, x, J, target)

    def __repr__(self) -> str:
        """Show the controller and its robot."""
        task = "" if self.task == as_task() else f", task={self.task.name!r}"
        return f"{type(self).__name__}(robot={self.robot.name!r}{task})"

"""What training asks of a task: its targets, and ``(x, J, x_d)`` for a batch of episodes.

A training episode runs toward a *goal*; the loop stores goals in one array
per batch (``goal_shape`` per episode) and asks the space for the task value
``x``, its Jacobian ``J`` and the target value ``x_d`` at each step, so that
``e = x_d - x`` is the task error. Each task builds its own space
(:meth:`Task.training_space <powercube_snac.tasks.Task.training_space>`).
"""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING

import numpy as np

from ..kernels import Kernel
from ..kernels import numpy_ as numpy_kernel

if TYPE_CHECKING:
    from ..robots.robot import Robot
    from .task import Task


class TrainingSpace(abc.ABC):
    """A task as training sees it (see the module docstring).

    Attributes:
        task: The task.
        robot: The robot trained on.
        dim: m, the task's dimension.
        goal_shape: Shape of one episode's goal.
        learning_rate_scale: Factor on the default learning rate
            (``TrainingConfig.learning_rate=None``; an explicit rate is used as given).
        safeguard: Whether training clips its steps as the controller's limit
            safeguard does (``TrainingConfig.safeguard=None``; an explicit
            choice is used as given). Off: the paper's rule.
        kernel: The backend of the batched work (``powercube_snac.kernels``):
            the numpy kernel, until training sets its ``TrainingConfig.kernel``.
    """

    goal_shape: tuple[int, ...]
    learning_rate_scale: float = 1.0
    safeguard: bool = False

    def __init__(self, task: Task, robot: Robot) -> None:
        """Bind the task to the robot."""
        self.task, self.robot, self.dim = task, robot, task.dim
        self.kernel: Kernel = numpy_kernel.KERNEL

    def prepare(self, pool: np.ndarray) -> None:  # noqa: B027 - a hook: position targets need no pool
        """Take the run's start configurations ``(n, nq)`` (in the box), once, before the first pass."""

    @abc.abstractmethod
    def ball_targets(
        self,
        rng: np.random.Generator,
        n: int,
        lower: np.ndarray,
        upper: np.ndarray,
        centre: np.ndarray,
        radius: float,
    ) -> np.ndarray:
        """``n`` goals whose tip position lies in the box and in the ball ``||p - centre|| < radius``."""

    @abc.abstractmethod
    def held_out_targets(
        self,
        rng: np.random.Generator,
        n: int,
        lower: np.ndarray,
        upper: np.ndarray,
        joint_lower: np.ndarray,
        joint_upper: np.ndarray,
    ) -> np.ndarray:
        """``n`` goals of the fixed held-out set, drawn from ``rng``."""

    @abc.abstractmethod
    def kinematics_into(self, Q: np.ndarray, goals: np.ndarray, X: np.ndarray, J: np.ndarray) -> np.ndarray:
        """Fill ``X`` ``(n, m)`` and ``J`` ``(n, m, nq)`` at the checked ``Q``; return ``x_d`` ``(n, m)``."""

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The task Jacobian ``(m, nq)`` at one configuration (the Riccati start's linearisation)."""
        X, J = np.empty((1, self.dim)), np.empty((1, self.dim, self.robot.nq))
        self.kinematics_into(q[None], self.current_goals(q[None]), X, J)
        return J[0]

    @abc.abstractmethod
    def current_goals(self, Q: np.ndarray) -> np.ndarray:
        """The goals that ``Q`` reaches exactly (zero error), ``(n, *goal_shape)``."""

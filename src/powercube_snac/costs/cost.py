"""Base class of the integral costs J_c = 1/2 sum(e^T Q e + dtheta^T R dtheta), eq. (7).

A cost answers every question generic code asks of it: its joint bounds for a
robot, whether R is constant (and its value), the weights function on a
kernel, its state, its name and parameters, and a smooth model of sqrt(R) for
the optimum. The training loop, the controllers, the experiments and the
optimum never ask which cost they hold.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np

from ..exceptions import InvalidInputError

if TYPE_CHECKING:
    from ..kernels import Kernel
    from ..robots.robot import Robot
    from ..scenes import Scene

#: ``(q, state) -> (R diagonal, next state)``: R(theta) of one step, eq. (16) and the like.
WeightsFunction = Callable[[np.ndarray, Any], tuple[np.ndarray, Any]]


class InputWeights(NamedTuple):
    """Diagonal of R at one step, and the state the next step needs.

    Attributes:
        R: Diagonal of the input weight matrix, shape ``(..., nq)``.
        state: Cost state to pass to the next call (``None`` if stateless).
    """

    R: np.ndarray
    state: Any


class SmoothWeights(NamedTuple):
    """sqrt(R_k) along a path and its derivatives, for the optimum's Gauss-Newton solver.

    Attributes:
        sqrt_R: sqrt(R_k), ``(H, nq)``.
        d_this: d sqrt(R_k) / d theta_k, ``(H, nq)`` (diagonal).
        d_prev: d sqrt(R_k) / d theta_{k-1}, ``(H, nq)`` (diagonal).
    """

    sqrt_R: np.ndarray
    d_this: np.ndarray
    d_prev: np.ndarray


class Cost(abc.ABC):
    """An additional task written as the input weight R of a quadratic cost.

    ``Q = I`` (uniform convergence of the primary positioning task, Section
    V-B); subclasses choose ``R``, possibly depending on the configuration and
    on the previous step (explicit ``state``, never hidden in the object).

    Attributes:
        feedback_gain: The critic input is ``K e``; this is ``K`` (Section V-B2).
        nq: Number of joints.
        kernel_table: Read-only rows a kernel's weights helper reads, or ``None``
            when R is computed in Python (:meth:`weights_function`).
    """

    #: Report name ("quadratic", "joint-limit", ...), the key of the cost registry.
    name: ClassVar[str]
    #: Infinite at its joint bounds: starts, runs and the optimum keep strictly inside them,
    #: and limit-aware controllers guard them.
    bounded: ClassVar[bool] = False
    #: R_k depends on the previous step (a switching rule such as eq. 16).
    switching: ClassVar[bool] = False
    #: Built only with a scene (``make_cost(robot, name, scene=...)``): not in a scene-free run's defaults.
    needs_scene: ClassVar[bool] = False

    kernel_table: np.ndarray | None = None
    #: The obstacles (and self-collision) the cost keeps the arm clear of; ``None``: a scene-free cost.
    scene: Scene | None = None
    #: R depends on the direction of the step being taken (see :meth:`step_weights`).
    needs_direction: bool = False

    def __init__(self, nq: int, feedback_gain: float) -> None:
        """Initialise the common attributes.

        Args:
            nq: Number of joints.
            feedback_gain: K, in (0, 1].
        """
        if not 0.0 < feedback_gain <= 1.0:
            raise InvalidInputError(f"feedback gain K must be in (0, 1], got {feedback_gain}")
        self.nq = int(nq)
        self.feedback_gain = float(feedback_gain)

    # -- construction -------------------------------------------------------------
    @classmethod
    def for_robot(cls, robot: Robot, **params: Any) -> Cost:
        """The cost for ``robot`` with the given parameters (the others at the paper's values)."""
        return cls(robot.nq, **params)

    @classmethod
    def from_params(cls, nq: int, params: dict[str, Any]) -> Cost:
        """Rebuild a cost saved with :meth:`params` (stored with a trained critic)."""
        return cls(nq, **params)

    @abc.abstractmethod
    def params(self) -> dict[str, Any]:
        """Parameters that rebuild this cost (saved with a trained critic)."""

    # -- what generic code asks ---------------------------------------------------
    def joint_bounds(self, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
        """Joint bounds [rad] that starts respect and violations count under this cost.

        The robot's limits unless the cost has bounds of its own.
        """
        return np.asarray(robot.lower), np.asarray(robot.upper)

    def admissible(self, robot: Robot, Q: np.ndarray) -> np.ndarray:
        """Which configurations ``Q`` ``(n, nq)`` a run or a training episode may start from, ``(n,)`` bool.

        Inside the cost's joint bounds (where every sampled start already is); a
        cost with a scene also asks for clearance.
        """
        lower, upper = self.joint_bounds(robot)
        return np.all((Q >= lower) & (Q <= upper), axis=-1)

    def gradient(self, q: np.ndarray) -> np.ndarray:
        """dH/dtheta of the cost's criterion H(theta), shape of ``q`` (what a nullspace method descends).

        Raises:
            InvalidInputError: The cost has no criterion (R is not built from one).
        """
        raise InvalidInputError(
            f"the {self.name!r} cost has no criterion H(theta) to descend; "
            "use the joint-limit or the clearance cost"
        )

    def in_scene(self, scene: Scene) -> Cost:
        """The same cost among ``scene``'s obstacles; a scene-free cost is itself in any scene."""
        return self

    def scene_free(self) -> Cost:
        """The cost with its scene left out: the one whose critic this cost's SNAC runs.

        A critic sees the tip and the error, never the obstacles, so a critic
        trained without them serves a cost with them, R(theta) taken from this
        cost. Itself for a scene-free cost.
        """
        return self

    @property
    def constant_R(self) -> np.ndarray | None:
        """R's diagonal if it is the same at every step, else ``None``."""
        return None

    def initial_state(self, batch: tuple[int, ...] = ()) -> Any:
        """State before the first step of a run (``batch`` leading axes)."""
        return None

    @abc.abstractmethod
    def input_weights(self, q: np.ndarray, state: Any) -> InputWeights:
        """Diagonal of R at configuration(s) ``q`` of shape ``(..., nq)``.

        Args:
            q: Configuration(s) [rad].
            state: What the previous call returned (or :meth:`initial_state`).

        Returns:
            R's diagonal and the state for the next step.
        """

    def step_weights(self, q: np.ndarray, state: Any, direction: np.ndarray) -> InputWeights:
        """R for a step along ``direction`` (for eq. 13: J^T lambda_hat, whose signs R > 0 keeps).

        By default :meth:`input_weights`, which ignores the direction; a cost
        with :attr:`needs_direction` uses it.
        """
        return self.input_weights(q, state)

    def weights_function(self, kernel: Kernel) -> WeightsFunction:
        """R(theta) of one configuration through ``kernel`` (the hot path of a controller).

        By default :meth:`input_weights` itself; a cost with a kernel helper
        returns that helper bound to its :attr:`kernel_table`.
        """
        return self.input_weights

    def stage_cost(self, e: np.ndarray, dq: np.ndarray, R: np.ndarray) -> float:
        """One term 1/2 (e^T Q e + dtheta^T R dtheta) with Q = I."""
        return 0.5 * float(e @ e + dq @ (R * dq))

    def trajectory_cost(self, q: np.ndarray, e: np.ndarray, dq: np.ndarray) -> float:
        """Integral cost of a run: 1/2 sum_k (e_k^T e_k + dq_k^T R(q_k) dq_k).

        Args:
            q: Configurations q_0..q_{T-1} at which the inputs were applied, ``(T, nq)``.
            e: Errors e_0..e_{T-1} [m], ``(T, 3)``.
            dq: Inputs dtheta_0..dtheta_{T-1} [rad], ``(T, nq)``.

        Returns:
            The cost; ``inf`` where R is infinite (a joint-limit cost past a limit).
        """
        state = self.initial_state()
        total = 0.0
        for q_k, e_k, dq_k in zip(q, e, dq):
            R, state = self.input_weights(q_k, state)
            total += self.stage_cost(e_k, dq_k, R)
        return total

    # -- what the optimum asks ----------------------------------------------------
    def switching_pattern(self, Q: np.ndarray) -> np.ndarray | None:
        """Where a switching rule raises R_k on theta_0..theta_{H-1}, ``(H, nq)`` bool; ``None``: no rule."""
        return None

    def smooth_weights(self, Q: np.ndarray, switch: float | str) -> SmoothWeights:
        """A differentiable model of sqrt(R_k) at the configurations ``Q`` = theta_0..theta_{H-1}.

        Args:
            Q: Where the steps are applied, inside the problem's box [rad], ``(H, nq)``.
            switch: For a switching cost, how R_k (k >= 1) is modelled (see
                :mod:`powercube_snac.optimal.problem`); others ignore it.

        Raises:
            InvalidInputError: The cost has neither a constant R nor a model.
        """
        R = self.constant_R
        if R is None:
            raise InvalidInputError(
                f"the {self.name!r} cost has no smooth model of R for the optimum; implement "
                "Cost.smooth_weights for it"
            )
        H = len(Q)
        zeros = np.zeros((H, self.nq))
        return SmoothWeights(np.broadcast_to(np.sqrt(R), (H, self.nq)).copy(), zeros, zeros.copy())

"""Base class of the integral costs J_c = 1/2 sum(e^T Q e + dtheta^T R dtheta), eq. (7)."""

from __future__ import annotations

import abc
from typing import Any, ClassVar, NamedTuple

import numpy as np


class InputWeights(NamedTuple):
    """Diagonal of R at one step, and the state the next step needs.

    Attributes:
        R: Diagonal of the input weight matrix, shape ``(..., nq)``.
        state: Cost state to pass to the next call (``None`` if stateless).
    """

    R: np.ndarray
    state: Any


class Cost(abc.ABC):
    """An additional task written as the input weight R of a quadratic cost.

    ``Q = I`` (uniform convergence of the primary positioning task, Section
    V-B); subclasses choose ``R``, possibly depending on the configuration and
    on the previous step (explicit ``state``, never hidden in the object).

    Attributes:
        feedback_gain: The critic input is ``K e``; this is ``K`` (Section V-B2).
        nq: Number of joints.
    """

    name: ClassVar[str]

    def __init__(self, nq: int, feedback_gain: float) -> None:
        """Initialise the common attributes.

        Args:
            nq: Number of joints.
            feedback_gain: K, in (0, 1].
        """
        from ..exceptions import InvalidInputError

        if not 0.0 < feedback_gain <= 1.0:
            raise InvalidInputError(f"feedback gain K must be in (0, 1], got {feedback_gain}")
        self.nq = int(nq)
        self.feedback_gain = float(feedback_gain)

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

    @abc.abstractmethod
    def params(self) -> dict[str, Any]:
        """Parameters that rebuild this cost (saved with a trained critic)."""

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

"""``snac-online``: a SNAC whose critic keeps learning from measured transitions.

Section VII-A of the paper ends: "This performance can be further improved by
updating the critic in real time." This controller does that. It plans like
:class:`SNAC` (eq. 13) and remembers the critic evaluation behind its latest
step; when the experiment reports where the tip was *measured* after that step
was applied (:meth:`OnlineSNAC.observe`), it forms the costate target of
eq. (9) from the measurement,

    lambda_d(k+1) = Q e(k+1) + lambda_hat(k+2),   e(k+1) = x_d - x_measured,

with lambda_hat(k+2) the critic at (x_measured, K e(k+1)) and Q = I, and takes
one normalised gradient step (NLMS) of the firing W_i toward it with
:meth:`FuzzyCritic.update`. ``x_d`` is the target the controller pursues from
the measured state on, so e(k+1) is the error it will actually act on next.

The critic is a private copy: the shipped (or passed) critic is never changed.
With the joint-limit cost the :class:`LimitSafeguard` of :class:`SNAC` stays in
place. Nothing here is random: the same measurements give the same weights.

Why NLMS and not the training's plain gradient: with errors of a few
millimetres the plain step 0.2 / K^2 moves lambda_hat by about 1e-5 of the
residual per update, so a 126-instant run would learn nothing. The normalised
step ``learning_rate / (sum_r w_r^2 max(||K e||, K error_floor)^2)`` removes the
share ``learning_rate`` of the residual at the sample itself; the floor keeps
errors smaller than the measurement noise from producing huge steps. An update
that would leave a W_i without a positive definite symmetric part is refused
(:meth:`OnlineSNAC.observe` says why).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Protocol, runtime_checkable

import numpy as np

from ..controller import Controller, CriticSource
from ..costs import Cost
from ..critic import FuzzyCritic
from ..critics import Critic
from ..exceptions import InvalidInputError
from ..robots.robot import Robot
from ..tasks import Task
from ..validation import as_vector
from .snac import SNAC

#: NLMS share of the residual removed per update (averages the noise over ~10 instants).
DEFAULT_LEARNING_RATE = 0.1
#: Error below which the NLMS normaliser stops shrinking [m] (about the default rig's noise).
DEFAULT_ERROR_FLOOR = 5e-3


@runtime_checkable
class OnlineLearner(Protocol):
    """A controller that learns from where the tip was measured after its last step."""

    def observe(self, x_measured: np.ndarray, x_d: np.ndarray) -> float | None:
        """Learn from the measured tip position ``x_measured`` [m], pursuing ``x_d`` [m] next."""


class OnlineSNAC(SNAC):
    """SNAC with online critic adaptation from measured transitions (eq. 9).

    Attributes:
        critic: The private, adapting copy of the critic.
        learning_rate: NLMS share of the residual removed per update, in (0, 1].
        error_floor: Floor of ||e|| in the NLMS normaliser [m].
        updates: Critic updates so far.
        rejected: Updates refused because a W_i would have lost its positive
            definite symmetric part (see :meth:`observe`).
        residuals: Relative residual ||lambda_d - lambda_hat|| / ||lambda_d|| of each update.
    """

    name = "snac-online"
    learns_online = True
    reproduces_paper = False

    #: The private copy it adapts: a zone critic (the only kind eq. (9) updates).
    critic: FuzzyCritic

    def __init__(
        self,
        robot: Robot,
        critic: Critic,
        cost: Cost | None = None,
        *,
        learning_rate: float = DEFAULT_LEARNING_RATE,
        error_floor: float = DEFAULT_ERROR_FLOOR,
        safeguard: bool = True,
        overshoot_guard: bool = False,
    ) -> None:
        """Create the controller on a copy of ``critic``.

        Args:
            robot: Robot model to plan on (the critic's robot).
            critic: Trained critic; it is copied, never changed.
            cost: Cost weighing the step; the critic's by default.
            learning_rate: NLMS share of the residual removed per update, in (0, 1].
            error_floor: Floor of ||e|| in the normaliser [m], positive.
            safeguard: Keep the joint-limit safeguard (see :class:`SNAC`).
            overshoot_guard: Shorten overshooting steps (see :class:`SNAC`), without
                its descent fallback.

        Raises:
            TaskMismatchError: A pose critic: the updates learn from measured
                tip positions, so the critic must be a position critic.
            InvalidInputError: A fitted critic (the rpc critic), which eq. (9) does not update.
        """
        if not critic.trainable:
            raise InvalidInputError(
                "an online SNAC updates its critic by eq. (9), and a fitted (rpc) critic is not "
                "trained that way; give it a zone critic (ps.train(..., critic='zone'))"
            )
        critic.check_task(
            "position", source="an online SNAC's critic (it learns from measured tip positions)"
        )
        if not (math.isfinite(learning_rate) and 0.0 < learning_rate <= 1.0):
            raise InvalidInputError(f"learning_rate must be in (0, 1], got {learning_rate}")
        if not (math.isfinite(error_floor) and error_floor > 0.0):
            raise InvalidInputError(f"error_floor must be positive [m], got {error_floor}")
        self._pending: tuple[np.ndarray, np.ndarray] | None = None
        # No descent fallback: a step of the critic's that does not reduce the error is what
        # the next measurement teaches it to fix (with the fallback its laps improve less).
        super().__init__(
            robot,
            copy.deepcopy(critic),
            cost,
            safeguard=safeguard,
            overshoot_guard=overshoot_guard,
            descent_fallback=False,
        )
        self.learning_rate = float(learning_rate)
        self.error_floor = float(error_floor)
        self.updates = 0
        self.rejected = 0
        self.residuals: list[float] = []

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
        """The online version of the critics' SNAC: it learns on a copy, the source is never changed."""
        return cls.from_snac(cls.trained(cost, task, critics, params))

    @classmethod
    def from_snac(cls, snac: SNAC, **kwargs: float) -> OnlineSNAC:
        """The online version of a SNAC controller (same robot, cost and critic, copied)."""
        return cls(
            snac.robot,
            snac.critic,
            snac.cost,
            safeguard=snac.safeguard is not None,
            overshoot_guard=snac.overshoot_guard,
            **kwargs,
        )

    def reset(self) -> None:
        """Forget the last step (the learned weights stay: they are the point)."""
        super().reset()
        self._pending = None

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta of eq. (13); remembers the critic input (x_c, e) for :meth:`observe`."""
        dq = super().control_law(q, x, J, x_d)
        self._pending = (np.array(x, dtype=float), np.array(x_d - x, dtype=float))
        return dq

    def observe(self, x_measured: np.ndarray, x_d: np.ndarray) -> float | None:
        """One eq. (9) update from the tip measured after the last step was applied.

        The update is refused (and counted in :attr:`rejected`) if it would
        leave a firing W_i whose symmetric part is not positive definite. On
        the linearised problem the critic of eq. (10) is
        W = (I + P B R^-1 B^T)^-1 P = (P^-1 + J R^-1 J^T)^-1, symmetric positive
        definite, so e^T lambda_hat > 0: the predicted costate never points
        against the error; every shipped W_i has a positive definite symmetric
        part too. A W_i without one can turn lambda_hat against the error, and
        the per-instant iteration on the model then stalls in its zone (seen
        in the second lap of the joint-limit run before this check).

        Args:
            x_measured: Measured tip position x_c(k+1) [m].
            x_d: Target pursued from there [m]; e(k+1) = x_d - x_measured.

        Returns:
            The relative residual before the update, or ``None`` when no step
            was taken since the last observation (nothing to learn from).

        Raises:
            ConcurrentUseError: Another thread's run holds the controller.
        """
        self.claim()
        x_next = as_vector(x_measured, 3, "measured tip position", finite_norm=True)
        e_next = as_vector(x_d, 3, "target x_d", finite_norm=True) - x_next
        if self._pending is None:
            return None
        x, e = self._pending
        self._pending = None
        critic = self.critic
        firing = critic.firing(x[None])
        lam = critic.costate_from_firing(firing, e[None])
        lam_d = e_next + critic.costate(x_next[None], e_next[None])  # eq. (9), A = I, Q = I
        residual = lam_d - lam
        size = critic.feedback_gain * max(float(np.linalg.norm(e)), self.error_floor)
        step = self.learning_rate / (float(np.sum(firing.weights**2)) * size * size)
        relative = float(np.linalg.norm(residual) / max(float(np.linalg.norm(lam_d)), 1e-300))
        self.residuals.append(relative)
        if not _stays_monotone(critic, firing.zones[0], firing.weights[0], step * np.outer(residual[0], e)):
            self.rejected += 1
            return relative
        critic.update(firing, e[None], residual, np.array([step]))
        self.updates += 1
        return relative


def _stays_monotone(critic: FuzzyCritic, zones: np.ndarray, weights: np.ndarray, change: np.ndarray) -> bool:
    """Whether every firing W_i keeps a positive definite symmetric part after the update.

    ``change`` is ``step * residual (e)^T``; zone r moves by ``w_r K change``
    (the gradient of :meth:`FuzzyCritic.update`).
    """
    W = critic.flat_weights[zones] + (critic.feedback_gain * weights)[:, None, None] * change
    return bool(np.all(np.linalg.eigvalsh(W + np.swapaxes(W, 1, 2)) > 0.0))

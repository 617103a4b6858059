"""What a training run is given and what it reports (Section V-C)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .. import paper
from ..exceptions import InvalidInputError, UnknownNameError
from ..kernels import KERNEL_NAMES
from ..validation import is_real_number

#: Learning rate of the effective gain K W; the step on W is this / K^2.
GAIN_LEARNING_RATE = 0.2
#: Where the Riccati start may linearise (``TrainingConfig.linearisation``).
LINEARISATIONS = ("nearest", "mid-range")


@dataclass(frozen=True)
class TrainingConfig:
    """Every setting of a training run (saved with the critic).

    Attributes:
        targets: Total random targets (the paper: 500 000).
        seed: Seed of every random draw.
        learning_rate: Gradient step on W; ``None`` (default) takes
            ``GAIN_LEARNING_RATE / K^2``, so the effective costate gain K W learns
            at the same rate whatever K (0.8 for the quadratic cost, 20 for the
            joint-limit cost), times the task's ``learning_rate_scale`` (1/8 for
            the pose task, :mod:`powercube_snac.tasks.pose_space`). The paper's
            0.01 moves the weights little in metres (see docs/training.md).
        normalized: Divide each sample's step by ||d lambda_hat / d W||^2
            (normalised LMS), which makes the step independent of the error's
            size in metres. ``False`` is the plain gradient of the paper.
        epsilon_e: Episode accuracy [m]: a bound on ||e||, the 6-D error's norm
            for the pose task (orientation counted as l * theta).
        n_max: Step cap of an episode.
        zones: Number of target balls S_i (the last covers the whole box).
        targets_per_pass: N_D, targets per pass over a ball.
        epsilon_lambda: Relative residual below which training moves to the next ball.
        batch: Episodes advanced in lock step.
        pool: Random start configurations drawn once (starts are picked from them).
        held_out: Size of the fixed held-out set the report measures.
        linearisation: Where the Riccati start (eq. 10) linearises: ``"nearest"``,
            the IK solution from the pool start nearest the box centre (the
            first found), or ``"mid-range"``, of the solutions from the 16
            nearest starts the one with the smallest total input weight sum(R),
            i.e. the farthest from the cost's joint bounds.
        safeguard: Clip training steps as the controller's ``LimitSafeguard``
            does (half the remaining way to a bound, 1 mrad margin), under a
            cost with joint bounds, in training and in the held-out residual.
            ``None`` (default): the task's choice, off for the position task
            (the paper's rule), on for the pose task
            (:mod:`powercube_snac.tasks.pose_space` says why).
        kernel: The backend of the batched work (``powercube_snac.kernels``): the
            critic's firing, costate and update and the task's inputs (the pose
            task's after its Pinocchio pass). ``"auto"`` (the compiled one if built),
            ``"numpy"`` or ``"compiled"``; both give the same critic (bit for bit
            on the machines measured, to rounding in any case).
    """

    targets: int = paper.TRAINING_TARGETS
    seed: int = 0
    learning_rate: float | None = None
    normalized: bool = False
    epsilon_e: float = paper.EPSILON_E
    n_max: int = paper.N_MAX
    zones: int = 5
    targets_per_pass: int = 2000
    epsilon_lambda: float = 0.3
    batch: int = 256
    pool: int = 50_000
    held_out: int = 2000
    linearisation: str = "nearest"
    safeguard: bool | None = None
    kernel: str = "auto"

    def check(self) -> None:
        """Raise :class:`InvalidInputError` for unusable settings (:class:`UnknownNameError` for a kernel)."""
        if self.kernel not in KERNEL_NAMES:
            raise UnknownNameError("kernel", self.kernel, KERNEL_NAMES)
        if self.linearisation not in LINEARISATIONS:
            raise InvalidInputError(
                f"linearisation must be one of {', '.join(LINEARISATIONS)}, got {self.linearisation!r}"
            )
        for name in ("targets", "n_max", "zones", "targets_per_pass", "batch", "pool", "held_out"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise InvalidInputError(f"{name} must be a positive integer, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidInputError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.safeguard is not None and not isinstance(self.safeguard, (bool, np.bool_)):
            raise InvalidInputError(f"safeguard must be True, False or None, got {self.safeguard!r}")
        if self.learning_rate is not None and not is_real_number(self.learning_rate):
            raise InvalidInputError(f"learning_rate must be a number, got {self.learning_rate!r}")
        if self.learning_rate is not None and not self.learning_rate > 0.0:
            raise InvalidInputError(f"learning_rate must be positive, got {self.learning_rate}")
        if not (is_real_number(self.epsilon_e) and is_real_number(self.epsilon_lambda)) or not (
            self.epsilon_e > 0.0 and self.epsilon_lambda > 0.0
        ):
            raise InvalidInputError("epsilon_e and epsilon_lambda must be positive")

    def step_size(self, feedback_gain: float) -> float:
        """The learning rate on W for a critic with gain K (see ``learning_rate``)."""
        if self.learning_rate is not None:
            return self.learning_rate
        return GAIN_LEARNING_RATE / feedback_gain**2


@dataclass(frozen=True)
class TrainingReport:
    """What a training run did and how well.

    Attributes:
        config: The settings.
        residual_before: Relative costate residual of the Riccati-initialised
            critic on the held-out set.
        residual_after: The same for the trained critic.
        episodes: Targets trained on.
        steps: Closed-loop steps (weight updates) taken.
        reached: Share of episodes that reached epsilon_e.
        seconds: Wall time [s].
        learning_rate: The step on W actually used.
        passes: Per pass: ball radius [m], targets, residual, reached share.
        outside_bounds: Share of steps that ended with a joint at or past the cost's
            joint bounds (theta_4's (-1.25, 1.25) for the paper's joint-limit cost).
        held_out_start_error: Median ||e|| at the held-out episodes' starts [m]
            (the 6-D norm for the pose task); ``NaN`` in reports saved before it.
        held_out_error_before: Median ||e|| where the Riccati-initialised
            critic's held-out episodes ended (epsilon_e or n_max steps).
        held_out_error_after: The same for the trained critic. The relative
            residual alone can mislead: a critic whose weights run away meets
            lambda_d = e + lambda_hat(e) ever better while the arm stalls.
    """

    config: TrainingConfig
    residual_before: float
    residual_after: float
    episodes: int
    steps: int
    reached: float
    seconds: float
    learning_rate: float
    passes: list[dict[str, float]] = field(default_factory=list)
    outside_bounds: float = 0.0
    held_out_start_error: float = float("nan")
    held_out_error_before: float = float("nan")
    held_out_error_after: float = float("nan")

    def to_json(self) -> dict[str, Any]:
        """The report as plain JSON types."""
        out = asdict(self)
        out["config"] = asdict(self.config)
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> TrainingReport:
        """Rebuild a report saved with :meth:`to_json`."""
        return cls(**{**data, "config": TrainingConfig(**data["config"])})

"""Typed records of experiment runs and their metrics (SPEC section 8)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """One closed-loop run, step by step.

    Attributes:
        q: Configurations theta_0..theta_T [rad], ``(T+1, nq)``.
        x: Tip positions [m], ``(T+1, 3)``.
        x_d: Desired tip positions at those instants [m], ``(T+1, 3)``.
        dq: Applied joint increments dtheta_0..dtheta_{T-1} [rad], ``(T, nq)``.
        step_us: Wall time of every controller call [us].
        cost: Integral cost 1/2 sum(e^T Q e + dtheta^T R dtheta) of the run.
        iterations: Controller iterations per instant (ellipse), else ``None``.
        failure: Why the run stopped early (solver failure, non-finite step), else ``None``.
    """

    q: np.ndarray
    x: np.ndarray
    x_d: np.ndarray
    dq: np.ndarray
    step_us: np.ndarray
    cost: float
    iterations: np.ndarray | None = None
    failure: str | None = None

    @property
    def e(self) -> np.ndarray:
        """Errors e_k = x_d - x_c [m], ``(T+1, 3)``."""
        return self.x_d - self.x

    @property
    def error_norm(self) -> np.ndarray:
        """||e_k|| [m], ``(T+1,)``."""
        return np.linalg.norm(self.e, axis=1)

    def first_step_below(self, tolerance: float) -> int | None:
        """Steps taken until ||e|| < ``tolerance`` [m] (``None`` if never)."""
        below = np.flatnonzero(self.error_norm < tolerance)
        return int(below[0]) if below.size else None


#: JSON names of :class:`Metrics` fields where they are not valid identifiers.
_JSON_NAMES = {
    "steps_to_accuracy_median": "steps_to_0.1mm_median",
    "steps_to_accuracy_max": "steps_to_0.1mm_max",
}


@dataclass(frozen=True)
class Metrics:
    """The SPEC section 8 metrics of one experiment x cost x controller.

    Fields that do not apply to the experiment are ``None``; so are infinite
    values (a run that never reached 0.1 mm, a joint-limit cost past a limit),
    which the ``notes`` then explain.

    The ``cost_ratio_*`` fields compare each run's integral cost with the
    ``optimal`` reference of the same start and target (mean, median, worst and best
    over the runs with a finite cost; :mod:`powercube_snac.optimal`), and
    ``integral_cost_lower_bound`` is the mean lower bound on the optimum where
    the reference is only an upper bound (joint-limit cost).
    """

    steps_to_accuracy_median: float | None = None
    steps_to_accuracy_max: float | None = None
    error_after_10_steps_mm_median: float | None = None
    success_rate: float | None = None
    tracking_error_mm_max: float | None = None
    tracking_error_mm_rms: float | None = None
    iterations_per_instant_mean: float | None = None
    joint_min_rad: list[float] = field(default_factory=list)
    joint_max_rad: list[float] = field(default_factory=list)
    limit_violations: int = 0
    integral_cost: float | None = None
    step_us_median: float | None = None
    runs: int = 0
    steps_budget: int | None = None
    error_after_20_steps_mm_median: float | None = None
    integral_cost_finite_runs: int = 0
    safeguard_activations: int = 0
    critic_clamped_steps: int = 0
    cost_ratio_to_optimal_mean: float | None = None
    cost_ratio_to_optimal_median: float | None = None
    cost_ratio_to_optimal_max: float | None = None
    cost_ratio_to_optimal_min: float | None = None
    cost_ratio_to_lower_bound_mean: float | None = None
    integral_cost_lower_bound: float | None = None
    iterations_per_instant_max: int | None = None
    paths: int | None = None
    paths_within_12mm: float | None = None
    path_max_error_mm: dict[str, float] | None = None
    path_rms_error_mm: dict[str, float] | None = None
    instants_error_grew: int | None = None
    paths_error_grew: int | None = None
    notes: list[str] = field(default_factory=list)
    #: Positioning runs per status ("reached", "out of reach", ...; see ``experiments.status``).
    run_statuses: dict[str, int] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The metrics as SPEC section 8 names them (finite numbers or null)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                value = None
            out[_JSON_NAMES.get(f.name, f.name)] = value
        return out


@dataclass(frozen=True)
class ExperimentResult:
    """All runs of one experiment with one controller under one cost.

    Attributes:
        experiment: ``"fixed-target"``, ``"random-targets"``, ``"ellipse"``, ...
        cost: Cost name.
        controller: Controller name.
        trajectories: The runs.
        metrics: Their metrics.
    """

    experiment: str
    cost: str
    controller: str
    trajectories: tuple[Trajectory, ...]
    metrics: Metrics

    def to_json(self) -> dict[str, Any]:
        """One row of the ``results`` list of the compare JSON."""
        return {
            "experiment": self.experiment,
            "cost": self.cost,
            "controller": self.controller,
            "metrics": self.metrics.to_json(),
        }


def finite_or_none(value: float) -> float | None:
    """``value`` as a float, or ``None`` if it is infinite or NaN."""
    value = float(value)
    return value if math.isfinite(value) else None

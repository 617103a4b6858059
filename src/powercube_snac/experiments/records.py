"""Typed records of experiment runs and their metrics (SPEC section 8)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..tasks import Task, as_task


@dataclass(frozen=True)
class Trajectory:
    """One closed-loop run, step by step.

    Attributes:
        q: Configurations theta_0..theta_T [rad], ``(T+1, nq)``.
        x: Tip positions [m], ``(T+1, 3)``.
        x_d: Desired tip positions at those instants [m], ``(T+1, 3)``.
        dq: Realised joint increments theta_{k+1} - theta_k [rad], ``(T, nq)``: the step
            the arm made after the plant stopped it at its hardware limits.
        step_us: Wall time of every controller call [us].
        cost: Integral cost 1/2 sum(e^T Q e + dtheta^T R dtheta) of the run, charged for the
            realised steps ``dq`` (one accounting for every controller and the optimum).
        iterations: Controller iterations per instant (ellipse), else ``None``.
        failure: Why the run stopped early (solver failure, non-finite step), else ``None``.
        dq_commanded: The steps the controller asked for, where they can differ from ``dq``
            (positioning runs), else ``None``.
        commanded_cost: The integral cost charged for ``dq_commanded`` instead (reported
            beside ``cost``, labelled), else ``None``.
        orientation_error: ||log3(R_d R^T)|| [rad] at every instant, ``(T+1,)``, for runs of
            the pose task; ``None`` for the position task (``x``, ``x_d`` and ``e`` are the
            tip position's in both).
        target: The task target of a positioning run where it is more than ``x_d[0]``
            (the 4 x 4 transform of a pose run), else ``None``.
    """

    q: np.ndarray
    x: np.ndarray
    x_d: np.ndarray
    dq: np.ndarray
    step_us: np.ndarray
    cost: float
    iterations: np.ndarray | None = None
    failure: str | None = None
    dq_commanded: np.ndarray | None = None
    commanded_cost: float | None = None
    orientation_error: np.ndarray | None = None
    target: Any = None

    @property
    def task_target(self) -> Any:
        """The target the run steered to: ``target``, or the tip target ``x_d[0]`` [m]."""
        return self.x_d[0] if self.target is None else self.target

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

    def first_step_within(self, tolerance: float, orientation_tolerance: float) -> int | None:
        """Steps taken until ||e|| < ``tolerance`` [m] and the orientation error < ``orientation_tolerance``.

        [rad]; without orientation errors (position runs) as :meth:`first_step_below`.
        """
        inside = self.error_norm < tolerance
        if self.orientation_error is not None:
            inside &= self.orientation_error < orientation_tolerance
        below = np.flatnonzero(inside)
        return int(below[0]) if below.size else None


#: JSON names of :class:`Metrics` fields where they are not valid identifiers.
_JSON_NAMES = {
    "steps_to_accuracy_median": "steps_to_0.1mm_median",
    "steps_to_accuracy_max": "steps_to_0.1mm_max",
    "steps_to_pose_tolerance_median": "steps_to_0.1mm_0.1mrad_median",
    "steps_to_pose_tolerance_max": "steps_to_0.1mm_0.1mrad_max",
}

#: Fields of the pose experiments, in the JSON of rows that set any (position rows stay as they were).
_POSE_FIELDS = frozenset(
    {
        "steps_to_pose_tolerance_median",
        "steps_to_pose_tolerance_max",
        "position_error_after_30_steps_mm_median",
        "position_error_after_30_steps_mm_max",
        "position_error_after_60_steps_mm_median",
        "position_error_after_60_steps_mm_max",
        "orientation_error_after_30_steps_mrad_median",
        "orientation_error_after_30_steps_mrad_max",
        "orientation_error_after_60_steps_mrad_median",
        "orientation_error_after_60_steps_mrad_max",
        "tracking_orientation_error_mrad_max",
        "tracking_orientation_error_mrad_rms",
    }
)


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

    ``integral_cost`` charges the realised steps theta_{k+1} - theta_k (after the
    plant's clip to the hardware limits), as the optimum is charged;
    ``integral_cost_commanded`` charges the commanded steps instead, where they
    differ (positioning runs), and is reported beside it, labelled.

    The ``*_median`` and ``*_worst`` fields (``ellipse-starts``) give, over the
    seeded starts, the median and the worst (largest) of each start's max and
    rms tracking error [mm], mean iterations per instant, violating instants and
    integral cost; ``starts_with_violations`` counts starts that left the bounds.

    Pose experiments (:mod:`.pose`) add the median and max over the runs of the
    position [mm] and orientation [mrad] errors after 30 and 60 steps, the steps
    until both are below 0.1 mm and 0.1 mrad (``success_rate`` is then the share
    of runs that got there), and the max and rms orientation tracking error [mrad].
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
    integral_cost_commanded: float | None = None
    tracking_error_mm_max_median: float | None = None
    tracking_error_mm_max_worst: float | None = None
    tracking_error_mm_rms_median: float | None = None
    tracking_error_mm_rms_worst: float | None = None
    iterations_per_instant_median: float | None = None
    iterations_per_instant_worst: float | None = None
    limit_violations_median: float | None = None
    limit_violations_worst: float | None = None
    integral_cost_median: float | None = None
    integral_cost_worst: float | None = None
    starts_with_violations: int | None = None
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
    steps_to_pose_tolerance_median: float | None = None
    steps_to_pose_tolerance_max: float | None = None
    position_error_after_30_steps_mm_median: float | None = None
    position_error_after_30_steps_mm_max: float | None = None
    position_error_after_60_steps_mm_median: float | None = None
    position_error_after_60_steps_mm_max: float | None = None
    orientation_error_after_30_steps_mrad_median: float | None = None
    orientation_error_after_30_steps_mrad_max: float | None = None
    orientation_error_after_60_steps_mrad_median: float | None = None
    orientation_error_after_60_steps_mrad_max: float | None = None
    tracking_orientation_error_mrad_max: float | None = None
    tracking_orientation_error_mrad_rms: float | None = None

    def to_json(self) -> dict[str, Any]:
        """The metrics as SPEC section 8 names them (finite numbers or null)."""
        out: dict[str, Any] = {}
        pose = any(getattr(self, name) is not None for name in _POSE_FIELDS)
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                value = None
            if f.name in _POSE_FIELDS and not pose:
                continue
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
        settings: ``"paper"`` (the paper's gains), ``"tuned"`` (gains from the tuning
            search of :mod:`powercube_snac.comparison.tuning`), or ``None`` (the
            optimal reference, which has no gains).
        params: The gains the controller ran with.
        task: The task the controller solved (:mod:`powercube_snac.tasks`).
    """

    experiment: str
    cost: str
    controller: str
    trajectories: tuple[Trajectory, ...]
    metrics: Metrics
    settings: str | None = "paper"
    params: dict[str, Any] = field(default_factory=dict)
    task: Task = field(default_factory=as_task)

    @property
    def label(self) -> str:
        """The row's name in tables: the controller, ``[tuned]`` appended for tuned gains."""
        return self.controller if self.settings != "tuned" else f"{self.controller} [tuned]"

    def to_json(self) -> dict[str, Any]:
        """One row of the ``results`` list of the compare JSON."""
        row: dict[str, Any] = {
            "experiment": self.experiment,
            "cost": self.cost,
            "controller": self.controller,
            "task": self.task.name,
            "metrics": self.metrics.to_json(),
        }
        task_params = {k: v for k, v in self.task.params().items() if k != "name"}
        if task_params:
            row["task_params"] = task_params
        if self.settings is not None:
            row["settings"] = self.settings
            row["params"] = dict(self.params)
        return row


def finite_or_none(value: float) -> float | None:
    """``value`` as a float, or ``None`` if it is infinite or NaN."""
    value = float(value)
    return value if math.isfinite(value) else None

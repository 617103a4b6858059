"""The metrics of an experiment row: one record per experiment kind, read by their JSON names.

:class:`Metrics` holds what every experiment reports; each kind adds its own
(:class:`PositioningMetrics`, :class:`TrackingMetrics` and its variants), and
the task adds its own too (``task_fields``: the pose task's orientation errors,
...). Reports and tests read any of them by its JSON name (SPEC section 8):
``metrics["steps_to_0.1mm_median"]``. The JSON of a row holds the SPEC section 8
fields (``null`` where they do not apply), the kind's and the task's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

#: The metric names of SPEC section 8: in every row's JSON, ``null`` where they do not apply.
SPEC_FIELDS = (
    "steps_to_0.1mm_median",
    "steps_to_0.1mm_max",
    "error_after_10_steps_mm_median",
    "success_rate",
    "tracking_error_mm_max",
    "tracking_error_mm_rms",
    "iterations_per_instant_mean",
    "joint_min_rad",
    "joint_max_rad",
    "limit_violations",
    "integral_cost",
    "step_us_median",
)

#: JSON names of fields where they are not valid identifiers.
_JSON_NAMES = {
    "steps_to_accuracy_median": "steps_to_0.1mm_median",
    "steps_to_accuracy_max": "steps_to_0.1mm_max",
}


def _json_value(value: Any) -> Any:
    """A finite number as it is, an infinite or NaN one as ``None`` (JSON has neither)."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


@dataclass(frozen=True)
class Metrics:
    """What every experiment reports.

    Infinite values (a joint-limit cost past a limit) are ``None``, which the
    ``notes`` then explain.

    Attributes:
        runs: Runs of the row.
        steps_budget: Steps (positioning) or iterations per instant (tracking) a run may take.
        success_rate: Share of the runs (positioning) or instants (tracking) that got
            within the task's tolerance.
        joint_min_rad: Smallest value of each joint over every run [rad].
        joint_max_rad: Largest value of each joint [rad].
        limit_violations: Configurations at or outside the cost's joint bounds.
        integral_cost: Mean integral cost of the runs, charged for the realised steps.
        integral_cost_finite_runs: Runs with a finite cost.
        integral_cost_commanded: The mean cost charged for the commanded steps, where
            they differ (positioning).
        step_us_median: Median wall time of a controller call [us].
        safeguard_activations: Steps the controller's limit safeguard shortened.
        clearance_safeguard_activations: Steps its clearance safeguard changed (in a scene).
        critic_clamped_steps: Steps whose tip was outside the critic's box.
        collision_runs: Runs with a configuration in collision (a negative clearance), the
            start included; ``None`` for a row run without a scene
            (:mod:`powercube_snac.experiments.clearance`).
        collision_starts: Of them, the runs that start in collision.
        min_clearance_mm: The smallest clearance of any configuration of any run [mm].
        notes: What the numbers need said beside them.
        task_fields: The task's own metrics, by JSON name (:meth:`Task.positioning_fields
            <powercube_snac.tasks.Task.positioning_fields>`, ...).
    """

    runs: int = 0
    steps_budget: int | None = None
    success_rate: float | None = None
    joint_min_rad: list[float] = field(default_factory=list)
    joint_max_rad: list[float] = field(default_factory=list)
    limit_violations: int = 0
    integral_cost: float | None = None
    integral_cost_finite_runs: int = 0
    integral_cost_commanded: float | None = None
    step_us_median: float | None = None
    safeguard_activations: int = 0
    clearance_safeguard_activations: int = 0
    critic_clamped_steps: int = 0
    collision_runs: int | None = None
    collision_starts: int | None = None
    min_clearance_mm: float | None = None
    notes: list[str] = field(default_factory=list)
    task_fields: Mapping[str, Any] = field(default_factory=dict)

    def values(self) -> dict[str, Any]:
        """Every metric by its JSON name: the record's fields, then the task's."""
        own = {_JSON_NAMES.get(f.name, f.name): getattr(self, f.name) for f in fields(self)}
        del own["task_fields"]
        return {**own, **self.task_fields}

    def get(self, name: str, default: Any = None) -> Any:
        """The metric ``name`` (its JSON name), or ``default`` if the row has none."""
        return self.values().get(name, default)

    def __getitem__(self, name: str) -> Any:
        """The metric ``name`` (its JSON name).

        Raises:
            KeyError: The row has no such metric.
        """
        values = self.values()
        if name not in values:
            raise KeyError(f"{type(self).__name__} has no metric {name!r}; it has {sorted(values)}")
        return values[name]

    def to_json(self) -> dict[str, Any]:
        """The metrics as SPEC section 8 names them (finite numbers or null)."""
        out: dict[str, Any] = dict.fromkeys(SPEC_FIELDS)
        out.update({name: _json_value(value) for name, value in self.values().items()})
        return out


@dataclass(frozen=True)
class PositioningMetrics(Metrics):
    """A positioning experiment's: steps to 0.1 mm, run statuses and the ratios to the optimum.

    The ``cost_ratio_*`` fields compare each run's integral cost with the
    ``optimal`` reference of the same start and target (mean, median, worst and
    best over the runs with a finite cost; :mod:`powercube_snac.optimal`), and
    ``integral_cost_lower_bound`` is the mean lower bound on the optimum where
    the reference is only an upper bound (joint-limit cost).

    Attributes:
        steps_to_accuracy_median: Median steps until the tip is within 0.1 mm.
        steps_to_accuracy_max: The most steps it took (``None`` if a run never got there).
        run_statuses: Runs per status ("reached", "out of reach", ...; :mod:`.status`).
        cost_ratio_to_optimal_mean: Mean of cost / the optimum's, run by run.
        cost_ratio_to_optimal_median: Median of those ratios.
        cost_ratio_to_optimal_max: The worst ratio.
        cost_ratio_to_optimal_min: The best ratio.
        cost_ratio_to_lower_bound_mean: Mean cost / the lower bound on the optimum.
        integral_cost_lower_bound: Mean lower bound on the optimum (joint-limit cost).
    """

    steps_to_accuracy_median: float | None = None
    steps_to_accuracy_max: float | None = None
    run_statuses: dict[str, int] = field(default_factory=dict)
    cost_ratio_to_optimal_mean: float | None = None
    cost_ratio_to_optimal_median: float | None = None
    cost_ratio_to_optimal_max: float | None = None
    cost_ratio_to_optimal_min: float | None = None
    cost_ratio_to_lower_bound_mean: float | None = None
    integral_cost_lower_bound: float | None = None


@dataclass(frozen=True)
class TrackingMetrics(Metrics):
    """A tracking experiment's: the error to the path [mm] and the iterations per instant.

    Attributes:
        tracking_error_mm_max: Largest tip error after an instant [mm].
        tracking_error_mm_rms: Its rms over the instants [mm].
        iterations_per_instant_mean: Mean controller iterations per instant.
    """

    tracking_error_mm_max: float | None = None
    tracking_error_mm_rms: float | None = None
    iterations_per_instant_mean: float | None = None


@dataclass(frozen=True)
class StartsMetrics(TrackingMetrics):
    """Tracking from many seeded starts: the median and the worst (largest) over the starts.

    Attributes:
        tracking_error_mm_max_median: Median over the starts of each start's max error [mm].
        tracking_error_mm_max_worst: The worst start's max error [mm].
        tracking_error_mm_rms_median: Median of each start's rms error [mm].
        tracking_error_mm_rms_worst: The worst start's rms error [mm].
        iterations_per_instant_median: Median of each start's mean iterations per instant.
        iterations_per_instant_worst: The worst start's.
        limit_violations_median: Median of each start's violating instants.
        limit_violations_worst: The worst start's.
        integral_cost_median: Median of each start's integral cost.
        integral_cost_worst: The worst start's (``None`` if infinite).
        starts_with_violations: Starts that left the bounds.
    """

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


@dataclass(frozen=True)
class FamilyMetrics(TrackingMetrics):
    """Tracking a family of paths: per-path distributions and the instants whose error grew.

    Attributes:
        iterations_per_instant_max: Most iterations any instant took.
        paths: Paths tracked.
        paths_within_12mm: Share of paths whose max error stayed within 12 mm.
        path_max_error_mm: Distribution (min, median, p95, max) of each path's max error [mm].
        path_rms_error_mm: Distribution of each path's rms error [mm].
        instants_error_grew: Instants whose predicted error grew between two iterations.
        paths_error_grew: Paths with such an instant.
    """

    iterations_per_instant_max: int | None = None
    paths: int | None = None
    paths_within_12mm: float | None = None
    path_max_error_mm: dict[str, float] | None = None
    path_rms_error_mm: dict[str, float] | None = None
    instants_error_grew: int | None = None
    paths_error_grew: int | None = None


@dataclass(frozen=True)
class SceneFamilyMetrics(FamilyMetrics):
    """Tracking in many scenes: how many scenes each controller crosses clear, and tracks.

    Attributes:
        scenes: Scenes (one path each).
        scenes_collision_free: Share of the scenes whose run never collides.
        scenes_tracked: Share of the scenes whose run never collides and keeps its largest
            tracking error within the family's bar (12 mm, as without obstacles).
        scene_min_clearance_mm: Distribution (min, median, p95, max) of each scene's
            smallest clearance [mm].
    """

    scenes: int | None = None
    scenes_collision_free: float | None = None
    scenes_tracked: float | None = None
    scene_min_clearance_mm: dict[str, float] | None = None


@dataclass(frozen=True)
class StereoMetrics(TrackingMetrics):
    """Tracking (against the TRUE tip) through stereo vision, plus the cameras' view.

    Attributes:
        camera_tracking_error_mm_max: Max ||x_d - x_m|| over the instants [mm].
        camera_tracking_error_mm_rms: Its rms [mm].
        vision_error_mm_rms: rms of ||x_m - x_true||, the stereo measurement error [mm].
        model_error_mm_max: Max ||x_true - FK(theta)|| along the run, the model's error [mm].
        prediction: How the measurement entered the iteration.
        online_updates: Critic updates of an online learner (0 for the others).
        online_rejected: Its updates refused to keep every W_i monotone (see ``OnlineSNAC.observe``).
    """

    camera_tracking_error_mm_max: float | None = None
    camera_tracking_error_mm_rms: float | None = None
    vision_error_mm_rms: float | None = None
    model_error_mm_max: float | None = None
    prediction: str = ""
    online_updates: int = 0
    online_rejected: int = 0

"""Readable tables of a comparison, the paper's figure beside ours."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from .. import paper
from ..experiments import ExperimentResult
from .run import Comparison

Column = tuple[str, Callable[[ExperimentResult], Any]]


def _number(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, (int,)) and not isinstance(value, bool):
        return str(value)
    return f"{value:.{digits}f}"


def _paper(result: ExperimentResult, key: str) -> Any:
    if result.controller != "snac":
        return None
    value = paper.FIGURES.get((result.experiment, result.cost), {}).get(key)
    if isinstance(value, tuple):
        return f"({value[0]:.2f}, {value[1]:.2f})"
    return value


def _ratio(result: ExperimentResult) -> str:
    """Cost over the optimal reference's, run by run: mean (worst); see powercube_snac.optimal."""
    m = result.metrics
    if m.cost_ratio_to_optimal_mean is None:
        return "-"
    return f"{m.cost_ratio_to_optimal_mean:.3f} ({_number(m.cost_ratio_to_optimal_max, 2)})"


def _theta4(result: ExperimentResult) -> str:
    m = result.metrics
    if len(m.joint_min_rad) < 4:
        return "-"
    return f"({m.joint_min_rad[3]:.2f}, {m.joint_max_rad[3]:.2f})"


_POSITIONING: list[Column] = [
    ("steps to 0.1 mm (median)", lambda r: _number(r.metrics.steps_to_accuracy_median, 1)),
    ("paper", lambda r: _number(_paper(r, "steps_to_0.1mm_median"), 0)),
    ("max", lambda r: _number(r.metrics.steps_to_accuracy_max, 0)),
    ("error @10 [mm]", lambda r: _number(r.metrics.error_after_10_steps_mm_median, 3)),
    ("paper", lambda r: "< 1" if _paper(r, "error_after_10_steps_mm_median") else "-"),
    ("success", lambda r: _number(r.metrics.success_rate, 2)),
    ("integral cost", lambda r: _number(r.metrics.integral_cost, 4)),
    ("cost/optimal mean (max)", lambda r: _ratio(r)),
    ("theta4 range [rad]", _theta4),
    ("violations", lambda r: str(r.metrics.limit_violations)),
    ("step [us]", lambda r: _number(r.metrics.step_us_median, 1)),
]

_TRACKING: list[Column] = [
    ("tracking max [mm]", lambda r: _number(r.metrics.tracking_error_mm_max, 2)),
    ("paper", lambda r: _number(_paper(r, "tracking_error_mm_max"), 1)),
    ("rms [mm]", lambda r: _number(r.metrics.tracking_error_mm_rms, 2)),
    ("iterations/instant", lambda r: _number(r.metrics.iterations_per_instant_mean, 3)),
    ("paper", lambda r: _number(_paper(r, "iterations_per_instant_mean"), 3)),
    ("theta4 range [rad]", _theta4),
    ("paper", lambda r: _paper(r, "theta4_range_rad") or "-"),
    ("violations", lambda r: str(r.metrics.limit_violations)),
    ("integral cost", lambda r: _number(r.metrics.integral_cost, 4)),
    ("step [us]", lambda r: _number(r.metrics.step_us_median, 1)),
]


def _metric(result: ExperimentResult, name: str, digits: int = 2) -> str:
    return _number(getattr(result.metrics, name, None), digits)


#: Stereo-ellipse: tracking against the true tip, then what the cameras saw and the model's error.
_STEREO: list[Column] = [
    *_TRACKING[:3],
    ("camera rms [mm]", lambda r: _metric(r, "camera_tracking_error_mm_rms")),
    ("vision rms [mm]", lambda r: _metric(r, "vision_error_mm_rms")),
    ("model error max [mm]", lambda r: _metric(r, "model_error_mm_max")),
    *_TRACKING[3:],
]


def _quantile(result: ExperimentResult, name: str, key: str) -> str:
    values = getattr(result.metrics, name, None)
    return _number(None if values is None else values.get(key), 1)


#: Tracking a family of paths: the distribution over paths of each path's max and rms error.
_FAMILY: list[Column] = [
    ("paths", lambda r: _metric(r, "paths")),
    ("max <= 12 mm", lambda r: _metric(r, "paths_within_12mm")),
    ("path max [mm] median", lambda r: _quantile(r, "path_max_error_mm", "median")),
    ("p95", lambda r: _quantile(r, "path_max_error_mm", "p95")),
    ("worst", lambda r: _quantile(r, "path_max_error_mm", "max")),
    ("path rms [mm] median", lambda r: _quantile(r, "path_rms_error_mm", "median")),
    ("iterations/instant", lambda r: _number(r.metrics.iterations_per_instant_mean, 2)),
    ("max", lambda r: _metric(r, "iterations_per_instant_max")),
    ("instants error grew", lambda r: _metric(r, "instants_error_grew")),
    ("theta4 range [rad]", _theta4),
    ("violations", lambda r: str(r.metrics.limit_violations)),
    ("step [us]", lambda r: _number(r.metrics.step_us_median, 1)),
]

#: Columns of each experiment's table; experiments not listed use the tracking columns.
COLUMNS: dict[str, list[Column]] = {
    "fixed-target": _POSITIONING,
    "random-targets": _POSITIONING,
    "stereo-ellipse": _STEREO,
    "tracking": _FAMILY,
}


def table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    """A plain text table with aligned columns."""
    widths = [max(len(str(cell)) for cell in column) for column in zip(header, *rows)]
    line = "  ".join("-" * w for w in widths)
    out = ["  ".join(str(h).ljust(w) for h, w in zip(header, widths)), line]
    out += ["  ".join(str(c).ljust(w) for c, w in zip(row, widths)) for row in rows]
    return "\n".join(out)


def experiment_table(comparison: Comparison, experiment: str) -> str:
    """The table of one experiment: a row per cost x controller."""
    columns = COLUMNS.get(experiment, _TRACKING)
    results = [r for r in comparison.results if r.experiment == experiment]
    rows = [[r.cost, r.controller, *[fn(r) for _, fn in columns]] for r in results]
    notes = sorted({f"{r.cost}/{r.controller}: {note}" for r in results for note in r.metrics.notes})
    text = table(rows, ["cost", "controller", *[name for name, _ in columns]])
    return f"== {experiment} ==\n{text}" + ("".join(f"\n  note: {n}" for n in notes) if notes else "")


def render(comparison: Comparison) -> str:
    """All tables of a comparison."""
    experiments = list(dict.fromkeys(r.experiment for r in comparison.results))
    meta = comparison.meta
    head = (
        f"robot {comparison.robot}; seed {comparison.settings.seed}; {comparison.settings.runs} runs of "
        f"{comparison.settings.steps} steps; machine: {meta.get('cpu', '?')} ({meta.get('cores', '?')} cores)"
    )
    skipped = "".join(f"\n  {line}" for line in comparison.skipped)
    tail = [f"skipped:{skipped}"] if skipped else []
    return "\n\n".join([head, *[experiment_table(comparison, e) for e in experiments], *tail])

"""Readable tables of a comparison, the paper's figure beside ours."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from .. import paper
from ..experiments import ExperimentResult
from .labels import TOLERANCE, verdict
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
    ("commanded-step cost", lambda r: _number(r.metrics.integral_cost_commanded, 4)),
    ("cost/best-found mean (max)", lambda r: _ratio(r)),
    ("theta4 range [rad]", _theta4),
    ("violations", lambda r: str(r.metrics.limit_violations)),
    ("step [us]", lambda r: _number(r.metrics.step_us_median, 1)),
]


def _params(result: ExperimentResult) -> str:
    """The gains of the row, short (``K=0.3 damping=0.02``)."""
    short = {"gain": "K", "regularization": "reg"}
    return " ".join(
        f"{short.get(k, k)}={v:g}" for k, v in result.params.items() if isinstance(v, (int, float))
    )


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


def _spread(name: str, digits: int = 2) -> Callable[[ExperimentResult], str]:
    """``median / worst`` of a per-start figure."""
    return lambda r: f"{_metric(r, name + '_median', digits)} / {_metric(r, name + '_worst', digits)}"


#: Ellipse from seeded starts: median / worst over the starts.
_STARTS: list[Column] = [
    ("max err [mm] med/worst", _spread("tracking_error_mm_max")),
    ("rms [mm] med/worst", _spread("tracking_error_mm_rms")),
    ("iter/instant med/worst", _spread("iterations_per_instant", 3)),
    ("violating instants med/worst", _spread("limit_violations", 0)),
    ("starts violating", lambda r: _number(r.metrics.starts_with_violations)),
    ("cost med/worst", _spread("integral_cost", 4)),
    ("step [us]", lambda r: _number(r.metrics.step_us_median, 1)),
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


def _both(name: str, digits: int = 3) -> Callable[[ExperimentResult], str]:
    """``median / max`` over the runs of a pose error."""
    return lambda r: f"{_metric(r, name + '_median', digits)} / {_metric(r, name + '_max', digits)}"


#: Pose positioning: position [mm] beside orientation [mrad] errors, median / max over the runs.
_POSE_POSITIONING: list[Column] = [
    ("steps to 0.1 mm+0.1 mrad med/max", _both("steps_to_pose_tolerance", 0)),
    ("success", lambda r: _number(r.metrics.success_rate, 2)),
    ("pos @30 [mm] med/max", _both("position_error_after_30_steps_mm")),
    ("rot @30 [mrad] med/max", _both("orientation_error_after_30_steps_mrad")),
    ("pos @60 [mm] med/max", _both("position_error_after_60_steps_mm")),
    ("rot @60 [mrad] med/max", _both("orientation_error_after_60_steps_mrad")),
    ("integral cost", lambda r: _number(r.metrics.integral_cost, 4)),
    ("cost/best-found mean (max)", lambda r: _ratio(r)),
    ("violations", lambda r: str(r.metrics.limit_violations)),
    ("step [us]", lambda r: _number(r.metrics.step_us_median, 1)),
]

#: Pose ellipse: position [mm] beside orientation [mrad] tracking errors.
_POSE_TRACKING: list[Column] = [
    ("tracking max [mm]", lambda r: _number(r.metrics.tracking_error_mm_max, 2)),
    ("rms [mm]", lambda r: _number(r.metrics.tracking_error_mm_rms, 2)),
    ("max [mrad]", lambda r: _metric(r, "tracking_orientation_error_mrad_max")),
    ("rms [mrad]", lambda r: _metric(r, "tracking_orientation_error_mrad_rms")),
    ("iterations/instant", lambda r: _number(r.metrics.iterations_per_instant_mean, 3)),
    ("converged", lambda r: _number(r.metrics.success_rate, 2)),
    ("violations", lambda r: str(r.metrics.limit_violations)),
    ("integral cost", lambda r: _number(r.metrics.integral_cost, 4)),
    ("step [us]", lambda r: _number(r.metrics.step_us_median, 1)),
]

#: Columns of each experiment's table; experiments not listed use the tracking columns.
COLUMNS: dict[str, list[Column]] = {
    "fixed-target": _POSITIONING,
    "random-targets": _POSITIONING,
    "pose-fixed-target": _POSE_POSITIONING,
    "pose-random-targets": _POSE_POSITIONING,
    "pose-ellipse": _POSE_TRACKING,
    "pose-ellipse-turning": _POSE_TRACKING,
    "ellipse-starts": _STARTS,
    "stereo-ellipse": _STEREO,
    "tracking": _FAMILY,
}

#: What each experiment's table is, printed under its title.
CAPTIONS: dict[str, str] = {
    "fixed-target": "integral cost: realised steps q(k+1) - q(k); commanded-step cost beside it; "
    "cost/best-found: over the optimal row, the best local optimum found (not certified)",
    "random-targets": "as fixed-target",
    "ellipse": "from the paper-like start (chosen on the quadratic SNAC's theta_4 range: SNAC's "
    "ground; see ellipse-starts for seeded starts)",
    "ellipse-starts": "seeded starts on x_d(t_0) inside the experiment's bounds, chosen without "
    "running any controller; median / worst over the starts",
    "pose-fixed-target": "one reachable pose per cost (the tool placement of the IK solution at the "
    "fixed target with the most clearance inside the cost's bounds) from seeded starts; errors "
    "median / max over the runs; integral cost of the 6-D pose error (orientation weighted by the "
    "task's length); cost/best-found as fixed-target",
    "pose-random-targets": "reachable poses (tool placements of seeded configurations 5 % of each "
    "range inside the cost's bounds, tip in the box) from seeded starts; as pose-fixed-target",
    "pose-ellipse": "the ellipse with the tool's orientation held at the start's; each instant "
    "iterated until the predicted errors are below 10 mm and 10 mrad; on the PowerCube the pose "
    "fixes theta_4, which this path drives past its hardware limit (experiments.pose.pose_ellipse)",
    "pose-ellipse-turning": "as pose-ellipse, the orientation turning about the vertical by a quarter "
    "turn over the cycle",
}


def paper_lines(results: Sequence[ExperimentResult]) -> list[str]:
    """The SNAC rows' paper figures, each reached or missed by the one rule of :mod:`.labels`."""
    names = {
        "steps_to_0.1mm_median": ("steps to 0.1 mm (median)", "steps_to_accuracy_median"),
        "error_after_10_steps_mm_median": ("error after 10 steps [mm]", "error_after_10_steps_mm_median"),
        "tracking_error_mm_max": ("max tracking error [mm]", "tracking_error_mm_max"),
        "iterations_per_instant_mean": ("iterations per instant", "iterations_per_instant_mean"),
    }
    lines = []
    for r in results:
        if r.controller != "snac":
            continue
        for key, figure in paper.FIGURES.get((r.experiment, r.cost), {}).items():
            if key == "theta4_range_rad":
                ours: Any = (r.metrics.joint_min_rad[3], r.metrics.joint_max_rad[3])
                text, shown = "theta_4 range [rad]", f"({ours[0]:.2f}, {ours[1]:.2f})"
            elif key in names:
                text, field_name = names[key]
                ours = getattr(r.metrics, field_name)
                shown = _number(ours, 2)
            else:
                continue
            lines.append(f"{r.cost}/snac {text}: paper {figure}, ours {shown}: {verdict(ours, figure)}")
    return lines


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
    rows = [[r.cost, r.label, _params(r) or "-", *[fn(r) for _, fn in columns]] for r in results]
    notes = sorted({f"{r.cost}/{r.label}: {note}" for r in results for note in r.metrics.notes})
    text = table(rows, ["cost", "controller", "params", *[name for name, _ in columns]])
    caption = f"\n({CAPTIONS[experiment]})" if experiment in CAPTIONS else ""
    verdicts = paper_lines(results)
    rule = f"paper figures (reached: within {TOLERANCE:.0%} of the paper's value):"
    tail = (f"\n  {rule}" + "".join(f"\n    {line}" for line in verdicts)) if verdicts else ""
    return (
        f"== {experiment} =={caption}\n{text}"
        + tail
        + ("".join(f"\n  note: {n}" for n in notes) if notes else "")
    )


def render(comparison: Comparison) -> str:
    """All tables of a comparison."""
    experiments = list(dict.fromkeys(r.experiment for r in comparison.results))
    meta = comparison.meta
    task = "" if comparison.task == "position" else f"; task {comparison.task}"
    head = (
        f"robot {comparison.robot}{task}; seed {comparison.settings.seed}; "
        f"{comparison.settings.runs} runs of "
        f"{comparison.settings.steps} steps; machine: {meta.get('cpu', '?')} ({meta.get('cores', '?')} cores)"
    )
    skipped = "".join(f"\n  {line}" for line in comparison.skipped)
    tail = [f"skipped:{skipped}"] if skipped else []
    return "\n\n".join([head, *[experiment_table(comparison, e) for e in experiments], *tail])

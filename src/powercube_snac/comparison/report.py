"""Readable tables of a comparison, the paper's figure beside ours.

Every experiment declares its columns (:attr:`Experiment.columns
<powercube_snac.experiments.Experiment.columns>`: its kind's and its task's);
this module only renders them, one row per cost x controller.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..columns import Row
from ..controllers import CONTROLLERS
from ..experiments import ExperimentResult, find_experiment
from ..experiments.clearance import clearance_columns
from .labels import TOLERANCE, verdict
from .run import Comparison

#: The paper's figures a row's verdict lines read: key -> (text, our metric's JSON name).
VERDICT_METRICS: dict[str, tuple[str, str]] = {
    "steps_to_0.1mm_median": ("steps to 0.1 mm (median)", "steps_to_0.1mm_median"),
    "error_after_10_steps_mm_median": ("error after 10 steps [mm]", "error_after_10_steps_mm_median"),
    "tracking_error_mm_max": ("max tracking error [mm]", "tracking_error_mm_max"),
    "iterations_per_instant_mean": ("iterations per instant", "iterations_per_instant_mean"),
}


def paper_figures(comparison: Comparison, result: ExperimentResult) -> Mapping[str, Any]:
    """The paper's figures of ``result``'s experiment and cost, if its controller is the paper's method."""
    cls = CONTROLLERS.get(result.controller)  # the optimal reference row is no controller
    if cls is None or not cls.reproduces_paper:
        return {}
    return comparison.settings.figures.get((result.experiment, result.cost), {})


def _params(result: ExperimentResult) -> str:
    """The gains of the row, short (``K=0.3 damping=0.02``)."""
    short = {"gain": "K", "regularization": "reg"}
    return " ".join(
        f"{short.get(k, k)}={v:g}" for k, v in result.params.items() if isinstance(v, (int, float))
    )


def paper_lines(comparison: Comparison, results: Sequence[ExperimentResult]) -> list[str]:
    """The paper's rows' figures, each reached or missed by the one rule of :mod:`.labels`."""
    watched = comparison.settings.watched_joint
    lines = []
    for r in results:
        for key, figure in paper_figures(comparison, r).items():
            if key == "theta4_range_rad":
                if watched is None:
                    continue
                ours: Any = (
                    r.metrics["joint_min_rad"][watched.joint],
                    r.metrics["joint_max_rad"][watched.joint],
                )
                text, shown = f"{watched.label} range [rad]", f"({ours[0]:.2f}, {ours[1]:.2f})"
            elif key in VERDICT_METRICS:
                text, name = VERDICT_METRICS[key]
                ours = r.metrics.get(name)
                shown = "-" if ours is None else f"{ours:.2f}" if not isinstance(ours, int) else str(ours)
            else:
                continue
            lines.append(
                f"{r.cost}/{r.controller} {text}: paper {figure}, ours {shown}: {verdict(ours, figure)}"
            )
    return lines


def table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    """A plain text table with aligned columns."""
    widths = [max(len(str(cell)) for cell in column) for column in zip(header, *rows)]
    line = "  ".join("-" * w for w in widths)
    out = ["  ".join(str(h).ljust(w) for h, w in zip(header, widths)), line]
    out += ["  ".join(str(c).ljust(w) for c, w in zip(row, widths)) for row in rows]
    return "\n".join(out)


def experiment_table(comparison: Comparison, experiment: str) -> str:
    """The table of one experiment row name: a row per cost x controller, its kind's and task's columns."""
    results = [r for r in comparison.results if r.experiment == experiment]
    task = results[0].task
    record = find_experiment(experiment, task)
    columns = list(record.columns(task))
    shown = {getattr(c, "fields", None) for c in columns}
    if comparison.settings.scene is not None and "collision_runs" not in shown:  # run in the --scene
        columns += clearance_columns()
    watched = comparison.settings.watched_joint
    label = watched.label if watched is not None else "joint"
    rows = []
    for r in results:
        context = Row(
            paper=paper_figures(comparison, r), watched_joint=None if watched is None else watched.joint
        )
        rows.append(
            [r.cost, r.label, _params(r) or "-", *[c.render(r.metrics.get, context) for c in columns]]
        )
    notes = sorted({f"{r.cost}/{r.label}: {note}" for r in results for note in r.metrics.notes})
    header = ["cost", "controller", "params", *[c.header.format(joint=label) for c in columns]]
    caption = record.captions.get(task.name)
    verdicts = paper_lines(comparison, results)
    rule = f"paper figures (reached: within {TOLERANCE:.0%} of the paper's value):"
    tail = (f"\n  {rule}" + "".join(f"\n    {line}" for line in verdicts)) if verdicts else ""
    return (
        f"== {experiment} =={'' if caption is None else chr(10) + '(' + caption + ')'}\n{table(rows, header)}"
        + tail
        + "".join(f"\n  note: {n}" for n in notes)
    )


def render(comparison: Comparison) -> str:
    """All tables of a comparison."""
    experiments = list(dict.fromkeys(r.experiment for r in comparison.results))
    meta = comparison.meta
    head = (
        f"robot {comparison.robot}; task {comparison.task}; seed {comparison.settings.seed}; "
        f"{comparison.settings.runs} runs of "
        f"{comparison.settings.steps} steps; machine: {meta.get('cpu', '?')} ({meta.get('cores', '?')} cores)"
    )
    skipped = "".join(f"\n  {line}" for line in comparison.skipped)
    tail = [f"skipped:{skipped}"] if skipped else []
    return "\n\n".join([head, *[experiment_table(comparison, e) for e in experiments], *tail])

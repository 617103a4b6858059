"""Readable tables of a comparison, the paper's figure beside ours.

Every experiment declares its columns (:attr:`Experiment.columns
<powercube_snac.experiments.Experiment.columns>`: its kind's and its task's);
this module only renders them, one row per cost x controller.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from ..columns import Lookup, Row
from ..controllers import CONTROLLERS
from ..experiments import ExperimentResult, find_experiment
from ..experiments.clearance import clearance_columns
from ..experiments.setup import WatchedJoint
from ..tasks import Task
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
    return row_figures(comparison.settings.figures, result.experiment, result.cost, result.controller)


def row_figures(
    figures: Mapping[tuple[str, str], Mapping[str, Any]], experiment: str, cost: str, controller: str
) -> Mapping[str, Any]:
    """The paper's figures of one row: those of its (experiment, cost) if its controller is the paper's."""
    cls = CONTROLLERS.get(controller)  # the optimal reference row is no controller
    if cls is None or not cls.reproduces_paper:
        return {}
    return figures.get((experiment, cost), {})


@dataclass(frozen=True)
class TableRow:
    """One row of a report table, from a run or from a row of the compare JSON.

    Attributes:
        cost: Cost name.
        controller: Controller name.
        label: The row's name in the table (``[tuned]`` appended for tuned gains).
        params: The gains the controller ran with.
        get: Looks a metric up by its JSON name.
        notes: What the numbers need said beside them.
        paper: The paper's figures of the row (empty unless the row is the paper's method).
    """

    cost: str
    controller: str
    label: str
    params: Mapping[str, Any]
    get: Lookup
    notes: Sequence[str]
    paper: Mapping[str, Any]


def table_row(comparison: Comparison, result: ExperimentResult) -> TableRow:
    """The table row of one result of a run."""
    return TableRow(
        result.cost,
        result.controller,
        result.label,
        result.params,
        result.metrics.get,
        result.metrics.notes,
        paper_figures(comparison, result),
    )


def params_text(params: Mapping[str, Any]) -> str:
    """The gains of a row, short (``K=0.3 damping=0.02``)."""
    short = {"gain": "K", "regularization": "reg"}
    return " ".join(f"{short.get(k, k)}={v:g}" for k, v in params.items() if isinstance(v, (int, float)))


class Verdict(NamedTuple):
    """One paper figure of a paper row against ours.

    Attributes:
        cost: Cost name.
        controller: Controller name.
        text: What the figure is (``steps to 0.1 mm (median)``).
        paper: The paper's figure.
        ours: Our value, as shown.
        verdict: ``reached`` or ``missed`` (:mod:`.labels`).
    """

    cost: str
    controller: str
    text: str
    paper: Any
    ours: str
    verdict: str

    def line(self) -> str:
        """The verdict as one line of the printed report."""
        return (
            f"{self.cost}/{self.controller} {self.text}: paper {self.paper}, ours {self.ours}: {self.verdict}"
        )


def verdicts(rows: Sequence[TableRow], watched: WatchedJoint | None) -> list[Verdict]:
    """The paper's rows' figures, each reached or missed by the one rule of :mod:`.labels`."""
    found = []
    for r in rows:
        for key, figure in r.paper.items():
            if key == "theta4_range_rad":
                if watched is None:
                    continue
                ours: Any = (r.get("joint_min_rad")[watched.joint], r.get("joint_max_rad")[watched.joint])
                text, shown = f"{watched.label} range [rad]", f"({ours[0]:.2f}, {ours[1]:.2f})"
            elif key in VERDICT_METRICS:
                text, name = VERDICT_METRICS[key]
                ours = r.get(name)
                shown = "-" if ours is None else f"{ours:.2f}" if not isinstance(ours, int) else str(ours)
            else:
                continue
            found.append(Verdict(r.cost, r.controller, text, figure, shown, verdict(ours, figure)))
    return found


def verdict_lines(rows: Sequence[TableRow], watched: WatchedJoint | None) -> list[str]:
    """The paper's rows' figures as the printed report's lines."""
    return [v.line() for v in verdicts(rows, watched)]


def paper_lines(comparison: Comparison, results: Sequence[ExperimentResult]) -> list[str]:
    """The paper's rows' figures of a run's results, each reached or missed."""
    return verdict_lines([table_row(comparison, r) for r in results], comparison.settings.watched_joint)


def table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    """A plain text table with aligned columns."""
    widths = [max(len(str(cell)) for cell in column) for column in zip(header, *rows)]
    line = "  ".join("-" * w for w in widths)
    out = ["  ".join(str(h).ljust(w) for h, w in zip(header, widths)), line]
    out += ["  ".join(str(c).ljust(w) for c, w in zip(row, widths)) for row in rows]
    return "\n".join(out)


@dataclass(frozen=True)
class ExperimentTable:
    """The table of one experiment row name, ready to print as text or Markdown.

    Attributes:
        experiment: The experiment's row name.
        caption: What the experiment is (``None``: no caption).
        header: Column headers.
        cells: One list of cells per row.
        verdicts: The paper's figures of the paper's rows, each reached or missed.
        notes: What the numbers need said beside them, each ``cost/row: note``.
    """

    experiment: str
    caption: str | None
    header: list[str]
    cells: list[list[str]]
    verdicts: list[Verdict]
    notes: list[str]


def build_table(
    experiment: str, task: Task, rows: Sequence[TableRow], watched: WatchedJoint | None, in_scene: bool
) -> ExperimentTable:
    """The table of one experiment: a row per cost x controller, its kind's and task's columns.

    Args:
        experiment: The experiment's row name.
        task: The task its rows solved.
        rows: Its rows.
        watched: The joint whose range the tables show (``None``: none).
        in_scene: The rows ran in a ``--scene``: add the collision columns.
    """
    record = find_experiment(experiment, task)
    columns = list(record.columns(task))
    shown = {getattr(c, "fields", None) for c in columns}
    if in_scene and "collision_runs" not in shown:
        columns += clearance_columns()
    label = watched.label if watched is not None else "joint"
    cells = []
    for r in rows:
        context = Row(paper=r.paper, watched_joint=None if watched is None else watched.joint)
        cells.append(
            [r.cost, r.label, params_text(r.params) or "-", *[c.render(r.get, context) for c in columns]]
        )
    return ExperimentTable(
        experiment,
        record.captions.get(task.name),
        ["cost", "controller", "params", *[c.header.format(joint=label) for c in columns]],
        cells,
        verdicts(rows, watched),
        sorted({f"{r.cost}/{r.label}: {note}" for r in rows for note in r.notes}),
    )


RULE = f"paper figures (reached: within {TOLERANCE:.0%} of the paper's value):"


def experiment_table(comparison: Comparison, experiment: str) -> str:
    """The table of one experiment row name: a row per cost x controller, its kind's and task's columns."""
    results = [r for r in comparison.results if r.experiment == experiment]
    built = build_table(
        experiment,
        results[0].task,
        [table_row(comparison, r) for r in results],
        comparison.settings.watched_joint,
        comparison.settings.scene is not None,
    )
    caption = "" if built.caption is None else f"\n({built.caption})"
    tail = (f"\n  {RULE}" + "".join(f"\n    {v.line()}" for v in built.verdicts)) if built.verdicts else ""
    return (
        f"== {experiment} =={caption}\n{table(built.cells, built.header)}"
        + tail
        + "".join(f"\n  note: {n}" for n in built.notes)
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

"""The compare tables as Markdown, from the JSON of a run (``compare --from-json F --markdown DIR``).

The documentation includes these files, so its results tables come from a
committed run and cannot go stale. The rows are rendered by the same columns,
figures and verdicts as the printed tables (:mod:`.report`); a row of the JSON
answers for its metrics by their JSON names, as a run's result does.

>>> document = {"robot": "powercube", "results": [], "settings": {}, "paper": []}
>>> list(markdown_tables(document))
['PAPER', 'COSTS', 'RATIOS', 'OPTIMUM']
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..columns import ratio_text
from ..exceptions import ComparisonFileError, InvalidInputError
from ..experiments.setup import WatchedJoint
from ..files import write_text_atomically
from ..tasks import as_task
from .report import RULE, ExperimentTable, TableRow, build_table, row_figures

#: The keys every row of the compare JSON's ``results`` has (SPEC section 8).
ROW_KEYS = ("experiment", "cost", "controller", "task", "metrics")


def _fail(path: Path, reason: str) -> ComparisonFileError:
    return ComparisonFileError(
        str(path), f"{reason}; write it with `python -m powercube_snac.compare --json FILE`"
    )


def load_compare_json(path: str | Path) -> dict[str, Any]:
    """Read and check a ``compare --json`` file.

    Raises:
        ComparisonFileError: The file is missing, is not JSON, or is not a compare document.
    """
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise _fail(path, f"cannot be read ({exc.strerror})") from exc
    except json.JSONDecodeError as exc:
        raise _fail(path, f"is not JSON (line {exc.lineno}: {exc.msg})") from exc
    if not isinstance(document, dict) or not isinstance(document.get("results"), list):
        raise _fail(path, "has no 'results' list")
    for number, row in enumerate(document["results"]):
        missing = [key for key in ROW_KEYS if not isinstance(row, dict) or key not in row]
        if missing:
            raise _fail(path, f"result {number} lacks {', '.join(missing)}")
    return document


def _tupled(value: Any) -> Any:
    """JSON lists back to the tuples the paper's ranges are (``(1.04, 1.53)``)."""
    return tuple(value) if isinstance(value, list) else value


def paper_figures_of(document: Mapping[str, Any]) -> dict[tuple[str, str], dict[str, Any]]:
    """The paper's figures of a compare document, by (experiment, cost)."""
    return {
        (entry["experiment"], entry["cost"]): {k: _tupled(v) for k, v in entry["figures"].items()}
        for entry in document.get("paper", [])
    }


def json_row(row: Mapping[str, Any], figures: Mapping[tuple[str, str], Mapping[str, Any]]) -> TableRow:
    """The table row of one row of the compare JSON."""
    metrics = dict(row["metrics"])
    tuned = row.get("settings") == "tuned"
    return TableRow(
        row["cost"],
        row["controller"],
        f"{row['controller']} [tuned]" if tuned else row["controller"],
        row.get("params", {}),
        metrics.get,
        metrics.get("notes") or [],
        row_figures(figures, row["experiment"], row["cost"], row["controller"]),
    )


def tables_of(document: Mapping[str, Any]) -> list[ExperimentTable]:
    """One table per experiment row name of a compare document, in the run's order."""
    figures = paper_figures_of(document)
    watched_json = document.get("settings", {}).get("watched_joint")
    watched = None if watched_json is None else WatchedJoint(**watched_json)
    rows = document["results"]
    tables = []
    for experiment in dict.fromkeys(row["experiment"] for row in rows):
        mine = [row for row in rows if row["experiment"] == experiment]
        task = as_task({"name": mine[0]["task"], **mine[0].get("task_params", {})})
        in_scene = any(row["metrics"].get("collision_runs") is not None for row in mine)
        table_rows = [json_row(row, figures) for row in mine]
        tables.append(build_table(experiment, task, table_rows, watched, in_scene))
    return tables


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown_table(table: ExperimentTable) -> str:
    """One experiment's table in Markdown: the caption, the table, the verdicts and the notes."""
    lines = [] if table.caption is None else [f"*{table.caption}*", ""]
    lines += ["| " + " | ".join(_cell(h) for h in table.header) + " |"]
    lines += ["|" + "---|" * len(table.header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in table.cells]
    if table.verdicts:
        lines += ["", RULE[0].upper() + RULE[1:], ""] + [f"* {v.line()}" for v in table.verdicts]
    if table.notes:
        lines += ["", "Notes:", ""] + [f"* {note}" for note in table.notes]
    return "\n".join(lines) + "\n"


def _names(text: str | Sequence[str] | None) -> list[str]:
    """``"a; b"`` or ``["a", "b"]`` as a list; ``None`` or empty: no selection."""
    if not text:
        return []
    parts = text.split(";") if isinstance(text, str) else list(text)
    return [part.strip() for part in parts if part.strip()]


def _unknown(kind: str, asked: list[str], known: list[str], experiment: str) -> None:
    missing = [name for name in asked if name not in known]
    if missing:
        raise InvalidInputError(
            f"no {kind} {', '.join(map(repr, missing))} in the {experiment!r} table; "
            f"its {kind}s are: {'; '.join(dict.fromkeys(known))}"
        )


def _column_indices(header: list[str], names: list[str]) -> list[int]:
    """The columns named, a repeated header (``paper``) by its occurrences in order."""
    seen: dict[str, int] = {}
    indices = []
    for name in names:
        places = [i for i, h in enumerate(header) if h == name]
        indices.append(places[min(seen.get(name, 0), len(places) - 1)])
        seen[name] = seen.get(name, 0) + 1
    return indices


def selected_table(
    document: Mapping[str, Any],
    experiment: str,
    *,
    costs: str | Sequence[str] | None = None,
    controllers: str | Sequence[str] | None = None,
    columns: str | Sequence[str] | None = None,
) -> str:
    """One experiment's table of a compare document, cut to some of its rows and columns.

    The cells, verdicts and notes are those of :func:`markdown_table`; only the rows of
    the named costs and controllers (a tuned row is ``"qp [tuned]"``, as the table labels
    it) and the named columns (by header, in the order given) are kept. ``None`` keeps all.

    Raises:
        InvalidInputError: An experiment, cost, controller or column the run's table lacks.
    """
    tables = {table.experiment: table for table in tables_of(document)}
    if experiment not in tables:
        _unknown("experiment", [experiment], list(tables), "run's")
    table = tables[experiment]
    wanted = {"cost": _names(costs), "controller": _names(controllers), "column": _names(columns)}
    _unknown("cost", wanted["cost"], [row[0] for row in table.cells], experiment)
    _unknown("controller", wanted["controller"], [row[1] for row in table.cells], experiment)
    _unknown("column", wanted["column"], table.header, experiment)
    kept = [
        row
        for row in table.cells
        if all(
            not wanted[key] or row[index] in wanted[key] for index, key in ((0, "cost"), (1, "controller"))
        )
    ]
    pairs = {(row[0], row[1]) for row in kept}  # a verdict's row is the paper's, never "[tuned]"
    indices = _column_indices(table.header, wanted["column"]) or list(range(len(table.header)))
    cut = ExperimentTable(
        experiment,
        table.caption,
        [table.header[i] for i in indices],
        [[row[i] for i in indices] for row in kept],
        [v for v in table.verdicts if (v.cost, v.controller) in pairs],
        [note for note in table.notes if tuple(note.split(":", 1)[0].split("/", 1)) in pairs],
    )
    return markdown_table(cut)


def paper_table(tables: list[ExperimentTable]) -> str:
    """Every paper figure of a run in one Markdown table: the paper's, ours and the verdict."""
    lines = ["| experiment | cost | controller | figure | paper | ours | verdict |", "|" + "---|" * 7]
    for table in tables:
        for v in table.verdicts:
            cells = (table.experiment, v.cost, v.controller, v.text, str(v.paper), v.ours, v.verdict)
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


#: The name of the file (``PAPER.md``) and key of the table of every paper figure.
PAPER = "PAPER"
#: The name of the file (``COSTS.md``) and key of the integral-cost table of every row.
COSTS = "COSTS"


def _cost_cell(metrics: Mapping[str, Any]) -> str:
    """A row's integral cost: the median over starts or paths where it has one, else the mean.

    An infinite cost (a joint-limit cost at a bound) is ``∞ (runs at a bound / runs)``.
    """
    value = metrics.get("integral_cost_median", metrics.get("integral_cost"))
    if value is not None:
        return f"{value:.3g}"
    runs, finite = metrics.get("runs") or 0, metrics.get("integral_cost_finite_runs") or 0
    return f"∞ ({runs - finite}/{runs})" if runs else "-"


def _pivot(document: Mapping[str, Any], metric: str, cell: Callable[[Mapping[str, Any]], str]) -> str:
    """Every experiment x cost (rows) and controller (columns) with ``metric``: *paper / tuned* cells."""
    rows = [r for r in document["results"] if metric in r["metrics"]]
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    cells: dict[tuple[str, str], dict[str, dict[str | None, str]]] = {}
    for r in rows:
        by_setting = cells.setdefault((r["experiment"], r["cost"]), {}).setdefault(r["controller"], {})
        by_setting[r.get("settings")] = cell(r["metrics"])
    header = ["experiment", "cost", *controllers]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for (experiment, cost), by_controller in cells.items():
        shown = [" / ".join(by_controller.get(c, {"": "-"}).values()) for c in controllers]
        lines.append("| " + " | ".join(_cell(c) for c in (experiment, cost, *shown)) + " |")
    return "\n".join(lines) + "\n"


def cost_table(document: Mapping[str, Any]) -> str:
    """The integral cost of every experiment x cost (rows) and controller (columns), *paper / tuned*."""
    return _pivot(document, "integral_cost", _cost_cell)


#: The name of the file (``OPTIMUM.md``) and key of the cost / best optimum found table.
OPTIMUM = "OPTIMUM"


def optimum_table(document: Mapping[str, Any]) -> str:
    """Cost / the best optimum found, run by run, ``mean (worst)``: experiment x cost by controller.

    Cells are *paper / tuned* where a controller has both; ``-`` where no run has a finite ratio;
    a row whose cost is infinite in some runs (a joint-limit cost at a bound) says over how many
    runs its ratios are.
    """
    return _pivot(document, "cost_ratio_to_optimal_mean", lambda m: ratio_text(m.get) + _finite_share(m))


#: The name of the file (``RATIOS.md``) and key of the table of every row's cost against the optimum.
RATIOS = "RATIOS"


def _finite_share(metrics: Mapping[str, Any]) -> str:
    """`` (finite k/n)`` where only k of a row's n runs have a finite cost (the ratios are over those)."""
    finite, runs = metrics.get("integral_cost_finite_runs"), metrics.get("runs")
    return f" (finite {finite}/{runs})" if finite is not None and runs is not None and finite < runs else ""


def _ratio_row(row: Mapping[str, Any]) -> list[str]:
    m = row["metrics"]
    ratio = m.get("cost_ratio_to_optimal_median")
    shown = ("-" if ratio is None else f"{ratio:.3f}") + _finite_share(m)
    runs = m.get("runs")
    # The pose task's tolerance adds 0.1 mrad; its steps are under their own name.
    steps = m.get("steps_to_0.1mm_0.1mrad_median", m.get("steps_to_0.1mm_median"))
    reached = "-" if runs is None or m.get("success_rate") is None else str(round(m["success_rate"] * runs))
    label = row["controller"] + ("" if row.get("settings") in (None, "paper") else f" ({row['settings']})")
    return [row["experiment"], row["cost"], label, shown, reached, "-" if steps is None else f"{steps:g}"]


def ratio_table(document: Mapping[str, Any]) -> str:
    """Median integral cost / optimum, runs within the tolerance and median steps to it, every row.

    Rows without a ratio (experiments with no optimum) are left out; an empty table has its
    header only.
    """
    header = ["experiment", "cost", "controller", "median cost / optimum", "runs within tolerance"]
    lines = ["| " + " | ".join([*header, "median steps to it"]) + " |", "|" + "---|" * (len(header) + 1)]
    for row in document["results"]:
        if "cost_ratio_to_optimal_median" in row["metrics"]:
            lines.append("| " + " | ".join(_cell(c) for c in _ratio_row(row)) + " |")
    return "\n".join(lines) + "\n"


def markdown_tables(document: Mapping[str, Any]) -> dict[str, str]:
    """Every table of a compare document in Markdown, by experiment row name; ``PAPER``: the figures."""
    tables = tables_of(document)
    generated = {
        PAPER: paper_table(tables),
        COSTS: cost_table(document),
        RATIOS: ratio_table(document),
        OPTIMUM: optimum_table(document),
    }
    return {**{t.experiment: markdown_table(t) for t in tables}, **generated}


def write_markdown(document: Mapping[str, Any], folder: str | Path) -> list[Path]:
    """Write one ``EXPERIMENT.md`` per experiment of ``document`` into ``folder``; the paths written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for experiment, text in markdown_tables(document).items():
        path = folder / f"{experiment}.md"
        write_text_atomically(path, text)
        written.append(path)
    return written


__all__ = [
    "COSTS",
    "OPTIMUM",
    "PAPER",
    "RATIOS",
    "cost_table",
    "load_compare_json",
    "markdown_table",
    "markdown_tables",
    "optimum_table",
    "paper_table",
    "ratio_table",
    "selected_table",
    "tables_of",
    "write_markdown",
]

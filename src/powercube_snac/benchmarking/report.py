"""The benchmark's outputs: its JSON document, its Markdown tables and its figure.

The JSON document (``format`` ``"powercube-snac-benchmark"``, version 1)::

    {"format": ..., "format_version": 1,
     "settings": {"targets", "steps", "seed", "block", "optimal_targets", "tuning_runs",
                  "tuning_seed", "train_targets", "train_seed", "tolerances": {measure: SI}},
     "arms": [{"name", "joints", "joint_names", "identity", "box": [lower, upper], "notes"}],
     "cells": [{"robot", "task", "cost", "controller", "settings": "paper" | "tuned",
                "params", "critic": null | {"source": "shipped" | "trained", ...},
                "metrics": {...}}],            # the metrics of benchmarking.metrics
     "skipped": [{"robot", "task", "cost", "controller", "setting", "reason"}],  # null: every
     "critics": [{"group", "source", ...}], "tuned": [{"group", "controller", "params", ...}],
     "meta": {"package", "machine", "executor", "jobs": {"computed", "reused"}, "seconds"}}

Everything but ``meta`` and the metrics' ``step_us_median`` (:func:`without_timing`) is
the same on any rerun of the same command, on any executor, with any number of
workers, resumed or not.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..comparison.plots import save_figure, subplots
from ..environment import describe_environment
from ..exceptions import BenchmarkFileError
from ..tasks import as_task
from .grid import BLOCK, TUNING_SEED
from .metrics import TIMING
from .sweep import Benchmark

#: Name and version of the JSON document.
FORMAT, FORMAT_VERSION = "powercube-snac-benchmark", 1


def to_json(bench: Benchmark, *, executor: str, package: str) -> dict[str, Any]:
    """The JSON document of ``bench`` (module docstring)."""
    s = bench.settings
    tasks = sorted({cell["task"] for cell in bench.cells})
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "settings": {
            "targets": s.targets,
            "steps": s.steps,
            "seed": s.seed,
            "block": BLOCK,
            "optimal_targets": s.optimal_runs,
            "tuning_runs": s.tuning_runs,
            "tuning_seed": TUNING_SEED,
            "train_targets": s.train_targets,
            "train_seed": s.train_seed,
            "tolerances": {m.name: m.tolerance for name in tasks for m in as_task(name).measures},
        },
        "arms": [arm.to_json() for arm in bench.arms],
        "cells": bench.cells,
        "skipped": [skip.to_json() for skip in bench.skipped],
        "critics": bench.critics,
        "tuned": bench.tuned,
        "meta": {
            "package": package,
            "machine": describe_environment(),
            "executor": executor,
            "jobs": dict(bench.jobs),
            "seconds": round(bench.seconds, 3),
        },
    }


def without_timing(document: dict[str, Any]) -> dict[str, Any]:
    """The document without ``meta`` and the timing metrics: what every rerun reproduces exactly."""
    plain = {key: value for key, value in document.items() if key != "meta"}
    plain["cells"] = [
        {**cell, "metrics": {k: v for k, v in cell["metrics"].items() if k not in TIMING}}
        for cell in document["cells"]
    ]
    return plain


def _number(value: float | None, digits: int) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def _row(cell: dict[str, Any], measures: Sequence[tuple[str, str]]) -> str:
    m = cell["metrics"]
    name = cell["controller"] + (" (tuned)" if cell["settings"] == "tuned" else "")
    steps = f"{_number(m['steps_median'], 0)} / {_number(m['steps_p95'], 0)}"
    errors = [_number(m[f"{measure}_error_{unit}_p90"], 3) for measure, unit in measures]
    ratio = m["cost_ratio_to_optimal_median"]
    infinite = f" ({m['infinite_cost_runs']} inf)" if m["infinite_cost_runs"] else ""
    ratio_text = ("–" if ratio is None else f"{ratio:.3f}") + infinite
    cells = [
        cell["robot"],
        cell["cost"],
        name,
        f"{m['success_rate']:.2f}",
        steps,
        *errors,
        f"{m['joint_limit_runs_percent']:.0f}",
        ratio_text,
        _number(m["step_us_median"], 0),
    ]
    return "| " + " | ".join(cells) + " |"


#: The keys of the document, of each cell and of each skip (the module docstring's format).
DOCUMENT_KEYS = ("format", "format_version", "settings", "arms", "cells", "skipped")
CELL_KEYS = ("robot", "task", "cost", "controller", "settings", "params", "metrics")


def load_json(path: str | Path) -> dict[str, Any]:
    """Read and check a benchmark document (``python -m powercube_snac.benchmark --json FILE``).

    Raises:
        BenchmarkFileError: The file is missing, not JSON, of another format or version, or lacks a key.
    """
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise BenchmarkFileError(str(path), f"cannot read it ({exc.strerror})") from exc
    except json.JSONDecodeError as exc:
        raise BenchmarkFileError(str(path), f"not JSON (line {exc.lineno}: {exc.msg})") from exc
    again = "; write it with `python -m powercube_snac.benchmark --json FILE`"
    if not isinstance(document, dict) or (document.get("format"), document.get("format_version")) != (
        FORMAT,
        FORMAT_VERSION,
    ):
        raise BenchmarkFileError(str(path), f"not a {FORMAT} v{FORMAT_VERSION} document{again}")
    missing = [key for key in DOCUMENT_KEYS if key not in document]
    missing += [
        f"cells[{i}].{key}"
        for i, cell in enumerate(document.get("cells") or [])
        for key in CELL_KEYS
        if not isinstance(cell, dict) or key not in cell
    ]
    if missing:
        raise BenchmarkFileError(str(path), f"lacks {', '.join(missing[:5])}{again}")
    return document


def markdown(document: dict[str, Any]) -> str:
    """One table per task (arm x cost x controller), and what did not run, as Markdown."""
    s = document["settings"]
    lines = [
        f"{s['targets']} seeded random reachable targets per arm, task and cost (seed {s['seed']}), each "
        f"from its own start, at most {s['steps']} steps; success: every error within tolerance "
        f"({', '.join(f'{k} {v:g}' for k, v in s['tolerances'].items())} [m, rad]); steps median / p95 over "
        f"the runs that succeed; errors p90 at the run's end; limits: % runs touching the cost's joint "
        f"bounds; cost/opt: median over the first {s['optimal_targets']} targets of the integral cost over "
        f"the best optimum found (whole-horizon runs); step: median controller call [us].",
        "",
    ]
    for task in dict.fromkeys(cell["task"] for cell in document["cells"]):
        measures = [(m.name, m.unit) for m in as_task(task).measures]
        errors = [f"{name} p90 [{unit}]" for name, unit in measures]
        header = [
            "arm",
            "cost",
            "controller",
            "success",
            "steps med / p95",
            *errors,
            "limits [%]",
            "cost/opt",
            "step [us]",
        ]
        lines += [f"### {task}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += [_row(cell, measures) for cell in document["cells"] if cell["task"] == task]
        lines.append("")
    if document["skipped"]:
        lines += ["Not run:", ""]
        for skip in document["skipped"]:
            where = " / ".join(
                str(skip[k])
                for k in ("robot", "task", "cost", "controller", "setting")
                if skip[k] is not None
            )
            lines.append(f"* {where or 'everywhere'}: {skip['reason']}")
    return "\n".join(lines).rstrip() + "\n"


def plot(document: dict[str, Any], path: Path) -> Path:
    """Success rate (colour) and median steps (text) of every cell, one panel per task, as a PNG."""
    tasks = list(dict.fromkeys(cell["task"] for cell in document["cells"]))
    fig, axes = subplots(len(tasks), 1, figsize=(14, 4.5 * len(tasks)), squeeze=False)
    for ax, task in zip(axes[:, 0], tasks):
        cells = [cell for cell in document["cells"] if cell["task"] == task]
        rows = list(
            dict.fromkeys(c["controller"] + (" (tuned)" if c["settings"] == "tuned" else "") for c in cells)
        )
        columns = list(dict.fromkeys(f"{c['robot']}\n{c['cost']}" for c in cells))
        rate = np.full((len(rows), len(columns)), np.nan)
        for c in cells:
            i = rows.index(c["controller"] + (" (tuned)" if c["settings"] == "tuned" else ""))
            j = columns.index(f"{c['robot']}\n{c['cost']}")
            rate[i, j] = c["metrics"]["success_rate"]
            steps = c["metrics"]["steps_median"]
            ax.text(j, i, "–" if steps is None else f"{steps:.0f}", ha="center", va="center", fontsize=7)
        image = ax.imshow(rate, vmin=0.0, vmax=1.0, cmap="RdYlGn", aspect="auto")
        ax.set_xticks(range(len(columns)), columns, fontsize=7)
        ax.set_yticks(range(len(rows)), rows, fontsize=8)
        ax.set_title(f"{task}: success rate (colour), median steps to tolerance (text); blank: not run")
        fig.colorbar(image, ax=ax, fraction=0.02)
    return save_figure(fig, path)

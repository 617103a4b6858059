"""Tables of a benchmark run: ``python -m powercube_snac.bench_report FILE``.

``FILE`` is what ``pytest benchmarks --benchmark-only --benchmark-json FILE``
wrote. The output (Markdown) has, per group, the time per operating point of
every method and way (median, mean and standard deviation [us]); the SNAC's
ratio to the pseudoinverse method of Tables III and IV next to the paper's; the
DOF-scaling growth factors; and the training throughput.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import paper
from .exceptions import BenchmarkFileError

#: Per group: the pseudoinverse method the SNAC is compared with, and the paper's ratio.
REFERENCES: dict[str, tuple[str, float]] = {
    "table3-minimum-norm": ("minimum_norm", paper.TABLE_III_US["snac"] / paper.TABLE_III_US["pinv"]),
    "table4-joint-limit": ("nullspace_gradient", paper.TABLE_IV_US["snac"] / paper.TABLE_IV_US["pinv"]),
    "external": ("minimum_norm", float("nan")),
}


@dataclass(frozen=True)
class Row:
    """One benchmark: its labels and its per-call statistics [us].

    Attributes:
        group: pytest-benchmark group.
        method: Method name (``snac``, ``minimum_norm``, ...).
        way: ``law`` (given x and J), ``step`` (full step) or ``training``.
        median_us: Median time per call [us].
        mean_us: Mean [us].
        std_us: Standard deviation [us].
        rounds: Rounds measured.
        extra: The benchmark's ``extra_info``.
    """

    group: str
    method: str
    way: str
    median_us: float
    mean_us: float
    std_us: float
    rounds: int
    extra: dict[str, Any] = field(default_factory=dict)


def load(path: str | Path) -> tuple[list[Row], dict[str, Any]]:
    """Rows and machine description of a ``--benchmark-json`` file.

    Raises:
        BenchmarkFileError: Missing file, not JSON, or not pytest-benchmark's format.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as exc:
        raise BenchmarkFileError(str(path), f"cannot read it ({exc})") from exc
    except json.JSONDecodeError as exc:
        raise BenchmarkFileError(str(path), f"not JSON ({exc})") from exc
    if not isinstance(data, dict) or not isinstance(data.get("benchmarks"), list):
        raise BenchmarkFileError(str(path), "no 'benchmarks' list; write it with --benchmark-json")
    rows = []
    for entry in data["benchmarks"]:
        try:
            extra, stats = entry.get("extra_info", {}), entry["stats"]
            params = entry.get("params") or {}
            rows.append(
                Row(
                    group=str(entry.get("group") or ""),
                    method=str(extra.get("method") or params.get("method") or entry["name"]),
                    way=str(extra.get("way") or params.get("way") or ""),
                    median_us=float(stats["median"]) * 1e6,
                    mean_us=float(stats["mean"]) * 1e6,
                    std_us=float(stats["stddev"]) * 1e6,
                    rounds=int(stats["rounds"]),
                    extra=dict(extra),
                )
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise BenchmarkFileError(
                str(path), f"benchmark {entry.get('name', '?')!r} lacks stats ({exc!r})"
            ) from exc
    return rows, {key: data.get(key) for key in ("machine_info", "commit_info", "datetime")}


def _table(header: Sequence[str], lines: Sequence[Sequence[object]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(cell) for cell in line) + " |" for line in lines]
    return out


def _us(value: float) -> str:
    return f"{value:.2f}" if value < 100 else f"{value:.0f}"


def point_table(rows: list[Row], group: str) -> list[str]:
    """Per-point times of one group, by way then median."""
    chosen = sorted((r for r in rows if r.group == group), key=lambda r: (r.way, r.median_us))
    lines = [(r.method, r.way, _us(r.median_us), _us(r.mean_us), _us(r.std_us), r.rounds) for r in chosen]
    return _table(("method", "way", "median [us]", "mean [us]", "std [us]", "rounds"), lines)


def ratios(rows: list[Row], group: str) -> list[str]:
    """SNAC / reference per way (medians and means), with the paper's ratio (of means)."""
    reference, paper_ratio = REFERENCES[group]
    lines = []
    for way in sorted({r.way for r in rows if r.group == group}):
        by_method = {r.method: r for r in rows if r.group == group and r.way == way}
        if "snac" in by_method and reference in by_method:
            snac, ref = by_method["snac"], by_method[reference]
            lines.append(
                (
                    f"snac / {reference}",
                    way,
                    f"{snac.median_us / ref.median_us:.3f}",
                    f"{snac.mean_us / ref.mean_us:.3f}",
                    "" if paper_ratio != paper_ratio else f"{paper_ratio:.3f}",
                )
            )
    return _table(("ratio", "way", "of medians", "of means", "paper (means)"), lines) if lines else []


def dof_growth(rows: list[Row]) -> list[str]:
    """Median per DOF and method, and the growth from the fewest to the most joints."""
    chosen = [r for r in rows if r.group == "dof-scaling" and "dof" in r.extra]
    if not chosen:
        return []
    dofs = sorted({int(r.extra["dof"]) for r in chosen})
    methods = sorted({r.method for r in chosen}, key=lambda m: m != "snac")
    median = {(r.method, int(r.extra["dof"])): r.median_us for r in chosen}
    lines: list[Sequence[object]] = [
        (dof, *(_us(median[(m, dof)]) if (m, dof) in median else "" for m in methods)) for dof in dofs
    ]
    lo, hi = dofs[0], dofs[-1]
    growth, slope = [], []
    for m in methods:
        if (m, lo) in median and (m, hi) in median:
            growth.append(f"x{median[(m, hi)] / median[(m, lo)]:.3f}")
            slope.append(f"{1e3 * (median[(m, hi)] - median[(m, lo)]) / (hi - lo):.1f}")
        else:
            growth.append("")
            slope.append("")
    lines.append((f"growth {lo} -> {hi}", *growth))
    lines.append(("ns per extra joint", *slope))
    return _table(("DOF", *(f"{m} [us]" for m in methods)), lines)


def training_table(rows: list[Row]) -> list[str]:
    """Wall time and throughput of the training benchmarks."""
    chosen = sorted(
        (r for r in rows if r.group == "training"), key=lambda r: (r.extra.get("cost", ""), r.median_us)
    )
    lines = [
        (
            r.extra.get("cost", ""),
            r.extra.get("targets", ""),
            f"{r.median_us / 1e6:.2f}",
            f"{float(r.extra.get('targets_per_s', float('nan'))):.0f}",
            r.rounds,
        )
        for r in chosen
    ]
    return _table(("cost", "targets", "median [s]", "targets/s", "rounds"), lines) if lines else []


def machine_line(meta: dict[str, Any]) -> str:
    """CPU, Python and date of the run."""
    info = meta.get("machine_info") or {}
    cpu = info.get("cpu") or {}
    commit = meta.get("commit_info") or {}
    return (
        f"Machine: {cpu.get('brand_raw', info.get('processor', '?'))}, {cpu.get('count', '?')} cores; "
        f"Python {info.get('python_version', '?')}; {meta.get('datetime', '?')}; "
        f"commit {str(commit.get('id', '?'))[:10]}{' (dirty)' if commit.get('dirty') else ''}"
    )


def render(rows: list[Row], meta: dict[str, Any]) -> str:
    """The Markdown report."""
    out = [machine_line(meta), ""]
    for group in ("table3-minimum-norm", "table4-joint-limit", "external"):
        if any(r.group == group for r in rows):
            out += [f"### {group}", "", *point_table(rows, group), ""]
            table = ratios(rows, group)
            if table:
                out += [*table, ""]
    growth = dof_growth(rows)
    if growth:
        out += ["### dof-scaling (control law given x and J)", "", *growth, ""]
    training = training_table(rows)
    if training:
        out += ["### training", "", *training, ""]
    others = sorted({r.group for r in rows} - {*REFERENCES, "dof-scaling", "training"})
    for group in others:
        out += [f"### {group}", "", *point_table(rows, group), ""]
    return "\n".join(out).rstrip() + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Print the report of a benchmark JSON file; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m powercube_snac.bench_report",
        description="Tables of `pytest benchmarks --benchmark-only --benchmark-json FILE`.",
    )
    parser.add_argument("file", type=Path, help="the --benchmark-json file")
    args = parser.parse_args(argv)
    try:
        rows, meta = load(args.file)
    except BenchmarkFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    sys.stdout.write(render(rows, meta))
    return 0


if __name__ == "__main__":
    sys.exit(main())

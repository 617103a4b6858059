"""The stand-alone tables of a benchmark run: DOF scaling, training, clearance, scenes, throughput.

``bench-report`` (:mod:`.bench_report`) prints them after the Tables III/IV
tiers; the docs take one at a time (:func:`.bench_report.section`).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .bench_report import Row

#: The benchmark method label of the paper's critic, the numerator of the Tables III/IV ratios.
CRITIC = "snac"


def markdown_table(header: Sequence[str], lines: Sequence[Sequence[object]]) -> list[str]:
    """A Markdown table's lines: the header, its rule, one line per row."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(cell) for cell in line) + " |" for line in lines]
    return out


def microseconds(value: float) -> str:
    """A time in us as the report shows it: two decimals under 100 us, none above."""
    return f"{value:.2f}" if value < 100 else f"{value:.0f}"


def dof_growth(rows: list[Row]) -> list[str]:
    """Median per DOF and method, and the growth from the fewest to the most joints."""
    chosen = [r for r in rows if r.group == "dof-scaling" and "dof" in r.extra]
    if not chosen:
        return []
    dofs = sorted({int(r.extra["dof"]) for r in chosen})
    methods = sorted({r.method for r in chosen}, key=lambda m: (not m.startswith(CRITIC), m))
    median = {(r.method, int(r.extra["dof"])): r.median_us for r in chosen}
    lines: list[Sequence[object]] = [
        (dof, *(microseconds(median[(m, dof)]) if (m, dof) in median else "" for m in methods))
        for dof in dofs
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
    return markdown_table(("DOF", *(f"{m} [us]" for m in methods)), lines)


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
    return markdown_table(("cost", "targets", "median [s]", "targets/s", "rounds"), lines) if lines else []


#: The groups of the clearance queries, of the tiny trainings per cost and of the steps in a scene.
CLEARANCE, CLEARANCE_TRAINING, SCENE_STEPS = "clearance", "clearance-training", "clearance-steps"


def clearance_table(rows: list[Row]) -> list[str]:
    """The clearance queries per configuration over the bare FK + Jacobian of their group."""
    chosen = [r for r in rows if r.group == CLEARANCE]
    reference = next((r.median_us for r in chosen if r.way == "reference"), None)
    lines = [
        (
            r.method,
            r.way,
            r.extra.get("pairs", ""),
            microseconds(r.median_us),
            f"{r.median_us / reference:.1f}" if reference else "",
        )
        for r in chosen
    ]
    return markdown_table(("scene", "query", "pairs", "median [us]", "/ FK+J"), lines) if lines else []


def clearance_training(rows: list[Row]) -> list[str]:
    """The tiny trainings' wall time per cost, and each over the joint-limit cost's."""
    chosen = {
        r.method.removeprefix("train-"): r.median_us / 1e6 for r in rows if r.group == CLEARANCE_TRAINING
    }
    base = chosen.get("joint-limit")
    lines = [(cost, f"{s:.1f}", f"{s / base:.1f}" if base else "") for cost, s in sorted(chosen.items())]
    return markdown_table(("cost", "training [s]", "/ joint-limit"), lines) if lines else []


def scene_steps(rows: list[Row]) -> list[str]:
    """Each controller's step without a scene and in one, and their ratio."""
    at = {(r.method, r.extra.get("scene")): r.median_us for r in rows if r.group == SCENE_STEPS}
    methods = sorted({method for method, _ in at}, key=lambda m: at.get((m, "scene-free"), 0.0))
    lines = []
    for method in methods:
        free, scene = at.get((method, "scene-free")), at.get((method, "scene"))
        ratio = f"{scene / free:.1f}" if free and scene else ""
        lines.append(
            (method, microseconds(free) if free else "", microseconds(scene) if scene else "", ratio)
        )
    header = ("controller", "without a scene [us]", "in the scene [us]", "ratio")
    return markdown_table(header, lines) if lines else []


#: The groups of the throughput benchmarks: the engine's own jobs, the benchmark command's sweep, and
#: the machine's ceiling (the same jobs, then pure arithmetic, on a plain process pool).
THROUGHPUT = ("engine", "benchmark-sweep", "process-pool", "process-pool-spin")


def throughput(rows: list[Row]) -> list[str]:
    """Each throughput benchmark's pairs: the median round per worker count, the speedup, the load.

    A pair is the benchmarks of one ``extra_info["pair"]`` (a run without pairs is one
    pair); its speedup is the 1-worker median over the 2-worker one. A benchmark with
    several pairs ends with a line of the median speedup over its pairs.
    """
    pairs: dict[tuple[str, int], dict[int, Row]] = {}
    for r in rows:
        if r.group in THROUGHPUT:
            pairs.setdefault((r.group, int(r.extra.get("pair", 0))), {})[int(r.extra["workers"])] = r
    lines: list[Sequence[object]] = []
    for group in sorted({group for group, _ in pairs}):
        speedups = []
        for pair in sorted(p for g, p in pairs if g == group):
            by_workers = pairs[group, pair]
            one, two = by_workers.get(1), by_workers.get(2)
            speedup = one.median_us / two.median_us if one and two else None
            speedups += [speedup] if speedup else []
            lines.append(
                (
                    group,
                    pair,
                    next(iter(by_workers.values())).extra.get("jobs", ""),
                    *(f"{r.median_us / 1e6:.2f}" if r else "" for r in (one, two)),
                    f"{speedup:.2f}" if speedup else "",
                    " / ".join(
                        f"{r.extra.get('load_average_before', float('nan')):.2f}" for r in (one, two) if r
                    ),
                )
            )
        if len(speedups) > 1:
            lines.append((group, "median", "", "", "", f"**{statistics.median(speedups):.2f}**", ""))
    header = ("benchmark", "pair", "jobs", "1 worker [s]", "2 workers [s]", "speedup", "load before (1 / 2)")
    return markdown_table(header, lines) if lines else []


@dataclass(frozen=True)
class Section:
    """A table of the report that stands alone.

    Attributes:
        title: Its heading in the report.
        groups: The benchmark groups it shows (the report gives them no table of their own).
        table: Its Markdown lines from the run's rows (none if the run timed none of its groups).
    """

    title: str
    groups: tuple[str, ...]
    table: Callable[[list[Row]], list[str]]


#: The sections of the report one can take alone (the docs' ``bench-table`` directive), in report order.
SECTIONS = {
    "dof-scaling": Section("dof-scaling (control law given x and J)", ("dof-scaling",), dof_growth),
    "training": Section("training", ("training",), training_table),
    "clearance": Section("clearance queries", (CLEARANCE,), clearance_table),
    "clearance-training": Section(
        "training per cost (300 targets)", (CLEARANCE_TRAINING,), clearance_training
    ),
    "scene-steps": Section("steps in a scene", (SCENE_STEPS,), scene_steps),
    "throughput": Section("throughput of the engine", THROUGHPUT, throughput),
}

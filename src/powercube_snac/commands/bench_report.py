"""Tables of a benchmark run: ``python -m powercube_snac bench-report FILE``.

``FILE`` is what ``pytest benchmarks --benchmark-only --benchmark-json FILE``
wrote. The output (Markdown) has, for Tables III and IV, one table per tier
(``numpy``, ``compiled``, ``qp``: the benchmarks' ``extra_info["tier"]``) with
the time per operating point of every method, law and full step, and the full
step over the bare Pinocchio FK + Jacobian call timed in the same run; then
the SNAC's ratios to both pseudoinverse variants *within* each tier next to
the paper's ratio, and the cross-tier ratios, labelled as such. The pose steps
(group ``pose``) get the same tier tables, over the bare 6-D kinematics
(``computeFrameJacobian`` + ``updateFramePlacement``) timed in the same run.
Then the DOF-scaling growth factors, the training throughput, the clearance
queries, the tiny trainings per cost and the steps in a scene, and the other
groups' times.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import paper
from ..exceptions import BenchmarkFileError, InvalidInputError
from ..files import write_text_atomically
from .bench_sections import CRITIC, SECTIONS, markdown_table, microseconds

#: Tiers in report order; a tier ratio is only taken between two methods of one tier.
TIERS: tuple[str, ...] = ("numpy", "compiled", "qp")
#: The tier of the solver-backed methods (no pseudoinverse to compare the critic with).
QP_TIER = "qp"

#: Per tiered group: the pseudoinverse variants the SNAC is compared with, and the paper's ratio.
TIER_REFERENCES: dict[str, tuple[tuple[str, ...], float]] = {
    "table3-minimum-norm": (
        ("minimum-norm-svd", "minimum-norm-cholesky"),
        paper.TABLE_III_US["snac"] / paper.TABLE_III_US["pinv"],
    ),
    "table4-joint-limit": (
        ("nullspace-gradient-svd", "nullspace-gradient-cholesky"),
        paper.TABLE_IV_US["snac"] / paper.TABLE_IV_US["pinv"],
    ),
}

#: The group and method of the bare Pinocchio FK + Jacobian reference.
KINEMATICS = ("kinematics", "pinocchio-fk-jacobian")
#: The group and method of the bare 6-D reference (``computeFrameJacobian`` + ``updateFramePlacement``).
POSE_KINEMATICS = ("pose-kinematics", "pinocchio-frame-jacobian-placement")
#: The group of the pose steps (every tier), judged against :data:`POSE_KINEMATICS`.
POSE = "pose"

#: Per group of full steps: its yardstick (group, method) and how the report names it.
_FK_J = "Bare Pinocchio FK + Jacobian (`robot.kinematics(q, check=False)`)"
YARDSTICKS: dict[str, tuple[tuple[str, str], str]] = {
    "table3-minimum-norm": (KINEMATICS, _FK_J),
    "table4-joint-limit": (KINEMATICS, _FK_J),
    POSE: (POSE_KINEMATICS, "Bare Pinocchio 6-D kinematics (`computeFrameJacobian`, `updateFramePlacement`)"),
}

#: The goal for every full step in the compiled tier: within this factor of the bare kinematics.
STEP_GOAL = 3.0

#: Per untiered group (older files, ``external``): the reference method and the paper's ratio.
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
        way: ``law`` (given x and J), ``step`` (full step), ``kinematics`` or ``training``.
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

    @property
    def tier(self) -> str:
        """``extra_info["tier"]``, or ``""`` for an untiered benchmark."""
        return str(self.extra.get("tier") or "")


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


def point_table(rows: list[Row], group: str) -> list[str]:
    """Per-point times of one group, by way then median."""
    chosen = sorted((r for r in rows if r.group == group), key=lambda r: (r.way, r.median_us))
    lines = [
        (
            r.method,
            r.way,
            microseconds(r.median_us),
            microseconds(r.mean_us),
            microseconds(r.std_us),
            r.rounds,
        )
        for r in chosen
    ]
    return markdown_table(("method", "way", "median [us]", "mean [us]", "std [us]", "rounds"), lines)


def ratios(rows: list[Row], group: str) -> list[str]:
    """SNAC / reference per way (medians and means), with the paper's ratio (of means)."""
    reference, paper_ratio = REFERENCES[group]
    lines = []
    for way in sorted({r.way for r in rows if r.group == group}):
        by_method = {r.method: r for r in rows if r.group == group and r.way == way}
        if CRITIC in by_method and reference in by_method:
            snac, ref = by_method[CRITIC], by_method[reference]
            lines.append(
                (
                    f"snac / {reference}",
                    way,
                    f"{snac.median_us / ref.median_us:.3f}",
                    f"{snac.mean_us / ref.mean_us:.3f}",
                    "" if paper_ratio != paper_ratio else f"{paper_ratio:.3f}",
                )
            )
    return markdown_table(("ratio", "way", "of medians", "of means", "paper (means)"), lines) if lines else []


def _tiers(rows: list[Row], group: str) -> list[str]:
    present = {r.tier for r in rows if r.group == group}
    return [t for t in TIERS if t in present] + sorted(present - set(TIERS))


def kinematics_median(rows: list[Row], reference: tuple[str, str] = KINEMATICS) -> float | None:
    """Median of the bare kinematics call ``reference`` (group, method) [us], if it was timed."""
    chosen = [r for r in rows if (r.group, r.method) == reference]
    return chosen[0].median_us if chosen else None


def tier_tables(rows: list[Row], group: str) -> list[str]:
    """One table per tier: law and full-step medians and means, and the step over the bare kinematics."""
    kinematics = kinematics_median(rows, YARDSTICKS.get(group, (KINEMATICS, ""))[0])
    out: list[str] = []
    for tier in _tiers(rows, group):
        by_key = {(r.method, r.way): r for r in rows if r.group == group and r.tier == tier}
        methods = sorted(
            {m for m, _ in by_key},
            key=lambda m: (m != CRITIC, by_key[(m, "step")].median_us if (m, "step") in by_key else 0.0),
        )
        lines = []
        for m in methods:
            law, step = by_key.get((m, "law")), by_key.get((m, "step"))
            lines.append(
                (
                    m,
                    microseconds(law.median_us) if law else "",
                    microseconds(step.median_us) if step else "",
                    microseconds(law.mean_us) if law else "",
                    microseconds(step.mean_us) if step else "",
                    f"{step.median_us / kinematics:.2f}" if step and kinematics else "",
                )
            )
        header = ("method", "law median [us]", "step median [us]", "law mean [us]", "step mean [us]")
        out += [f"{tier} tier:", "", *markdown_table((*header, "step / FK+J"), lines), ""]
    return out


def _ratio_line(label: str, way: str, a: Row, b: Row, *extra: str) -> tuple[str, ...]:
    return (label, way, f"{a.median_us / b.median_us:.3f}", f"{a.mean_us / b.mean_us:.3f}", *extra)


def tier_ratios(rows: list[Row], group: str) -> list[str]:
    """SNAC / each pseudoinverse variant within each tier, then the cross-tier ratios, labelled."""
    references, paper_ratio = TIER_REFERENCES[group]
    at = {(r.tier, r.method, r.way): r for r in rows if r.group == group}
    within: list[Sequence[object]] = []
    across: list[Sequence[object]] = []
    tiers = [t for t in _tiers(rows, group) if t != QP_TIER]
    for tier in tiers:
        for reference in references:
            for way in ("law", "step"):
                snac, ref = at.get((tier, CRITIC, way)), at.get((tier, reference, way))
                if snac and ref:
                    line = _ratio_line(f"snac / {reference}", way, snac, ref, f"{paper_ratio:.3f}")
                    within.append((tier, *line))
    for snac_tier in tiers:
        for ref_tier in tiers:
            if snac_tier == ref_tier:
                continue
            for reference in references:
                snac, ref = at.get((snac_tier, CRITIC, "step")), at.get((ref_tier, reference, "step"))
                if snac and ref:
                    label = f"cross-tier: snac ({snac_tier}) / {reference} ({ref_tier})"
                    across.append(_ratio_line(label, "step", snac, ref))
    out = []
    if within:
        within_header = ("tier", "ratio", "way", "of medians", "of means", "paper (means)")
        out += ["Within-tier ratios:", "", *markdown_table(within_header, within), ""]
    if across:
        across_header = ("ratio (not like for like)", "way", "of medians", "of means")
        out += [
            "Cross-tier ratios (different implementation tiers):",
            "",
            *markdown_table(across_header, across),
            "",
        ]
    return out


def step_goal(rows: list[Row], groups: Sequence[str] = tuple(TIER_REFERENCES)) -> list[str]:
    """Every compiled-tier full step of ``groups`` over their bare kinematics call, against the 3x goal."""
    reference, name = YARDSTICKS[groups[0]]
    kinematics = kinematics_median(rows, reference)
    if kinematics is None:
        return []
    chosen = sorted(
        (r for r in rows if r.tier == "compiled" and r.way == "step" and r.group in groups),
        key=lambda r: (r.group, r.median_us),
    )
    lines = [
        (
            r.group,
            r.method,
            microseconds(r.median_us),
            f"{r.median_us / kinematics:.2f}",
            "yes" if r.median_us <= STEP_GOAL * kinematics else "no",
        )
        for r in chosen
    ]
    header = ("group", "method", "step median [us]", "/ FK+J", f"within {STEP_GOAL:g}x")
    head = f"{name}: {microseconds(kinematics)} us median."
    return [head, "", *markdown_table(header, lines)] if lines else [head]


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


def section(path: str | Path, name: str) -> tuple[list[str], dict[str, Any]]:
    """The table of the section ``name`` of :data:`SECTIONS` of a benchmark run, and the run's machine.

    Raises:
        InvalidInputError: No such section (the message lists them).
        BenchmarkFileError: The file is not a benchmark run (:func:`load`), or it timed none of
            the section's benchmarks.
    """
    if name not in SECTIONS:
        raise InvalidInputError(f"no bench-report section {name!r}; the sections are {', '.join(SECTIONS)}")
    rows, meta = load(path)
    table = SECTIONS[name].table(rows)
    if not table:
        raise BenchmarkFileError(str(path), f"times none of the benchmarks of section {name!r}")
    return table, meta


def render(rows: list[Row], meta: dict[str, Any]) -> str:
    """The Markdown report."""
    out = [machine_line(meta), ""]
    for group in ("table3-minimum-norm", "table4-joint-limit", "external"):
        if not any(r.group == group for r in rows):
            continue
        if group in TIER_REFERENCES and all(r.tier for r in rows if r.group == group):
            out += [f"### {group}", "", *tier_tables(rows, group), *tier_ratios(rows, group)]
            continue
        out += [f"### {group}", "", *point_table(rows, group), ""]
        table = ratios(rows, group)
        if table:
            out += [*table, ""]
    goal = step_goal(rows)
    if goal:
        out += ["### full step against the bare kinematics", "", *goal, ""]
    if any(r.group == POSE for r in rows):
        out += [f"### {POSE}", "", *tier_tables(rows, POSE)]
        pose_goal = step_goal(rows, (POSE,))
        if pose_goal:
            out += ["### pose step against the bare 6-D kinematics", "", *pose_goal, ""]
    for part in SECTIONS.values():
        table = part.table(rows)
        if table:
            out += [f"### {part.title}", "", *table, ""]
    shown = {*REFERENCES, KINEMATICS[0], POSE, POSE_KINEMATICS[0]}
    shown |= {group for part in SECTIONS.values() for group in part.groups}
    others = sorted({r.group for r in rows} - shown)
    for group in others:
        out += [f"### {group}", "", *point_table(rows, group), ""]
    return "\n".join(out).rstrip() + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Print the report of a benchmark JSON file; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m powercube_snac bench-report",
        description="Tables of `pytest benchmarks --benchmark-only --benchmark-json FILE`.",
    )
    parser.add_argument("file", type=Path, help="the --benchmark-json file")
    parser.add_argument(
        "--compact",
        type=Path,
        metavar="OUT",
        help="also write the file to OUT without its per-round timings (a run to commit: the report "
        "needs only the statistics)",
    )
    args = parser.parse_args(argv)
    try:
        rows, meta = load(args.file)
    except BenchmarkFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.compact is not None:
        write_compact(args.file, args.compact)
    sys.stdout.write(render(rows, meta))
    return 0


def write_compact(source: str | Path, target: str | Path) -> Path:
    """Write the ``--benchmark-json`` file ``source`` to ``target`` without ``stats["data"]``.

    pytest-benchmark keeps every round's time there (100 MB for the Tables III/IV
    run); :func:`load` and :func:`render` read only the statistics, which stay.

    Raises:
        BenchmarkFileError: ``source`` is not a benchmark file (:func:`load`).
    """
    load(source)
    document = json.loads(Path(source).read_text())
    for entry in document["benchmarks"]:
        entry.get("stats", {}).pop("data", None)
    text = json.dumps(document, indent=1, sort_keys=True) + "\n"
    return write_text_atomically(target, text)

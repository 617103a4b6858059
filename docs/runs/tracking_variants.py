"""The critic variants of docs/tracking.md: the joint-limit path family, with the guard and without.

Trains the PowerCube's joint-limit critic with each training option of the
table (``python -m powercube_snac.training --cost joint-limit OPTION``, the
paper's 500 000 targets, seed 0), then runs the tracking experiment with it
(``python -m powercube_snac.compare --critic F --experiments tracking --costs
joint-limit --controllers snac snac-paper --no-optimal --overshoot-guard``):
``snac`` is the critic with the overshoot guard, ``snac-paper`` the same critic
without. Writes the table file ``docs/results/tracking-variants.json``::

    python docs/runs/tracking_variants.py --json docs/results/tracking-variants.json

The shipped row is not retrained: it runs the shipped critic, which the default
training command regenerates bit for bit (``tests/test_pretrained.py`` checks
it). Four trainings and five tracking runs: 12 minutes for the
committed run, on a 2-core machine beside one other job (the file records its
``run_minutes``).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from in_process import run_quietly, write_run

from powercube_snac.commands import compare as compare_command
from powercube_snac.commands import train as train_command
from powercube_snac.tables import Column, Table

#: The table's rows: label and the training command's options (none: the shipped critic).
VARIANTS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("**shipped: eq. (16) as in the paper**", ()),
    ("direction rule", ("--rule", "direction")),
    ("always penalised", ("--rule", "always")),
    ("mid-range Riccati start", ("--linearisation", "mid-range")),
    ("safeguard in training", ("--safeguard",)),
)
#: The tracking run of every row.
TRACKING = ["--experiments", "tracking", "--costs", "joint-limit", "--no-optimal", "--no-progress"]
#: The two controllers of a cell, in the order "no guard / guard".
GUARDS = ("snac-paper", "snac")


def _pair(name: str, format: str) -> tuple[Column, Column]:
    return Column(f"{name}, no guard", format), Column(f"{name}, guard", format)


COLUMNS = (
    Column("critic (training option)"),
    Column("option"),
    *_pair("paths ≤ 12 mm", "g"),
    *_pair("worst [mm]", ".1f"),
    *_pair("instants error grew", "g"),
    *_pair("iterations / instant", ".2f"),
)


def tracking_rows(critic: Path | None, work: Path) -> dict[str, dict]:
    """The tracking metrics of ``snac`` and ``snac-paper`` with ``critic`` (the shipped one if ``None``)."""
    out = work / "tracking.json"
    chosen = ["--controllers", *GUARDS]
    given = [] if critic is None else ["--critic", str(critic), "--overshoot-guard"]
    run_quietly(compare_command.main, "compare", [*TRACKING, *chosen, *given, "--json", str(out)])
    results = json.loads(out.read_text(encoding="utf-8"))["results"]
    return {row["controller"]: row["metrics"] for row in results if row["experiment"] == "tracking"}


def row(label: str, options: Sequence[str], metrics: dict[str, dict]) -> tuple:
    """One row of the table from the two controllers' metrics."""
    measures = (
        lambda m: round(m["paths_within_12mm"] * m["paths"]),
        lambda m: m["tracking_error_mm_max"],
        lambda m: m["instants_error_grew"],
        lambda m: m["iterations_per_instant_mean"],
    )
    cells = [measure(metrics[name]) for measure in measures for name in GUARDS]
    shown = f"`{' '.join(options)}`" if options else "(none)"
    return (label, shown, *cells)


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, required=True, metavar="OUT", help="the table file to write")
    parser.add_argument("--targets", type=int, default=None, help="training targets [the paper's 500000]")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Train every variant, track the family with it and write the table file; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    budget = [] if args.targets is None else ["--targets", str(args.targets)]
    rows, started = [], time.perf_counter()
    with tempfile.TemporaryDirectory() as scratch:
        work = Path(scratch)
        for number, (label, options) in enumerate(VARIANTS, 1):
            begun = time.perf_counter()
            critic = None
            if options:
                critic = work / "critic.npz"
                training = ["--cost", "joint-limit", *options, *budget, "--out", str(critic), "--no-progress"]
                run_quietly(train_command.main, "training", training)
            rows.append(row(label, options, tracking_rows(critic, work)))
            cells = " ".join(f"{cell:.3g}" for cell in rows[-1][2:])
            print(
                f"[{number}/{len(VARIANTS)}] {label.strip('*')}: {cells}",
                f"({time.perf_counter() - begun:.0f} s)",
                flush=True,
            )
    write_run(
        args.json, "tracking_variants.py", argv, "tracking-variants", Table(COLUMNS, tuple(rows)), started
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

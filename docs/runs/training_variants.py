"""The training variants of docs/reading-the-paper.md ("Learning rate"): held-out residuals per rate.

Trains the PowerCube's zone critic with each variant of the table, one
``python -m powercube_snac.training`` run each (its ``main(argv)``, in this
process, seed 0 as the command's default), and writes the table file
``docs/results/training-variants.json``::

    python docs/runs/training_variants.py --json docs/results/training-variants.json

The two shipped rows are not retrained: the shipped critics
``src/powercube_snac/data/{quadratic,joint-limit}.npz`` are regenerated bit for
bit by the default command (``tests/test_pretrained.py`` checks it), so their
rows are read from the report the files carry (``info["training"]``);
``--retrain-shipped`` trains them too. The other rows take three runs of the
paper's 500 000 targets and nine of 100 000: 15 minutes for the committed run,
on a 2-core machine beside one other job (2-2.5 min per 500 000 targets); the
file records its ``run_minutes``.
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

from powercube_snac.commands import train as train_command
from powercube_snac.controllers.shipped import pretrained_path
from powercube_snac.critics import load_critic
from powercube_snac.tables import Column, Table

#: The paper's budget, of the rows that do not sweep a rate.
PAPER_TARGETS = 500_000
#: The budget of the rate sweeps.
SWEEP_TARGETS = 100_000
#: Swept rates: the quadratic critic's, then the joint-limit critic's.
QUADRATIC_RATES = ("0.5", "2", "5", "10", "20")
JOINT_LIMIT_RATES = ("0.5", "2", "5", "10")

COLUMNS = (
    Column("training variant (quadratic unless noted)"),
    Column("command options"),
    Column("targets"),
    Column("held-out residual, Riccati start", ".3f"),
    Column("held-out residual, trained", ".3f"),
    Column("episodes reaching 0.5 mm [%]", ".1f"),
)


def variants(paper: int, sweep: int) -> list[tuple[str, list[str], str | None]]:
    """The rows: label, the training command's options, and the shipped critic the row reads (or ``None``).

    Args:
        paper: Targets of the rows at the paper's budget.
        sweep: Targets of the rate sweeps.
    """
    rows: list[tuple[str, list[str], str | None]] = [
        ("**shipped: step 0.8 = 0.2/K²**", [], "quadratic"),
        ("step 0.01 (the paper's number, in metres)", ["--learning-rate", "0.01"], None),
        ("normalised (NLMS) step 0.01", ["--normalized", "--learning-rate", "0.01"], None),
    ]
    rows += [
        (f"step {rate}", ["--learning-rate", rate, "--targets", str(sweep)], None) for rate in QUADRATIC_RATES
    ]
    limit = ["--cost", "joint-limit"]
    rows += [
        ("**joint-limit, shipped: step 20 = 0.2/K²**", limit, "joint-limit"),
        ("joint-limit, step 0.01", [*limit, "--learning-rate", "0.01"], None),
    ]
    rows += [
        (f"joint-limit, step {rate}", [*limit, "--learning-rate", rate, "--targets", str(sweep)], None)
        for rate in JOINT_LIMIT_RATES
    ]
    # The rows without --targets run at the paper's budget: the command's default, or --targets.
    budget = [] if paper == PAPER_TARGETS else ["--targets", str(paper)]
    return [(label, o if "--targets" in o else [*o, *budget], shipped) for label, o, shipped in rows]


def trained_report(options: list[str], work: Path) -> dict:
    """Run ``python -m powercube_snac.training OPTIONS`` in this process; its training report.

    Raises:
        SystemExit: The command failed (its status).
    """
    report = work / "report.json"
    run_quietly(train_command.main, "training", [*options, "--report", str(report), "--no-progress"])
    return json.loads(report.read_text(encoding="utf-8"))


def shipped_report(name: str) -> dict:
    """The training report a shipped critic carries (written by the default command)."""
    return dict(load_critic(pretrained_path(name)).info["training"])


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, required=True, metavar="OUT", help="the table file to write")
    parser.add_argument(
        "--targets",
        type=int,
        default=PAPER_TARGETS,
        help=f"targets of the rows at the paper's budget [{PAPER_TARGETS}]",
    )
    parser.add_argument(
        "--sweep-targets",
        type=int,
        default=SWEEP_TARGETS,
        help=f"targets of the rate sweeps [{SWEEP_TARGETS}]",
    )
    parser.add_argument(
        "--retrain-shipped",
        action="store_true",
        help="train the shipped rows too instead of reading their files",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Train every variant and write the table file; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    rows, started = [], time.perf_counter()
    table = variants(args.targets, args.sweep_targets)
    with tempfile.TemporaryDirectory() as work:
        for number, (label, options, shipped) in enumerate(table, 1):
            begun = time.perf_counter()
            read = shipped is not None and not args.retrain_shipped and args.targets == PAPER_TARGETS
            report = shipped_report(shipped) if read else trained_report(options, Path(work))
            shown = " ".join(options) if options else "(default)"
            rows.append(
                (
                    label,
                    f"`{shown}`" if options else shown,
                    report["episodes"],
                    report["residual_before"],
                    report["residual_after"],
                    100 * report["reached"],
                )
            )
            print(
                f"[{number}/{len(table)}] {label.strip('*')}: {report['episodes']} targets, residual "
                f"{report['residual_before']:.3f} -> {report['residual_after']:.3f}, "
                f"{100 * report['reached']:.1f} % reached"
                f" ({'read from the shipped file' if read else f'{time.perf_counter() - begun:.0f} s'})",
                flush=True,
            )
    write_run(
        args.json, "training_variants.py", argv, "training-variants", Table(COLUMNS, tuple(rows)), started
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

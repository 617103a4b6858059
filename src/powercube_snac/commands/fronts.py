"""Trade-off fronts: ``python -m powercube_snac fronts --plot DIR``.

Each controller's one tuning parameter swept over the random-target runs
(:mod:`powercube_snac.comparison.fronts`), each setting at its point (task
error integral, motion integral); a setting is on the front when no setting of
any controller has both integrals lower.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from ..cli import CommandParser, output_directory, output_file
from ..comparison.fronts import R_GAINS, SWEEPS, TRAIN_TARGETS, plot, reading, sweep, to_json
from ..files import write_text_atomically
from ..robots.powercube import powercube


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = CommandParser(prog="python -m powercube_snac fronts", description=__doc__)
    parser.add_argument("--plot", type=output_directory, metavar="DIR", help="write DIR/fronts.png")
    parser.add_argument("--json", type=output_file, metavar="FILE", help="write the points as JSON")
    parser.add_argument("--runs", type=int, default=50, help="random-target runs per setting [50]")
    parser.add_argument("--seed", type=int, default=0, help="seed of the runs and the retraining [0]")
    parser.add_argument("--train-targets", type=int, default=TRAIN_TARGETS, help="targets per critic")
    parser.add_argument("--r-gains", type=float, nargs="+", default=list(R_GAINS), help="SNAC R_gain values")
    parser.add_argument("--controllers", nargs="+", default=list(SWEEPS), choices=list(SWEEPS))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the sweeps; returns the exit status."""
    args = build_parser().parse_args(argv)
    points = sweep(
        powercube(),
        runs=args.runs,
        seed=args.seed,
        r_gains=args.r_gains,
        train_targets=args.train_targets,
        controllers=args.controllers,
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    )
    for p in points:
        mark = " (paper setting)" if p.paper_setting else ""
        front = "  on the front" if p.on_front else ""
        print(
            f"{p.controller:22s} {p.parameter}={p.value:<7g} error {p.error_integral:.4g} m^2  motion "
            f"{p.motion_integral:.4g} rad^2  steps {p.steps_to_accuracy_median}{mark}{front}"
        )
    print("\n".join(reading(points)))
    document = to_json(points, args.runs, args.seed)
    document["train_targets"] = args.train_targets
    if args.json is not None:
        write_text_atomically(args.json, json.dumps(document, indent=1) + "\n")
    if args.plot is not None:
        print(f"wrote {plot(points, args.plot / 'fronts.png')}")
    return 0

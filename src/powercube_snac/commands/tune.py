"""Tune every baseline's gains: ``python -m powercube_snac tune [--write]``.

The search itself is :mod:`powercube_snac.comparison.tuning`: every grid point
on a tuning seed set disjoint from the reported one; ``--write`` writes the
package's ``data/tuned.json``, which ``compare`` reads.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence

from ..cli import CommandParser, add_robot_choice, load_robot, other_arm, output_file
from ..comparison.tuning import document, grids, packaged_file, tune_all
from ..experiments import Setup, paper_setup
from ..files import write_text_atomically
from ..robots.workspace import workspace_box


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = CommandParser(
        prog="python -m powercube_snac tune",
        description="Grid-search every baseline's gains on a tuning seed set disjoint from the reported "
        "one; print the choices, and write them for compare.",
    )
    parser.add_argument("--write", action="store_true", help="write the package's data/tuned.json")
    parser.add_argument("--out", type=output_file, help="write the choices to this file instead")
    parser.add_argument("--controllers", nargs="+", default=list(grids()), choices=list(grids()))
    parser.add_argument("--costs", nargs="+", default=["quadratic", "joint-limit"])
    add_robot_choice(parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the search; returns the exit status."""
    args = build_parser().parse_args(argv)
    robot = load_robot(args.urdf, args.tip, args.robot)
    # As compare places the experiments: the paper's setup, or one fitted to another arm's box.
    setup = Setup.fitted(*workspace_box(robot, seed=0)) if other_arm(args) else paper_setup()
    costs = [setup.cost(robot, name) for name in args.costs]
    choices = tune_all(
        robot, costs, args.controllers, progress=lambda line: print(line, flush=True), setup=setup
    )
    text = json.dumps(document(robot, choices), indent=1) + "\n"
    target = args.out if args.out is not None else (packaged_file() if args.write else None)
    if target is not None:
        write_text_atomically(target, text)
        print(f"wrote {target}")
    return 0

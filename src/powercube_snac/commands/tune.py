"""Tune every baseline's gains: ``python -m powercube_snac tune [--write]``.

The search itself is :mod:`powercube_snac.comparison.tuning`: every grid point
on a tuning seed set disjoint from the reported one; ``--write`` writes the
package's tuned file of the robot (``data/tuned.json`` for the PowerCube,
``data/ARM-tuned.json`` for ``--robot ARM``), which ``compare`` reads. Every grid is
extended past an edge its choice sits on (the search's "Edges"). ``--task pose`` tunes
the pose rows (the baselines and the peers); a file's entries of the other task are kept.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence

from ..cli import CommandParser, add_robot_choice, load_robot, other_arm, output_file
from ..comparison.tuning import (
    TUNED_ON,
    document,
    entry_task,
    grids,
    packaged_file,
    read_tuned_file,
    tune_all,
)
from ..experiments import EXPERIMENTS, Setup, paper_setup
from ..files import write_text_atomically
from ..robots.workspace import workspace_box
from ..tasks import as_task


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = CommandParser(
        prog="python -m powercube_snac tune",
        description="Grid-search every baseline's gains on a tuning seed set disjoint from the reported "
        "one; print the choices, and write them for compare.",
    )
    parser.add_argument("--write", action="store_true", help="write the robot's tuned file in the package")
    parser.add_argument("--out", type=output_file, help="write the choices to this file instead")
    parser.add_argument("--task", choices=["position", "pose"], default="position")
    parser.add_argument(
        "--controllers",
        nargs="+",
        default=None,
        choices=sorted(set(grids()) | set(grids("pose"))),
        help="default: every controller tuned on the task",
    )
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
    # Every experiment a reported row is tuned on that runs for the task (the ellipse's seeded starts:
    # the position task's only).
    task = as_task(args.task)
    experiments = [name for name in dict.fromkeys(TUNED_ON.values()) if EXPERIMENTS[name].runs_for(task)]
    choices = tune_all(
        robot,
        costs,
        args.controllers,
        experiments,
        progress=lambda line: print(line, flush=True),
        setup=setup,
        task=args.task,
    )
    target = args.out if args.out is not None else (packaged_file(robot) if args.write else None)
    kept: list[dict] = []
    if target is not None and target.exists():
        previous = read_tuned_file(target)
        if previous["identity"] == robot.identity:
            kept = [entry for entry in previous["choices"] if entry_task(entry) != args.task]
    text = json.dumps(document(robot, choices, kept), indent=1) + "\n"
    if target is not None:
        write_text_atomically(target, text)
        print(f"wrote {target}")
    return 0

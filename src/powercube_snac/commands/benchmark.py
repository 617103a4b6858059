"""The benchmark of every arm: ``python -m powercube_snac.benchmark``.

Every arm the package ships (the PowerCube and the example-robot-data arms) x the
tasks x the costs x every controller (the baselines at their paper and tuned settings,
the SNAC with its shipped or trained critic, Pink and mink where installed), on
seeded random reachable targets: success, steps, errors, joint limits, cost over the
optimum, step time (:mod:`powercube_snac.benchmarking`). The work runs as jobs on the
engine (a local cluster of every core, ``--cluster ADDRESS`` to join one) and every
result is kept in the store (``--store``, by default next to ``--json``), so a killed
run resumes and a rerun with more targets computes only the new ones::

    python -m powercube_snac.benchmark --json bench.json --markdown bench.md --plot bench.png
    python -m powercube_snac.benchmark --robots panda,ur5 --tasks position --targets 200
    python -m powercube_snac.benchmark --targets 10000 --tuning-runs 10 --train-targets 50000 --json full.json
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from tqdm import tqdm

from ..benchmarking import ARMS, Settings, load_arms, markdown, plot, run_benchmark, to_json
from ..cli import (
    CommandParser,
    non_negative_int,
    output_file,
    positive_int,
    report_error,
    warnings_as_lines,
)
from ..controllers import CONTROLLERS
from ..costs import COSTS
from ..engine import Executor, LazyExecutor, ResultStore, add_engine_options, executor_from_args
from ..engine.keys import package_version
from ..exceptions import InvalidInputError, PowercubeSnacError
from ..files import write_text_atomically
from ..tasks import TASKS, as_task

_DEFAULTS = Settings()
#: The size options: the field of :class:`~powercube_snac.benchmarking.Settings`, its type, its help.
_SIZES = (
    ("targets", positive_int, "seeded random reachable targets per arm, task, cost"),
    ("steps", positive_int, "horizon"),
    ("seed", non_negative_int, "seed of the targets"),
    ("optimal_targets", non_negative_int, "the first targets that get the optimum (cost / optimum)"),
    ("tuning_runs", positive_int, "runs each tuning grid point is scored on"),
    ("train_targets", positive_int, "targets of a critic trained where none is shipped"),
)


def names(valid: Sequence[str]) -> Callable[[str], list[str]]:
    """An argparse ``type``: a comma-separated list of names, each one of ``valid``."""

    def parse(text: str) -> list[str]:
        items = [item.strip() for item in text.split(",") if item.strip()]
        unknown = [item for item in items if item not in valid]
        if not items or unknown:
            raise argparse.ArgumentTypeError(
                f"{', '.join(unknown) or repr(text)}: not one of {', '.join(valid)} (comma-separated)"
            )
        return items

    return parse


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = CommandParser(
        prog="python -m powercube_snac.benchmark",
        description="Every arm x task x cost x controller on seeded random reachable targets.",
    )
    scene_free = [name for name, cost in COSTS.items() if not cost.needs_scene]
    parser.add_argument("--robots", type=names(ARMS), help=f"arms, comma-separated [{','.join(ARMS)}]")
    parser.add_argument("--urdf", type=Path, help="another arm: its URDF (with --tip), added to --robots")
    parser.add_argument("--tip", help="tip frame of the --urdf arm")
    parser.add_argument("--tasks", type=names(list(TASKS)), default=list(TASKS), help="[position,pose]")
    parser.add_argument(
        "--costs", type=names(scene_free), default=scene_free, help=f"[{','.join(scene_free)}]"
    )
    parser.add_argument("--controllers", type=names(list(CONTROLLERS)), help="[every installed one]")
    for field, kind, help_text in _SIZES:
        default = getattr(_DEFAULTS, field)
        parser.add_argument(
            "--" + field.replace("_", "-"), type=kind, default=default, help=f"{help_text} [{default}]"
        )
    parser.add_argument("--json", type=output_file, metavar="FILE", help="write the results as JSON")
    parser.add_argument("--markdown", type=output_file, metavar="FILE", help="write the tables as Markdown")
    parser.add_argument("--plot", type=output_file, metavar="FILE", help="write the figure as PNG")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_engine_options(parser)
    return parser


def _store(args: argparse.Namespace) -> ResultStore | None:
    """``--store``, or a folder next to ``--json`` (``F.store``), or none."""
    folder = (
        args.store if args.store is not None else (args.json.with_suffix(".store") if args.json else None)
    )
    return ResultStore(folder) if folder is not None else None


def _bar(args: argparse.Namespace) -> tqdm:
    return tqdm(total=0, unit="job", desc="benchmark", disable=args.no_progress, file=sys.stderr)


def _run(args: argparse.Namespace, executor: Executor, bar: tqdm) -> dict[str, object]:
    """Run the benchmark the options ask for; its JSON document."""
    if args.tip is not None and args.urdf is None:
        raise InvalidInputError("--tip needs --urdf")
    if args.urdf is not None and args.tip is None:
        raise InvalidInputError("--urdf needs --tip FRAME (the frame whose origin is the tool tip)")
    robots = args.robots if args.robots is not None else ([] if args.urdf else list(ARMS))
    arms = load_arms(robots, (args.urdf, args.tip) if args.urdf else None)
    settings = Settings(**{field: getattr(args, field) for field, _, _ in _SIZES})

    def progress(done: int, planned: int, cells: int, cells_planned: int) -> None:
        bar.total, bar.n = planned, done
        bar.set_postfix_str(f"cells {cells}/{cells_planned}", refresh=False)
        bar.refresh()

    bench = run_benchmark(
        arms,
        tasks=[as_task(name) for name in args.tasks],
        costs=args.costs,
        controllers=args.controllers,
        settings=settings,
        executor=executor,
        store=_store(args),
        progress=progress,
    )
    return to_json(bench, executor=executor.describe(), package=package_version())


@warnings_as_lines()
def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; returns the exit status."""
    args = build_parser().parse_args(argv)
    bar = _bar(args)
    try:
        with executor_from_args(args) as executor:
            if isinstance(executor, LazyExecutor) and not args.no_progress:
                executor.on_start = lambda started: bar.write(started.describe(), file=sys.stderr)
            document = _run(args, executor, bar)
    except PowercubeSnacError as exc:
        bar.close()
        return report_error(exc)
    bar.close()
    text = markdown(document)
    print(text, end="")
    if args.json is not None:
        write_text_atomically(args.json, json.dumps(document, indent=1) + "\n")
        print(f"\nwrote {args.json}")
    if args.markdown is not None:
        write_text_atomically(args.markdown, text)
        print(f"wrote {args.markdown}")
    if args.plot is not None:
        print(f"wrote {plot(document, args.plot)}")
    return 0


__all__ = ["build_parser", "main"]

"""Compare SNAC with the classic baselines: ``python -m powercube_snac.compare``.

Runs every experiment (fixed target, random targets, ellipse) under both costs
with every controller on the PowerCube, prints one table per experiment with
the paper's figure beside ours, and optionally writes the JSON of SPEC
section 8 (``--json``) and figures (``--plots``). ``--urdf PATH --tip FRAME``
runs the same comparison on another arm. ``--task pose`` runs the pose
experiments instead (position and orientation of the tool, issue 15) with every
controller built for the pose task, and reports orientation errors [mrad]
beside position errors [mm]. ``--scene FILE`` puts a scene's obstacles around
the arm in every experiment: the clearance cost joins the costs (its
controllers keep clear of the scene) and every row gains ``collision_runs`` and
``min_clearance_mm``; the experiments with scenes of their own
(``ellipse-obstacle``, ``shelf``, ``scene-family``, ``self-collision``) run when
named in ``--experiments``.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from copy import deepcopy
from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..cli import (
    CommandParser,
    add_robot_options,
    load_robot,
    non_negative_int,
    other_arm,
    output_directory,
    output_file,
    positive_int,
    report_error,
    warnings_as_lines,
)
from ..comparison.markdown import load_compare_json, markdown_tables, write_markdown
from ..comparison.plots import write_plots
from ..comparison.report import render
from ..comparison.run import Comparison, run_comparison
from ..comparison.tuning import load_tuned
from ..controller import CriticSource
from ..controllers import CONTROLLERS, SNAC, controller_class, default_controllers, pretrained, shipped_for
from ..costs import COSTS, Cost
from ..critics import Critic
from ..exceptions import InvalidInputError, NotRedundantError, PowercubeSnacError
from ..experiments import (
    EXPERIMENTS,
    Settings,
    Setup,
    available_experiments,
    default_experiments,
    find_experiment,
    paper_setup,
)
from ..files import write_text_atomically
from ..robots.robot import Robot
from ..robots.workspace import workspace_box
from ..scenes import Scene
from ..tasks import TASKS, Task, as_task
from ..training.loop import train
from ..training.rpc_fit import FITS


def chosen_controllers(args: argparse.Namespace) -> list[str]:
    """``--controllers``, or the task's default controllers (the pose task adds the peers)."""
    if getattr(args, "controllers", None):
        return list(args.controllers)
    return default_controllers(getattr(args, "task", "position"))


def add_scene_options(parser: argparse.ArgumentParser) -> None:
    """``--scene FILE`` (obstacles in every experiment) and ``--scenes N`` (the scene families' size)."""
    parser.add_argument(
        "--scene",
        type=Path,
        metavar="FILE",
        help="a scene file (powercube_snac.scenes): its obstacles around the arm in every experiment",
    )
    parser.add_argument(
        "--scenes",
        type=positive_int,
        default=50,
        help="scenes of the scene-family and self-collision experiments [50]",
    )


def add_output_options(parser: argparse.ArgumentParser) -> None:
    """What the comparison writes: JSON, figures, Markdown tables; or the tables of an earlier JSON."""
    parser.add_argument(
        "--json", type=output_file, metavar="FILE", help="write the results as JSON (SPEC section 8)"
    )
    parser.add_argument("--plots", type=output_directory, metavar="DIR", help="write PNG figures into DIR")
    parser.add_argument(
        "--markdown",
        type=output_directory,
        metavar="DIR",
        help="write the tables as Markdown into DIR, one EXPERIMENT.md each (the documentation's tables)",
    )
    parser.add_argument(
        "--from-json",
        type=Path,
        metavar="FILE",
        help="run nothing: read the tables of an earlier --json FILE (print them as Markdown, or "
        "write them with --markdown DIR)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = CommandParser(
        prog="python -m powercube_snac.compare",
        description="SNAC against Moore-Penrose, damped least squares, nullspace gradient, "
        "weighted least norm and QP: accuracy, integral cost, joint limits, speed.",
    )
    parser.add_argument(
        "--task",
        default="position",
        choices=list(TASKS),
        help="what the tool must do: reach a tip position (the paper's, the default) or a pose "
        "(position and orientation; the pose experiments, orientation errors in mrad)",
    )
    parser.add_argument(
        "--experiments",
        nargs="+",
        choices=sorted({*EXPERIMENTS, *(n for task in TASKS for n in available_experiments(task))}),
        help="experiments of the task [all of them]",
    )
    parser.add_argument(
        "--costs",
        nargs="+",
        choices=list(COSTS),
        help="costs [without a scene; with --scene or an experiment with scenes, the clearance cost too]",
    )
    add_scene_options(parser)
    parser.add_argument(
        "--controllers",
        nargs="+",
        choices=list(CONTROLLERS),
        help="controllers [all; the pose task adds the peers pink and mink (bench extra)]",
    )
    parser.add_argument("--seed", type=non_negative_int, default=0, help="seed of starts and targets [0]")
    parser.add_argument(
        "--runs", type=positive_int, help="runs per positioning experiment [50; 5 with --quick]"
    )
    parser.add_argument("--steps", type=positive_int, help="steps per positioning run [150; 60 with --quick]")
    parser.add_argument(
        "--ellipse-starts",
        type=positive_int,
        help="seeded starts of the ellipse-starts experiment [20; 3 --quick]",
    )
    parser.add_argument("--quick", action="store_true", help="a fast smoke run")
    add_output_options(parser)
    add_robot_options(parser)
    parser.add_argument(
        "--no-optimal",
        action="store_true",
        help="skip the optimal reference row and the cost ratios to it (the optimum of the integral "
        "cost of every positioning run; about 1 s per joint-limit run, most of the default run's time)",
    )
    parser.add_argument(
        "--tuned",
        type=Path,
        metavar="FILE",
        help="tuned baseline gains (default: the package's, python -m powercube_snac tune); "
        "each adds a 'tuned' row beside the baseline's 'paper' row",
    )
    parser.add_argument("--no-tuned", action="store_true", help="only the paper's settings (K = 0.5)")
    parser.add_argument(
        "--overshoot-guard",
        action="store_true",
        help="run --critic and trained-here SNACs with the overshoot guard (the shipped joint-limit "
        "SNAC has it; snac-paper is then the same critic without)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def settings_from_args(args: argparse.Namespace, setup: Setup) -> Settings:
    """The comparison's settings from the command's options, placed by ``setup`` (the viewer shares it)."""
    runs = args.runs if args.runs is not None else (5 if args.quick else 50)
    steps = args.steps if args.steps is not None else (60 if args.quick else 150)
    # Commands that share these settings (the viewer) may not offer --ellipse-starts.
    starts = getattr(args, "ellipse_starts", None)
    starts = starts if starts is not None else (3 if args.quick else 20)
    return Settings.of(
        setup,
        seed=args.seed,
        runs=runs,
        steps=steps,
        optimal=not args.no_optimal,
        ellipse_starts=starts,
        scene=getattr(args, "loaded_scene", None),
        scene_count=getattr(args, "scenes", 50),
    )


def snac_factory(robot: Robot, args: argparse.Namespace) -> tuple[CriticSource, Setup]:
    """How to get the SNAC for each cost, and the setup of the experiments.

    ``--critic`` files come first (any robot; they must share one box, which
    becomes the experiments' box). A cost without one gets the critic shipped
    for the robot (by its name and identity) and task if it was made in the
    experiments' box (the pose task's fitted critics of the PowerCube, Panda and
    xArm7; the paper's on the PowerCube), else a critic trained here in the box of
    :func:`~powercube_snac.robots.workspace_box`. The PowerCube in the paper's
    cube runs the paper's setup; any other box the same experiments fitted to
    it (:meth:`Setup.fitted`). A cost with a scene runs the critic of its
    scene-free part with R(theta) from itself: a ``--critic`` file's, else the
    shipped one if it is an rpc critic, else an rpc critic fitted here (seed 0,
    seconds; :mod:`powercube_snac.critic_rpc` weighs R per state through
    M = J R^-1 J^T, a zone critic only through the tips its zones cover). Every
    call returns a fresh copy of the critic, so that its counters belong to one run.
    """
    if any(controller_class(name).needs_critic for name in chosen_controllers(args)) and robot.nq < 4:
        raise NotRedundantError(robot.nq)
    if args.train_targets is not None and args.train_targets < 1:
        raise InvalidInputError(f"--train-targets must be a positive integer, got {args.train_targets}")
    loaded = _loaded_critics(robot, args.critic)
    another = other_arm(args)
    box, setup = _box_and_setup(robot, loaded, another, args.seed)
    trained: dict[str, SNAC] = {}
    fitted: dict[str, SNAC] = {}
    cube = box if box is not None else setup.box
    task = as_task(getattr(args, "task", "position"))
    shipped = shipped_for(robot, task) if args.urdf is None else []

    def scene_free_snac(free: Cost) -> SNAC:
        # A --critic file's, else the shipped one if it weighs R(theta) per state (an rpc critic), else an
        # rpc critic fitted here (seconds): a zone critic sees R only through the tips its zones cover.
        if free.name in loaded:
            return factory(free)
        if free.name in shipped and not (found := factory(free)).critic.trainable:
            return found
        if free.name not in fitted:
            fitted[free.name] = train(robot, free, task=task, critic="rpc", cube=cube)
        return fitted[free.name]

    def factory(cost: Cost) -> SNAC:
        if cost.scene_free() is not cost and not (
            cost.name in loaded and loaded[cost.name].cost.scene == cost.scene
        ):
            # A critic sees no obstacles: the scene-free cost's critic, R(theta) from this cost.
            free = scene_free_snac(cost.scene_free())
            return SNAC(
                robot,
                _fresh(free.critic),
                cost,
                overshoot_guard=free.overshoot_guard,
                descent_fallback=free.descent_fallback,
            )
        if cost.name in loaded:
            # The critic's own cost: a joint-limit critic trained with another --rule keeps it.
            return SNAC(robot, _fresh(loaded[cost.name].critic), overshoot_guard=args.overshoot_guard)
        if cost.name in shipped:
            found = pretrained(cost.name, robot, task=task)  # another arm's: if made in this box
            if (
                not another
                or box is None
                or all(map(np.array_equal, box, (found.critic.lower, found.critic.upper)))
            ):
                return found
        if cost.name not in trained:
            trained[cost.name] = train(
                robot,
                cost,
                task=task,
                cube=cube,
                targets=_budget(args.train_targets, task),
                seed=args.seed,
                progress=not args.no_progress,
            )
        return SNAC(robot, _fresh(trained[cost.name].critic), cost, overshoot_guard=args.overshoot_guard)

    return factory, setup


#: Targets of a zone critic trained here when ``--train-targets`` is not given (the paper's: 500 000).
ZONE_TRAIN_TARGETS = 50_000


def _budget(given: int | None, task: Task) -> int | None:
    """``--train-targets`` if given, else the budget of the task's critic kind.

    A zone critic gets 50 000 targets; a fitted kind ``None``, its fit's own default
    number of configurations.
    """
    if given is not None:
        return given
    return None if task.default_critic in FITS else ZONE_TRAIN_TARGETS


def _loaded_critics(robot: Robot, paths: Sequence[str]) -> dict[str, SNAC]:
    """The ``--critic`` files' SNACs by cost name, checked to be one per cost and to share one box.

    Raises:
        InvalidInputError: Two files for one cost, or files of different boxes.
    """
    loaded: dict[str, SNAC] = {}
    for path in paths:
        snac = SNAC.load(path, robot)
        if snac.cost.name in loaded:
            raise InvalidInputError(f"two --critic files for the {snac.cost.name!r} cost; pass one per cost")
        loaded[snac.cost.name] = snac
    boxes = {(tuple(s.critic.lower), tuple(s.critic.upper)) for s in loaded.values()}
    if len(boxes) > 1:
        raise InvalidInputError(
            f"the --critic files cover different boxes {sorted(boxes)}; train them in one box "
            "(the same --seed, or the same --cube)"
        )
    return loaded


def _box_and_setup(
    robot: Robot, loaded: dict[str, SNAC], another: bool, seed: int
) -> tuple[tuple[np.ndarray, np.ndarray] | None, Setup]:
    """The ``--critic`` files' box (a workspace box for another arm, else none), and the setup in it."""
    box: tuple[np.ndarray, np.ndarray] | None = None
    if loaded:
        critic = next(iter(loaded.values())).critic
        box = (critic.lower.copy(), critic.upper.copy())
    elif another:
        box = workspace_box(robot, seed=seed)
    setup = paper_setup()
    if box is not None and (another or not all(map(np.array_equal, box, setup.box))):
        setup = Setup.fitted(*box)
    return box, setup


def _fresh(critic: Critic) -> Critic:
    """A copy of ``critic`` with its clamp counter at zero."""
    copy = deepcopy(critic)
    copy.clamped_count = 0
    return copy


def _experiments(args: argparse.Namespace) -> list[str]:
    """The row names of the ``--experiments`` (all of the task's by default).

    Raises:
        InvalidInputError: An experiment that does not run for the ``--task``.
    """
    task = as_task(args.task)
    own = available_experiments(task)
    if args.experiments is None:
        return default_experiments(task)
    other = [name for name in args.experiments if name not in own and name not in EXPERIMENTS]
    other += [n for n in args.experiments if n in EXPERIMENTS and not EXPERIMENTS[n].runs_for(task)]
    if other:
        raise InvalidInputError(
            f"--experiments {' '.join(other)} do not run for --task {args.task}; "
            f"the {args.task} task runs {', '.join(own)}"
        )
    return [find_experiment(name, task).row_name(task) for name in args.experiments]


def chosen_costs(args: argparse.Namespace, robot: Robot, setup: Setup, experiments: list[str]) -> list[Cost]:
    """The ``--costs`` (by default the scene-free ones, and those with a scene where there is one).

    A cost with a scene is built in the ``--scene`` (empty without one: the
    experiments with scenes of their own put it in each of theirs).
    """
    scene = args.loaded_scene if args.loaded_scene is not None else Scene()
    with_scenes = args.loaded_scene is not None or any(
        not find_experiment(e, args.task).by_default for e in experiments
    )
    names = args.costs or [n for n, cls in COSTS.items() if with_scenes or not cls.needs_scene]
    return [setup.cost(robot, n, **({"scene": scene} if COSTS[n].needs_scene else {})) for n in names]


def tables_from_json(path: Path, folder: Path | None) -> int:
    """``--from-json FILE``: the Markdown tables of an earlier run, printed or written into ``folder``."""
    try:
        document = load_compare_json(path)
    except PowercubeSnacError as exc:
        return report_error(exc)
    if folder is None:
        print("\n".join(f"## {name}\n\n{text}" for name, text in markdown_tables(document).items()))
    for written in write_markdown(document, folder) if folder is not None else []:
        print(f"wrote {written}")
    return 0


@warnings_as_lines()
def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; returns the exit status."""
    args = build_parser().parse_args(argv)
    if args.from_json is not None:
        return tables_from_json(args.from_json, args.markdown)
    args.controllers = chosen_controllers(args)
    try:
        args.loaded_scene = None if args.scene is None else Scene.load(args.scene)
        robot = load_robot(args.urdf, args.tip, args.robot)
        factory, setup = snac_factory(robot, args)
        settings = settings_from_args(args, setup)
        if not args.no_tuned:
            settings = replace(settings, tuned=load_tuned(robot, args.tuned))
        experiments = _experiments(args)
        costs = chosen_costs(args, robot, setup, experiments)
        total = len(experiments) * len(costs) * len(args.controllers)
        if settings.optimal:
            total += sum(find_experiment(e, args.task).optimal for e in experiments) * len(costs)
        bar = tqdm(total=total, disable=args.no_progress, unit="run", desc="compare")

        def step(label: str) -> None:
            bar.set_postfix_str(label)
            bar.update(1)

        comparison: Comparison = run_comparison(
            robot,
            costs,
            critics=factory,
            experiments=experiments,
            controllers=args.controllers,
            settings=settings,
            progress=step,
            task=args.task,
        )
        bar.close()
    except PowercubeSnacError as exc:
        return report_error(exc)
    print(render(comparison))
    if args.json is not None:
        write_text_atomically(args.json, json.dumps(comparison.to_json(), indent=1) + "\n")
        print(f"\nwrote {args.json}")
    if args.plots is not None:
        for path in write_plots(comparison, args.plots):
            print(f"wrote {path}")
    for path in write_markdown(comparison.to_json(), args.markdown) if args.markdown is not None else []:
        print(f"wrote {path}")
    return 0


__all__ = ["add_scene_options", "build_parser", "chosen_costs", "main", "settings_from_args", "snac_factory"]

r"""Train a SNAC critic: ``python -m powercube_snac.training --cost quadratic --out critic.npz``.

The PowerCube is the default robot; ``--urdf PATH --tip FRAME`` trains for any
serial arm; ``--task pose`` (``--length L``) makes a pose critic (6-D error,
see :mod:`powercube_snac.tasks`): by default the fitted rpc critic
(:mod:`powercube_snac.critic_rpc`, seconds), ``--critic zone`` the paper's
critic trained by eq. (9). The shipped critics are regenerated, bit for bit, by::

    python -m powercube_snac.training --cost quadratic --out src/powercube_snac/data/quadratic.npz
    python -m powercube_snac.training --cost joint-limit --out src/powercube_snac/data/joint-limit.npz
    python -m powercube_snac.training --task pose --cost COST --out src/powercube_snac/data/pose-COST.npz
    python -m powercube_snac.training --robot ARM --task pose --cost COST \
        --out src/powercube_snac/data/ARM-pose-COST.npz

(COST: quadratic, joint-limit; ARM: panda, xarm7).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence

from ..cli import (
    CommandParser,
    add_robot_choice,
    finite_float,
    load_robot,
    non_negative_int,
    other_arm,
    output_file,
    positive_float,
    report_error,
    warnings_as_lines,
)
from ..costs import COSTS, make_cost
from ..costs.joint_limit import RULES
from ..critics import CRITIC_KINDS
from ..exceptions import PowercubeSnacError
from ..experiments.setup import paper_setup
from ..files import write_text_atomically
from ..tasks import TASKS, as_task
from ..training.config import LINEARISATIONS
from ..training.loop import TrainingConfig, train

_DEFAULTS = TrainingConfig()


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = CommandParser(
        prog="python -m powercube_snac.training", description="Train a SNAC critic (paper Section V-C)."
    )
    add_robot_choice(parser)
    parser.add_argument("--cost", default="quadratic", choices=list(COSTS))
    parser.add_argument(
        "--task", default="position", choices=list(TASKS), help="position (3-D, default) or pose (6-D)"
    )
    parser.add_argument(
        "--critic",
        default=None,
        choices=list(CRITIC_KINDS),
        help="the critic kind: zone (the paper's, trained by eq. 9) or rpc (fitted by least squares) "
        "[the task's: zone for position, rpc for pose]",
    )
    parser.add_argument(
        "--length",
        type=positive_float,
        default=None,
        help="pose task: characteristic length l [m] weighing orientation errors [rad] [1.0]",
    )
    parser.add_argument(
        "--rule",
        default=None,
        choices=RULES,
        help="joint-limit cost: what 'dH/dtheta grows' compares (eq. 16) [previous: the paper's]",
    )
    parser.add_argument(
        "--targets",
        type=int,
        default=None,
        help="random targets [500000]; rpc: configurations whose spectrum the fit weighs [2000]",
    )
    parser.add_argument("--seed", type=non_negative_int, default=0)
    parser.add_argument("--grid", type=int, default=None, help="Gaussian centres per axis [5]")
    parser.add_argument(
        "--K", type=positive_float, default=None, help="feedback gain (0.5 quadratic, 0.1 joint-limit)"
    )
    parser.add_argument(
        "--learning-rate",
        type=positive_float,
        default=None,
        help="step on W [0.2 / K^2: 0.8 quadratic, 20 joint-limit]",
    )
    parser.add_argument("--normalized", action="store_true", help="normalised (NLMS) gradient steps")
    parser.add_argument(
        "--linearisation",
        default=None,
        choices=LINEARISATIONS,
        help="where the Riccati start linearises [nearest]",
    )
    parser.add_argument(
        "--safeguard",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="clip training steps as the controller's limit safeguard does [on for --task pose, "
        "off for position: the paper's rule]",
    )
    parser.add_argument("--batch", type=int, default=None, help=f"episodes in lock step [{_DEFAULTS.batch}]")
    parser.add_argument(
        "--cube",
        type=finite_float,
        nargs=6,
        metavar=("XMIN", "YMIN", "ZMIN", "XMAX", "YMAX", "ZMAX"),
        help="box of the critic [m] (default: the paper's cube, or one sampled in the arm's workspace)",
    )
    parser.add_argument("--out", type=output_file, help="write the critic here (.npz)")
    parser.add_argument("--report", type=output_file, help="write the training report here (.json)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


@warnings_as_lines()
def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        robot = load_robot(args.urdf, args.tip, args.robot)
        # The PowerCube (no --urdf) trains in the paper's setup: its cube and theta_4 bound.
        setup = None if other_arm(args) else paper_setup()
        cube = None if args.cube is None else (args.cube[:3], args.cube[3:])
        if cube is None and setup is not None:
            cube = setup.box
        params = {} if setup is None else dict(setup.cost_params.get(args.cost, {}))
        if args.rule is not None:  # a cost without rules refuses it (make_cost)
            params["rule"] = args.rule
        if args.K is not None:
            params["feedback_gain"] = args.K
        # A task without a characteristic length refuses --length (as_task).
        task = as_task(args.task, **({} if args.length is None else {"length": args.length}))
        # Only the options given reach train(): the rpc fit refuses the zone training's.
        options = {
            "grid": args.grid,
            "K": args.K,
            "learning_rate": args.learning_rate,
            "normalized": args.normalized or None,
            "batch": args.batch,
            "linearisation": args.linearisation,
            "safeguard": args.safeguard,
        }
        snac = train(
            robot,
            make_cost(robot, args.cost, **params),
            task=task,
            critic=args.critic,
            cube=cube,
            targets=args.targets,
            seed=args.seed,
            progress=not args.no_progress,
            **{name: value for name, value in options.items() if value is not None},
        )
        report = snac.critic.info["training"]
        if args.out is not None:
            snac.save(args.out)
        if args.report is not None:
            write_text_atomically(args.report, json.dumps(report, indent=2) + "\n")
    except PowercubeSnacError as exc:
        return report_error(exc)
    if "episodes" not in report:  # a fitted critic: no episodes to report
        print(
            f"{robot.name} {args.cost} {task!r}: {report['critic']} critic fitted on {report['samples']} "
            f"configurations in {report['seconds']:.1f} s (degree {report['degree']}, largest eigenvalue "
            f"of M {report['largest_eigenvalue']:.3g})" + (f"; wrote {args.out}" if args.out else "")
        )
        return 0
    # The position task's line is the one it always printed.
    label, tolerance = (
        (args.cost, "mm") if task.dim == 3 else (f"{args.cost} {task!r}", "mm (6-D error norm)")
    )
    print(
        f"{robot.name} {label}: {report['episodes']} targets, {report['steps']} steps in "
        f"{report['seconds']:.1f} s ({report['episodes'] / report['seconds']:.0f} targets/s); "
        f"held-out costate residual {report['residual_before']:.4f} -> {report['residual_after']:.4f}, "
        f"median error {1e3 * report['held_out_start_error']:.1f} at the start, "
        f"{1e3 * report['held_out_error_before']:.2f} -> {1e3 * report['held_out_error_after']:.2f} "
        f"{tolerance.split()[0]} at the end; "
        f"{100 * report['reached']:.1f} % of episodes reached "
        f"{1e3 * report['config']['epsilon_e']:.1f} {tolerance}; "
        f"{100 * report['outside_bounds']:.2f} % of steps ended at or past the cost's joint bounds"
        + (f"; wrote {args.out}" if args.out else "")
    )
    return 0

"""Watch the experiments in 3-D in the browser: ``python -m powercube_snac.view``.

Runs one experiment of ``compare`` under one cost with the chosen controllers
and replays the runs, one arm per controller (the first solid, the others as
ghosts), with the target, the paths, a timeline, the error and the joints
against their limits. It serves the page on 127.0.0.1 and prints the URL;
``--html FILE`` writes it as one self-contained file instead. ``--urdf PATH
--tip FRAME --critic FILE`` replays another arm, as in ``compare``.

In a scene (``--scene FILE``, or an experiment with scenes of its own such as
``ellipse-obstacle``, ``shelf``, ``scene-family``, ``self-collision``) the page
draws the obstacles and colours every moving link by its clearance: its own
colour when farther than 50 mm from anything, yellow inside that, deepening to
amber as it closes in, red in collision; the panel gives each arm's clearance at the step shown.
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Sequence

from ..cli import CommandParser, add_robot_options, load_robot, output_file, port_number, robot_urdf
from ..comparison.run import check_names, run_comparison
from ..controllers import CONTROLLERS
from ..costs import COSTS
from ..exceptions import InvalidInputError, PowercubeSnacError
from ..experiments import available_experiments, find_experiment
from ..files import write_text_atomically
from ..scenes import Scene
from ..viewer.geometry import GEOMETRY_KINDS, arm_geometry
from ..viewer.page import render_page, serve
from ..viewer.scene import build_scene
from .compare import add_scene_options, settings_from_args, snac_factory


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = CommandParser(
        prog="python -m powercube_snac.view",
        description="Replay an experiment's runs in 3-D in the browser, one arm per controller.",
    )
    parser.add_argument("--experiment", default="ellipse", choices=available_experiments(), help="[ellipse]")
    parser.add_argument("--cost", default="quadratic", choices=list(COSTS), help="[quadratic]")
    parser.add_argument(
        "--controllers",
        default="snac,weighted-least-norm",
        metavar="A,B,...",
        help=f"comma-separated, of {', '.join(CONTROLLERS)} [snac,weighted-least-norm]",
    )
    parser.add_argument(
        "--run", type=int, default=0, help="which run of a positioning experiment to show [0]"
    )
    parser.add_argument("--runs", type=int, help="runs of a positioning experiment [--run + 1]")
    parser.add_argument("--steps", type=int, help="steps per positioning run [150]")
    parser.add_argument("--seed", type=int, default=0, help="seed of starts and targets [0]")
    parser.add_argument(
        "--html", type=output_file, metavar="FILE", help="write a self-contained page and exit"
    )
    parser.add_argument("--host", default="127.0.0.1", help="address to serve on [127.0.0.1]")
    parser.add_argument(
        "--port", type=port_number, default=8765, help="port to serve on (0: any free one) [8765]"
    )
    parser.add_argument(
        "--geometry", default="visual", choices=list(GEOMETRY_KINDS), help="URDF shapes to draw [visual]"
    )
    parser.add_argument(
        "--meshes-anywhere",
        action="store_true",
        help="read meshes from any path the URDF names (default: its own folder tree and packages)",
    )
    add_scene_options(parser)
    add_robot_options(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar while training")
    return parser


def page_for(args: argparse.Namespace) -> str:
    """Run the experiment ``args`` name and return the page replaying it.

    Raises:
        PowercubeSnacError: Bad options, a robot or critic that cannot be loaded, no run to show.
    """
    args.controllers = check_names(
        "controller", [c.strip() for c in args.controllers.split(",")], tuple(CONTROLLERS)
    )
    if args.run < 0 or (args.runs is not None and args.run >= args.runs):
        raise InvalidInputError(f"--run must be in [0, --runs), got --run {args.run} with --runs {args.runs}")
    args.runs = args.runs if args.runs is not None else args.run + 1
    args.quick, args.no_optimal = False, True
    robot = load_robot(args.urdf, args.tip, args.robot)
    geometry = arm_geometry(
        robot, robot_urdf(args.urdf, args.robot), args.geometry, meshes_anywhere=args.meshes_anywhere
    )
    args.loaded_scene = None if args.scene is None else Scene.load(args.scene)
    factory, setup = snac_factory(robot, args)
    scene_free = args.loaded_scene if args.loaded_scene is not None else Scene()
    cost = setup.cost(robot, args.cost, **({"scene": scene_free} if COSTS[args.cost].needs_scene else {}))
    settings = settings_from_args(args, setup)
    comparison = run_comparison(
        robot,
        [cost],
        critics=factory,
        experiments=[args.experiment],
        controllers=args.controllers,
        settings=settings,
    )
    for note in comparison.skipped:
        print(f"skipped {note}", file=sys.stderr)
    if not comparison.results:
        raise InvalidInputError(f"none of the controllers {args.controllers} runs in {args.experiment}")
    runs = len(comparison.results[0].trajectories)
    if args.run >= runs:
        raise InvalidInputError(f"{args.experiment} makes {runs} run(s); pass --run below {runs}")
    run = args.run
    label = f", run {run}" if runs > 1 else ""
    title = f"{robot.name}: {args.experiment}{label}, {cost.name} cost"
    band = setup.cost(robot, "joint-limit").joint_bounds(robot)
    scenes = find_experiment(args.experiment).scenes
    scene = settings.scene if scenes is None else scenes(robot, settings)[run]
    return render_page(
        build_scene(robot, geometry, comparison.results, run=run, band=band, title=title, scene=scene)
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        page = page_for(args)
        if args.html is not None:
            write_text_atomically(args.html, page)
            print(f"wrote {args.html} ({len(page) / 1e6:.1f} MB); open it in a browser, no server needed")
            return 0
        server = serve(page, args.host, args.port)
    except PowercubeSnacError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file that cannot be written, an address in use
        print(f"error: {exc}; pick another --html path, or --port (0: any free port)", file=sys.stderr)
        return 2
    port = server.server_address[1]
    print(f"serving the viewer on http://{args.host}:{port}/ (Ctrl-C to stop)", flush=True)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        server.shutdown()
    return 0

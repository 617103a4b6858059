"""What the commands share: the robot of ``--urdf``/``--tip``, or the PowerCube."""

from __future__ import annotations

import argparse
from pathlib import Path

from .exceptions import InvalidInputError
from .robots.powercube import powercube
from .robots.robot import Robot


def load_robot(urdf: Path | None, tip: str | None) -> Robot:
    """The PowerCube, or the chain of ``urdf`` ending at ``tip``.

    Raises:
        InvalidInputError: ``--tip`` without ``--urdf`` or the other way round.
    """
    if urdf is None:
        if tip is not None:
            raise InvalidInputError("--tip needs --urdf")
        return powercube()
    if tip is None:
        raise InvalidInputError("--urdf needs --tip FRAME (the frame whose origin is the tool tip)")
    return Robot.from_urdf(urdf, tip=tip)


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    """Add the options choosing the robot and its critics (``--urdf``, ``--tip``, ``--critic``, ...).

    ``compare``'s ``_snac_factory`` reads them; ``view`` takes the same ones.
    """
    parser.add_argument("--urdf", type=Path, help="another robot: its URDF (default: the PowerCube)")
    parser.add_argument("--tip", help="tip frame of the --urdf robot")
    parser.add_argument(
        "--critic",
        type=Path,
        action="append",
        default=[],
        metavar="FILE",
        help="trained critic (repeat for both costs); its box becomes the experiments' box",
    )
    parser.add_argument(
        "--train-targets",
        type=int,
        default=50_000,
        help="budget of the critic trained on the fly for a --urdf robot without --critic [50000]",
    )

"""What the commands share: the robot of ``--urdf``/``--tip``, or the PowerCube."""

from __future__ import annotations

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

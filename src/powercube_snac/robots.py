"""Arms from example-robot-data, loaded through :meth:`Robot.from_urdf`.

example-robot-data 6 ships its URDFs under ``cmeel.prefix/share`` in
site-packages but no Python loader; this finds them.
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

from .exceptions import UnknownNameError, URDFError
from .robot import Robot

#: name -> (URDF path inside example-robot-data's robots folder, tip frame).
EXAMPLE_ROBOTS: dict[str, tuple[str, str]] = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "ur5": ("ur_description/urdf/ur5_joint_limited_robot.urdf", "tool0"),
}


def example_robot_data_path(relative: str) -> Path:
    """Absolute path of a file in example-robot-data's ``robots`` folder."""
    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise URDFError(
            relative, "example-robot-data is not installed; `pip install example-robot-data`"
        ) from exc
    root = Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return root / relative


def example_robot(name: str) -> Robot:
    """One of :data:`EXAMPLE_ROBOTS`, e.g. ``example_robot("panda")`` (fingers locked)."""
    if name not in EXAMPLE_ROBOTS:
        raise UnknownNameError("example robot", name, EXAMPLE_ROBOTS)
    relative, tip = EXAMPLE_ROBOTS[name]
    return Robot.from_urdf(example_robot_data_path(relative), tip=tip, name=name)

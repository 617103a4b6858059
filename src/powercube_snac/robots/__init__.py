"""The robot model: a serial chain from a URDF, seen by its tip, and the arms we ship.

``Robot`` wraps Pinocchio (q -> (x, J) in one pass); ``powercube`` builds the
paper's arm from its DH table; ``example_robot`` loads example-robot-data arms;
``workspace_box`` finds a task box in any arm's reach.
"""

from __future__ import annotations

from .dh import DHLink
from .examples import EXAMPLE_ROBOTS, example_robot
from .powercube import joint_limit_bounds, powercube, powercube_urdf
from .robot import Robot
from .workspace import check_box, workspace_box

__all__ = [
    "EXAMPLE_ROBOTS",
    "DHLink",
    "Robot",
    "check_box",
    "example_robot",
    "joint_limit_bounds",
    "powercube",
    "powercube_urdf",
    "workspace_box",
]

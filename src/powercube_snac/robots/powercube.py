"""The 7-DOF Amtec PowerCube arm of the paper (Tables I and II)."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .. import paper
from ..exceptions import InvalidInputError
from .dh import DHLink
from .robot import Robot
from .urdf import dh_urdf, urdf_string

_DEG = math.pi / 180.0

#: Standard DH rows of the PowerCube (paper Tables I, II; SPEC section 1).
POWERCUBE_DH: tuple[DHLink, ...] = (
    DHLink(alpha=-90 * _DEG, a=0.0, d=0.368, lower=-160 * _DEG, upper=160 * _DEG, velocity=2.618),
    DHLink(alpha=90 * _DEG, a=0.0, d=0.0, lower=-95 * _DEG, upper=95 * _DEG, velocity=2.618),
    DHLink(alpha=-90 * _DEG, a=0.0, d=0.3815, lower=-160 * _DEG, upper=160 * _DEG, velocity=2.618),
    DHLink(alpha=90 * _DEG, a=0.0, d=0.0, lower=-90 * _DEG, upper=90 * _DEG, velocity=2.618),
    DHLink(alpha=-90 * _DEG, a=0.0, d=0.3085, lower=-160 * _DEG, upper=160 * _DEG, velocity=2.618),
    DHLink(alpha=90 * _DEG, a=0.0, d=0.0, lower=-120 * _DEG, upper=120 * _DEG, velocity=4.189),
    DHLink(alpha=0.0, a=0.0, d=0.2656, lower=-720 * _DEG, upper=720 * _DEG, velocity=6.283),
)

#: Name of the tip frame: the origin of DH frame 7.
TIP = "tip"


@lru_cache(maxsize=1)
def powercube_urdf() -> str:
    """URDF text of the PowerCube, generated from :data:`POWERCUBE_DH` with yourdfpy."""
    return urdf_string(dh_urdf(POWERCUBE_DH, name="powercube", tip=TIP))


def powercube() -> Robot:
    """The PowerCube of the paper, independent of the working directory.

    The URDF is generated in memory from the DH table; ``urdf/powercube.urdf``
    in the repository is the same text (``python -m powercube_snac powercube-urdf``).
    """
    return Robot.from_urdf_string(powercube_urdf(), tip=TIP, name="powercube")


#: Index of theta_4, the joint eq. (20) bounds, in the PowerCube's configuration.
THETA4_INDEX = 3


def joint_limit_bounds(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Joint bounds of the paper's joint-limit runs on the PowerCube: theta_4 in (-1.25, 1.25) rad, eq. (20).

    The other joints keep the robot's own limits (Table II).

    Raises:
        InvalidInputError: ``robot`` is not the PowerCube (the bound is its theta_4's);
            give another arm's bounds to :class:`~powercube_snac.JointLimitCost` directly.
    """
    if robot.identity != powercube().identity:
        raise InvalidInputError(
            f"the paper's theta_4 bound (eq. 20) is the PowerCube's, {robot.name!r} is another chain; "
            "pass your arm's joint bounds to JointLimitCost(lower, upper)"
        )
    lower, upper = np.array(robot.lower), np.array(robot.upper)
    lower[THETA4_INDEX], upper[THETA4_INDEX] = -paper.THETA4_LIMIT, paper.THETA4_LIMIT
    return lower, upper

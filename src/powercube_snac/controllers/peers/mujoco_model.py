"""mink's model of the robot: MJCF written from the robot's own Pinocchio model.

Rather than MuJoCo's compile of the URDF: the robot may be a reduced model
(joints off the chain locked), and MuJoCo's URDF import needs ``<inertial>`` on
every link, fuses fixed links unless told not to and loads the meshes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ...exceptions import InvalidInputError
from ...robots.robot import Robot, tip_frame_id
from ...scenes.mujoco_twin import geom_xml

if TYPE_CHECKING:
    from ...scenes import CollisionWorld

#: Prefix of the geom of shape k of a collision world in the MuJoCo model: ``f"{GEOM_PREFIX}{k}"``.
GEOM_PREFIX = "powercube_snac_shape_"
#: Name of the tool frame the peers track: a site of the MuJoCo model of :func:`mujoco_xml`, and
#: an operational frame added to Pink's copy of the Pinocchio model (the tip's own name may be
#: ambiguous there, as in the Z1, where a joint and a body share it).
TOOL_SITE = "powercube_snac_tool"


def _vector(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in values)


def _world_geoms(world: CollisionWorld | None) -> dict[int, list[str]]:
    """The MJCF geoms of every shape of ``world`` (robot shapes, obstacles), by the joint carrying them."""
    geoms: dict[int, list[str]] = {}
    if world is None:
        return geoms
    for k, shape in enumerate(world.model.geometryObjects):
        line = geom_xml(f"{GEOM_PREFIX}{k}", shape.geometry, shape.placement)
        geoms.setdefault(int(shape.parentJoint), []).append(line)
    return geoms


def mujoco_xml(
    robot: Robot,
    *,
    site: str = TOOL_SITE,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
    world: CollisionWorld | None = None,
) -> str:
    """MJCF text of the robot's chain, from its Pinocchio model, with the tool frame as a site.

    One body per joint, placed as Pinocchio places the joint in its parent's
    frame, with a hinge (revolute) or slide (prismatic) joint on the joint's
    axis and the robot's limits (or ``lower``/``upper`` [rad]); the tool frame
    is the site ``site`` on the body of its joint. Each body has a small inertial (MuJoCo needs one on
    moving bodies; the kinematics never read it). With ``world``, every shape of
    the collision world is a geom ``GEOM_PREFIX + k`` (k its index in
    ``world.model``) on the body of its joint, placed as Pinocchio places it, and
    the obstacles and the base's shapes are geoms of the world body: MuJoCo's
    distances are then those of the same primitives (capsules for meshes).

    Raises:
        InvalidInputError: A joint is neither revolute nor prismatic about one axis,
            or a shape of ``world`` is not a primitive.
    """
    geoms = _world_geoms(world)
    model = robot.model
    low = robot.lower if lower is None else lower
    high = robot.upper if upper is None else upper
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    frame = model.frames[tip_frame_id(model, robot.tip)]
    lines = [
        f'<mujoco model="{robot.name}">',
        '  <compiler angle="radian" autolimits="true"/>',
        "  <worldbody>",
        *(f"    {line}" for line in geoms.get(0, [])),
    ]
    for j in range(1, model.njoints):
        joint = model.joints[j]
        # The joint's motion subspace in its own frame: [linear; angular].
        S = pin.getJointJacobian(model, data, j, pin.LOCAL)[:, joint.idx_v]
        linear, angular = S[:3], S[3:]
        if np.allclose(linear, 0.0, atol=1e-12) and abs(np.linalg.norm(angular) - 1.0) < 1e-12:
            kind, axis = "hinge", angular
        elif np.allclose(angular, 0.0, atol=1e-12) and abs(np.linalg.norm(linear) - 1.0) < 1e-12:
            kind, axis = "slide", linear
        else:
            raise InvalidInputError(
                f"joint {model.names[j]!r} is not revolute or prismatic about one axis; mink's "
                "MuJoCo model takes those only"
            )
        placement = model.jointPlacements[j]
        x, y, z, w = pin.Quaternion(placement.rotation).coeffs()
        indent = "  " * (j + 1)
        lines += [
            f'{indent}<body name="{model.names[j]}_body" pos="{_vector(placement.translation)}" '
            f'quat="{_vector(np.array([w, x, y, z]))}">',
            f'{indent}  <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>',
            f'{indent}  <joint name="{model.names[j]}" type="{kind}" axis="{_vector(axis)}" '
            f'range="{_vector(np.array([low[j - 1], high[j - 1]]))}" limited="true"/>',
            *(f"{indent}  {line}" for line in geoms.get(j, [])),
        ]
        if j == frame.parentJoint:
            x, y, z, w = pin.Quaternion(frame.placement.rotation).coeffs()
            lines.append(
                f'{indent}  <site name="{site}" pos="{_vector(frame.placement.translation)}" '
                f'quat="{_vector(np.array([w, x, y, z]))}"/>'
            )
    for j in range(model.njoints - 1, 0, -1):
        lines.append(f"{'  ' * (j + 1)}</body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines) + "\n"

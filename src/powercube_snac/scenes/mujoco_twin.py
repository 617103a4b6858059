"""An independent check of a world's distances: the same primitives in MuJoCo, ``mj_geomDistance``.

MuJoCo's collision code shares nothing with coal. :func:`mujoco_distances`
places a :class:`~powercube_snac.scenes.CollisionWorld`'s shapes at a
configuration (Pinocchio), writes them as static MuJoCo geoms (MuJoCo sizes
are half-sizes; a half-space becomes a plane geom), and asks MuJoCo for each
pair's signed distance and witness points (its ``fromto`` segment). Needs
``mujoco`` (the ``test`` extra); primitives only (a world with meshes cannot be
checked this way: build it with ``meshes="capsule"``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError, PeerDependencyError
from ..robots.collision import z_axis_to

if TYPE_CHECKING:
    from .world import CollisionWorld

#: MuJoCo's GJK/EPA tolerance and iteration cap in the check (and in mink's model of a scene).
CCD_TOLERANCE, CCD_ITERATIONS = 1e-12, 10_000


def _numbers(values: object) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(np.asarray(values, dtype=float)))


def geom_xml(name: str, shape: Any, placement: pin.SE3) -> str:
    """The MJCF ``<geom>`` of one coal primitive at ``placement`` (in the frame of the body it is put in).

    MuJoCo sizes are half-sizes; a coal half-space (the solid below n . x = d)
    becomes a plane geom through n d with its z axis along n.

    Raises:
        InvalidInputError: The shape is not a box, cylinder, capsule, sphere or half-space.
    """
    kind = type(shape).__name__
    if kind == "Halfspace":
        normal = np.asarray(shape.n, dtype=float)
        plane = pin.SE3(z_axis_to(normal), normal * float(shape.d))
        return _placed(name, "plane", "0 0 1", placement * plane)
    sizes = {
        "Box": lambda: shape.halfSide,
        "Cylinder": lambda: [shape.radius, shape.halfLength],
        "Capsule": lambda: [shape.radius, shape.halfLength],
        "Sphere": lambda: [shape.radius],
    }
    if kind not in sizes:
        raise InvalidInputError(
            f"shape {name} is a {kind}; MuJoCo geoms are made of primitives only (use meshes='capsule')"
        )
    return _placed(name, kind.lower(), _numbers(sizes[kind]()), placement)


def _placed(name: str, kind: str, size: str, placement: pin.SE3) -> str:
    x, y, z, w = pin.Quaternion(placement.rotation).coeffs()
    return (
        f'<geom name="{name}" type="{kind}" size="{size}" pos="{_numbers(placement.translation)}" '
        f'quat="{_numbers([w, x, y, z])}"/>'
    )


def mujoco_distances(world: CollisionWorld, q: object) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's signed distances and witness points of ``world``'s pairs at configuration ``q``.

    Args:
        world: The robot in a scene (primitive shapes only).
        q: Joint configuration [rad].

    Returns:
        ``(distance, fromto)``: ``(P,)`` [m] and ``(P, 6)`` [m], the witness
        point on the pair's first shape then on its second, in
        :attr:`CollisionWorld.pairs` order.

    Raises:
        PeerDependencyError: MuJoCo is not installed.
        InvalidInputError: A shape is not a primitive (a mesh or convex hull).
    """
    try:
        import mujoco
    except ImportError as exc:
        raise PeerDependencyError("mujoco", "the MuJoCo distance check") from exc
    robot = world.robot
    data = world.geometry_data
    pin.forwardKinematics(robot.model, robot.data, robot.check_configuration(q))
    pin.updateGeometryPlacements(robot.model, robot.data, world.model, data)
    shapes = world.model.geometryObjects
    bodies = "".join(geom_xml(f"g{k}", shape.geometry, data.oMg[k]) for k, shape in enumerate(shapes))
    model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{bodies}</worldbody></mujoco>")
    model.opt.ccd_tolerance, model.opt.ccd_iterations = CCD_TOLERANCE, CCD_ITERATIONS
    mj_data = mujoco.MjData(model)
    mujoco.mj_forward(model, mj_data)
    distance, fromto = np.empty(len(world.pairs)), np.empty((len(world.pairs), 6))
    for k, pair in enumerate(world.model.collisionPairs):
        first = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"g{pair.first}")
        second = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"g{pair.second}")
        distance[k] = mujoco.mj_geomDistance(model, mj_data, first, second, 10.0, fromto[k])
    return distance, fromto

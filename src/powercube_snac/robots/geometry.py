"""Simple bodies of a DH arm: a cube per joint module, a tube per link, their inertials.

The PowerCube is built from cubic joint modules (sides 110, 90 and 70 mm from
base to wrist) joined by aluminium tubes. :func:`link_body` gives one DH link
that look: the module of its joint as a cube at the link frame's origin and a
tube from there to the next joint, as URDF visual, collision and inertial
elements. None of it changes the kinematics; it lets viewers draw the arm and
simulators that need masses (MuJoCo) load the URDF.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import yourdfpy

from .dh import DHLink

#: Module sides [m] of the first and the last joint; those between are interpolated.
MODULE_SIDE_BASE, MODULE_SIDE_WRIST = 0.11, 0.07
#: Density of a module [kg/m^3]: a 110 mm module weighs 2 kg (motor, gear, electronics).
MODULE_DENSITY = 1500.0
#: Tube radius as a fraction of the module side, wall thickness [m], aluminium [kg/m^3].
TUBE_RADIUS_RATIO, TUBE_WALL, TUBE_DENSITY = 0.3, 0.003, 2700.0

_MODULE_RGBA = np.array([0.25, 0.32, 0.45, 1.0])
_TUBE_RGBA = np.array([0.75, 0.75, 0.78, 1.0])


@dataclass(frozen=True)
class _Solid:
    """A rigid solid: mass [kg], centre of mass [m] and inertia about it [kg m^2], in one frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def module_side(index: int, count: int) -> float:
    """Side [m] of the cube of joint ``index`` (0-based) of ``count``, shrinking toward the wrist."""
    share = index / (count - 1) if count > 1 else 0.0
    return MODULE_SIDE_BASE + share * (MODULE_SIDE_WRIST - MODULE_SIDE_BASE)


def _cube(side: float) -> _Solid:
    mass = MODULE_DENSITY * side**3
    return _Solid(mass, np.zeros(3), np.eye(3) * mass * side**2 / 6.0)


def _tube(radius: float, rotation: np.ndarray, centre: np.ndarray, length: float) -> _Solid:
    """A hollow tube along the z axis of ``rotation``, centred at ``centre``."""
    inner = max(radius - TUBE_WALL, 0.0)
    mass = TUBE_DENSITY * math.pi * (radius**2 - inner**2) * length
    axial = mass * (radius**2 + inner**2) / 2.0
    transverse = mass * (3.0 * (radius**2 + inner**2) + length**2) / 12.0
    local = np.diag([transverse, transverse, axial])
    return _Solid(mass, centre, rotation @ local @ rotation.T)


def _combined(parts: list[_Solid]) -> _Solid:
    """One solid from several (parallel-axis theorem)."""
    mass = sum(p.mass for p in parts)
    com = np.sum([p.mass * p.com for p in parts], axis=0) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        r = p.com - com
        inertia += p.inertia + p.mass * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return _Solid(mass, com, inertia)


def _z_to(direction: np.ndarray) -> np.ndarray:
    """A rotation taking the z axis onto the unit vector ``direction``."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, direction)
    s, c = float(np.linalg.norm(axis)), float(z @ direction)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def _pose(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, translation
    return pose


def _shape(
    name: str, geometry: yourdfpy.Geometry, origin: np.ndarray, rgba: np.ndarray
) -> tuple[yourdfpy.Visual, yourdfpy.Collision]:
    material = yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=rgba))
    visual = yourdfpy.Visual(name=name, origin=origin, geometry=geometry, material=material)
    return visual, yourdfpy.Collision(name=name, origin=origin, geometry=geometry)


def link_body(link: DHLink, index: int, count: int) -> yourdfpy.Link:
    """The URDF link ``link{index+1}`` of DH row ``index`` (0-based) of ``count``, with its body.

    In the link frame (right after the joint's rotation), the next joint sits
    at (a, 0, d): the module cube is centred at the origin and the tube runs
    from there to (a, 0, d), if that is longer than half the cube.
    """
    side = module_side(index, count)
    visuals, collisions = [], []
    visual, collision = _shape(
        f"module{index + 1}",
        yourdfpy.Geometry(box=yourdfpy.Box(size=np.full(3, side))),
        np.eye(4),
        _MODULE_RGBA,
    )
    visuals.append(visual)
    collisions.append(collision)
    parts = [_cube(side)]
    reach = np.array([link.a, 0.0, link.d])
    length = float(np.linalg.norm(reach))
    if length > side / 2.0:
        radius = TUBE_RADIUS_RATIO * side
        rotation, centre = _z_to(reach / length), reach / 2.0
        visual, collision = _shape(
            f"tube{index + 1}",
            yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length)),
            _pose(rotation, centre),
            _TUBE_RGBA,
        )
        visuals.append(visual)
        collisions.append(collision)
        parts.append(_tube(radius, rotation, centre, length))
    body = _combined(parts)
    inertial = yourdfpy.Inertial(origin=_pose(np.eye(3), body.com), mass=body.mass, inertia=body.inertia)
    return yourdfpy.Link(name=f"link{index + 1}", inertial=inertial, visuals=visuals, collisions=collisions)


def base_body(count: int) -> yourdfpy.Link:
    """``base_link`` with a flat plate under the first module (fixed to the world)."""
    side = module_side(0, count)
    thickness = 0.02
    plate = yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([2.0 * side, 2.0 * side, thickness])))
    origin = _pose(np.eye(3), np.array([0.0, 0.0, -(side + thickness) / 2.0]))
    visual, collision = _shape("base", plate, origin, _TUBE_RGBA)
    mass = TUBE_DENSITY * 4.0 * side**2 * thickness
    inertia = np.diag([mass * (4 * side**2 + thickness**2) / 12.0] * 2 + [mass * 8.0 * side**2 / 12.0])
    inertial = yourdfpy.Inertial(origin=origin, mass=mass, inertia=inertia)
    return yourdfpy.Link(name="base_link", inertial=inertial, visuals=[visual], collisions=[collision])

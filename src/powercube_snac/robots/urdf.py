"""URDF of serial arms given by standard Denavit-Hartenberg parameters.

The file is written with yourdfpy, not from a string template, so what
Pinocchio loads is a regular URDF tree. ``python -m powercube_snac powercube-urdf``
writes the paper's arm to ``urdf/powercube.urdf``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import yourdfpy
from lxml import etree

from ..exceptions import InvalidInputError
from .dh import DHLink
from .geometry import base_body, link_body


def _fixed_part(link: DHLink) -> np.ndarray:
    """Return ``Tz(d) Tx(a) Rx(alpha)``, the joint-independent part of a DH link."""
    ca, sa = math.cos(link.alpha), math.sin(link.alpha)
    return np.array(
        [
            [1.0, 0.0, 0.0, link.a],
            [0.0, ca, -sa, 0.0],
            [0.0, sa, ca, link.d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_urdf(links: Sequence[DHLink], name: str, tip: str = "tip") -> yourdfpy.URDF:
    """Build the URDF of a serial chain of revolute joints from its DH table.

    Link frame ``link{i}`` sits right after the rotation of ``joint{i}``; the
    fixed remainder of DH row ``i`` is the origin of the next joint, and that
    of the last row is the origin of a fixed joint to the ``tip`` link, whose
    frame is DH frame N. Every link carries the simple body of
    :func:`~powercube_snac.robots.geometry.link_body` (a cube per joint
    module, a tube to the next joint, their inertial), which leaves the
    kinematics as they are.

    Args:
        links: DH rows, base first.
        name: Robot name written in the URDF.
        tip: Name of the tip link (the DH frame N).

    Returns:
        The URDF model, ready for ``write_xml_file``.
    """
    if not links:
        raise InvalidInputError("a DH table needs at least one row")
    urdf_links = [base_body(len(links))]
    joints = []
    parent, origin = "base_link", np.eye(4)
    for i, link in enumerate(links, start=1):
        if not link.lower < link.upper or link.velocity <= 0.0:
            raise InvalidInputError(f"DH row {i}: need lower < upper and a positive speed limit, got {link}")
        child = f"link{i}"
        urdf_links.append(link_body(link, i - 1, len(links)))
        joints.append(
            yourdfpy.Joint(
                name=f"joint{i}",
                type="revolute",
                parent=parent,
                child=child,
                origin=origin,
                axis=np.array([0.0, 0.0, 1.0]),
                limit=yourdfpy.Limit(effort=0.0, velocity=link.velocity, lower=link.lower, upper=link.upper),
            )
        )
        parent, origin = child, _fixed_part(link)
    urdf_links.append(yourdfpy.Link(name=tip))
    joints.append(yourdfpy.Joint(name=f"{tip}_joint", type="fixed", parent=parent, child=tip, origin=origin))
    robot = yourdfpy.Robot(name=name, links=urdf_links, joints=joints)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def urdf_string(urdf: yourdfpy.URDF) -> str:
    """Serialise a yourdfpy model to the exact text ``write_xml_file`` produces."""
    text: bytes = etree.tostring(urdf.write_xml(), xml_declaration=True, pretty_print=True, encoding="utf-8")
    return text.decode("utf-8")

"""Checks of a URDF's joint tree before Pinocchio parses it.

Pinocchio's URDF parser trusts the tree: a joint whose parent and child are
the same link crashes the interpreter (segmentation fault), and links with two
parents or cycles give surprising models. A URDF is a tree (the format has no
closed chains), so these are refused here, with the joint to fix.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from ..exceptions import URDFError


def check_joint_tree(xml: str, source: str) -> None:
    """Raise :class:`URDFError` unless ``xml`` is a ``<robot>`` whose joints form a tree of links.

    Args:
        xml: The URDF text.
        source: The file (or ``"<string>"``), for the message.
    """
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise URDFError(source, f"could not parse it (not well-formed XML: {exc}); fix the XML") from exc
    if root.tag != "robot":
        raise URDFError(source, f"the root element is <{root.tag}>, a URDF's is <robot>")
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (joint, parent link)
    for joint in root.findall("joint"):
        name = joint.get("name", "?")
        parent, child = (joint.find(tag) for tag in ("parent", "child"))
        parent_link = None if parent is None else parent.get("link")
        child_link = None if child is None else child.get("link")
        if parent_link is None or child_link is None:
            raise URDFError(source, f'joint {name!r} needs <parent link="..."/> and <child link="..."/>')
        if parent_link == child_link:
            raise URDFError(
                source, f"joint {name!r} joins link {parent_link!r} to itself; give it another child"
            )
        if child_link in parent_of:
            other = parent_of[child_link][0]
            raise URDFError(
                source,
                f"link {child_link!r} is the child of two joints ({other!r} and {name!r}); "
                "a URDF is a tree (no closed chains): remove one of them",
            )
        parent_of[child_link] = (name, parent_link)
        _check_axis(joint, name, source)
    for start in parent_of:
        seen, link = {start}, start
        while link in parent_of:
            joint_name, link = parent_of[link]
            if link in seen:
                raise URDFError(
                    source, f"the joints form a loop through joint {joint_name!r}; a URDF must be a tree"
                )
            seen.add(link)


def _check_axis(joint: ET.Element, name: str, source: str) -> None:
    """A moving joint's ``<axis xyz>`` must be three finite numbers, not all zero (it would never move)."""
    axis = joint.find("axis")
    if joint.get("type") in ("fixed", "floating", "planar") or axis is None or axis.get("xyz") is None:
        return
    try:
        values = [float(v) for v in (axis.get("xyz") or "").split()]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values) or not any(values):
        raise URDFError(
            source,
            f"joint {name!r} has axis xyz={axis.get('xyz')!r}: a {joint.get('type')} joint needs a nonzero, "
            "finite axis (three numbers), or it never moves its child; fix the axis or make the joint fixed",
        )

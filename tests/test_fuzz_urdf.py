"""Fuzzing ``Robot.from_urdf`` / ``from_urdf_string`` with mutated URDFs.

Mutations of the PowerCube's URDF: truncated, bytes flipped, tags renamed,
elements dropped or duplicated, kinematic loops, zero-length chains, limits
made NaN, infinite, swapped or not numbers; random tip names. Every outcome is
either a robot whose kinematics are finite, or one of the package's errors.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import powercube_snac as ps
from fuzzing import call, fuzz

BASE = ps.powercube_urdf()
FRAMES = ["tip", "link7", "link4", "base_link", "joint3", "tip_joint", "universe"]
_NUMBERS = list(re.finditer(r'(lower|upper|velocity|xyz|rpy)="([^"]*)"', BASE))
_ELEMENTS = list(re.finditer(r"  <(link|joint)[^>]*?(/>|>.*?</joint>)\n", BASE, flags=re.S))


def _truncate(data: st.DataObject) -> str:
    return BASE[: data.draw(st.integers(0, len(BASE) - 1))]


def _flip(data: st.DataObject) -> str:
    raw = bytearray(BASE.encode())
    for _ in range(data.draw(st.integers(1, 8))):
        i = data.draw(st.integers(0, len(raw) - 1))
        raw[i] ^= 1 << data.draw(st.integers(0, 6))  # 7 bits: stays ASCII
    return raw.decode()


def _rename_tag(data: st.DataObject) -> str:
    old = data.draw(st.sampled_from(["link", "joint", "parent", "child", "limit", "robot", "origin", "axis"]))
    new = data.draw(st.sampled_from(["lnk", "jiont", "frame", "", "link", "joint", "child", "parent"]))
    count = data.draw(st.integers(1, 3))
    return BASE.replace(f"<{old}", f"<{new}", count)


def _number(data: st.DataObject) -> str:
    match = data.draw(st.sampled_from(_NUMBERS))
    value = data.draw(
        st.sampled_from(["nan", "inf", "-inf", "1e400", "abc", "", "1 2", "0 0 nan", "1e308 1e308 1e308"])
        | st.floats(allow_nan=True).map(repr)
    )
    return BASE[: match.start(2)] + value + BASE[match.end(2) :]


def _swap_limits(data: st.DataObject) -> str:
    joint = data.draw(st.integers(1, 7))
    block = re.search(rf'<joint name="joint{joint}".*?</joint>', BASE, flags=re.S)
    assert block is not None
    text = block.group(0)
    swapped = re.sub(r'lower="([^"]*)" upper="([^"]*)"', r'lower="\2" upper="\1"', text)
    if data.draw(st.booleans()):
        kind = data.draw(st.sampled_from(["continuous", "prismatic", "floating", "planar", "bogus"]))
        swapped = swapped.replace('type="revolute"', f'type="{kind}"')
    return BASE.replace(text, swapped)


def _drop_or_duplicate(data: st.DataObject) -> str:
    element = data.draw(st.sampled_from(_ELEMENTS)).group(0)
    return BASE.replace(element, element * 2 if data.draw(st.booleans()) else "", 1)


def _loop(data: st.DataObject) -> str:
    child = data.draw(st.sampled_from(["base_link", "link1", "link3", "tip"]))
    parent = data.draw(st.sampled_from(["link7", "link5", "tip", "base_link"]))
    return BASE.replace("</robot>", _loop_joint(parent, child) + "</robot>")


def _loop_joint(parent: str, child: str) -> str:
    return (
        f'  <joint name="loop" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="0" velocity="1"/></joint>\n'
    )


def _zero_length(data: st.DataObject) -> str:
    return data.draw(
        st.sampled_from(
            [
                '<robot name="empty"/>',
                '<robot name="one"><link name="tip"/></robot>',
                '<robot name="fixed"><link name="a"/><link name="tip"/>'
                '<joint name="j" type="fixed"><parent link="a"/><child link="tip"/></joint></robot>',
                "",
                "<robot>",
                "not xml at all",
            ]
        )
    )


MUTATIONS = [_truncate, _flip, _rename_tag, _number, _swap_limits, _drop_or_duplicate, _loop, _zero_length]


def _check(robot: ps.Robot | None, error: ps.PowercubeSnacError | None) -> None:
    if error is not None:
        assert str(error)  # a message that says what to do
        return
    assert robot is not None and robot.nq >= 1
    assert np.all(np.isfinite(robot.lower)) and np.all(robot.lower < robot.upper)
    x, J = robot.kinematics((robot.lower + robot.upper) / 2.0)
    assert np.isfinite(x).all() and np.isfinite(J).all()


@fuzz(1000)
@given(data=st.data(), tip=st.sampled_from(FRAMES) | st.text(max_size=6))
def test_from_urdf_string(data: st.DataObject, tip: str) -> None:
    xml = data.draw(st.sampled_from(MUTATIONS))(data)
    robot, error = call("Robot.from_urdf_string", lambda: ps.Robot.from_urdf_string(xml, tip=tip))
    _check(robot, error)


@fuzz(200)
@given(data=st.data(), as_bytes=st.booleans())
def test_from_urdf(data: st.DataObject, as_bytes: bool) -> None:
    xml = data.draw(st.sampled_from(MUTATIONS))(data)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "arm.urdf"
        if as_bytes:  # not UTF-8 any more
            path.write_bytes(xml.encode() + bytes(data.draw(st.binary(max_size=16))))
        else:
            path.write_text(xml)
        target = data.draw(st.sampled_from([path, Path(folder), Path(folder) / "missing.urdf"]))
        robot, error = call("Robot.from_urdf", lambda: ps.Robot.from_urdf(target, tip="tip"))
    _check(robot, error)


@pytest.mark.parametrize(
    ("parent", "child", "message"),
    [
        ("tip", "tip", "joins link 'tip' to itself"),  # crashed Pinocchio's parser (segfault)
        ("link7", "tip", "child of two joints"),  # Pinocchio built a model of it
        ("link5", "link3", "child of two joints"),
    ],
)
def test_joint_trees_pinocchio_trusts_are_refused(parent: str, child: str, message: str) -> None:
    xml = BASE.replace("</robot>", f"{_loop_joint(parent, child)}</robot>")
    with pytest.raises(ps.URDFError, match=message):
        ps.Robot.from_urdf_string(xml, tip="tip")

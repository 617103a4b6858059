"""A robot records what it was built from, and the record rebuilds it."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest

import powercube_snac as ps
from powercube_snac.robots.examples import EXAMPLE_ROBOTS, example_robot_data_path
from powercube_snac.robots.source import RobotSource, locked_items, read_text


def test_from_urdf_records_the_text_the_srdf_and_the_folders(panda: ps.Robot) -> None:
    source = panda.source
    assert source is not None
    path = example_robot_data_path(EXAMPLE_ROBOTS["panda"][0])
    assert source.urdf == path.read_text() and source.tip == "panda_hand_tcp" and source.name == "panda"
    assert source.srdf is not None and "disable_collisions" in source.srdf
    assert str(path.parent) == source.package_dirs[0] and "/" in source.package_dirs


def test_the_json_text_rebuilds_the_same_chain(panda: ps.Robot) -> None:
    source = panda.source
    assert source is not None
    again = RobotSource.from_json(source.to_json(), source.package_dirs)
    assert again == source
    rebuilt = ps.Robot.from_urdf_string(again.urdf, again.tip, name=again.name, srdf=again.srdf)
    assert rebuilt.identity == panda.identity
    assert "package_dirs" not in json.loads(source.to_json())  # machine-specific


def test_locked_joints_are_recorded() -> None:
    robot = ps.Robot.from_urdf_string(
        example_robot_data_path(EXAMPLE_ROBOTS["panda"][0]).read_text(),
        "panda_hand_tcp",
        locked={"panda_finger_joint1": 0.02},
    )
    assert robot.source is not None and robot.source.locked == (("panda_finger_joint1", 0.02),)


def test_the_powercube_has_a_source_and_pickles(robot: ps.Robot) -> None:
    assert robot.source is not None and robot.source.urdf == ps.powercube_urdf()
    assert pickle.loads(pickle.dumps(robot)).source == robot.source


FIELDS = {"version": 1, "urdf": "", "tip": "", "name": "", "locked": [], "srdf": None}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{", "not JSON text"),
        ("[]", "expected a JSON object with the fields"),
        (json.dumps({**FIELDS, "version": 2}), "version 1"),
        (json.dumps({**FIELDS, "urdf": 3}), "strings"),
        (json.dumps({**FIELDS, "locked": [1]}), "pairs"),
        (json.dumps({**FIELDS, "srdf": 1}), "srdf a string or null"),
    ],
)
def test_a_bad_json_text_is_refused(text: str, message: str) -> None:
    with pytest.raises(ps.URDFError, match=message):
        RobotSource.from_json(text)


def test_files_and_locked_maps_are_checked(tmp_path: Path) -> None:
    with pytest.raises(ps.URDFError, match="no such file"):
        read_text(tmp_path / "none.srdf")
    (tmp_path / "bad.srdf").write_bytes(b"\xff\xfe")
    with pytest.raises(ps.URDFError, match="UTF-8"):
        read_text(tmp_path / "bad.srdf")
    with pytest.raises(ps.InvalidInputError, match="locked must map joint names to positions"):
        locked_items({"joint": "open"})  # type: ignore[dict-item]
    with pytest.raises(ps.URDFError, match="no such file"):
        path = example_robot_data_path(EXAMPLE_ROBOTS["panda"][0])
        ps.Robot.from_urdf(path, "panda_hand_tcp", srdf=tmp_path / "x")

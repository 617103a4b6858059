"""Scenes: immutable, validated, saved and loaded as JSON, and asked for the robot's clearance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import powercube_snac as ps
from powercube_snac.scenes import Box, Capsule, Plane, Scene, Sphere
from powercube_snac.scenes.scene import MAX_FILE_BYTES, MAX_OBSTACLES

SCENE = Scene(
    [
        Sphere(center=(0.45, 0.1, 0.35), radius=0.06, name="ball"),
        Box(center=(0.5, 0.0, 0.3), size=(0.3, 0.6, 0.02), rpy=(0.0, 0.0, 0.3)),
        Capsule(start=(0.3, -0.4, 0.0), end=(0.3, -0.4, 1.0), radius=0.05, name="pillar"),
        Plane(point=(0.0, 0.0, -0.08), normal=(0.0, 0.0, 1.0), name="floor"),
    ],
    self_collision=True,
)


def test_the_spec_example_builds() -> None:
    scene = Scene([Sphere(center=(0.45, 0.1, 0.35), radius=0.06)], self_collision=True)
    assert scene.obstacles[0].name == "obstacle0" and scene.self_collision and scene.meshes == "capsule"


def test_unnamed_obstacles_are_named_by_position_and_the_scene_is_frozen() -> None:
    assert [o.name for o in SCENE.obstacles] == ["ball", "obstacle1", "pillar", "floor"]
    assert isinstance(SCENE.obstacles, tuple)
    with pytest.raises(AttributeError):
        SCENE.self_collision = False  # type: ignore[misc]
    assert hash(SCENE) == hash(Scene(list(SCENE.obstacles), self_collision=True))


def test_save_and_load_give_the_same_scene(tmp_path: Path) -> None:
    path = SCENE.save(tmp_path / "scene.json")
    assert Scene.load(path) == SCENE
    data = json.loads(path.read_text())
    assert data["format"] == "powercube-snac scene" and data["version"] == 1
    assert data["obstacles"][1] == {
        "kind": "box", "name": "obstacle1", "center": [0.5, 0.0, 0.3], "size": [0.3, 0.6, 0.02],
        "rpy": [0.0, 0.0, 0.3],
    }  # fmt: skip
    assert Scene.from_json(SCENE.to_json()) == SCENE
    assert not list(tmp_path.glob(".*.tmp"))  # the atomic write left no temporary file


def test_a_numpy_bool_is_a_bool() -> None:
    scene = Scene([], self_collision=np.bool_(True))
    assert scene.self_collision is True and scene == Scene([], self_collision=True)


def test_optional_fields_take_their_defaults() -> None:
    text = '{"format": "powercube-snac scene", "version": 1, "obstacles": [{"kind": "sphere", '
    text += '"center": [0, 0, 1], "radius": 0.1}]}'
    scene = Scene.from_json(text)
    assert scene == Scene([Sphere(center=(0.0, 0.0, 1.0), radius=0.1)])


GOOD = {"format": "powercube-snac scene", "version": 1, "obstacles": []}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", r"not valid JSON \(Expecting property name enclosed in double quotes at line 1"),
        ("[]", "the file must hold one JSON object, got list"),
        (json.dumps({**GOOD, "colour": 1}), r"unknown fields \['colour'\]"),
        (json.dumps({"format": GOOD["format"], "obstacles": []}), r"missing fields \['version'\]"),
        (json.dumps({**GOOD, "format": "urdf"}), "not a scene file"),
        (json.dumps({**GOOD, "version": 2}), "this package reads version 1"),
        (json.dumps({**GOOD, "version": True}), "this package reads version 1"),
        (json.dumps({**GOOD, "obstacles": {}}), "obstacles must be a list, got dict"),
        (json.dumps({**GOOD, "self_collision": "yes"}), "self_collision must be true or false"),
        (json.dumps({**GOOD, "meshes": "spheres"}), r"meshes must be one of \['capsule', 'convex', 'mesh'\]"),
        ('{"format": "powercube-snac scene", "format": "x", "version": 1, "obstacles": []}', "repeated keys"),
        (
            json.dumps(
                {**GOOD, "obstacles": [{"kind": "sphere", "center": [0, 0, 0], "radius": float("nan")}]}
            ),
            "NaN is not a number a scene can hold",
        ),
        (
            json.dumps(
                {**GOOD, "obstacles": [{"kind": "sphere", "name": "a", "center": [0, 0, 0], "radius": 1}] * 2}
            ),
            r"obstacle names must be unique; repeated: \['a'\]",
        ),
        (
            json.dumps({**GOOD, "obstacles": [{"kind": "plane", "point": [0, 0, 0], "normal": [0, 0, 0]}]}),
            r"obstacles\[0\]: plane normal must be a non-zero vector",
        ),
    ],
)
def test_a_malformed_file_names_the_file_and_the_problem(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ps.SceneError, match=message) as info:
        Scene.load(path)
    assert str(path) in str(info.value) and info.value.source == str(path)


def test_numbers_too_large_for_a_float_are_refused() -> None:
    huge = "1" + "0" * 400  # JSON integers have no bound; a float does
    text = '{"format": "powercube-snac scene", "version": 1, "obstacles": [{"kind": "sphere", '
    with pytest.raises(ps.SceneError, match="sphere center must be finite"):
        Scene.from_json(text + f'"center": [0, 0, {huge}], "radius": 1}}]}}')
    with pytest.raises(ps.SceneError, match="sphere radius must be finite and positive"):
        Scene.from_json(text + f'"center": [0, 0, 0], "radius": {huge}}}]}}')


def test_missing_large_and_binary_files_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ps.SceneError, match="no such file"):
        Scene.load(tmp_path / "none.json")
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (MAX_FILE_BYTES + 1))
    with pytest.raises(ps.SceneError, match=f"at most {MAX_FILE_BYTES} bytes"):
        Scene.load(big)
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe{}")
    with pytest.raises(ps.SceneError, match="cannot read it as UTF-8"):
        Scene.load(binary)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Scene(Sphere(center=(0, 0, 0), radius=1)), "obstacles must be a list of obstacles"),
        (lambda: Scene([{"kind": "sphere"}]), r"obstacles\[0\] is a dict, not an obstacle"),
        (lambda: Scene([], self_collision=1), "self_collision must be true or false"),
        (lambda: Scene([], meshes="exact"), "meshes must be one of"),
        (
            lambda: Scene([Sphere(center=(0, 0, 0), radius=1, name="a")] * 2),
            r"obstacle names must be unique; repeated: \['a'\]",
        ),
        (
            lambda: Scene([Sphere(center=(0, 0, i), radius=1) for i in range(MAX_OBSTACLES + 1)]),
            f"at most {MAX_OBSTACLES}",
        ),
    ],
)
def test_bad_scenes_in_python_get_a_scene_error(make: object, message: str) -> None:
    with pytest.raises(ps.SceneError, match=message):
        make()  # type: ignore[operator]


def test_the_clearance_is_the_nearest_moving_shape(robot: ps.Robot) -> None:
    q = np.zeros(robot.nq)  # the arm upright: module 1 (110 mm cube) around the world origin
    assert Scene([Sphere(center=(0.3, 0.0, 0.0), radius=0.05)]).clearance(robot, q) == pytest.approx(0.195)
    # The floor under the base plate: the plate is fixed (part of the world), module 1 is not.
    floor = Scene([Plane(point=(0.0, 0.0, -0.3), normal=(0.0, 0.0, 1.0))])
    assert floor.clearance(robot, q) == pytest.approx(0.3 - 0.055)
    assert Scene().clearance(robot, q) == np.inf
    inside = Scene([Sphere(center=(0.0, 0.0, 0.0), radius=0.02)])
    assert inside.clearance(robot, q) == pytest.approx(-0.075)  # 55 mm to the cube's face, plus 20 mm


def test_queries_check_the_configuration(robot: ps.Robot) -> None:
    with pytest.raises(ps.InvalidInputError, match=r"shape \(7,\)"):
        SCENE.clearance(robot, np.zeros(6))
    with pytest.raises(ps.InvalidInputError, match="finite"):
        SCENE.distances(robot, np.full(7, np.nan))
    with pytest.raises(ps.InvalidInputError, match="within must be a distance"):
        SCENE.distances(robot, np.zeros(7), within="near")


KEYS = ["format", "version", "obstacles", "self_collision", "meshes", "kind", "name", "center", "radius",
        "size", "rpy", "start", "end", "point", "normal", "x"]  # fmt: skip
VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-3, 3) | st.integers(-(10**400), 10**400)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from(["powercube-snac scene", "sphere", "box", "capsule", "plane", "mesh", "capsule", ""]),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.sampled_from(KEYS), inner, max_size=6),
    max_leaves=20,
)  # fmt: skip


def _mutated(data: st.DataObject) -> bytes:
    """The good file's bytes, truncated or with bits flipped."""
    raw = bytearray(SCENE.to_json().encode())
    if data.draw(st.booleans()):
        return bytes(raw[: data.draw(st.integers(0, len(raw) - 1))])
    for _ in range(data.draw(st.integers(1, 6))):
        raw[data.draw(st.integers(0, len(raw) - 1))] ^= 1 << data.draw(st.integers(0, 7))
    return bytes(raw)


def _structured(data: st.DataObject) -> bytes:
    """A JSON document of scene-like keys and odd values, sometimes on top of the good one."""
    document = data.draw(VALUES)
    if isinstance(document, dict) and data.draw(st.booleans()):
        document = {**SCENE.to_dict(), **document}
    return json.dumps(document).encode()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_file_loads_as_a_valid_scene_or_gets_a_scene_error(tmp_path: Path, data: st.DataObject) -> None:
    path = tmp_path / "fuzz.json"
    path.write_bytes(data.draw(st.sampled_from([_mutated, _structured]))(data))
    try:
        scene = Scene.load(path)
    except ps.SceneError as exc:
        assert str(path) in str(exc)
        return
    assert Scene.from_json(scene.to_json()) == scene  # what loads is a scene that validates again

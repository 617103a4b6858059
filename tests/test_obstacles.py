"""Obstacles validate themselves, round-trip through JSON objects and become the coal shapes they say."""

from __future__ import annotations

import coal
import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.scenes import OBSTACLES, Box, Capsule, Plane, Sphere, obstacle_from_dict

EXAMPLES = [
    Sphere(center=(0.45, 0.1, 0.35), radius=0.06, name="ball"),
    Box(center=(0.5, 0.0, 0.3), size=(0.3, 0.6, 0.02), rpy=(0.1, -0.2, 0.3), name="shelf"),
    Capsule(start=(0.3, -0.4, 0.0), end=(0.3, -0.4, 1.0), radius=0.05, name="pillar"),
    Plane(point=(0.0, 0.0, -0.08), normal=(0.0, 0.0, 2.0), name="floor"),
]


@pytest.mark.parametrize("obstacle", EXAMPLES, ids=lambda o: o.kind)
def test_json_objects_round_trip(obstacle: ps.scenes.Obstacle) -> None:
    data = obstacle.to_dict()
    assert data["kind"] == obstacle.kind and data["name"] == obstacle.name
    assert obstacle_from_dict(data, "here") == obstacle
    assert hash(obstacle_from_dict(data, "here")) == hash(obstacle)


def test_shapes_are_placed_where_the_fields_say() -> None:
    sphere, box, capsule, plane = (o.shape() for o in EXAMPLES)
    assert isinstance(sphere[0], coal.Sphere) and np.allclose(sphere[1].translation, [0.45, 0.1, 0.35])
    assert isinstance(box[0], coal.Box) and np.allclose(box[0].halfSide, [0.15, 0.3, 0.01])
    R = box[1].rotation  # R = Rz(yaw) Ry(pitch) Rx(roll), as URDF origins
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(0.1), -s(0.1)], [0, s(0.1), c(0.1)]])
    Ry = np.array([[c(-0.2), 0, s(-0.2)], [0, 1, 0], [-s(-0.2), 0, c(-0.2)]])
    Rz = np.array([[c(0.3), -s(0.3), 0], [s(0.3), c(0.3), 0], [0, 0, 1]])
    assert np.allclose(R, Rz @ Ry @ Rx)
    assert isinstance(capsule[0], coal.Capsule) and capsule[0].halfLength == pytest.approx(0.5)
    assert np.allclose(capsule[1].translation, [0.3, -0.4, 0.5])
    assert np.allclose(capsule[1].rotation[:, 2], [0.0, 0.0, 1.0])
    assert isinstance(plane[0], coal.Halfspace)
    assert np.allclose(plane[0].n, [0.0, 0.0, 1.0]) and plane[0].d == pytest.approx(-0.08)


def test_a_capsule_with_equal_ends_is_a_ball() -> None:
    shape, placement = Capsule(start=(1.0, 2.0, 3.0), end=(1.0, 2.0, 3.0), radius=0.1).shape()
    assert shape.halfLength == 0.0 and np.allclose(placement.translation, [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Sphere(center=(0.0, 0.0, 0.0), radius=-0.1), "sphere radius must be finite and positive"),
        (lambda: Sphere(center=(0.0, 0.0, 0.0), radius=0.0), "sphere radius must be finite and positive"),
        (lambda: Sphere(center=(0.0, np.nan, 0.0), radius=0.1), "sphere center must be finite"),
        (lambda: Sphere(center=(0.0, 0.0), radius=0.1), r"sphere center must be three numbers"),
        (lambda: Sphere(center="0 0 0", radius=0.1), r"sphere center must be three numbers"),
        (lambda: Sphere(center=(0.0, 0.0, 0.0), radius="1"), "sphere radius must be a number"),
        (lambda: Sphere(center=(0.0, 0.0, True), radius=0.1), "three numbers"),
        (lambda: Sphere(center=(0.0, 0.0, 0.0), radius=0.1, name=3), "name must be a string"),
        (lambda: Box(center=(0.0, 0.0, 0.0), size=(0.1, 0.0, 0.1)), "box size must be three positive"),
        (lambda: Box(center=(0, 0, 0), size=(0.1, 0.1, 0.1), rpy=(0, 0, np.inf)), "box rpy must be finite"),
        (lambda: Capsule(start=(0, 0, 0), end=(1, 1, 1), radius=np.inf), "capsule radius must be finite"),
        (lambda: Plane(point=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 0.0)), "plane normal must be a non-zero"),
        (lambda: Plane(point=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1e-13)), "plane normal must be a non-zero"),
    ],
)
def test_bad_fields_get_a_scene_error(make: object, message: str) -> None:
    with pytest.raises(ps.SceneError, match=message) as info:
        make()  # type: ignore[operator]
    assert isinstance(info.value, ValueError) and isinstance(info.value, ps.PowercubeSnacError)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ([1, 2], r"obstacles\[0\] must be a JSON object with a 'kind', got list"),
        ({"kind": "cone", "center": [0, 0, 0]}, r"unknown kind 'cone'; the kinds are \['box', 'capsule'"),
        ({"center": [0, 0, 0], "radius": 1}, "unknown kind None"),
        ({"kind": "sphere", "center": [0, 0, 0]}, r"\(sphere\): fields .* \(required: \['center', 'radius"),
        ({"kind": "sphere", "center": [0, 0, 0], "radius": 1, "colour": "red"}, r"got \['center', 'colour'"),
        ({"kind": "sphere", "center": [0, 0, 0], "radius": -1}, r"obstacles\[0\]: sphere radius must be"),
    ],
)
def test_bad_json_objects_get_a_scene_error(data: object, message: str) -> None:
    with pytest.raises(ps.SceneError, match=message):
        obstacle_from_dict(data, "obstacles[0]")


def test_every_kind_is_registered() -> None:
    assert set(OBSTACLES) == {"sphere", "box", "capsule", "plane"}
    assert all(OBSTACLES[o.kind] is type(o) for o in EXAMPLES)

"""PinholeCamera: conventions, projection, validation."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.exceptions import VisionError
from powercube_snac.vision import PinholeCamera

TARGET = np.array([0.45, 0.0, 0.15])


@pytest.fixture()
def camera() -> PinholeCamera:
    return PinholeCamera.look_at((1.5, -0.5, 1.0), TARGET, horizontal_fov_deg=45.0, name="left camera")


def test_look_at_puts_the_target_on_the_principal_point(camera: PinholeCamera) -> None:
    np.testing.assert_allclose(camera.project(TARGET), camera.principal_px, atol=1e-12)
    assert camera.principal_px == (159.5, 119.5)
    assert camera.focal_px[0] == pytest.approx(160.0 / np.tan(np.radians(22.5)))


def test_image_axes_follow_opencv(camera: PinholeCamera) -> None:
    above = camera.project(TARGET + np.array([0.0, 0.0, 0.1]))
    assert above[1] < 119.5  # world up is image up (v decreases)
    # Seen from x = 1.5 looking back at the robot, world +y is to the right of the image.
    right = camera.project(TARGET + np.array([0.0, 0.1, 0.0]))
    assert right[0] > 159.5
    np.testing.assert_allclose(camera.rotation @ camera.rotation.T, np.eye(3), atol=1e-12)


def test_projection_matrix_agrees_with_project(camera: PinholeCamera, rng: np.random.Generator) -> None:
    points = rng.uniform([0.2, -0.25, 0.0], [0.7, 0.25, 0.3], size=(50, 3))
    homogeneous = np.hstack([points, np.ones((50, 1))]) @ camera.projection_matrix().T
    np.testing.assert_allclose(homogeneous[:, :2] / homogeneous[:, 2:], camera.project(points), atol=1e-9)


def test_in_image_uses_pixel_centres(camera: PinholeCamera) -> None:
    inside = camera.in_image(np.array([[-0.5, -0.5], [319.49, 239.49], [-0.51, 10.0], [10.0, 239.5]]))
    assert inside.tolist() == [True, True, False, False]


def test_a_point_behind_the_camera_is_an_error(camera: PinholeCamera) -> None:
    behind = camera.position + (camera.position - TARGET)
    with pytest.raises(VisionError, match=r"behind left camera .* move the camera"):
        camera.project(behind)


def test_metres_per_pixel(camera: PinholeCamera) -> None:
    depth = np.linalg.norm(camera.position - TARGET)
    assert camera.metres_per_pixel(TARGET) == pytest.approx(depth / camera.focal_px[0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"focal_px": (0.0, 300.0)}, "focal lengths must be positive"),
        ({"width": 0}, "image size must be positive integers"),
        ({"rotation": np.diag([1.0, 1.0, -1.0])}, "proper rotation matrix"),
        ({"position": [0.0, np.nan, 0.0]}, "camera position must be a finite array"),
    ],
)
def test_bad_parameters_say_what_is_wrong(kwargs: dict[str, object], message: str) -> None:
    good: dict[str, object] = {
        "focal_px": (300.0, 300.0),
        "principal_px": (159.5, 119.5),
        "width": 320,
        "height": 240,
        "rotation": np.eye(3),
        "position": np.zeros(3),
    }
    with pytest.raises(ps.InvalidInputError, match=message):
        PinholeCamera(**{**good, **kwargs})  # type: ignore[arg-type]


def test_look_at_rejects_degenerate_views() -> None:
    with pytest.raises(ps.InvalidInputError, match="parallel to 'up'"):
        PinholeCamera.look_at((0.45, 0.0, 2.0), TARGET)
    with pytest.raises(ps.InvalidInputError, match="must differ from its position"):
        PinholeCamera.look_at(TARGET, TARGET)
    with pytest.raises(ps.InvalidInputError, match=r"horizontal_fov_deg must be in \(0, 180\)"):
        PinholeCamera.look_at((1.5, 0.0, 1.0), TARGET, horizontal_fov_deg=180.0)

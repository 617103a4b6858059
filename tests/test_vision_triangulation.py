"""Linear (DLT) triangulation: exact on exact pixels, validated input."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac import paper
from powercube_snac.vision import PinholeCamera, default_rig, triangulate


def test_exact_pixels_give_the_true_point(rng: np.random.Generator) -> None:
    rig = default_rig(noise_px=0.0, quantize=False)
    points = rng.uniform(paper.CUBE_LOWER, paper.CUBE_UPPER, size=(200, 3))
    for point in points:
        recovered = triangulate(rig.cameras, rig.project(point))
        np.testing.assert_allclose(recovered, point, rtol=0.0, atol=1e-9)


def test_more_than_two_views(rng: np.random.Generator) -> None:
    target = np.array([0.45, 0.0, 0.15])
    cameras = [PinholeCamera.look_at(p, target) for p in [(1.5, -0.5, 1.0), (1.5, 0.5, 1.0), (0.4, 1.6, 0.9)]]
    point = rng.uniform(paper.CUBE_LOWER, paper.CUBE_UPPER)
    pixels = np.stack([c.project(point) for c in cameras])
    np.testing.assert_allclose(triangulate(cameras, pixels), point, atol=1e-9)


def test_one_pixel_of_error_moves_the_point_by_millimetres() -> None:
    rig = default_rig(noise_px=0.0, quantize=False)
    point = np.array([0.45, 0.0, 0.15])
    pixels = rig.project(point)
    pixels[0, 0] += 1.0
    moved = np.linalg.norm(triangulate(rig.cameras, pixels) - point)
    assert 0.5 * rig.left.metres_per_pixel(point) < moved < 3.0 * rig.left.metres_per_pixel(point)


@pytest.mark.parametrize(
    "pixels", [np.zeros((2, 3)), np.zeros((3, 2)), np.array([[1.0, np.nan], [1.0, 2.0]])]
)
def test_bad_pixels_are_rejected(pixels: np.ndarray) -> None:
    rig = default_rig()
    with pytest.raises(ps.InvalidInputError, match=r"need finite pixels of shape \(2, 2\)"):
        triangulate(rig.cameras, pixels)


def test_one_camera_is_not_enough() -> None:
    rig = default_rig()
    with pytest.raises(ps.InvalidInputError, match="at least two cameras"):
        triangulate(rig.cameras[:1], np.zeros((1, 2)))

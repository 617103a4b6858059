"""StereoRig: the default rig sees the workspace; centroid noise and quantisation have the expected size."""

from __future__ import annotations

import numpy as np
import pytest

from powercube_snac import paper
from powercube_snac.exceptions import VisionError
from powercube_snac.experiments import EllipsePath
from powercube_snac.vision import PinholeCamera, StereoRig, default_rig

CENTRE = np.array([0.45, 0.0, 0.15])


def pixel_sensitivity(rig: StereoRig, point: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """d triangulate / d pixels (3 x 4) by central differences."""
    base = rig.project(point).ravel()
    columns = []
    for i in range(4):
        step = np.zeros(4)
        step[i] = h
        plus = rig.triangulate((base + step).reshape(2, 2))
        minus = rig.triangulate((base - step).reshape(2, 2))
        columns.append((plus - minus) / (2 * h))
    return np.array(columns).T


def test_default_rig_sees_the_cube_and_the_ellipse() -> None:
    rig = default_rig()
    assert all((c.width, c.height) == (320, 240) for c in rig.cameras)
    assert rig.sees_box(paper.CUBE_LOWER, paper.CUBE_UPPER, margin_px=20.0)
    ellipse = EllipsePath().point(np.arange(126))
    for camera in rig.cameras:
        assert np.all(camera.in_image(camera.project(ellipse), margin_px=40.0))
    assert 3e-3 < rig.left.metres_per_pixel(CENTRE) < 4e-3  # 3.7 mm per pixel, as documented


def test_pixel_jacobian_matches_finite_differences() -> None:
    rig = default_rig()
    h = 1e-7
    numeric = np.array(
        [(rig.project(CENTRE + h * e) - rig.project(CENTRE - h * e)).ravel() / (2 * h) for e in np.eye(3)]
    ).T
    np.testing.assert_allclose(rig.pixel_jacobian(CENTRE), numeric, rtol=1e-6, atol=1e-6)


def test_exact_rig_measures_the_true_point(rng: np.random.Generator) -> None:
    rig = default_rig(noise_px=0.0, quantize=False)
    for point in rng.uniform(paper.CUBE_LOWER, paper.CUBE_UPPER, size=(50, 3)):
        np.testing.assert_allclose(rig.measure(point, rng).position, point, atol=1e-9)


def test_quantisation_error_is_uniform_half_pixel_and_propagates_to_first_order(
    rng: np.random.Generator,
) -> None:
    rig = default_rig(noise_px=0.0, quantize=True)
    points = rng.uniform(paper.CUBE_LOWER, paper.CUBE_UPPER, size=(2000, 3))
    pixel_errors, squared, predicted = [], [], []
    for point in points:
        measurement = rig.measure(point, rng)
        assert np.array_equal(measurement.pixels, np.round(measurement.pixels))
        pixel_errors.append(measurement.pixels - rig.project(point))
        squared.append(np.sum((measurement.position - point) ** 2))
        D = pixel_sensitivity(rig, point)
        predicted.append(np.trace(D @ D.T) / 12.0)  # uniform on (-1/2, 1/2): variance 1/12
    pixel_errors = np.array(pixel_errors)
    assert np.abs(pixel_errors).max() <= 0.5
    assert pixel_errors.std() == pytest.approx(np.sqrt(1.0 / 12.0), rel=0.05)
    assert np.sqrt(np.mean(squared)) == pytest.approx(np.sqrt(np.mean(predicted)), rel=0.1)


@pytest.mark.parametrize(("noise_px", "quantize"), [(1.0, False), (0.5, True)])
def test_noise_propagates_to_first_order(noise_px: float, quantize: bool, rng: np.random.Generator) -> None:
    rig = default_rig(noise_px=noise_px, quantize=quantize)
    D = pixel_sensitivity(rig, CENTRE)
    # Rounding after Gaussian noise of 0.5 px adds a nearly independent uniform error.
    pixel_variance = noise_px**2 + (1.0 / 12.0 if quantize else 0.0)
    expected_rms = np.sqrt(pixel_variance * np.trace(D @ D.T))
    errors = np.array([rig.measure(CENTRE, rng).position - CENTRE for _ in range(4000)])
    assert np.sqrt(np.mean(np.sum(errors**2, axis=1))) == pytest.approx(expected_rms, rel=0.05)
    assert np.abs(errors.mean(axis=0)).max() < 0.1 * expected_rms  # unbiased
    if not quantize:
        pixels = np.array([rig.observe(CENTRE, rng) - rig.project(CENTRE) for _ in range(4000)])
        assert pixels.std() == pytest.approx(noise_px, rel=0.05)


def test_default_rig_error_is_a_few_millimetres(rng: np.random.Generator) -> None:
    rig = default_rig()
    errors = [np.linalg.norm(rig.measure(CENTRE, rng).position - CENTRE) for _ in range(2000)]
    assert 3e-3 < np.sqrt(np.mean(np.square(errors))) < 7e-3


def test_measurements_are_seeded() -> None:
    rig = default_rig()
    a = [rig.observe(CENTRE, np.random.default_rng(7)) for _ in range(3)]
    b = [rig.observe(CENTRE, np.random.default_rng(7)) for _ in range(3)]
    np.testing.assert_array_equal(a, b)
    c = np.random.default_rng(8)
    assert any(not np.array_equal(rig.observe(CENTRE, c), a[0]) for _ in range(10))


def test_a_marker_outside_an_image_is_an_error() -> None:
    narrow = PinholeCamera.look_at((1.5, -0.5, 1.0), CENTRE, horizontal_fov_deg=5.0, name="left camera")
    rig = StereoRig(narrow, default_rig().right)
    with pytest.raises(VisionError, match=r"outside the image of left camera .* move the cameras"):
        rig.project([0.6, 0.2, 0.2])


def test_cameras_that_miss_the_cube_are_refused() -> None:
    with pytest.raises(VisionError, match="do not see the whole cube"):
        default_rig(horizontal_fov_deg=20.0)


def test_negative_noise_is_refused() -> None:
    from powercube_snac import InvalidInputError

    with pytest.raises(InvalidInputError, match="noise_px must be >= 0"):
        default_rig(noise_px=-0.1)

"""The eye-to-hand stereo pair of Section VII: tip marker -> two centroids -> x_c.

The paper tracks red tape on the tool tip with two fixed Fire-i cameras
(320 x 240 images) and uses the centroid (u, v) of the tape in both images to
locate the tip. Here the marker's centroid is the projection of the tip point,
corrupted by seeded Gaussian noise (segmentation jitter) and rounded to whole
pixels (quantisation), in that order; the tip is recovered by linear
triangulation (:func:`triangulate`) with the rig's exact calibration.
Occlusion by the arm is not modelled.

Default rig (:func:`default_rig`): both cameras 1.0 m above the floor at
x = 1.5 m, y = -0.5 m (left) and +0.5 m (right), looking at the cube's centre
(0.45, 0, 0.15) m; 45 deg horizontal field of view (f = 386.3 px), principal
point at the image centre, square pixels. They stand 1.44 m from the cube's
centre, where a pixel spans 3.7 mm; the whole cube of the paper (and so the
ellipse of eq. 18) is in both images with at least 22 px to spare.
Centroid noise 0.5 px (standard deviation per coordinate).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .. import paper
from ..exceptions import InvalidInputError, VisionError
from .camera import PinholeCamera
from .triangulation import triangulate

#: Default rig (see the module docstring).
DEFAULT_NOISE_PX = 0.5
DEFAULT_FOV_DEG = 45.0
DEFAULT_LEFT_POSITION = (1.5, -0.5, 1.0)
DEFAULT_RIGHT_POSITION = (1.5, 0.5, 1.0)
DEFAULT_LOOK_AT = (0.45, 0.0, 0.15)
IMAGE_WIDTH, IMAGE_HEIGHT = 320, 240


@dataclass(frozen=True)
class StereoMeasurement:
    """One stereo measurement of the tip.

    Attributes:
        position: Triangulated tip position x_c [m], shape ``(3,)``.
        pixels: Measured centroids, ``[[u_left, v_left], [u_right, v_right]]`` [px].
    """

    position: np.ndarray
    pixels: np.ndarray


@dataclass(frozen=True, eq=False)
class StereoRig:
    """Two fixed calibrated cameras and the marker's centroid measurement model.

    Attributes:
        left: The left camera.
        right: The right camera.
        noise_px: Standard deviation of the centroid noise per image coordinate [px].
        quantize: Round each centroid to whole pixels (after the noise).
    """

    left: PinholeCamera
    right: PinholeCamera
    noise_px: float = DEFAULT_NOISE_PX
    quantize: bool = True

    def __post_init__(self) -> None:
        """Validate the noise level."""
        if not (math.isfinite(self.noise_px) and self.noise_px >= 0.0):
            raise InvalidInputError(f"noise_px must be >= 0 [px], got {self.noise_px}")

    @property
    def cameras(self) -> tuple[PinholeCamera, PinholeCamera]:
        """``(left, right)``."""
        return (self.left, self.right)

    def project(self, point_world: object) -> np.ndarray:
        """Exact centroids ``(2, 2)`` [px] of a world point [m] in (left, right).

        Raises:
            VisionError: The point is behind a camera or outside its image.
        """
        pixels = np.stack([camera.project(point_world) for camera in self.cameras])
        for camera, uv in zip(self.cameras, pixels):
            if not bool(camera.in_image(uv)):
                raise VisionError(
                    f"the marker at {np.round(np.asarray(point_world, dtype=float), 4).tolist()} m is "
                    f"outside the image of {camera.name} (pixel {np.round(uv, 1).tolist()}); "
                    "move the cameras or widen their field of view"
                )
        return pixels

    def observe(self, point_world: object, rng: np.random.Generator) -> np.ndarray:
        """Measured centroids ``(2, 2)`` [px]: projection + N(0, noise_px^2), then rounding."""
        pixels = self.project(point_world)
        if self.noise_px > 0.0:
            pixels = pixels + rng.normal(0.0, self.noise_px, size=pixels.shape)
        return np.round(pixels) if self.quantize else pixels

    def triangulate(self, pixels: object) -> np.ndarray:
        """Tip position [m] from the two centroids ``(2, 2)`` [px] (linear DLT)."""
        return triangulate(self.cameras, pixels)

    def measure(self, point_world: object, rng: np.random.Generator) -> StereoMeasurement:
        """Observe the marker at ``point_world`` [m] and triangulate it back."""
        pixels = self.observe(point_world, rng)
        return StereoMeasurement(self.triangulate(pixels), pixels)

    def pixel_jacobian(self, point_world: object) -> np.ndarray:
        """d(u_l, v_l, u_r, v_r) / dx at a world point, shape ``(4, 3)`` [px/m] (error analysis)."""
        rows = []
        for camera in self.cameras:
            X, Y, Z = camera.to_camera(point_world)
            (fx, fy) = camera.focal_px
            d_dcam = np.array([[fx / Z, 0.0, -fx * X / Z**2], [0.0, fy / Z, -fy * Y / Z**2]])
            rows.append(d_dcam @ camera.rotation)
        return np.vstack(rows)

    def sees_box(self, lower: object, upper: object, margin_px: float = 0.0) -> bool:
        """Whether all 8 corners of a box [m] project inside both images, ``margin_px`` from the border."""
        lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        corners = np.array([np.where(bits, hi, lo) for bits in itertools.product((0, 1), repeat=3)])
        try:
            return all(bool(np.all(c.in_image(c.project(corners), margin_px))) for c in self.cameras)
        except VisionError:
            return False


def default_rig(
    *,
    noise_px: float = DEFAULT_NOISE_PX,
    quantize: bool = True,
    horizontal_fov_deg: float = DEFAULT_FOV_DEG,
    left_position: object = DEFAULT_LEFT_POSITION,
    right_position: object = DEFAULT_RIGHT_POSITION,
    look_at: object = DEFAULT_LOOK_AT,
) -> StereoRig:
    """The default eye-to-hand pair (module docstring), 320 x 240 images.

    Raises:
        VisionError: The cameras so placed do not see the whole cube of the paper.
    """
    cameras = [
        PinholeCamera.look_at(
            position,
            look_at,
            horizontal_fov_deg=horizontal_fov_deg,
            width=IMAGE_WIDTH,
            height=IMAGE_HEIGHT,
            name=name,
        )
        for name, position in (("left camera", left_position), ("right camera", right_position))
    ]
    rig = StereoRig(cameras[0], cameras[1], noise_px=noise_px, quantize=quantize)
    if not rig.sees_box(paper.CUBE_LOWER, paper.CUBE_UPPER):
        raise VisionError(
            "these cameras do not see the whole cube (0.2, -0.25, 0) .. (0.7, 0.25, 0.3) m; "
            "move them back or widen the field of view"
        )
    return rig

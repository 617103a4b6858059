"""A fixed pinhole camera: world point [m] -> pixel (u, v) [px].

Conventions (OpenCV's): the camera frame has z along the optical axis, x to
the right of the image and y down; pixel (0, 0) is the centre of the top-left
pixel, so an image of ``width`` x ``height`` pixels covers
``-0.5 <= u < width - 0.5`` and ``-0.5 <= v < height - 0.5``.

    X_cam = R (X_world - c),   u = f_x X_cam / Z_cam + c_x,   v = f_y Y_cam / Z_cam + c_y
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError, VisionError
from ..validation import as_vector


def _frozen(array: object, shape: tuple[int, ...], name: str) -> np.ndarray:
    out = np.array(array, dtype=float)
    if out.shape != shape or not np.isfinite(out).all():
        raise InvalidInputError(f"{name} must be a finite array of shape {shape}, got {out.shape}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """Intrinsics and pose of one fixed (eye-to-hand) camera.

    Attributes:
        focal_px: Focal lengths (f_x, f_y) [px].
        principal_px: Principal point (c_x, c_y) [px].
        width: Image width [px].
        height: Image height [px].
        rotation: R, world to camera frame, shape ``(3, 3)``.
        position: Optical centre c in the world frame [m], shape ``(3,)``.
        name: Label in plots and messages.
    """

    focal_px: tuple[float, float]
    principal_px: tuple[float, float]
    width: int
    height: int
    rotation: np.ndarray
    position: np.ndarray
    name: str = "camera"

    def __post_init__(self) -> None:
        """Validate and freeze the parameters."""
        fx, fy = (float(f) for f in self.focal_px)
        if not (fx > 0.0 and fy > 0.0 and math.isfinite(fx) and math.isfinite(fy)):
            raise InvalidInputError(f"focal lengths must be positive [px], got {self.focal_px}")
        if (
            int(self.width) != self.width
            or int(self.height) != self.height
            or min(self.width, self.height) < 1
        ):
            raise InvalidInputError(f"image size must be positive integers, got {self.width} x {self.height}")
        rotation = _frozen(self.rotation, (3, 3), "rotation")
        if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9) or np.linalg.det(rotation) < 0.0:
            raise InvalidInputError("rotation must be a proper rotation matrix (R R^T = I, det R = +1)")
        object.__setattr__(self, "focal_px", (fx, fy))
        object.__setattr__(self, "principal_px", tuple(float(c) for c in self.principal_px))
        object.__setattr__(self, "rotation", rotation)
        object.__setattr__(self, "position", _frozen(self.position, (3,), "camera position"))

    @classmethod
    def look_at(
        cls,
        position: object,
        target: object,
        *,
        horizontal_fov_deg: float = 45.0,
        width: int = 320,
        height: int = 240,
        up: object = (0.0, 0.0, 1.0),
        name: str = "camera",
    ) -> PinholeCamera:
        """A camera at ``position`` [m] whose optical axis passes through ``target`` [m].

        Square pixels, the principal point at the image centre, the image's
        "up" as close to ``up`` (world frame) as the viewing direction allows.

        Args:
            position: Optical centre [m].
            target: A world point on the optical axis [m].
            horizontal_fov_deg: Horizontal field of view [deg]; f = (width / 2) / tan(fov / 2).
            width: Image width [px].
            height: Image height [px].
            up: World direction that appears upward in the image.
            name: Label.
        """
        c = as_vector(position, 3, "camera position")
        axis = as_vector(target, 3, "camera target") - c
        if not 0.0 < horizontal_fov_deg < 180.0:
            raise InvalidInputError(f"horizontal_fov_deg must be in (0, 180), got {horizontal_fov_deg}")
        if np.linalg.norm(axis) == 0.0:
            raise InvalidInputError("camera target must differ from its position")
        z = axis / np.linalg.norm(axis)
        x = np.cross(z, as_vector(up, 3, "up"))
        if np.linalg.norm(x) < 1e-9:
            raise InvalidInputError("the viewing direction is parallel to 'up'; pass another up vector")
        x /= np.linalg.norm(x)
        y = np.cross(z, x)  # image y points down
        f = (width / 2.0) / math.tan(math.radians(horizontal_fov_deg) / 2.0)
        return cls(
            focal_px=(f, f),
            principal_px=((width - 1) / 2.0, (height - 1) / 2.0),
            width=width,
            height=height,
            rotation=np.stack([x, y, z]),
            position=c,
            name=name,
        )

    @property
    def intrinsics(self) -> np.ndarray:
        """The 3 x 3 calibration matrix K [px]."""
        (fx, fy), (cx, cy) = self.focal_px, self.principal_px
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])

    def projection_matrix(self) -> np.ndarray:
        """P = K [R | -R c], shape ``(3, 4)``: homogeneous world point -> homogeneous pixel."""
        return self.intrinsics @ np.hstack([self.rotation, -(self.rotation @ self.position)[:, None]])

    def to_camera(self, points_world: object) -> np.ndarray:
        """Points in the camera frame [m], shape of ``points_world`` ``(..., 3)``."""
        return (np.asarray(points_world, dtype=float) - self.position) @ self.rotation.T

    def project(self, points_world: object) -> np.ndarray:
        """Exact (unquantised) pixels (u, v) [px] of world points ``(..., 3)`` -> ``(..., 2)``.

        Raises:
            VisionError: A point is not in front of the camera.
        """
        p = self.to_camera(points_world)
        depth = p[..., 2]
        if not np.all(depth > 0.0):
            raise VisionError(
                f"a point is behind {self.name} (depth {float(np.min(depth)):.3f} m); "
                "move the camera so that it faces the workspace"
            )
        (fx, fy), (cx, cy) = self.focal_px, self.principal_px
        return np.stack([fx * p[..., 0] / depth + cx, fy * p[..., 1] / depth + cy], axis=-1)

    def in_image(self, pixels: object, margin_px: float = 0.0) -> np.ndarray:
        """Whether pixels ``(..., 2)`` fall on the sensor, ``margin_px`` inside its border."""
        uv = np.asarray(pixels, dtype=float)
        low = -0.5 + margin_px
        return (
            (uv[..., 0] >= low)
            & (uv[..., 0] < self.width - 0.5 - margin_px)
            & (uv[..., 1] >= low)
            & (uv[..., 1] < self.height - 0.5 - margin_px)
        )

    def normalized(self, pixels: object) -> np.ndarray:
        """Pixels ``(..., 2)`` as normalised image coordinates (X/Z, Y/Z) = K^-1 (u, v, 1)."""
        uv = np.asarray(pixels, dtype=float)
        (fx, fy), (cx, cy) = self.focal_px, self.principal_px
        return np.stack([(uv[..., 0] - cx) / fx, (uv[..., 1] - cy) / fy], axis=-1)

    def metres_per_pixel(self, point_world: object) -> float:
        """Size of one pixel at the depth of ``point_world`` [m/px] (f_x taken)."""
        return float(self.to_camera(point_world)[..., 2]) / self.focal_px[0]

"""Triangulation of one point seen by calibrated cameras: the linear (DLT) method.

Each view gives two linear equations in the homogeneous point X (Hartley and
Zisserman, Multiple View Geometry, section 12.2):

    x_n P3 X - P1 X = 0,   y_n P3 X - P2 X = 0,

with (x_n, y_n) = K^-1 (u, v, 1) the normalised image coordinates and
P = [R | -R c] the camera's normalised projection. X is the right singular
vector of the stacked 2N x 4 system with the smallest singular value. Working
in normalised coordinates keeps the system well conditioned (entries of order
one rather than hundreds of pixels); with exact pixels the point is recovered
to rounding.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..exceptions import InvalidInputError, VisionError
from .camera import PinholeCamera


def triangulate(cameras: Sequence[PinholeCamera], pixels: object) -> np.ndarray:
    """The world point [m] whose projections best match ``pixels`` (linear DLT).

    Args:
        cameras: Two or more calibrated cameras.
        pixels: One (u, v) per camera [px], shape ``(len(cameras), 2)``.

    Returns:
        The point in the world frame [m], shape ``(3,)``.

    Raises:
        InvalidInputError: Wrong shapes or non-finite pixels.
        VisionError: The views are degenerate (point at infinity).
    """
    uv = np.asarray(pixels, dtype=float)
    if len(cameras) < 2 or uv.shape != (len(cameras), 2) or not np.isfinite(uv).all():
        raise InvalidInputError(
            f"need finite pixels of shape ({len(cameras)}, 2) from at least two cameras, got {uv.shape}"
        )
    rows = []
    for camera, point in zip(cameras, uv):
        P = np.hstack([camera.rotation, -(camera.rotation @ camera.position)[:, None]])
        xn, yn = camera.normalized(point)
        rows.append(xn * P[2] - P[0])
        rows.append(yn * P[2] - P[1])
    _, _, vt = np.linalg.svd(np.array(rows))
    X = vt[-1]
    if abs(X[3]) < 1e-12 * np.linalg.norm(X):
        raise VisionError("the rays are parallel: the point cannot be triangulated from these views")
    return X[:3] / X[3]

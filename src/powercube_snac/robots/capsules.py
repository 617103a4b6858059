"""A capsule that contains a mesh's vertices: the smooth stand-in for a link's mesh.

The distance between two meshes is the distance between their nearest
triangles: it is piecewise, and its gradient jumps whenever the nearest pair of
features changes (two triangles, an edge and a vertex, ...). A capsule (the
points within ``radius`` of a segment) has a distance to any convex shape that
is continuous with a continuous gradient almost everywhere, and distance
queries on it are analytic or short GJK runs. :func:`fit_capsule` finds one that
contains every vertex of the mesh (so the capsule's clearance never exceeds
the mesh's: an approximation on the safe side), with a small volume.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..exceptions import CollisionModelError

#: Radii tried per axis, from the smallest that contains the vertices to this multiple of it.
_RADIUS_SPAN, _RADIUS_STEPS = 2.0, 64


class CapsuleFit(NamedTuple):
    """A capsule: the points within ``radius`` of the segment ``start``-``end``.

    Attributes:
        start: One end of the axis segment [m], in the mesh's frame.
        end: The other end [m] (equal to ``start`` for a sphere).
        radius: Radius [m].
    """

    start: np.ndarray
    end: np.ndarray
    radius: float

    @property
    def length(self) -> float:
        """Length of the axis segment [m]."""
        return float(np.linalg.norm(self.end - self.start))

    @property
    def volume(self) -> float:
        """Volume [m^3]: a cylinder and a sphere."""
        return float(np.pi * self.radius**2 * (self.length + 4.0 * self.radius / 3.0))

    def contains(self, points: np.ndarray, tolerance: float = 1e-12) -> np.ndarray:
        """Whether each point of ``points`` ``(n, 3)`` is inside (within ``tolerance`` [m])."""
        axis = self.end - self.start
        length_sq = float(axis @ axis)
        t = np.zeros(len(points)) if length_sq == 0.0 else (points - self.start) @ axis / length_sq
        nearest = self.start + np.clip(t, 0.0, 1.0)[:, None] * axis
        return np.asarray(np.linalg.norm(points - nearest, axis=1) <= self.radius + tolerance)


def fit_capsule(vertices: np.ndarray) -> CapsuleFit:
    """A capsule containing every vertex, of small volume (not the proven minimum).

    For each principal axis of the vertices (largest variance first), the axis
    line is placed where the largest distance of a vertex from it is smallest
    (through the centre of the smallest circle holding the vertices projected
    across the axis, Welzl's algorithm); then, for
    radii from that distance up to twice it, the shortest segment on the line
    whose capsule holds every vertex is computed exactly, and the smallest
    volume over axes and radii is kept. Only the vertices of the convex hull
    matter (a capsule is convex). Every vertex is inside the result by
    construction (checked).

    Args:
        vertices: Mesh vertices ``(n, 3)`` [m], in the mesh's frame.

    Returns:
        The capsule, in the same frame.

    Raises:
        CollisionModelError: Fewer than one finite vertex.
    """
    points = np.asarray(vertices, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or not len(points) or not np.isfinite(points).all():
        raise CollisionModelError(f"a capsule needs finite vertices of shape (n, 3), got {points.shape}")
    centroid = points.mean(axis=0)
    _, _, axes = np.linalg.svd(points - centroid, full_matrices=False)
    corners = _hull(points)  # a capsule is convex: it holds the points iff it holds their hull
    best: CapsuleFit | None = None
    for axis in axes:
        fit = _fit_along(corners, centroid, axis)
        if best is None or fit.volume < best.volume:
            best = fit
    assert best is not None  # three axes were tried
    if not bool(np.all(best.contains(points, tolerance=1e-9))):
        raise CollisionModelError("the fitted capsule misses some vertices; report this mesh as a bug")
    return best


def _hull(points: np.ndarray) -> np.ndarray:
    """The vertices of the convex hull of ``points`` (all of them if they are flat or too few)."""
    try:
        return points[ConvexHull(points).vertices]
    except (QhullError, ValueError):
        return points


def _fit_along(points: np.ndarray, centroid: np.ndarray, axis: np.ndarray) -> CapsuleFit:
    """The smallest-volume capsule with its axis along ``axis`` holding ``points``."""
    across = np.linalg.svd(axis[None, :])[2][1:]  # two unit vectors orthogonal to the axis
    flat = (points - centroid) @ across.T
    centre_2d = _enclosing_centre(flat)
    origin = centroid + centre_2d @ across
    t = (points - origin) @ axis
    rho = np.linalg.norm(flat - centre_2d, axis=1)
    smallest = float(rho.max())
    best: CapsuleFit | None = None
    for radius in np.linspace(smallest, _RADIUS_SPAN * max(smallest, 1e-9), _RADIUS_STEPS):
        # A point at axial t and distance rho is inside iff the segment reaches t -/+ sqrt(r^2 - rho^2).
        reach = np.sqrt(np.maximum(radius**2 - rho**2, 0.0))
        low, high = float(np.max(t - reach)), float(np.min(t + reach))
        if low > high:  # the segment [high, low] is needed: a real capsule
            high, low = low, high
        else:  # a sphere at any point of [low, high] holds them all
            low = high = 0.5 * (low + high)
        fit = CapsuleFit(origin + low * axis, origin + high * axis, float(radius))
        if best is None or fit.volume < best.volume:
            best = fit
    assert best is not None  # at least one radius was tried
    return best


def _enclosing_centre(flat: np.ndarray) -> np.ndarray:
    """Centre of the smallest circle holding the 2-D points ``flat`` (Welzl, iterative, seeded order)."""
    points = _hull(flat)
    points = points[np.random.default_rng(0).permutation(len(points))]  # expected linear time
    centre, radius = points[0], 0.0
    for i in range(1, len(points)):
        if _outside(points[i], centre, radius):
            centre, radius = points[i], 0.0
            for j in range(i):
                if _outside(points[j], centre, radius):
                    centre = 0.5 * (points[i] + points[j])
                    radius = float(np.linalg.norm(points[i] - centre))
                    for k in range(j):
                        if _outside(points[k], centre, radius):
                            centre, radius = _circle_through(points[i], points[j], points[k])
    return np.asarray(centre)


def _outside(point: np.ndarray, centre: np.ndarray, radius: float) -> bool:
    return float(np.linalg.norm(point - centre)) > radius * (1.0 + 1e-12) + 1e-15


def _circle_through(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float]:
    """The circle through three points; for (nearly) collinear ones, that on the two farthest apart."""
    ab, ac = b - a, c - a
    determinant = 2.0 * (ab[0] * ac[1] - ab[1] * ac[0])
    if abs(determinant) < 1e-18:
        u, v = max(((a, b), (a, c), (b, c)), key=lambda pair: float(np.linalg.norm(pair[0] - pair[1])))
        return 0.5 * (u + v), 0.5 * float(np.linalg.norm(u - v))
    ab2, ac2 = float(ab @ ab), float(ac @ ac)
    offset = np.array([ac[1] * ab2 - ab[1] * ac2, ab[0] * ac2 - ac[0] * ab2]) / determinant
    return a + offset, float(np.linalg.norm(offset))

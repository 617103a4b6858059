"""The fitted capsule holds every vertex and is close to the capsule the vertices came from."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import powercube_snac as ps
from powercube_snac.robots.capsules import CapsuleFit, fit_capsule


def surface_points(fit: CapsuleFit, n: int, rng: np.random.Generator) -> np.ndarray:
    """Points on the surface of a capsule (sides and caps), uniform directions."""
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    along = rng.uniform(0.0, 1.0, size=(n, 1))
    axis = fit.end - fit.start
    unit = axis / np.linalg.norm(axis)
    # Side points: a direction orthogonal to the axis; cap points: a direction on the cap's side.
    side = directions - (directions @ unit)[:, None] * unit
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    sides = fit.start + along * axis + fit.radius * side
    caps = np.where((directions @ unit)[:, None] > 0, fit.end, fit.start) + fit.radius * directions
    return np.vstack([sides, caps])


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 200),
    scale=st.sampled_from([1e-3, 0.1, 1.0, 10.0]),
)
def test_every_vertex_is_inside(seed: int, n: int, scale: float) -> None:
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(n, 3)) * rng.uniform(0.1, 3.0, size=3) * scale + rng.normal(size=3)
    fit = fit_capsule(points)
    assert fit.contains(points, tolerance=1e-9 * scale).all()
    assert fit.radius >= 0.0 and np.isfinite(fit.volume)


def test_the_capsule_a_surface_was_sampled_from_is_recovered() -> None:
    rng = np.random.default_rng(7)
    true = CapsuleFit(np.array([0.1, -0.2, 0.3]), np.array([0.4, 0.1, 0.5]), 0.05)
    fit = fit_capsule(surface_points(true, 4000, rng))
    # Points on its surface only: no capsule of smaller volume holds them all, and the
    # radius grid steps by radius / 63; the fit's volume is within that step of the true one.
    step = true.radius / 63.0
    assert fit.radius == pytest.approx(true.radius, abs=step)
    assert fit.volume <= true.volume * (1.0 + 3.0 * step / true.radius)
    ends = sorted([fit.start, fit.end], key=lambda p: float(p @ (true.end - true.start)))
    assert np.allclose(ends, [true.start, true.end], atol=2.0 * step)


def test_points_in_a_ball_give_a_sphere() -> None:
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(500, 3))
    points = 0.2 * directions / np.linalg.norm(directions, axis=1, keepdims=True) + [1.0, 2.0, 3.0]
    fit = fit_capsule(points)
    # The ball itself holds them; the radius grid (steps of radius / 63) comes within a step of it.
    assert fit.volume <= 4.0 / 3.0 * np.pi * (0.2 * (1.0 + 1.0 / 63.0)) ** 3
    assert fit.contains(points).all()


def test_flat_and_single_point_sets() -> None:
    flat = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    assert fit_capsule(flat).contains(flat).all()
    single = fit_capsule(np.array([[0.3, 0.2, 0.1]]))
    assert single.radius == 0.0 and np.allclose(single.start, [0.3, 0.2, 0.1])


@pytest.mark.parametrize(
    "vertices", [np.zeros((0, 3)), np.zeros((4, 2)), np.array([[0.0, np.nan, 0.0]]), np.zeros(3)]
)
def test_bad_vertices_are_refused(vertices: np.ndarray) -> None:
    with pytest.raises(ps.CollisionModelError, match=r"finite vertices of shape \(n, 3\)"):
        fit_capsule(vertices)

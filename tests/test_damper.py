"""The velocity damper, the clearance safeguard and the sampler of admissible starts."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.robots.admissible import sample_admissible
from powercube_snac.safeguard import ClearanceSafeguard, LimitSafeguard
from powercube_snac.scenes import Damper, Scene, Sphere

# A ball beside the elbow at Q0 (the clearance cost's test configuration).
Q0 = np.array([0.3, 0.5, -0.2, 1.0, 0.4, -0.6, 0.2])
SCENE = Scene([Sphere(center=(0.33, 0.2, 0.66), radius=0.05, name="ball")])


@pytest.fixture(scope="module")
def world(robot: ps.Robot) -> ps.scenes.CollisionWorld:
    return SCENE.world(robot)


def toward(world: ps.scenes.CollisionWorld, q: np.ndarray, size: float) -> np.ndarray:
    """A joint step of ``size`` [rad] along minus the clearance gradient (straight at the ball)."""
    g = world.clearance_gradient(q)
    return -size * g / np.linalg.norm(g)


def test_rows_are_the_linearised_damper(robot: ps.Robot, world: ps.scenes.CollisionWorld) -> None:
    damper = Damper(safety_distance=0.01, detection_distance=0.2, xi=0.5)
    rows = damper.rows(world, Q0)
    found = world.distances(Q0, gradient=True, within=0.2)
    assert len(rows.h) == len(found.distance) > 0
    assert np.array_equal(rows.pair_index, found.index)
    assert np.allclose(rows.G, -found.gradient) and np.allclose(rows.h, 0.5 * (found.distance - 0.01))
    assert len(damper.rows(world, Q0, within=None).h) == len(world.pairs)


@pytest.mark.parametrize(
    "settings",
    [(-0.01, 0.1, 0.5), (0.1, 0.05, 0.5), (0.01, 0.1, 1.0), (0.01, 0.1, -0.1), (0.01, np.nan, 0.5)],
)
def test_bad_damper_settings_are_refused(settings: tuple[float, float, float]) -> None:
    with pytest.raises(ps.InvalidInputError, match="damper"):
        Damper(*settings)


def test_a_step_away_passes_untouched(robot: ps.Robot, world: ps.scenes.CollisionWorld) -> None:
    guard = ClearanceSafeguard(world)
    away = -toward(world, Q0, 0.01)
    assert guard(Q0, away) is away and guard.activations == 0


def test_a_step_into_the_ball_keeps_the_damper_and_slides(
    robot: ps.Robot, world: ps.scenes.CollisionWorld
) -> None:
    guard = ClearanceSafeguard(world)
    now = world.clearance(Q0)
    # Straight at the ball, 56 mm into it; plus a sideways part the guard should keep.
    into = toward(world, Q0, 0.3)
    side = np.random.default_rng(0).normal(size=robot.nq) * 0.02
    step = into + side
    assert world.clearance(Q0 + step) < 0.0
    out = guard(Q0, step)
    assert guard.activations == 1 and out is not step
    assert world.clearance(Q0 + out) >= guard.floor(now) > 0.0
    rows = guard.damper.rows(world, Q0)
    assert np.all(rows.G @ out <= np.maximum(rows.h, 0.0) + 1e-12)
    assert np.linalg.norm(out) > 0.0  # it slides, it does not stop


def test_the_limit_rows_keep_the_bounds(robot: ps.Robot, world: ps.scenes.CollisionWorld) -> None:
    limits = LimitSafeguard(robot.lower, robot.upper)
    guard = ClearanceSafeguard(world, limits=limits)
    # Into the ball, theta_4 more than half its way to its upper bound.
    step = toward(world, Q0, 0.3) * np.array([1, 1, 1, 9, 1, 1, 1])
    assert np.any(step > limits.fraction * (limits.upper - Q0))
    out = guard(Q0, step)
    q = Q0 + out
    assert np.all(q - Q0 <= limits.fraction * (limits.upper - Q0) + 1e-12)
    assert np.all(Q0 - q <= limits.fraction * (Q0 - limits.lower) + 1e-12)
    assert world.clearance(q) >= guard.floor(world.clearance(Q0))


def test_a_step_the_halvings_cannot_save_is_refused(robot: ps.Robot, world: ps.scenes.CollisionWorld) -> None:
    guard = ClearanceSafeguard(world, halvings=0)
    step = toward(world, Q0, 0.3)
    assert np.array_equal(guard.verified(Q0, step, world.clearance(Q0)), np.zeros(robot.nq))


@pytest.mark.parametrize("field", ["sweeps", "halvings"])
def test_bad_counts_are_refused(world: ps.scenes.CollisionWorld, field: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=field):
        ClearanceSafeguard(world, **{field: -1})


def test_an_admission_of_all_changes_no_draw(robot: ps.Robot) -> None:
    box = (ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER)
    plain = robot.sample_configurations(20, *box, seed=np.random.default_rng(3))
    admitted = sample_admissible(
        robot, 20, *box, seed=np.random.default_rng(3), admissible=lambda Q: np.ones(len(Q), bool)
    )
    assert np.array_equal(plain, admitted)


def test_only_admitted_draws_are_kept(robot: ps.Robot, world: ps.scenes.CollisionWorld) -> None:
    box = (ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER)

    def clear(Q: np.ndarray) -> np.ndarray:
        return np.array([world.clearance(q) >= 0.05 for q in Q])

    Q = sample_admissible(robot, 30, *box, seed=5, admissible=clear)
    assert Q.shape == (30, robot.nq) and clear(Q).all()
    assert np.array_equal(Q, sample_admissible(robot, 30, *box, seed=5, admissible=clear))
    with pytest.raises(ps.WorkspaceError, match="admitted"):
        sample_admissible(robot, 5, *box, seed=5, admissible=lambda Q: np.zeros(len(Q), bool))

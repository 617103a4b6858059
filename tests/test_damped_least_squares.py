"""DampedLeastSquares: the closed form, and bounded steps at a singularity."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.baselines import DampedLeastSquares


def test_closed_form(robot: ps.Robot, rng: np.random.Generator) -> None:
    controller = DampedLeastSquares(robot, gain=0.5, damping=0.05)
    for q in rng.uniform(robot.lower, robot.upper, size=(20, 7)):
        x_d = rng.uniform(ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER)
        x, J = robot.kinematics(q)
        expected = J.T @ np.linalg.solve(J @ J.T + 0.05**2 * np.eye(3), 0.5 * (x_d - x))
        np.testing.assert_allclose(controller.step(q, x_d), expected, atol=1e-12)


def test_bounded_at_a_singularity(robot: ps.Robot) -> None:
    # Stretched straight up (q = 0) the arm cannot move the tip vertically.
    dq = DampedLeastSquares(robot, damping=0.05).step(np.zeros(7), [0.0, 0.0, 1.5])
    assert np.all(np.isfinite(dq)) and np.linalg.norm(dq) < 1.0


def test_damping_is_validated(robot: ps.Robot) -> None:
    with pytest.raises(ps.InvalidInputError, match="damping must be positive"):
        DampedLeastSquares(robot, damping=0.0)

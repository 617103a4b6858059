"""WeightedLeastNorm: the weighted minimum-norm step with Chan and Dubey's weights (eq. 16)."""

from __future__ import annotations

import numpy as np

import powercube_snac as ps
from powercube_snac.baselines import WeightedLeastNorm


def test_weighted_minimum_norm_step(robot: ps.Robot, rng: np.random.Generator) -> None:
    lower, upper = ps.joint_limit_bounds(robot)
    wln = WeightedLeastNorm(robot, lower=lower, upper=upper)
    for _ in range(20):
        q = rng.uniform(lower * 0.8, upper * 0.8)
        x_d = robot.position(q) + rng.normal(size=3) * 2e-3
        wln.reset()
        x, J = robot.kinematics(q)
        W, _ = wln.cost.input_weights(q, wln.cost.initial_state())
        expected = np.diag(1 / W) @ J.T @ np.linalg.solve(J @ np.diag(1 / W) @ J.T, 0.5 * (x_d - x))
        dq = wln.step(q, x_d)
        np.testing.assert_allclose(dq, expected, atol=1e-10)
        np.testing.assert_allclose(J @ dq, 0.5 * (x_d - x), atol=1e-10)


def test_weight_memory_and_reset(robot: ps.Robot) -> None:
    lower, upper = ps.joint_limit_bounds(robot)
    wln = WeightedLeastNorm(robot, lower=lower, upper=upper)
    q = np.zeros(7)
    q[3] = 1.0
    wln.step(q, robot.position(q) + 0.001)
    assert np.all(np.isfinite(wln._state))
    wln.reset()
    assert np.isnan(wln._state).all()

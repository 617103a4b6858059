"""MinimumNorm: dtheta = J^+ K e is the smallest step with J dtheta = K e."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import powercube_snac as ps
from powercube_snac.baselines import MinimumNorm
from powercube_snac.kernels.numpy_pinv import pinv_solve

ROBOT = ps.powercube()


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_exact_minimum_norm_step(seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = rng.uniform(ROBOT.lower, ROBOT.upper)
    x_d = rng.uniform(ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER)
    x, J = ROBOT.kinematics(q)
    dq = MinimumNorm(ROBOT, gain=0.5).step(q, x_d)
    np.testing.assert_allclose(J @ dq, 0.5 * (x_d - x), atol=1e-10)
    np.testing.assert_allclose(dq, np.linalg.pinv(J) @ (0.5 * (x_d - x)), atol=1e-10)
    # Minimum norm: no component in the null space of J.
    null = np.linalg.svd(J)[2][3:]
    np.testing.assert_allclose(null @ dq, 0.0, atol=1e-10)


def test_rank_deficient_jacobian_drops_the_singular_direction() -> None:
    J = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_allclose(pinv_solve(J, np.array([1.0, 1.0, 1.0])), [1.0, 0.5, 0.0, 0.0])


def test_gain_is_validated() -> None:
    import pytest

    with pytest.raises(ps.InvalidInputError, match="gain K must be in"):
        MinimumNorm(ROBOT, gain=0.0)

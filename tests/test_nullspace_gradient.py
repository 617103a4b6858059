"""NullspaceGradient: the self-motion lives in the null space of J, and it is not zero."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import powercube_snac as ps
from powercube_snac.baselines import MinimumNorm, NullspaceGradient

ROBOT = ps.powercube()
LOWER, UPPER = ps.joint_limit_bounds(ROBOT)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_self_motion_is_in_the_null_space_and_not_zero(seed: int) -> None:
    rng = np.random.default_rng(seed)
    # Away from the bounds, so the safeguard stays out of the way.
    q = rng.uniform(LOWER * 0.8, UPPER * 0.8)
    q[3] = rng.uniform(0.6, 1.0)  # theta_4 well off centre: grad H is clearly non-zero
    x_d = ROBOT.position(q) + rng.normal(size=3) * 1e-3
    _, J = ROBOT.kinematics(q)
    nsg = NullspaceGradient(ROBOT, lower=LOWER, upper=UPPER)
    null_part = nsg.step(q, x_d) - MinimumNorm(ROBOT).step(q, x_d)
    assert nsg.safeguard.activations == 0
    np.testing.assert_allclose(J @ null_part, 0.0, atol=1e-10)
    assert np.linalg.norm(null_part) > 1e-4
    # It descends H: moving along the self-motion lowers Zghal's criterion.
    assert nsg.cost.gradient(q) @ null_part < 0.0


def test_self_motion_is_saturated() -> None:
    nsg = NullspaceGradient(ROBOT, k0=10.0, max_self_motion=0.05, lower=LOWER, upper=UPPER)
    q = np.zeros(7)
    q[3] = 1.24
    assert np.max(np.abs(nsg.self_motion(q))) == pytest.approx(0.05)


def test_parameters_are_validated() -> None:
    with pytest.raises(ps.InvalidInputError, match="k0 and max_self_motion must be positive"):
        NullspaceGradient(ROBOT, k0=-1.0)

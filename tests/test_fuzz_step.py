"""Fuzzing the hot path: ``Robot.kinematics`` and every controller's ``step`` on any input.

Only the package's own exceptions escape; what is returned has the right shape
and is finite; and an input that is not a finite real vector of the right size
is refused, never silently cast or broadcast.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import powercube_snac as ps
from fuzzing import anything_like_a_vector, as_finite_vector, call, fuzz, overflows
from powercube_snac.controllers import default_controllers

#: The controllers of a position comparison (the peers join only the pose task's).
CONTROLLER_NAMES = default_controllers()

LABELS = [f"{name}/{cost}" for cost in ("quadratic", "joint-limit") for name in CONTROLLER_NAMES]
NQ = 7


@pytest.fixture(scope="module")
def controllers(powercube_controllers: Callable[[], list[ps.Controller]]) -> dict[str, ps.Controller]:
    return dict(zip(LABELS, powercube_controllers(), strict=True))


@fuzz(1500)
@given(q=anything_like_a_vector(NQ), check=st.booleans())
def test_kinematics(robot: ps.Robot, q: object, check: bool) -> None:
    valid = as_finite_vector(q, NQ)
    check = check or valid is None  # check=False promises a checked float vector
    out, error = call("Robot.kinematics", lambda: robot.kinematics(valid if not check else q, check=check))
    if valid is None or (check and overflows(valid)):  # the check refuses what the laws would overflow on
        assert isinstance(error, ps.InvalidInputError)
        return
    assert error is None
    x, J = out
    assert x.shape == (3,) and J.shape == (3, NQ) and np.isfinite(x).all() and np.isfinite(J).all()


def _configurations() -> st.SearchStrategy[object]:
    """Mostly good configurations (inside, on and beyond the limits), then anything."""
    lower, upper = ps.powercube().lower, ps.powercube().upper
    inside = st.lists(st.floats(0.0, 1.0), min_size=NQ, max_size=NQ).map(
        lambda u: lower + np.asarray(u) * (upper - lower)
    )
    on_a_limit = st.tuples(inside, st.integers(0, NQ - 1), st.booleans()).map(
        lambda t: np.where(np.arange(NQ) == t[1], (upper if t[2] else lower), t[0])
    )
    return st.one_of(inside, on_a_limit, anything_like_a_vector(NQ))


def _targets() -> st.SearchStrategy[object]:
    """Targets in the cube, on and far beyond the workspace boundary, then anything."""
    near = st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3).map(np.asarray)
    far = st.lists(st.floats(-1e6, 1e6) | st.floats(-1e155, 1e155), min_size=3, max_size=3).map(np.asarray)
    return st.one_of(near, far, anything_like_a_vector(3))


@pytest.mark.parametrize("label", LABELS)
@fuzz(150)
@given(q=_configurations(), x_d=_targets())
def test_every_controller_step(
    controllers: dict[str, ps.Controller], label: str, q: object, x_d: object
) -> None:
    controller = controllers[label]
    dq, error = call(f"{label.split('/')[0]}.step", lambda: controller.step(q, x_d))
    target, configuration = as_finite_vector(x_d, 3), as_finite_vector(q, NQ)
    if configuration is None or target is None or overflows(configuration) or overflows(target):
        assert isinstance(error, ps.InvalidInputError)
        return
    if error is not None:
        # Only a QP may fail on a well-formed input (infeasible bounds outside the limits).
        assert isinstance(error, ps.SolverError) and label.startswith("qp"), error
        return
    assert isinstance(dq, np.ndarray) and dq.shape == (NQ,) and np.isfinite(dq).all()

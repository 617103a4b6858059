"""The reference of the step goal: a bare Pinocchio FK + Jacobian call at the same operating points.

``robot.kinematics(q, check=False)`` is the one Pinocchio pass inside every
controller's ``step``; timed in the same run as Tables III and IV, it is the
yardstick of "every full step within 3x a bare FK + Jacobian call".
"""

from __future__ import annotations

import itertools

import pytest

from operating_points import POINT_BENCHMARK, describe

pytestmark = pytest.mark.benchmark(group="kinematics", **POINT_BENCHMARK)


def test_kinematics(benchmark, robot, points) -> None:
    kinematics, cycle = robot.kinematics, itertools.cycle(list(points.q))
    describe(benchmark, "pinocchio-fk-jacobian", "kinematics", points, tier="pinocchio")
    x, J = benchmark(lambda: kinematics(next(cycle), check=False))
    assert x.shape == (3,) and J.shape == (3, robot.nq)

"""Fixtures of the benchmarks: the robot, the costs and the 12 600 ellipse operating points.

Run with ``pytest benchmarks --benchmark-only`` from the repository root (plain
``pytest`` collects ``tests/`` only); ``--benchmark-json FILE`` and
``python -m powercube_snac bench-report FILE`` give the README tables.
"""

from __future__ import annotations

import pytest

import powercube_snac as ps
from operating_points import OperatingPoints, record_points
from powercube_snac.experiments import paper_setup


@pytest.fixture(scope="session")
def robot() -> ps.Robot:
    return ps.powercube()


@pytest.fixture(scope="session")
def quadratic(robot: ps.Robot) -> ps.Cost:
    return paper_setup().cost(robot, "quadratic")


@pytest.fixture(scope="session")
def joint_limit(robot: ps.Robot) -> ps.Cost:
    return paper_setup().cost(robot, "joint-limit")


@pytest.fixture(scope="session")
def points(robot: ps.Robot, quadratic: ps.Cost) -> OperatingPoints:
    """The 12 600 operating points of 100 ellipse cycles tracked by the minimum-norm controller."""
    return record_points(robot, quadratic)

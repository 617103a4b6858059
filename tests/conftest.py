"""Shared fixtures: robots and costs."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.robots import example_robot


@pytest.fixture(scope="session")
def robot() -> ps.Robot:
    return ps.powercube()


@pytest.fixture(scope="session")
def panda() -> ps.Robot:
    return example_robot("panda")


@pytest.fixture(scope="session")
def quadratic(robot: ps.Robot) -> ps.QuadraticCost:
    return ps.QuadraticCost(robot.nq)


@pytest.fixture(scope="session")
def joint_limit(robot: ps.Robot) -> ps.JointLimitCost:
    return ps.JointLimitCost(*ps.joint_limit_bounds(robot))


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)

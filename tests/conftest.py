"""Shared fixtures: robots, costs and the SPEC section 8 metric names."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import fuzzing
import powercube_snac as ps
import soaking
from clusters import two_nodes  # noqa: F401  (the cluster tests' fixture)
from powercube_snac.controller import CriticSource
from powercube_snac.controllers import default_controllers, make_controller
from powercube_snac.costs import make_cost
from powercube_snac.experiments import paper_setup
from powercube_snac.robots.examples import example_robot

#: The controllers of a position comparison (the peers join only the pose task's).
CONTROLLER_NAMES = default_controllers()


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


@pytest.fixture(scope="session")
def spec_metrics() -> frozenset[str]:
    """The metric names of SPEC section 8, a contract of the JSON: written out here, not imported."""
    return frozenset(
        {
            "steps_to_0.1mm_median",
            "steps_to_0.1mm_max",
            "error_after_10_steps_mm_median",
            "success_rate",
            "tracking_error_mm_max",
            "tracking_error_mm_rms",
            "iterations_per_instant_mean",
            "joint_min_rad",
            "joint_max_rad",
            "limit_violations",
            "integral_cost",
            "step_us_median",
        }
    )


def every_controller(
    robot: ps.Robot, snac: CriticSource, cost: Callable[[ps.Robot, str], ps.Cost] = make_cost
) -> list[ps.Controller]:
    """One fresh controller of every kind (CONTROLLER_NAMES) under each cost (``cost(robot, name)``)."""
    costs = [cost(robot, name) for name in ("quadratic", "joint-limit")]
    return [make_controller(name, robot, cost, critics=snac) for cost in costs for name in CONTROLLER_NAMES]


@pytest.fixture(scope="session")
def powercube_controllers(robot: ps.Robot) -> Callable[[], list[ps.Controller]]:
    """:func:`every_controller` for the PowerCube in the paper's setup, the SNACs from the shipped critics."""
    return lambda: every_controller(robot, lambda cost: ps.pretrained(cost.name, robot), paper_setup().cost)


def pytest_sessionfinish(session: pytest.Session) -> None:
    """Write the fuzz counts (``PCSNAC_FUZZ_REPORT=FILE``) and the soak figures (``PCSNAC_SOAK_REPORT``)."""
    for variable, figures in (
        ("PCSNAC_FUZZ_REPORT", dict(sorted(fuzzing.TRIED.items()))),
        ("PCSNAC_SOAK_REPORT", soaking.report() if soaking.SOAKED else {}),
    ):
        path = os.environ.get(variable)
        if path and figures:
            Path(path).write_text(json.dumps(figures, indent=1) + "\n")

"""Choosing and checking boxes of tip targets inside an arm's workspace."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.robots.examples import EXAMPLE_ROBOTS, example_robot
from powercube_snac.robots.workspace import (
    AXIS_CLEARANCE,
    BOX_SHAPE,
    FARTHEST,
    NEAREST,
    arm_reach,
    check_box,
    sample_workspace,
    survey_box,
    workspace_box,
)

ARMS = ["panda", "ur5", "talos", "tiago", "so101"]


@pytest.fixture(scope="module", params=ARMS)
def arm(request: pytest.FixtureRequest) -> ps.Robot:
    return example_robot(request.param)


@pytest.fixture(scope="module")
def arm_box(arm: ps.Robot) -> tuple[np.ndarray, np.ndarray]:
    return workspace_box(arm, seed=0, samples=30_000)


def test_powercube_reach_and_shoulder(robot: ps.Robot) -> None:
    X, _ = sample_workspace(robot, 50_000, seed=0)
    reach = arm_reach(robot, X)
    np.testing.assert_allclose(reach.shoulder, [0.0, 0.0, 0.368], atol=1e-12)
    np.testing.assert_allclose(np.abs(reach.axis), [0.0, 0.0, 1.0], atol=1e-12)
    # 0.3815 + 0.3085 + 0.2656 m; random draws come close to it from below.
    assert 0.94 < reach.reach <= 0.9556 + 1e-12


def test_powercube_box_is_like_the_papers(robot: ps.Robot) -> None:
    lower, upper = workspace_box(robot)
    np.testing.assert_allclose(upper - lower, [0.5, 0.5, 0.3], atol=0.005)
    centre = (lower + upper) / 2.0
    assert np.linalg.norm(centre - [0.0, 0.0, 0.368]) == pytest.approx(0.5, abs=0.05)
    assert centre[0] > 0.4 and abs(centre[1]) < 0.01  # in front (+x), as the paper's cube
    paper_cube = survey_box(robot, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, samples=100_000)
    ours = survey_box(robot, lower, upper, samples=100_000)
    assert ours.conditioning > 0.9 * paper_cube.conditioning
    assert ours.share > paper_cube.share  # starts are found at least as fast


def test_box_is_well_inside_the_reach(arm: ps.Robot, arm_box: tuple[np.ndarray, np.ndarray]) -> None:
    lower, upper = arm_box
    X, _ = sample_workspace(arm, 20_000, seed=1)
    reach = arm_reach(arm, X)
    L = reach.reach
    np.testing.assert_allclose(upper - lower, BOX_SHAPE * L, atol=0.002 + 0.01 * L)
    assert lower[2] >= 0.0  # above the base plane
    grid = np.stack(np.meshgrid(*[np.linspace(lo, hi, 5) for lo, hi in zip(lower, upper)]), -1)
    points = grid.reshape(-1, 3)
    distance = np.linalg.norm(points - reach.shoulder, axis=1)
    assert distance.min() >= (NEAREST - 0.01) * L and distance.max() <= (FARTHEST + 0.01) * L
    v = points - reach.axis_point
    off_axis = np.linalg.norm(v - np.outer(v @ reach.axis, reach.axis), axis=1)
    assert off_axis.min() >= (AXIS_CLEARANCE - 0.01) * L
    survey = check_box(arm, lower, upper, seed=3, samples=30_000)  # fresh draws: the box holds up
    assert survey.share >= 0.004 and survey.coverage > 0.05
    assert survey.conditioning > 0.2


def test_box_is_reproducible_and_in_front(arm: ps.Robot, arm_box: tuple[np.ndarray, np.ndarray]) -> None:
    first, again = arm_box, workspace_box(arm, seed=0, samples=30_000)
    np.testing.assert_array_equal(first[0], again[0])
    np.testing.assert_array_equal(first[1], again[1])
    centre = (first[0] + first[1]) / 2.0
    X, _ = sample_workspace(arm, 1000, seed=0)
    direction = centre - arm_reach(arm, X).shoulder
    assert direction[0] > 0.0 and abs(direction[1]) < 0.25 * np.linalg.norm(direction)


def test_every_example_robot_loads_with_limits() -> None:
    counts = {}
    for name in EXAMPLE_ROBOTS:
        robot = example_robot(name)
        assert np.all(np.isfinite(robot.lower)) and np.all(robot.lower < robot.upper)
        counts[name] = robot.nq
    assert counts == {"panda": 7, "ur5": 6, "talos": 9, "tiago": 8, "xarm7": 7, "z1": 6, "so101": 5}


@pytest.mark.parametrize(
    ("lower", "upper", "message"),
    [
        ([3.0, 3.0, 3.0], [3.5, 3.5, 3.3], "outside or at the edge of the reachable workspace"),
        ([0.5, -0.25, 0.0], [1.5, 0.25, 0.3], "part of the box"),
    ],
)
def test_unreachable_boxes_are_refused(robot: ps.Robot, lower: list, upper: list, message: str) -> None:
    with pytest.raises(ps.WorkspaceError, match=message) as info:
        check_box(robot, lower, upper, samples=50_000)
    assert "workspace_box(robot)" in str(info.value)


def test_paper_cube_passes_the_check(robot: ps.Robot) -> None:
    survey = check_box(robot, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, samples=100_000)
    assert 0.004 < survey.share < 0.01  # 0.6 % of uniform draws land in it


def test_floor_above_the_reach_is_refused(robot: ps.Robot) -> None:
    with pytest.raises(ps.WorkspaceError, match=r"above z = 5\.0 m; lower the floor or pass floor=None"):
        workspace_box(robot, floor=5.0, samples=20_000)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"min_share": 0.0}, "min_share must be in"),
        ({"min_share": 1.5}, "min_share must be in"),
        ({"samples": 0}, "samples must be a positive integer"),
        ({"joint_lower": [0.0, 0.0]}, "joint_lower must have shape"),
    ],
)
def test_bad_settings(robot: ps.Robot, kwargs: dict, message: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=message):
        workspace_box(robot, **kwargs)


def test_joint_bounds_restrict_the_draws(robot: ps.Robot) -> None:
    lower, upper = ps.joint_limit_bounds(robot)
    X, _ = sample_workspace(robot, 5000, seed=0, joint_lower=lower, joint_upper=upper)
    Xall, _ = sample_workspace(robot, 5000, seed=0)
    assert not np.allclose(X, Xall)
    box = workspace_box(robot, samples=40_000, joint_lower=lower, joint_upper=upper)
    check_box(robot, *box, joint_lower=lower, joint_upper=upper)


def test_draws_match_pinocchio_and_svd(robot: ps.Robot) -> None:
    X, c = sample_workspace(robot, 20, seed=np.random.default_rng(7))
    q = np.random.default_rng(7).uniform(robot.lower, robot.upper, size=(20, robot.nq))
    _, J = robot.kinematics_batch(q)
    s = np.linalg.svd(J, compute_uv=False)
    np.testing.assert_allclose(X, robot.positions(q), atol=1e-12)
    np.testing.assert_allclose(c, s[:, -1] / s[:, 0], rtol=1e-6)

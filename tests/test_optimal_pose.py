"""The optimum of the pose task: exact gradients of the 6-D error, a reference no controller beats."""

from __future__ import annotations

import json

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac import paper
from powercube_snac.comparison.run import Comparison
from powercube_snac.controller import Controller
from powercube_snac.experiments import Settings, random_targets
from powercube_snac.optimal import (
    PESSIMISTIC,
    RELAXED,
    TOLERANCE,
    add_optimal_reference,
    evaluate,
    optimal_run,
    positioning_problem,
    true_cost,
    value,
)
from powercube_snac.optimal.problem import residuals
from powercube_snac.optimal.solver import _banded_matrix
from powercube_snac.tasks import PoseTask, pose_targets


class PoseMinimumNorm(Controller):
    """J^+ K e on the 6-D pose error (until the baselines take task=)."""

    name = "minimum-norm"

    def __init__(self, robot: ps.Robot, gain: float = 0.5, length: float = 1.0) -> None:
        super().__init__(robot, task=PoseTask(length))
        self.gain = gain

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        return np.linalg.pinv(J) @ (self.gain * (x_d - x))


def pose_problem(
    robot: ps.Robot, cost: ps.Cost, rng: np.random.Generator, horizon: int = 5, length: float = 1.0
):  # type: ignore[no-untyped-def]
    """A short pose problem toward a reachable pose and a random path in the middle of the joint box."""
    lower, upper = cost.joint_bounds(robot)
    centre, half = (lower + upper) / 2, (upper - lower) / 2
    q0 = rng.uniform(centre - 0.6 * half, centre + 0.6 * half)
    goal = robot.pose_kinematics(rng.uniform(centre - 0.6 * half, centre + 0.6 * half))[0]
    problem = positioning_problem(robot, cost, q0, goal.homogeneous, horizon, task=PoseTask(length))
    path = q0 + np.cumsum(rng.normal(scale=0.05, size=(horizon, robot.nq)), axis=0)
    return problem, np.clip(path, centre - 0.8 * half, centre + 0.8 * half).ravel()


@pytest.mark.parametrize("switch", [PESSIMISTIC, RELAXED, 1e-3])
@pytest.mark.parametrize("cost_name", ["quadratic", "joint_limit"])
@pytest.mark.parametrize("length", [1.0, 0.3])
def test_pose_gradient_matches_finite_differences(
    cost_name: str,
    switch: object,
    length: float,
    robot: ps.Robot,
    rng: np.random.Generator,
    request: pytest.FixtureRequest,
) -> None:
    cost = request.getfixturevalue(cost_name)
    for _ in range(2):
        problem, z = pose_problem(robot, cost, rng, length=length)
        assert problem.task.dim == 6 and residuals(problem, z, switch).size == 4 * 6 + 5 * robot.nq
        gradient = evaluate(problem, z, switch).gradient
        h = 1e-6
        numeric = np.array(
            [
                (value(problem, z + d, switch) - value(problem, z - d, switch)) / (2 * h)
                for d in np.eye(z.size) * h
            ]
        )
        np.testing.assert_allclose(gradient, numeric, rtol=1e-6, atol=1e-8 * np.abs(gradient).max())


def test_pose_banded_matrix_is_gauss_newton(robot: ps.Robot, rng: np.random.Generator) -> None:
    cost = ps.QuadraticCost(robot.nq)
    problem, z = pose_problem(robot, cost, rng)
    ab = _banded_matrix(problem, evaluate(problem, z), 0.0)
    u, n = ab.shape[0] - 1, z.size
    A = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - u), j + 1):
            A[i, j] = A[j, i] = ab[u + i - j, j]
    h = 1e-6
    Jr = np.array(
        [(residuals(problem, z + d) - residuals(problem, z - d)) / (2 * h) for d in np.eye(n) * h]
    ).T
    np.testing.assert_allclose(A, Jr.T @ Jr, atol=1e-7 * np.abs(A).max())


def test_pose_true_cost_is_the_runs_cost(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = PoseMinimumNorm(robot)
    result = random_targets(controller, quadratic, runs=2, steps=20, seed=4)
    for t in result.trajectories:
        problem = positioning_problem(robot, quadratic, t.q[0], t.target, 20, task="pose")
        assert true_cost(problem, t.q) == pytest.approx(t.cost, rel=1e-12)


@pytest.mark.parametrize("cost_name", ["quadratic", "joint_limit"])
def test_no_pose_controller_beats_the_controller_free_reference(
    cost_name: str, robot: ps.Robot, request: pytest.FixtureRequest
) -> None:
    cost = request.getfixturevalue(cost_name)
    controller = PoseMinimumNorm(robot)
    result = random_targets(controller, cost, runs=3, steps=40, seed=2)
    for t in result.trajectories:
        reference = optimal_run(robot, cost, t.q[0], t.target, horizon=40, task="pose")
        assert np.isfinite(reference.cost)
        # Not below it, and the reference is a real improvement on the controller's run.
        assert t.cost >= reference.cost * (1.0 - TOLERANCE)
        assert reference.cost < t.cost


def test_pose_comparison_gets_an_optimal_row(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = PoseMinimumNorm(robot)
    comparison = Comparison(robot.name, Settings(runs=3, steps=30), task="pose")
    comparison.results.append(random_targets(controller, quadratic, runs=3, steps=30, seed=1))
    add_optimal_reference(comparison, robot, [quadratic])
    mn, optimal = comparison.results
    assert optimal.controller == "optimal" and optimal.task.name == "pose"
    assert all(t.task_errors["orientation"].shape == (31,) for t in optimal.trajectories)
    ratios = np.array([a.cost / b.cost for a, b in zip(mn.trajectories, optimal.trajectories)])
    assert mn.metrics.cost_ratio_to_optimal_mean == pytest.approx(ratios.mean())
    assert mn.metrics.cost_ratio_to_optimal_min >= 1.0 - TOLERANCE  # type: ignore[operator]
    row = json.loads(json.dumps(optimal.to_json()))
    assert row["task"] == "pose" and row["task_params"] == {"length": 1.0}
    assert row["metrics"]["orientation_error_after_30_steps_mrad_median"] == pytest.approx(
        1e3 * np.median([t.task_errors["orientation"][30] for t in optimal.trajectories])
    )


def test_pose_problem_refuses_position_targets(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    q0 = np.zeros(robot.nq)
    with pytest.raises(ps.InvalidInputError, match=r"4 x 4 homogeneous transform .* use task='position'"):
        positioning_problem(robot, quadratic, q0, paper.FIXED_TARGET, 10, task="pose")
    with pytest.raises(ps.UnknownNameError, match="valid tasks: pose, position"):
        optimal_run(robot, quadratic, q0, paper.FIXED_TARGET, horizon=10, task="orientation")
    bent = np.eye(4)
    bent[0, 1] = 0.1
    with pytest.raises(ps.InvalidInputError, match="not a rotation"):
        optimal_run(robot, quadratic, q0, bent, horizon=10, task="pose")


def test_pose_reference_is_deterministic(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    q0 = robot.sample_configurations(
        1,
        paper.CUBE_LOWER,
        paper.CUBE_UPPER,
        seed=5,
        joint_lower=joint_limit.lower,
        joint_upper=joint_limit.upper,
    )[0]
    goal = pose_targets(robot, 1, paper.CUBE_LOWER, paper.CUBE_UPPER, seed=6)[0]
    first = optimal_run(robot, joint_limit, q0, goal, horizon=20, task="pose")
    again = optimal_run(robot, joint_limit, q0, goal, horizon=20, task="pose")
    assert np.array_equal(first.q, again.q) and first.cost == again.cost

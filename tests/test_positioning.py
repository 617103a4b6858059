"""Positioning experiments, run for every baseline: accuracy, limits, records."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.controllers import make_controller
from powercube_snac.experiments import fixed_target, random_targets, run_positioning

BASELINES = ["minimum-norm", "damped-least-squares", "nullspace-gradient", "weighted-least-norm", "qp"]
LIMIT_AWARE = ["nullspace-gradient", "weighted-least-norm", "qp"]


def pinned(robot: ps.Robot, cost: ps.Cost, q: np.ndarray, share: float = 0.05) -> bool:
    """Whether some joint ends within ``share`` of its range of a bound (a local minimum at a limit)."""
    lower, upper = cost.joint_bounds(robot)
    return bool(np.any(np.minimum(q - lower, upper - q) < share * (upper - lower)))


@pytest.mark.parametrize("name", BASELINES)
@pytest.mark.parametrize("cost_name", ["quadratic", "joint-limit"])
def test_baselines_reach_random_targets(
    name: str, cost_name: str, robot: ps.Robot, request: pytest.FixtureRequest
) -> None:
    cost = request.getfixturevalue(cost_name.replace("-", "_"))
    controller = make_controller(name, robot, cost)
    result = random_targets(controller, cost, runs=20, steps=150, seed=1)
    # Most runs reach 0.1 mm; theta_4 in (-1.25, 1.25) puts some targets out of reach from some starts.
    assert result.metrics.success_rate >= (0.95 if cost_name == "quadratic" else 0.75)
    for trajectory in result.trajectories:
        if trajectory.first_step_below(1e-4) is None:
            # The only excuse: a joint pinned at a bound, a local minimum every local method shares.
            assert pinned(robot, cost, trajectory.q[-1]), trajectory.q[-1]
        else:
            assert trajectory.error_norm[-1] < 1e-4


@pytest.mark.parametrize("name", LIMIT_AWARE)
@pytest.mark.parametrize("cost_name", ["quadratic", "joint-limit"])
def test_limit_aware_baselines_stay_inside(
    name: str, cost_name: str, robot: ps.Robot, request: pytest.FixtureRequest
) -> None:
    cost = request.getfixturevalue(cost_name.replace("-", "_"))
    controller = make_controller(name, robot, cost)
    for result in (
        fixed_target(controller, cost, starts=15, steps=100, seed=2),
        random_targets(controller, cost, runs=15, steps=100, seed=2),
    ):
        assert result.metrics.limit_violations == 0
        lower, upper = cost.joint_bounds(robot)
        Q = np.concatenate([t.q for t in result.trajectories])
        assert np.all((lower < Q) & (upper > Q))


def test_minimum_norm_presses_on_the_limits(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    result = fixed_target(
        make_controller("minimum-norm", robot, joint_limit), joint_limit, starts=15, steps=100
    )
    assert result.metrics.limit_violations > 0
    assert result.metrics.integral_cost is None and result.metrics.notes


def test_record_and_metrics(
    robot: ps.Robot, quadratic: ps.QuadraticCost, spec_metrics: frozenset[str]
) -> None:
    controller = make_controller("minimum-norm", robot, quadratic)
    result = fixed_target(controller, quadratic, starts=6, steps=40, seed=3)
    t = result.trajectories[0]
    assert (
        t.q.shape == (41, 7) and t.x.shape == (41, 3) and t.dq.shape == (40, 7) and t.step_us.shape == (40,)
    )
    np.testing.assert_allclose(t.x_d, np.broadcast_to(ps.paper.FIXED_TARGET, (41, 3)))
    assert t.dq_commanded is not None and t.dq_commanded.shape == (40, 7)
    np.testing.assert_allclose(t.q[1:], np.clip(t.q[:-1] + t.dq_commanded, robot.lower, robot.upper))
    np.testing.assert_array_equal(t.dq, np.diff(t.q, axis=0))
    np.testing.assert_allclose(t.x, robot.positions(t.q))
    expected = quadratic.trajectory_cost(t.q[:-1], t.e[:-1], np.diff(t.q, axis=0))
    assert t.cost == pytest.approx(expected)
    commanded = quadratic.trajectory_cost(t.q[:-1], t.e[:-1], t.dq_commanded)
    assert t.commanded_cost == pytest.approx(commanded)
    m = result.metrics
    reached = [r.first_step_below(1e-4) for r in result.trajectories]
    steps = np.array([np.inf if k is None else k for k in reached])
    assert m.steps_to_accuracy_median == (np.median(steps) if np.isfinite(np.median(steps)) else None)
    assert m.success_rate == np.isfinite(steps).mean()
    assert m.runs == 6 and m.steps_budget == 40
    assert m.integral_cost == pytest.approx(np.mean([r.cost for r in result.trajectories]))
    commanded_costs = [r.commanded_cost for r in result.trajectories]
    assert m.integral_cost_commanded == pytest.approx(np.mean(commanded_costs))
    json = m.to_json()
    assert spec_metrics <= set(json)
    assert json["tracking_error_mm_max"] is None


def test_same_seed_same_runs(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("damped-least-squares", robot, quadratic)
    a = random_targets(controller, quadratic, runs=4, steps=20, seed=9)
    b = random_targets(controller, quadratic, runs=4, steps=20, seed=9)
    for ta, tb in zip(a.trajectories, b.trajectories):
        np.testing.assert_array_equal(ta.q, tb.q)


def test_unreachable_target_is_reported_not_raised(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("minimum-norm", robot, quadratic)
    result = fixed_target(controller, quadratic, target=[1.5, 0.0, 0.4], starts=3, steps=30)
    assert result.metrics.success_rate == 0.0
    assert result.metrics.steps_to_accuracy_median is None and result.metrics.steps_to_accuracy_max is None


@pytest.mark.filterwarnings("ignore:OSQP exited with status")
def test_solver_failure_ends_the_run_with_a_reason(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = ps.baselines.QP(
        robot, solver_options={"max_iter": 1, "eps_abs": 1e-12, "eps_rel": 1e-12, "raise_error": False}
    )
    trajectory = run_positioning(
        controller,
        quadratic,
        robot.sample_configurations(1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=0)[0],
        ps.paper.FIXED_TARGET,
        steps=10,
    )
    assert trajectory.failure is not None and "SolverError" in trajectory.failure
    assert len(trajectory.dq) < 10


def test_bad_arguments(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("minimum-norm", robot, quadratic)
    with pytest.raises(ps.InvalidInputError, match="steps"):
        run_positioning(controller, quadratic, np.zeros(7), ps.paper.FIXED_TARGET, steps=0)
    with pytest.raises(ps.InvalidInputError, match="positive integer"):
        random_targets(controller, quadratic, runs=0)


def test_runs_are_charged_for_the_realised_step(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    """A step the plant cut at a hardware limit is paid as made, not as commanded."""
    controller = make_controller("minimum-norm", robot, quadratic)
    result = fixed_target(controller, quadratic, starts=12, steps=60, seed=1)
    clipped = [t for t in result.trajectories if not np.allclose(t.dq, t.dq_commanded, rtol=0, atol=1e-15)]
    assert clipped, "no start of this seed pushed a joint against a hardware limit"
    for t in result.trajectories:
        assert t.commanded_cost is not None
        # R is constant, and a cut step is shorter in every joint: the realised cost is the lower one.
        assert t.cost <= t.commanded_cost * (1 + 1e-12)
    for t in clipped:
        assert t.cost < t.commanded_cost

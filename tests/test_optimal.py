"""The optimal reference: exact gradients, a solver that reaches the optimum, no controller below it."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.optimize

import powercube_snac as ps
from powercube_snac import paper
from powercube_snac.comparison.run import run_comparison
from powercube_snac.controllers import default_controllers, make_controller, pretrained
from powercube_snac.costs import Cost
from powercube_snac.experiments import Settings, fixed_target, random_targets, run_positioning
from powercube_snac.optimal import (
    PESSIMISTIC,
    RELAXED,
    TOLERANCE,
    add_optimal_reference,
    cost_ratios,
    evaluate,
    optimal_run,
    positioning_problem,
    solve,
    true_cost,
    value,
    zigzag,
)
from powercube_snac.optimal.problem import residuals, switching_pattern
from powercube_snac.optimal.solver import _banded_matrix

#: The controllers of a position comparison (the peers join only the pose task's).
CONTROLLER_NAMES = default_controllers()

SWITCHES = [PESSIMISTIC, RELAXED, 0.05, 1e-3]


def snac_factory(robot: ps.Robot):  # type: ignore[no-untyped-def]
    return lambda cost: pretrained(cost.name, robot)


def limit_starts(robot: ps.Robot, joint_limit: ps.JointLimitCost, count: int, *, seed: int) -> np.ndarray:
    """Seeded starts with the tip in the paper's cube and theta_4 inside the joint-limit cost's bounds."""
    return robot.sample_configurations(
        count,
        paper.CUBE_LOWER,
        paper.CUBE_UPPER,
        seed=seed,
        joint_lower=joint_limit.lower,
        joint_upper=joint_limit.upper,
    )


def random_problem(robot: ps.Robot, cost: ps.Cost, rng: np.random.Generator, horizon: int = 6):
    """A short problem and a random path inside the middle of the joint box."""
    lower, upper = cost.joint_bounds(robot)
    centre, half = (lower + upper) / 2, (upper - lower) / 2
    q0 = rng.uniform(centre - 0.7 * half, centre + 0.7 * half)
    problem = positioning_problem(robot, cost, q0, paper.FIXED_TARGET, horizon)
    path = q0 + np.cumsum(rng.normal(scale=0.05, size=(horizon, robot.nq)), axis=0)
    return problem, np.clip(path, centre - 0.8 * half, centre + 0.8 * half).ravel()


@pytest.mark.parametrize("switch", SWITCHES)
@pytest.mark.parametrize("cost_name", ["quadratic", "joint_limit"])
def test_gradient_matches_finite_differences(
    cost_name: str, switch: object, robot: ps.Robot, rng: np.random.Generator, request: pytest.FixtureRequest
) -> None:
    cost = request.getfixturevalue(cost_name)
    for _ in range(3):
        problem, z = random_problem(robot, cost, rng)
        gradient = evaluate(problem, z, switch).gradient
        h = 1e-6
        numeric = np.array(
            [
                (value(problem, z + d, switch) - value(problem, z - d, switch)) / (2 * h)
                for d in np.eye(z.size) * h
            ]
        )
        np.testing.assert_allclose(gradient, numeric, rtol=1e-6, atol=1e-8 * np.abs(gradient).max())


@pytest.mark.parametrize("switch", SWITCHES)
@pytest.mark.parametrize("cost_name", ["quadratic", "joint_limit"])
def test_banded_matrix_is_gauss_newton(
    cost_name: str, switch: object, robot: ps.Robot, rng: np.random.Generator, request: pytest.FixtureRequest
) -> None:
    cost = request.getfixturevalue(cost_name)
    problem, z = random_problem(robot, cost, rng)
    ab = _banded_matrix(problem, evaluate(problem, z, switch), 0.0)
    u, n = ab.shape[0] - 1, z.size
    A = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - u), j + 1):
            A[i, j] = A[j, i] = ab[u + i - j, j]
    h = 1e-6
    Jr = np.array(
        [
            (residuals(problem, z + d, switch) - residuals(problem, z - d, switch)) / (2 * h)
            for d in np.eye(n) * h
        ]
    ).T
    np.testing.assert_allclose(A, Jr.T @ Jr, atol=1e-7 * np.abs(A).max())
    # and the gradient is J_r^T r
    np.testing.assert_allclose(
        evaluate(problem, z, switch).gradient, Jr.T @ residuals(problem, z, switch), atol=1e-7
    )


def test_models_bracket_the_true_cost(
    robot: ps.Robot, joint_limit: ps.JointLimitCost, rng: np.random.Generator
) -> None:
    for _ in range(5):
        problem, z = random_problem(robot, joint_limit, rng, horizon=10)
        true = true_cost(problem, problem.path(z))
        assert value(problem, z, RELAXED) <= true <= value(problem, z, PESSIMISTIC)
        # A switch narrower than every step reproduces the rule of eq. (16).
        assert value(problem, z, 1e-9) == pytest.approx(true, rel=1e-9)


def test_true_cost_is_the_runs_cost(
    robot: ps.Robot, quadratic: ps.QuadraticCost, joint_limit: ps.JointLimitCost
) -> None:
    for cost in (quadratic, joint_limit):
        result = fixed_target(pretrained(cost.name, robot), cost, starts=3, steps=80, seed=3)
        # Every run, also one the arm stopped at a hardware limit: both charge the realised step.
        for t in result.trajectories:
            problem = positioning_problem(robot, cost, t.q[0], t.x_d[0], 80)
            assert true_cost(problem, t.q) == pytest.approx(t.cost, rel=1e-12)


def test_solver_reaches_a_stationary_point_scipy_cannot_improve(
    robot: ps.Robot, quadratic: ps.QuadraticCost
) -> None:
    q0 = robot.sample_configurations(1, paper.CUBE_LOWER, paper.CUBE_UPPER, seed=4)[0]
    problem = positioning_problem(robot, quadratic, q0, paper.FIXED_TARGET, 60)
    result = solve(problem, np.tile(q0, 60), None)  # from standing still
    assert result.converged and result.projected_gradient <= 1e-8
    # An independent solver, started at the answer, finds nothing better.
    lbfgs = scipy.optimize.minimize(
        lambda z: (lambda ev: (ev.value, ev.gradient))(evaluate(problem, z)),
        result.z,
        jac=True,
        method="L-BFGS-B",
        bounds=list(zip(np.tile(problem.lower, 60), np.tile(problem.upper, 60))),
        options={"ftol": 1e-15, "gtol": 1e-12},
    )
    assert lbfgs.fun >= result.value * (1 - 1e-12)
    # And a very different start lands on the same optimum.
    other = solve(problem, np.tile(robot.solve_position(paper.FIXED_TARGET, q0), 60), None)
    assert other.value == pytest.approx(result.value, rel=1e-10)


def test_horizon_is_long_enough(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    q0 = robot.sample_configurations(1, paper.CUBE_LOWER, paper.CUBE_UPPER, seed=5)[0]
    H = optimal_run(robot, quadratic, q0, paper.FIXED_TARGET, horizon=150)
    twice = optimal_run(robot, quadratic, q0, paper.FIXED_TARGET, horizon=300)
    # J*_H <= J*_2H, and the second half adds what the linearised cost-to-go predicts: nothing.
    assert H.cost <= twice.cost * (1 + 1e-12)
    assert twice.cost - H.cost <= 1e-12 * H.cost
    assert H.tail < 1e-12 * H.cost


@pytest.mark.parametrize("experiment", ["fixed-target", "random-targets"])
def test_no_controller_beats_the_controller_free_reference(
    experiment: str, robot: ps.Robot, quadratic: ps.QuadraticCost
) -> None:
    runs = {}
    for name in CONTROLLER_NAMES:
        controller = make_controller(name, robot, quadratic, critics=snac_factory(robot))
        run = fixed_target if experiment == "fixed-target" else random_targets
        kwargs = {"starts": 4} if experiment == "fixed-target" else {"runs": 4}
        runs[name] = run(controller, quadratic, steps=150, seed=7, **kwargs).trajectories  # type: ignore[operator]
    for i, t in enumerate(runs["snac"]):
        reference = optimal_run(robot, quadratic, t.q[0], t.x_d[0], horizon=150)  # no controller's help
        for name, trajectories in runs.items():
            assert trajectories[i].cost >= reference.cost * (1 - TOLERANCE), (name, i)


def test_joint_limit_reference_is_bracketed_and_not_beaten(
    robot: ps.Robot, joint_limit: ps.JointLimitCost
) -> None:
    controllers = {
        n: make_controller(n, robot, joint_limit, critics=snac_factory(robot)) for n in CONTROLLER_NAMES
    }
    q0 = limit_starts(robot, joint_limit, 2, seed=8)
    for start in q0:
        reference = optimal_run(robot, joint_limit, start, paper.FIXED_TARGET, horizon=100)
        assert reference.lower_bound is not None and reference.lower_bound <= reference.cost
        for name, controller in controllers.items():
            run = run_positioning(controller, joint_limit, start, paper.FIXED_TARGET, steps=100)
            assert run.cost >= reference.cost * (1 - TOLERANCE), name


def test_zigzag_buys_unit_weights(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    q0 = limit_starts(robot, joint_limit, 1, seed=9)[0]
    problem = positioning_problem(robot, joint_limit, q0, paper.FIXED_TARGET, 40)
    path = zigzag(problem, optimal_run(robot, joint_limit, q0, paper.FIXED_TARGET, horizon=40).q)
    growing = switching_pattern(problem, path)
    assert growing is not None
    # Every move from an odd to an even step follows a step toward mid-range: R = 1 (eq. 16).
    assert not growing[1::2].any()
    assert np.abs(np.diff(path, axis=0)[1::2]).max() > 1e-3


def test_reference_is_deterministic(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    q0 = limit_starts(robot, joint_limit, 1, seed=10)[0]
    a = optimal_run(robot, joint_limit, q0, paper.FIXED_TARGET, horizon=40)
    b = optimal_run(robot, joint_limit, q0, paper.FIXED_TARGET, horizon=40)
    assert a.cost == b.cost and np.array_equal(a.q, b.q)


def test_comparison_gets_an_optimal_row(robot: ps.Robot, quadratic: ps.QuadraticCost, tmp_path) -> None:  # type: ignore[no-untyped-def]
    settings = Settings(runs=3, steps=50, seed=2)
    comparison = run_comparison(
        robot,
        [quadratic],
        critics=snac_factory(robot),
        experiments=["fixed-target", "ellipse"],
        controllers=["snac", "minimum-norm"],
        settings=settings,
    )
    rows = [(r.experiment, r.controller) for r in comparison.results]
    assert rows.index(("fixed-target", "optimal")) == 2  # after the controllers of its experiment
    assert ("ellipse", "optimal") not in rows
    ratios = cost_ratios(comparison, "fixed-target", "quadratic")
    assert set(ratios) == {"snac", "minimum-norm"}
    for name, ratio in ratios.items():
        metrics = comparison.find("fixed-target", "quadratic", name).metrics  # type: ignore[union-attr]
        assert metrics.cost_ratio_to_optimal_mean == pytest.approx(ratio.mean())
        assert metrics.cost_ratio_to_optimal_median == pytest.approx(np.median(ratio))
        assert metrics.cost_ratio_to_optimal_max == pytest.approx(ratio.max())
        assert np.all(ratio >= 1 - TOLERANCE)
    document = json.loads(json.dumps(comparison.to_json()))
    optimal = [r for r in document["results"] if r["controller"] == "optimal"]
    assert len(optimal) == 1 and optimal[0]["experiment"] == "fixed-target"
    assert optimal[0]["metrics"]["integral_cost"] > 0
    assert "cost_ratio_to_optimal_mean" in document["results"][0]["metrics"]
    from powercube_snac.comparison.plots import write_plots

    assert tmp_path / "cost_ratio.png" in write_plots(comparison, tmp_path)


def test_optimal_can_be_skipped(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    comparison = run_comparison(
        robot,
        [quadratic],
        critics=None,
        experiments=["fixed-target"],
        controllers=["minimum-norm"],
        settings=Settings(runs=2, steps=20, optimal=False),
    )
    assert [r.controller for r in comparison.results] == ["minimum-norm"]
    assert comparison.results[0].metrics.cost_ratio_to_optimal_mean is None
    from powercube_snac.commands.compare import build_parser

    assert build_parser().parse_args(["--no-optimal"]).no_optimal


def test_bad_input_is_explained(
    robot: ps.Robot, quadratic: ps.QuadraticCost, joint_limit: ps.JointLimitCost
) -> None:
    class Other(Cost):
        name = "other"

        def input_weights(self, q, state):  # type: ignore[no-untyped-def]
            return ps.costs.InputWeights(np.ones(7), None)

        def params(self):  # type: ignore[no-untyped-def]
            return {}

    q0 = np.zeros(robot.nq)
    other = positioning_problem(robot, Other(robot.nq, 0.5), q0, paper.FIXED_TARGET, 10)
    with pytest.raises(ps.InvalidInputError, match="'other' cost has no smooth model of R for the optimum"):
        evaluate(other, np.tile(q0, 10))
    with pytest.raises(ps.InvalidInputError, match="horizon must be an integer >= 2"):
        positioning_problem(robot, quadratic, q0, paper.FIXED_TARGET, 1)
    outside = q0.copy()
    outside[3] = 1.3  # past the 1.25 rad bound of eq. (20)
    with pytest.raises(ps.InvalidInputError, match=r"outside the joint box .* start inside the bounds"):
        positioning_problem(robot, joint_limit, outside, paper.FIXED_TARGET, 10)
    with pytest.raises(ps.InvalidInputError, match="needs a start: pass guesses or cold=True"):
        optimal_run(robot, quadratic, q0, paper.FIXED_TARGET, horizon=10, cold=False)
    problem = positioning_problem(robot, joint_limit, q0, paper.FIXED_TARGET, 10)
    with pytest.raises(
        ps.InvalidInputError, match="switch must be 'pessimistic', 'relaxed' or a positive width"
    ):
        evaluate(problem, np.tile(q0, 10), "sharp")


def test_rows_need_shared_starts(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    from powercube_snac.comparison.run import Comparison

    a = fixed_target(make_controller("minimum-norm", robot, quadratic), quadratic, starts=2, steps=20, seed=0)
    b = fixed_target(make_controller("qp", robot, quadratic), quadratic, starts=2, steps=20, seed=1)
    comparison = Comparison(robot.name, Settings(), results=[a, b])
    with pytest.raises(ps.InvalidInputError, match=r"did not run the same starts .* one Settings"):
        add_optimal_reference(comparison, robot, [quadratic])


@pytest.mark.slow
@pytest.mark.parametrize("cost_name", ["quadratic", "joint_limit"])
def test_no_controller_beats_the_controller_free_reference_over_many_runs(
    cost_name: str, robot: ps.Robot, request: pytest.FixtureRequest
) -> None:
    cost = request.getfixturevalue(cost_name)
    runs = {
        name: random_targets(
            make_controller(name, robot, cost, critics=snac_factory(robot)), cost, runs=12, seed=11
        )
        for name in CONTROLLER_NAMES
    }
    for i, t in enumerate(runs["snac"].trajectories):
        reference = optimal_run(robot, cost, t.q[0], t.x_d[0], horizon=150)
        for name, result in runs.items():
            assert result.trajectories[i].cost >= reference.cost * (1 - TOLERANCE), (name, i)


def test_riccati_cost_is_scipys_and_stays_finite_where_the_jacobian_loses_rank(robot: ps.Robot) -> None:
    """The local LQR start must not fail at a singular pose Jacobian (a default pose compare did)."""
    from powercube_snac.optimal.reference import riccati_cost

    rng = np.random.default_rng(3)
    J, R = rng.normal(size=(6, 7)), rng.uniform(1.0, 3.0, size=7)
    closed = riccati_cost(J, R)
    np.testing.assert_allclose(closed, scipy.linalg.solve_discrete_are(np.eye(6), -J, np.eye(6), np.diag(R)))
    singular = J.copy()
    singular[5] = 0.0  # a task direction no joint moves: rank 5
    with pytest.raises(np.linalg.LinAlgError):
        scipy.linalg.solve_discrete_are(np.eye(6), -singular, np.eye(6), np.diag(R))
    P = riccati_cost(singular, R)
    assert np.isfinite(P).all() and np.allclose(P, P.T)
    # Where J moves the task, the closed form meets the Riccati equation: P J (R + J^T P J)^-1 J^T P = I.
    U = np.linalg.svd(singular)[0][:, :5]
    gain = P @ singular @ np.linalg.solve(np.diag(R) + singular.T @ P @ singular, singular.T @ P)
    np.testing.assert_allclose(U.T @ gain @ U, np.eye(5), atol=1e-6)

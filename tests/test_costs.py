"""Costs: R of the quadratic and joint-limit costs, Zghal's H and its gradient, the explicit state."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps


def test_quadratic_weights_are_constant(quadratic: ps.QuadraticCost) -> None:
    R, state = quadratic.input_weights(np.zeros(7), None)
    np.testing.assert_array_equal(R, np.ones(7))
    assert state is None
    assert quadratic.feedback_gain == 0.5
    batch, _ = quadratic.input_weights(np.zeros((4, 7)), None)
    assert batch.shape == (4, 7)


def test_criterion_and_gradient(joint_limit: ps.JointLimitCost) -> None:
    lower, upper = joint_limit.lower, joint_limit.upper
    middle = (lower + upper) / 2
    # At the middle of every range each term is 1/4 (max-min)^2 / ((max-min)/2)^2 = 1.
    assert joint_limit.criterion(middle) == pytest.approx(7.0)
    np.testing.assert_allclose(joint_limit.gradient(middle), 0.0, atol=1e-12)
    rng = np.random.default_rng(0)
    for q in rng.uniform(lower * 0.95, upper * 0.95, size=(50, 7)):
        h = 1e-7
        numeric = [
            (joint_limit.criterion(q + h * np.eye(7)[i]) - joint_limit.criterion(q - h * np.eye(7)[i]))
            / (2 * h)
            for i in range(7)
        ]
        np.testing.assert_allclose(joint_limit.gradient(q), numeric, rtol=1e-5, atol=1e-6)
    assert joint_limit.criterion(np.where(np.arange(7) == 3, 1.25, 0.0)) == np.inf


def test_theta4_bound_of_eq_20(joint_limit: ps.JointLimitCost, robot: ps.Robot) -> None:
    assert joint_limit.lower[3] == -1.25 and joint_limit.upper[3] == 1.25
    np.testing.assert_array_equal(np.delete(joint_limit.upper, 3), np.delete(robot.upper, 3))
    assert joint_limit.feedback_gain == 0.1


def test_growth_rule_needs_the_previous_step(joint_limit: ps.JointLimitCost) -> None:
    q0 = np.zeros(7)
    q0[3] = 0.5
    first, state = joint_limit.input_weights(q0, joint_limit.initial_state())
    gradient = np.abs(joint_limit.gradient(q0))
    # No previous step: every joint counts as growing.
    np.testing.assert_allclose(first, 1.0 + gradient)
    np.testing.assert_array_equal(state, gradient)
    toward = q0.copy()
    toward[3] = 0.8  # theta_4 moves toward its limit: penalised
    R, state2 = joint_limit.input_weights(toward, state)
    assert R[3] == pytest.approx(1.0 + abs(joint_limit.gradient(toward)[3]))
    away = toward.copy()
    away[3] = 0.6  # and back: not penalised
    R_back, _ = joint_limit.input_weights(away, state2)
    assert R_back[3] == 1.0
    # The same configuration with no memory is penalised: the state matters.
    R_fresh, _ = joint_limit.input_weights(away, joint_limit.initial_state())
    assert R_fresh[3] > 1.0


def test_batched_state(joint_limit: ps.JointLimitCost) -> None:
    q = np.random.default_rng(1).uniform(-1, 1, size=(5, 7))
    R, state = joint_limit.input_weights(q, joint_limit.initial_state((5,)))
    assert R.shape == state.shape == (5, 7)
    for i in range(5):
        single, _ = joint_limit.input_weights(q[i], joint_limit.initial_state())
        np.testing.assert_array_equal(R[i], single)


def test_trajectory_cost(quadratic: ps.QuadraticCost, joint_limit: ps.JointLimitCost) -> None:
    q = np.zeros((2, 7))
    e = np.array([[0.1, 0.0, 0.0], [0.0, 0.2, 0.0]])
    dq = np.full((2, 7), 0.1)
    assert quadratic.trajectory_cost(q, e, dq) == pytest.approx(0.5 * (0.01 + 0.04 + 2 * 7 * 0.01))
    assert joint_limit.trajectory_cost(q, e, dq) == pytest.approx(0.5 * (0.01 + 0.04 + 2 * 7 * 0.01))
    q_out = q.copy()
    q_out[1, 3] = 1.3
    assert joint_limit.trajectory_cost(q_out, e, dq) == np.inf


@pytest.mark.parametrize("gain", [0.0, -0.1, 1.5])
def test_bad_gain(gain: float) -> None:
    with pytest.raises(ps.InvalidInputError, match="feedback gain"):
        ps.QuadraticCost(7, feedback_gain=gain)


def test_bad_bounds() -> None:
    with pytest.raises(ps.InvalidInputError, match="lower < upper"):
        ps.JointLimitCost(np.ones(3), np.zeros(3))
    with pytest.raises(ps.InvalidInputError, match="one shape"):
        ps.JointLimitCost(np.zeros(3), np.ones(4))
    with pytest.raises(ps.InvalidInputError, match="R_gain"):
        ps.QuadraticCost(7, R_gain=0.0)


def test_params_round_trip(joint_limit: ps.JointLimitCost) -> None:
    from powercube_snac.costs import cost_from_params

    rebuilt = cost_from_params("joint-limit", 7, joint_limit.params())
    np.testing.assert_array_equal(rebuilt.lower, joint_limit.lower)
    assert rebuilt.feedback_gain == joint_limit.feedback_gain
    with pytest.raises(ps.UnknownNameError, match="valid costs: clearance, joint-limit, quadratic"):
        cost_from_params("minimum-jerk", 7, {})


def test_direction_rule_penalises_the_joints_moving_toward_a_limit(robot: ps.Robot) -> None:
    cost = ps.JointLimitCost(*ps.joint_limit_bounds(robot), rule="direction")
    q = np.zeros(7)
    q[3] = 0.8  # dH/dtheta_4 > 0: theta_4 sits above mid-range
    gradient = cost.gradient(q)
    toward, away = np.zeros(7), np.zeros(7)
    toward[3], away[3] = 0.01, -0.01
    R_toward, state = cost.input_weights(q, cost.initial_state(), toward)
    R_away, _ = cost.input_weights(q, None, away)
    assert state is None and cost.initial_state() is None  # stateless
    assert R_toward[3] == pytest.approx(1.0 + abs(gradient[3])) and R_away[3] == 1.0
    # Without a direction (the Riccati start) every joint is penalised, the cautious choice.
    np.testing.assert_allclose(cost.input_weights(q, None).R, 1.0 + np.abs(gradient))
    # A batch: one direction per configuration.
    batch = cost.input_weights(np.stack([q, q]), None, np.stack([toward, away])).R
    np.testing.assert_allclose(batch, np.stack([R_toward, R_away]))


def test_direction_rule_scores_a_path_by_its_own_steps(robot: ps.Robot) -> None:
    cost = ps.JointLimitCost(*ps.joint_limit_bounds(robot), rule="direction")
    q = np.zeros((2, 7))
    q[:, 3] = 0.8
    e = np.zeros((2, 3))
    dq = np.zeros((2, 7))
    dq[0, 3], dq[1, 3] = 0.1, -0.1
    R = 1.0 + abs(cost.gradient(q[0])[3])
    assert cost.trajectory_cost(q, e, dq) == pytest.approx(0.5 * (R * 0.01 + 0.01))


def test_always_rule_is_the_stateless_weight(joint_limit: ps.JointLimitCost, robot: ps.Robot) -> None:
    cost = ps.JointLimitCost(*ps.joint_limit_bounds(robot), rule="always")
    q = np.full(7, 0.3)
    R, state = cost.input_weights(q, cost.initial_state())
    np.testing.assert_allclose(R, 1.0 + np.abs(cost.gradient(q)))
    assert state is None and cost.initial_state() is None


def test_rule_is_saved_and_old_files_mean_the_paper_rule(robot: ps.Robot) -> None:
    from powercube_snac.costs import cost_from_params

    cost = ps.JointLimitCost(*ps.joint_limit_bounds(robot), rule="direction")
    assert cost_from_params("joint-limit", 7, cost.params()).rule == "direction"
    old = {k: v for k, v in cost.params().items() if k != "rule"}
    assert cost_from_params("joint-limit", 7, old).rule == "previous"


def test_unknown_rule_is_refused(robot: ps.Robot) -> None:
    with pytest.raises(ps.UnknownNameError, match=r"unknown joint-limit rule 'sideways'; valid .*direction"):
        ps.JointLimitCost(*ps.joint_limit_bounds(robot), rule="sideways")

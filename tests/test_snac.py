"""SNAC controller: eq. (13), no inverse on the step path, explicit state, robot identity."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.experiments import paper_setup
from powercube_snac.kernels import available_kernels
from powercube_snac.training.start import initial_critic


@pytest.fixture(scope="module")
def starts(robot: ps.Robot) -> np.ndarray:
    return robot.sample_configurations(64, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=0)


@pytest.fixture(scope="module")
def snac_quadratic(robot: ps.Robot, starts: np.ndarray) -> ps.SNAC:
    cost = paper_setup().cost(robot, "quadratic")
    return ps.SNAC(
        robot, initial_critic(robot, cost, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, grid=5, starts=starts)
    )


@pytest.fixture(scope="module")
def snac_joint_limit(robot: ps.Robot, starts: np.ndarray) -> ps.SNAC:
    cost = paper_setup().cost(robot, "joint-limit")
    return ps.SNAC(
        robot, initial_critic(robot, cost, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, grid=5, starts=starts)
    )


def test_step_is_eq_13(robot: ps.Robot, snac_quadratic: ps.SNAC, starts: np.ndarray) -> None:
    x_d = np.array([0.4, 0.1, 0.2])
    for q in starts[:10]:
        x, J = robot.kinematics(q)
        lam = snac_quadratic.critic.costate(x, x_d - x)
        np.testing.assert_allclose(snac_quadratic.step(q, x_d), J.T @ lam / 1.0, rtol=1e-12, atol=1e-15)


def test_joint_limit_step_uses_and_updates_the_state(
    robot: ps.Robot, snac_joint_limit: ps.SNAC, starts: np.ndarray
) -> None:
    snac = snac_joint_limit
    cost = snac.cost
    snac.reset()
    q, x_d = starts[0], np.array([0.4, 0.1, 0.2])
    x, J = robot.kinematics(q)
    R, state = cost.input_weights(q, cost.initial_state())
    expected = J.T @ snac.critic.costate(x, x_d - x) / R
    np.testing.assert_allclose(snac.step(q, x_d), expected, rtol=1e-12)
    np.testing.assert_array_equal(snac.cost_state, state)
    snac.reset()
    assert np.isnan(snac.cost_state).all()


@pytest.mark.parametrize("fixture", ["snac_quadratic", "snac_joint_limit"])
def test_no_pseudoinverse_or_inverse_on_the_step_path(
    fixture: str, request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch, starts: np.ndarray
) -> None:
    snac: ps.SNAC = request.getfixturevalue(fixture)

    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("a matrix inverse or factorisation was called on the SNAC step path")

    import scipy.linalg

    for name in ("pinv", "inv", "solve", "lstsq", "svd", "cholesky", "qr", "eig", "eigh"):
        monkeypatch.setattr(np.linalg, name, forbidden)
    for name in ("pinv", "inv", "solve", "lstsq", "svd", "cholesky", "qr"):
        monkeypatch.setattr(scipy.linalg, name, forbidden)
    for q in starts[:5]:
        assert np.all(np.isfinite(snac.step(q, np.array([0.4, 0.1, 0.2]))))


def test_drives_the_error_down(snac_quadratic: ps.SNAC, robot: ps.Robot, starts: np.ndarray) -> None:
    x_d = np.array([0.45, 0.0, 0.15])
    for q in starts[:5]:
        before = np.linalg.norm(x_d - robot.position(q))
        for _ in range(30):
            q = np.clip(q + snac_quadratic.step(q, x_d), robot.lower, robot.upper)
        assert np.linalg.norm(x_d - robot.position(q)) < 0.5 * before


def test_refuses_a_critic_of_another_robot(snac_quadratic: ps.SNAC, panda: ps.Robot) -> None:
    with pytest.raises(ps.RobotMismatchError, match="trained for robot 'powercube'"):
        ps.SNAC(panda, snac_quadratic.critic)


def test_refuses_another_cost(
    snac_quadratic: ps.SNAC, robot: ps.Robot, joint_limit: ps.JointLimitCost
) -> None:
    with pytest.raises(ps.RobotMismatchError, match="'quadratic' cost"):
        ps.SNAC(robot, snac_quadratic.critic, joint_limit)


def test_save_and_load(tmp_path: Path, snac_joint_limit: ps.SNAC, robot: ps.Robot, panda: ps.Robot) -> None:
    path = snac_joint_limit.save(tmp_path / "jl.npz")
    loaded = ps.SNAC.load(path, robot)
    assert loaded.critic.weights.tobytes() == snac_joint_limit.critic.weights.tobytes()
    assert loaded.cost.name == "joint-limit"
    np.testing.assert_array_equal(loaded.cost.upper, snac_joint_limit.cost.upper)
    with pytest.raises(ps.RobotMismatchError):
        ps.SNAC.load(path, panda)


def test_bad_step_input(snac_quadratic: ps.SNAC) -> None:
    with pytest.raises(ps.InvalidInputError, match="target x_d"):
        snac_quadratic.step(np.zeros(7), [0.4, 0.1])
    with pytest.raises(ps.InvalidInputError, match="finite"):
        snac_quadratic.step(np.zeros(7), [0.4, np.nan, 0.1])


def test_pretrained_names() -> None:
    with pytest.raises(
        ps.UnknownNameError, match="valid pretrained critics: joint-limit, joint-limit-paper, quadratic"
    ):
        ps.pretrained("minimum-jerk")


@pytest.mark.parametrize("kernel", ["numpy", "auto"])
def test_direction_rule_weighs_the_step_by_its_own_direction(
    robot: ps.Robot, starts: np.ndarray, kernel: str
) -> None:
    cost = ps.JointLimitCost(*ps.joint_limit_bounds(robot), rule="direction")
    critic = initial_critic(robot, cost, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, grid=5, starts=starts)
    snac = ps.SNAC(robot, critic, kernel=kernel, safeguard=False)
    x_d = np.array([0.4, 0.1, 0.2])
    for q in starts[:10]:
        x, J = robot.kinematics(q)
        u = J.T @ critic.costate(x, x_d - x)
        gradient = cost.gradient(q)
        R = np.where(u * gradient > 0.0, 1.0 + np.abs(gradient), 1.0)
        np.testing.assert_allclose(snac.step(q, x_d), u / R, rtol=1e-12, atol=1e-15)
    assert snac.cost_state is None


def test_refuses_a_critic_of_another_rule(robot: ps.Robot, snac_joint_limit: ps.SNAC) -> None:
    direction = ps.JointLimitCost(*ps.joint_limit_bounds(robot), rule="direction")
    with pytest.raises(ps.RobotMismatchError, match="rule: trained previous, given direction"):
        ps.SNAC(robot, snac_joint_limit.critic, direction)


@pytest.mark.parametrize("kernel", available_kernels())
def test_guard_replaces_a_step_that_does_not_reduce_the_error(kernel: str) -> None:
    """A critic whose costate points away from the target: the guard steps along R^-1 J^T e instead."""
    robot = ps.powercube()
    critic = ps.FuzzyCritic.uniform(-np.eye(3), (2, 2, 2), lower=[-1.0] * 3, upper=[1.0] * 3)
    guarded = ps.SNAC(robot, critic, ps.QuadraticCost(robot.nq), kernel=kernel, overshoot_guard=True)
    plain = ps.SNAC(robot, critic, ps.QuadraticCost(robot.nq), kernel=kernel)
    q = np.full(robot.nq, 0.3)
    x, J = robot.kinematics(q)
    x_d = x + np.array([0.02, -0.01, 0.03])
    e = x_d - x
    assert e @ J @ plain.step(q, x_d) < 0.0  # the critic's step moves away
    dq = guarded.step(q, x_d)
    assert guarded.descent_fallbacks == 1 and guarded.guard_activations == 0
    u = J.T @ e  # R = I
    np.testing.assert_allclose(dq, u * (e @ J @ u) / np.linalg.norm(J @ u) ** 2, rtol=1e-12)
    assert np.linalg.norm(e - J @ dq) < np.linalg.norm(e)  # the linearised error shrinks

"""OnlineSNAC: eq. (9) updates from measured transitions on a private copy of the critic."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.controllers.online import DEFAULT_ERROR_FLOOR, OnlineLearner, OnlineSNAC
from powercube_snac.training.episodes import held_out_episodes, held_out_set

X_D = np.array([0.4, 0.1, 0.2])


@pytest.fixture(scope="module")
def shipped() -> ps.SNAC:
    return ps.pretrained("quadratic")


def start(robot: ps.Robot) -> np.ndarray:
    return robot.solve_position([0.5, 0.05, 0.15], np.full(robot.nq, 0.3))


def test_is_an_online_learner_named_snac_online(shipped: ps.SNAC) -> None:
    online = OnlineSNAC.from_snac(shipped)
    assert isinstance(online, OnlineLearner) and not isinstance(shipped, OnlineLearner)
    assert online.name == "snac-online" and online.cost.name == "quadratic"


def test_steps_like_snac_until_it_learns(shipped: ps.SNAC, robot: ps.Robot) -> None:
    online = OnlineSNAC.from_snac(shipped)
    q = start(robot)
    np.testing.assert_array_equal(online.step(q, X_D), shipped.step(q, X_D))


def test_the_shipped_critic_is_never_changed(shipped: ps.SNAC, robot: ps.Robot) -> None:
    before, version = shipped.critic.weights.copy(), shipped.critic.version
    online = OnlineSNAC.from_snac(shipped)
    q = start(robot)
    for _ in range(5):
        q = q + online.step(q, X_D)
        online.observe(robot.position(q) + 0.003, X_D)
    assert online.updates + online.rejected == 5 and online.critic.version == online.updates > 0
    assert not np.array_equal(online.critic.weights, before)
    np.testing.assert_array_equal(shipped.critic.weights, before)
    assert shipped.critic.version == version
    np.testing.assert_array_equal(ps.pretrained("quadratic").critic.weights, before)


def test_nothing_to_learn_without_a_step(shipped: ps.SNAC) -> None:
    online = OnlineSNAC.from_snac(shipped)
    assert online.observe(X_D, X_D) is None and online.updates == 0
    online.step(start(online.robot), X_D)
    online.reset()
    assert online.observe(X_D, X_D) is None


@pytest.mark.parametrize("error_size", [0.03, 0.001])
def test_an_update_removes_the_learning_rate_share_of_the_residual(
    shipped: ps.SNAC, robot: ps.Robot, error_size: float
) -> None:
    """NLMS: lambda_hat at the sample moves by rate * residual (scaled down below the error floor)."""
    online = OnlineSNAC.from_snac(shipped, learning_rate=0.2)
    critic = online.critic
    x = np.array([0.45, 0.02, 0.15])
    e = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5]) * error_size
    q = robot.solve_position(x, np.full(robot.nq, 0.3))
    online.control_law(q, x, robot.kinematics(q)[1], x + e)
    x_next = x + np.array(
        [0.004, -0.006, 0.001]
    )  # far from x's zone centres? does not matter: eq. 9 uses both
    e_next = (x + e) - x_next
    lam_before = critic.costate(x, e)
    lam_d = e_next + critic.costate(x_next, e_next)
    online.observe(x_next, x + e)
    share = 0.2 * min(1.0, (error_size / DEFAULT_ERROR_FLOOR) ** 2)
    np.testing.assert_allclose(critic.costate(x, e) - lam_before, share * (lam_d - lam_before), rtol=1e-9)


def test_learning_from_exact_transitions_lowers_the_costate_residual(robot: ps.Robot) -> None:
    """On the exact model the online rule is training: the costate residual of eq. (9) falls.

    Measured: 0.247 -> 0.206; the same loop with the residual's sign flipped gives 0.95.
    """
    snac = ps.pretrained("quadratic", robot)
    cost = snac.cost
    starts, targets = held_out_set(robot, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, cost, 60)
    measure = {"epsilon_e": ps.paper.EPSILON_E, "n_max": ps.paper.N_MAX}
    before = held_out_episodes(robot, snac.critic, cost, starts, targets, **measure).residual
    online = OnlineSNAC.from_snac(snac)
    for _ in range(3):
        for q0, x_d in zip(starts, targets):
            q = q0.copy()
            for _ in range(20):
                q = np.clip(q + online.step(q, x_d), robot.lower, robot.upper)
                online.observe(robot.position(q), x_d)
    after = held_out_episodes(robot, online.critic, cost, starts, targets, **measure).residual
    assert after < 0.9 * before


def test_joint_limit_version_keeps_the_safeguard(robot: ps.Robot) -> None:
    online = OnlineSNAC.from_snac(ps.pretrained("joint-limit", robot))
    assert online.safeguard is not None
    assert online.cost.name == "joint-limit"


def test_same_inputs_same_weights(shipped: ps.SNAC, robot: ps.Robot) -> None:
    runs = []
    for _ in range(2):
        online = OnlineSNAC.from_snac(shipped)
        q = start(robot)
        for k in range(10):
            q = q + online.step(q, X_D)
            online.observe(robot.position(q) + 0.001 * np.sin(k), X_D)
        runs.append(online.critic.weights)
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"learning_rate": 0.0}, r"learning_rate must be in \(0, 1\]"),
        ({"learning_rate": 1.5}, r"learning_rate must be in \(0, 1\]"),
        ({"error_floor": -1e-3}, "error_floor must be positive"),
    ],
)
def test_bad_settings_say_what_is_wrong(shipped: ps.SNAC, kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=message):
        OnlineSNAC.from_snac(shipped, **kwargs)


def test_bad_measurements_are_rejected(shipped: ps.SNAC) -> None:
    online = OnlineSNAC.from_snac(shipped)
    with pytest.raises(ps.InvalidInputError, match="measured tip position must be finite"):
        online.observe([np.nan, 0.0, 0.0], X_D)


def symmetric_eigenvalues(W: np.ndarray) -> np.ndarray:
    return np.linalg.eigvalsh(W + np.swapaxes(W, -1, -2))


def test_shipped_critics_are_monotone(robot: ps.Robot) -> None:
    """Every shipped W_i has a positive definite symmetric part, as the Riccati critic of eq. (10)."""
    for name in ("quadratic", "joint-limit"):
        assert symmetric_eigenvalues(ps.pretrained(name, robot).critic.flat_weights).min() > 0.0


def test_an_update_that_breaks_monotonicity_is_refused(shipped: ps.SNAC, robot: ps.Robot) -> None:
    online = OnlineSNAC.from_snac(shipped, learning_rate=1.0)
    x = np.array([0.45, 0.02, 0.15])
    q = robot.solve_position(x, np.full(robot.nq, 0.3))
    e = np.array([0.01, 0.0, 0.0])
    online.control_law(q, x, robot.kinematics(q)[1], x + e)
    before = online.critic.weights.copy()
    # The tip measured far behind, against the error: lambda_d points against e.
    online.observe(x - np.array([2.0, 0.0, 0.0]), x - np.array([2.1, 0.0, 0.0]))
    assert online.rejected == 1 and online.updates == 0
    np.testing.assert_array_equal(online.critic.weights, before)
    assert len(online.residuals) == 1  # the residual is still recorded

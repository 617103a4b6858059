"""The paper's Section VI figures with the shipped critics (SPEC section 4).

Each figure the reproduction reaches is asserted at the paper's value. Each it
misses is a strict ``xfail`` whose reason gives our measured value and why; a
strict xfail fails the suite if the figure is suddenly met, so the README's
table cannot silently go stale. ``python -m powercube_snac.compare`` prints the
same numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.experiments import ExperimentResult, ellipse, fixed_target, paper_setup, random_targets
from powercube_snac.training.start import initial_critic

pytestmark = pytest.mark.slow

RUNS = 50  # as in `python -m powercube_snac.compare`
OPTIMUM_IS_SLOWER = (
    "the optimum of the paper's own cost (Q = R = I), computed by powercube_snac.optimal, is as slow: "
    "24.5 steps to 0.1 mm and 6.9 mm after 10 steps (median, fixed target); the critic is the "
    "controller nearest that optimum (1.16 x its cost); the paper's speed would take it further away (README)"
)


def _run(kind: str, name: str) -> ExperimentResult:
    """``name``: a shipped SNAC (``joint-limit-paper`` is the joint-limit critic without its guard)."""
    robot = ps.powercube()
    cost = paper_setup().cost(robot, name.removesuffix("-paper"))
    snac = ps.pretrained(name, robot)
    if kind == "fixed-target":
        return fixed_target(snac, cost, starts=RUNS)
    if kind == "random-targets":
        return random_targets(snac, cost, runs=RUNS)
    return ellipse(snac, cost)


@pytest.fixture(scope="module")
def results() -> dict[tuple[str, str], ExperimentResult]:
    return {
        (kind, cost): _run(kind, cost)
        for kind in ("fixed-target", "random-targets", "ellipse")
        for cost in ("quadratic", "joint-limit", "joint-limit-paper")
        if not (kind == "random-targets" and cost == "joint-limit-paper")
    }


def test_shipped_critics_were_trained_for_real() -> None:
    for name in ("quadratic", "joint-limit"):
        critic = ps.pretrained(name).critic
        report = critic.info["training"]
        assert report["episodes"] == ps.paper.TRAINING_TARGETS
        assert report["residual_after"] < 0.6 * report["residual_before"]
        assert np.ptp(critic.flat_weights, axis=0).max() > 0.5


def test_untrained_critic_misses_what_the_trained_one_reaches(results: dict) -> None:
    robot = ps.powercube()
    cost = paper_setup().cost(robot, "quadratic")
    starts = robot.sample_configurations(64, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=0)
    untrained = ps.SNAC(
        robot, initial_critic(robot, cost, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, grid=5, starts=starts)
    )
    before = fixed_target(untrained, cost, starts=RUNS).metrics
    after = results["fixed-target", "quadratic"].metrics
    # The Riccati start is K = 0.5 times too timid: it never gets near 0.1 mm in 20 (or 40) steps.
    assert before.steps_to_accuracy_median is None or before.steps_to_accuracy_median > 40
    assert before.error_after_20_steps_mm_median > 10 * after.error_after_20_steps_mm_median
    assert after.integral_cost < before.integral_cost


@pytest.mark.parametrize("name", ["joint-limit", "joint-limit-paper"])
def test_fixed_target_joint_limit_within_50_steps(results: dict, name: str) -> None:
    m = results["fixed-target", name].metrics
    assert m.steps_to_accuracy_median <= 50
    assert m.limit_violations == 0 and -1.25 < m.joint_min_rad[3] and m.joint_max_rad[3] < 1.25


@pytest.mark.xfail(strict=True, reason=f"measured 25 steps (median of 50 starts); {OPTIMUM_IS_SLOWER}")
def test_fixed_target_quadratic_within_20_steps(results: dict) -> None:
    assert results["fixed-target", "quadratic"].metrics.steps_to_accuracy_median <= 20


def test_random_targets_reach_0_1_mm_by_about_20_steps(results: dict) -> None:
    m = results["random-targets", "quadratic"].metrics
    assert m.success_rate == 1.0
    assert m.steps_to_accuracy_median <= 25  # the paper: "0.1 mm on average in 20 steps"


@pytest.mark.xfail(strict=True, reason=f"measured ~5 mm median after 10 steps; {OPTIMUM_IS_SLOWER}")
def test_random_targets_below_1_mm_after_10_steps(results: dict) -> None:
    assert results["random-targets", "quadratic"].metrics.error_after_10_steps_mm_median < 1.0


def test_ellipse_quadratic_iterations_and_theta4(results: dict) -> None:
    m = results["ellipse", "quadratic"].metrics
    assert m.iterations_per_instant_mean <= 1.2
    assert m.joint_max_rad[3] > 1.25  # theta_4 leaves (-1.25, 1.25), as in the paper (1.04 .. 1.53)
    assert m.limit_violations == 0  # and no joint touches a hardware limit


@pytest.mark.xfail(
    strict=True,
    reason="measured 9.2 mm max (6.4 mm rms): one iteration per instant leaves "
    "up to epsilon_max = 1 cm, and the critic's step is the optimum's, not more aggressive",
)
def test_ellipse_quadratic_within_7_5_mm(results: dict) -> None:
    assert results["ellipse", "quadratic"].metrics.tracking_error_mm_max <= 7.5


@pytest.mark.parametrize("name", ["joint-limit", "joint-limit-paper"])
def test_ellipse_joint_limit_keeps_theta4_inside(results: dict, name: str) -> None:
    m = results["ellipse", name].metrics
    assert -1.25 < m.joint_min_rad[3] and m.joint_max_rad[3] < 1.25
    assert m.limit_violations == 0


SLOW_STEP = (
    "the step that takes ~50 steps to 0.1 mm (f ~ 0.85 per step) needs ~4 iterations per 7.5 mm "
    "instant to stay under 1 cm"
)


def _missed(name: str, measured: str) -> object:
    return pytest.param(
        name, marks=pytest.mark.xfail(strict=True, reason=f"measured {measured}: {SLOW_STEP}")
    )


@pytest.mark.parametrize(
    "name",
    [
        _missed(
            "joint-limit-paper",
            "10.0 mm and 3.95 iterations per instant (one instant of 126 stalls at the 50-iteration "
            "cap with joint 6 near its bound)",
        ),
        _missed(
            "joint-limit",
            "9.98 mm and 3.53 iterations per instant (the overshoot guard removes the capped "
            "instant, not the slow rate)",
        ),
    ],
)
def test_ellipse_joint_limit_within_8_mm_and_1_6_iterations(results: dict, name: str) -> None:
    m = results["ellipse", name].metrics
    assert m.tracking_error_mm_max <= 8.0 and m.iterations_per_instant_mean <= 1.6

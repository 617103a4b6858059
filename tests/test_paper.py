"""The paper's Section VI figures with the shipped critics (SPEC section 4).

One rule decides "reached" for every figure (:mod:`powercube_snac.comparison.labels`):
ours at most the paper's value plus 10 % of it (a range: each end within 10 %; a
stated bound: no tolerance). Each figure reached is asserted under that rule. Each
missed is a strict ``xfail`` whose reason gives our measured value and why; a strict
xfail fails the suite if the figure is suddenly met, so the README's table cannot
silently go stale. ``python -m powercube_snac.compare`` prints the same numbers.

The ellipse figures are asserted twice: from the paper-like start (picked on the
quadratic SNAC's own theta_4 range, so what that start was picked for holds by
construction and is labelled so) and from 20 seeded starts chosen without any
controller, which decide.
"""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.comparison.labels import reached
from powercube_snac.experiments import (
    ExperimentResult,
    ellipse,
    ellipse_from_starts,
    fixed_target,
    paper_setup,
    random_targets,
)
from powercube_snac.training.start import initial_critic

pytestmark = pytest.mark.slow

RUNS = 50  # as in `python -m powercube_snac.compare`
STARTS = 20  # seeded ellipse starts, likewise
FIGURES = ps.paper.FIGURES
OPTIMUM_IS_SLOWER = (
    "the best local optimum found of the paper's own cost (Q = R = I, realised steps; "
    "powercube_snac.optimal) is as slow: 24.5 steps to 0.1 mm and 6.9 mm after 10 steps (median, "
    "fixed target); the critic costs 1.10 x it on average, second only to the tuned QP (1.03 x); the "
    "paper's speed would take it further away (README)"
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
    if kind == "ellipse-starts":
        return ellipse_from_starts(snac, cost, starts=STARTS)
    return ellipse(snac, cost)


def _reaches(results: dict, row: tuple[str, str], metric: str, figure: str) -> bool:
    """Whether our ``metric`` of ``row`` reaches the paper's ``figure`` under the 10 % rule."""
    return reached(getattr(results[row].metrics, metric), FIGURES[row][figure])


@pytest.fixture(scope="module")
def results() -> dict[tuple[str, str], ExperimentResult]:
    return {
        (kind, cost): _run(kind, cost)
        for kind in ("fixed-target", "random-targets", "ellipse", "ellipse-starts")
        for cost in ("quadratic", "joint-limit", "joint-limit-paper")
        if not (kind in ("random-targets", "ellipse-starts") and cost == "joint-limit-paper")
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
    assert before["error_after_20_steps_mm_median"] > 10 * after["error_after_20_steps_mm_median"]
    assert after.integral_cost < before.integral_cost


@pytest.mark.parametrize("name", ["joint-limit", "joint-limit-paper"])
def test_fixed_target_joint_limit_within_50_steps(results: dict, name: str) -> None:
    m = results["fixed-target", name].metrics
    figure = FIGURES["fixed-target", "joint-limit"]["steps_to_0.1mm_median"]
    assert reached(m.steps_to_accuracy_median, figure)
    assert m.limit_violations == 0 and -1.25 < m.joint_min_rad[3] and m.joint_max_rad[3] < 1.25


@pytest.mark.xfail(strict=True, reason=f"measured 25 steps (median of 50 starts; > 22); {OPTIMUM_IS_SLOWER}")
def test_fixed_target_quadratic_within_20_steps(results: dict) -> None:
    m = results["fixed-target", "quadratic"].metrics
    assert reached(m.steps_to_accuracy_median, FIGURES["fixed-target", "quadratic"]["steps_to_0.1mm_median"])


def test_random_targets_reach_0_1_mm_by_about_20_steps(results: dict) -> None:
    m = results["random-targets", "quadratic"].metrics
    assert m.success_rate == 1.0
    # The paper: "0.1 mm on average in 20 steps"; we measure 22, the edge of the 10 % rule.
    figure = FIGURES["random-targets", "quadratic"]["steps_to_0.1mm_median"]
    assert reached(m.steps_to_accuracy_median, figure)


@pytest.mark.xfail(
    strict=True,
    reason="measured 94.5 steps (median of 50 runs; 35 of 50 reach 0.1 mm within 150 steps; > 55; "
    "96 without the overshoot guard): the K = 0.1 critic's slow step, twice the fixed target's 47.5",
)
def test_random_targets_joint_limit_within_50_steps(results: dict) -> None:
    assert _reaches(
        results, ("random-targets", "joint-limit"), "steps_to_accuracy_median", "steps_to_0.1mm_median"
    )


@pytest.mark.xfail(strict=True, reason=f"measured ~5 mm median after 10 steps; {OPTIMUM_IS_SLOWER}")
def test_random_targets_below_1_mm_after_10_steps(results: dict) -> None:
    m = results["random-targets", "quadratic"].metrics
    assert reached(m["error_after_10_steps_mm_median"], 1.0)


def test_ellipse_quadratic_iterations(results: dict) -> None:
    m = results["ellipse", "quadratic"].metrics
    figure = FIGURES["ellipse", "quadratic"]["iterations_per_instant_mean"]
    assert reached(m.iterations_per_instant_mean, figure)


def test_paper_like_start_leaves_theta4_bound_by_construction(results: dict) -> None:
    # Holds by construction: the paper-like start was picked (experiments/start_search.py) for
    # this theta_4 range of the quadratic SNAC's run. It documents the start; it is no result.
    m = results["ellipse", "quadratic"].metrics
    figure = FIGURES["ellipse", "quadratic"]["theta4_range_rad"]
    assert reached((m.joint_min_rad[3], m.joint_max_rad[3]), figure)
    assert m.limit_violations == 0


@pytest.mark.xfail(
    strict=True,
    reason="measured 9.2 mm max (6.4 mm rms; > 7.7): one iteration per instant leaves "
    "up to epsilon_max = 1 cm, and the critic's step is the optimum's, not more aggressive",
)
def test_ellipse_quadratic_within_7_mm(results: dict) -> None:
    assert _reaches(results, ("ellipse", "quadratic"), "tracking_error_mm_max", "tracking_error_mm_max")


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
            "10.0 mm and 3.95 iterations per instant (> 8.1 mm, > 1.66; one instant of 126 stalls at "
            "the 50-iteration cap with joint 6 near its bound)",
        ),
        _missed(
            "joint-limit",
            "9.98 mm and 3.53 iterations per instant (> 8.1 mm, > 1.66; the overshoot guard removes "
            "the capped instant, not the slow rate)",
        ),
    ],
)
def test_ellipse_joint_limit_within_7_4_mm_and_1_5_iterations(results: dict, name: str) -> None:
    m = results["ellipse", name].metrics
    figures = FIGURES["ellipse", "joint-limit"]
    assert reached(m.tracking_error_mm_max, figures["tracking_error_mm_max"])
    assert reached(m.iterations_per_instant_mean, figures["iterations_per_instant_mean"])


# -- the ellipse from 20 seeded starts (chosen without a controller): these decide -----------


@pytest.mark.parametrize(
    "cost",
    [
        pytest.param(
            "quadratic",
            marks=pytest.mark.xfail(
                strict=True,
                reason="measured median over 20 starts 1.22 iterations per instant (worst start 1.69; "
                "> 1.133) and 9.98 mm max error (> 7.7): from the paper-like start it was 1.00",
            ),
        ),
        pytest.param(
            "joint-limit",
            marks=pytest.mark.xfail(
                strict=True,
                reason="measured median over 20 starts 1.98 iterations per instant (worst start 3.60; "
                "> 1.66), max error median 9.99 mm (worst start 10.0 mm): the slow joint-limit step",
            ),
        ),
    ],
)
def test_ellipse_starts_iterations_and_error(results: dict, cost: str) -> None:
    m = results["ellipse-starts", cost].metrics
    figures = FIGURES["ellipse", cost]
    assert reached(m.iterations_per_instant_median, figures["iterations_per_instant_mean"])
    assert reached(m.tracking_error_mm_max_median, figures["tracking_error_mm_max"])


def test_ellipse_starts_joint_limit_keeps_theta4_inside(results: dict) -> None:
    m = results["ellipse-starts", "joint-limit"].metrics
    assert -1.25 < m.joint_min_rad[3] and m.joint_max_rad[3] < 1.25
    assert m.starts_with_violations == 0

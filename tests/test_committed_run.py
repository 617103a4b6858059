"""The paper's figures in the committed run whose tables the docs and the README show.

``docs/results/compare-position.json`` is written by ``python -m powercube_snac.compare
--json docs/results/compare-position.json``; the docs' tables and the README's headline
table are generated from it. Here each of the paper's figures in it is decided by the one
rule (:mod:`powercube_snac.comparison.labels`) and must come out as
``tests/test_paper.py`` asserts it on a fresh run: reached where that test asserts the
figure, missed where it is a strict ``xfail``. A rerun that changes a verdict, or a new
figure without a verdict here, fails this test until the docs are regenerated and this
table is updated with them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import powercube_snac as ps
from powercube_snac.comparison.labels import reached
from powercube_snac.comparison.markdown import load_compare_json, paper_figures_of

RUN = load_compare_json(Path(__file__).resolve().parents[1] / "docs" / "results" / "compare-position.json")
THETA4 = ps.paper_setup().watched_joint
#: (experiment, cost, figure) -> reached? As tests/test_paper.py (and test_stereo_ellipse.py) decide it.
VERDICTS = {
    ("fixed-target", "quadratic", "steps_to_0.1mm_median"): False,
    ("fixed-target", "joint-limit", "steps_to_0.1mm_median"): True,
    ("random-targets", "quadratic", "steps_to_0.1mm_median"): True,
    ("random-targets", "quadratic", "error_after_10_steps_mm_median"): False,
    ("random-targets", "joint-limit", "steps_to_0.1mm_median"): False,
    ("ellipse", "quadratic", "tracking_error_mm_max"): False,
    ("ellipse", "quadratic", "iterations_per_instant_mean"): True,
    ("ellipse", "quadratic", "theta4_range_rad"): True,  # by construction: the start was picked for it
    ("ellipse", "joint-limit", "tracking_error_mm_max"): False,
    ("ellipse", "joint-limit", "iterations_per_instant_mean"): False,
    ("stereo-ellipse", "quadratic", "tracking_error_mm_max"): False,
    ("stereo-ellipse", "joint-limit", "tracking_error_mm_max"): True,
}


def _row(experiment: str, cost: str, controller: str = "snac") -> dict:
    (row,) = [
        r
        for r in RUN["results"]
        if (r["experiment"], r["cost"], r["controller"]) == (experiment, cost, controller)
    ]
    return row["metrics"]


def _ours(experiment: str, cost: str, figure: str) -> object:
    metrics = _row(experiment, cost)
    if figure == "theta4_range_rad":
        return (metrics["joint_min_rad"][THETA4.joint], metrics["joint_max_rad"][THETA4.joint])
    return metrics[figure]


def test_every_figure_of_the_run_has_its_verdict_here() -> None:
    figures = {(e, c, f) for (e, c), found in paper_figures_of(RUN).items() for f in found}
    assert figures == set(VERDICTS)


@pytest.mark.parametrize(("key", "verdict"), VERDICTS.items(), ids=["/".join(key) for key in VERDICTS])
def test_the_papers_figure_in_the_committed_run(key: tuple[str, str, str], verdict: bool) -> None:
    experiment, cost, figure = key
    paper = paper_figures_of(RUN)[experiment, cost][figure]
    assert reached(_ours(experiment, cost, figure), paper) is verdict


@pytest.mark.parametrize("experiment", ["fixed-target", "ellipse", "ellipse-starts"])
@pytest.mark.parametrize("controller", ["snac", "snac-paper"])
def test_the_joint_limit_snac_keeps_theta4_inside_its_bound(experiment: str, controller: str) -> None:
    metrics = _row(experiment, "joint-limit", controller)
    low, high = metrics["joint_min_rad"][THETA4.joint], metrics["joint_max_rad"][THETA4.joint]
    assert -THETA4.bound < low and high < THETA4.bound and metrics["limit_violations"] == 0

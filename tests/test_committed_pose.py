"""The figures docs/pose.md, docs/your-arm.md and the README read off the committed pose and arm runs.

``docs/results/compare-pose-ARM[-seed2].json`` and ``compare-position-ARM-500k.json`` are written by
the commands on those pages; their tables are generated from them when the docs are built. The
pages quote the SNAC's median cost / optimum, its reach against the optimum's and the one row
below it: this test recomputes them, so a rerun that moves one fails here until the pages say the
new figure.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from powercube_snac.comparison.markdown import load_compare_json

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
ARMS = ("powercube", "panda", "xarm7", "tiago")


def _rows(name: str) -> dict[tuple[str, str, str], dict]:
    """(cost, controller, settings) -> metrics of one committed run's only experiment."""
    run = load_compare_json(RESULTS / f"compare-{name}.json")
    return {(r["cost"], r["controller"], r.get("settings") or "-"): r["metrics"] for r in run["results"]}


def _median(metrics: dict) -> float | None:
    return metrics.get("cost_ratio_to_optimal_median")


def _reached(metrics: dict) -> int:
    return round(metrics["success_rate"] * metrics["runs"])


@pytest.mark.parametrize(
    ("run", "quadratic", "joint_limit", "reach", "optimum_reach"),
    [
        ("pose-powercube", 1.034, 1.058, (17, 11), (17, 9)),
        ("pose-panda", 1.094, 1.077, (15, 13), (14, 12)),
        ("pose-xarm7", 1.121, 1.137, (14, 14), (15, 12)),
        ("pose-tiago", 1.030, 1.049, (17, 16), (17, 12)),
        ("pose-powercube-seed2", 1.057, 1.086, (16, 11), (16, 10)),
        ("pose-panda-seed2", 1.118, 1.093, (9, 11), (11, 10)),
        ("pose-xarm7-seed2", 1.075, 1.085, (15, 15), (16, 13)),
    ],
)
def test_the_pose_snac_figures_the_pages_quote(
    run: str,
    quadratic: float,
    joint_limit: float,
    reach: tuple[int, int],
    optimum_reach: tuple[int, int],
) -> None:
    rows = _rows(run)
    for cost, quoted, reached, optimum in zip(
        ("quadratic", "joint-limit"), (quadratic, joint_limit), reach, optimum_reach
    ):
        snac = rows[cost, "snac", "paper"]
        assert round(_median(snac), 3) == quoted
        assert _reached(snac) == reached
        assert _reached(rows[cost, "optimal", "-"]) == optimum
    # No step of the joint-limit SNAC at a bound.
    assert rows["joint-limit", "snac", "paper"]["limit_violations"] == 0


def test_only_the_tuned_qp_on_the_xarm7_is_below_the_quadratic_pose_snac() -> None:
    """Over the seven committed pose runs, tuned rows included (the pages: "the one row below it")."""
    below = []
    for run in [f"pose-{arm}" for arm in ARMS] + [f"pose-{arm}-seed2" for arm in ARMS[:3]]:
        rows = _rows(run)
        snac = _median(rows["quadratic", "snac", "paper"])
        for (cost, controller, settings), metrics in rows.items():
            ratio = _median(metrics)
            if (
                cost == "quadratic"
                and controller not in ("snac", "optimal")
                and ratio is not None
                and ratio < snac
            ):
                below.append((run, controller, settings, round(ratio, 3)))
    assert below == [("pose-xarm7", "qp", "tuned", 1.114)]


def test_the_joint_limit_pose_snac_is_below_every_limit_aware_row() -> None:
    limit_aware = ("nullspace-gradient", "weighted-least-norm", "qp", "pink", "mink")
    for run in [f"pose-{arm}" for arm in ARMS]:
        rows = _rows(run)
        snac = _median(rows["joint-limit", "snac", "paper"])
        others = [_median(m) for (c, n, _), m in rows.items() if c == "joint-limit" and n in limit_aware]
        assert min(r for r in others if r is not None) >= 1.61 > snac


@pytest.mark.parametrize(
    ("arm", "quoted", "nearer"),
    [
        ("panda", 1.140, {"damped-least-squares": 1.070, "qp": 1.103, "minimum-norm": 1.125}),
        (
            "xarm7",
            1.287,
            {
                "damped-least-squares": 1.032,
                "qp": 1.049,
                "minimum-norm": 1.156,
                "nullspace-gradient": 1.160,
                "weighted-least-norm": 1.244,
            },
        ),
    ],
)
def test_the_position_critics_at_the_shipped_budget(
    arm: str, quoted: float, nearer: dict[str, float]
) -> None:
    """docs/your-arm.md: SNAC's median, and exactly the tuned baselines nearer the optimum than it."""
    rows = _rows(f"position-{arm}-500k")
    snac = _median(rows["quadratic", "snac", "paper"])
    assert round(snac, 3) == quoted
    below = {
        (n, kind): round(_median(m), 3)
        for (_, n, kind), m in rows.items()
        if n != "optimal" and _median(m) < snac
    }
    assert below == {(n, "tuned"): ratio for n, ratio in nearer.items()}

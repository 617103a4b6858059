"""The ratios docs/speed.md and docs/results.md read off the committed benchmark run.

``docs/results/benchmark-steps.json`` is a ``--benchmark-json`` file compacted by
``bench-report FILE --compact OUT``; its tables are generated when the docs are built.
The pages quote the within-tier full-step ratios of Tables III and IV and how many
compiled steps are within 3 x the bare kinematics: this test recomputes them from the
file, so a new run that moves one fails here until the pages say the new figure.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from powercube_snac.commands import bench_report

ROWS, META = bench_report.load(
    Path(__file__).resolve().parents[1] / "docs" / "results" / "benchmark-steps.json"
)


def _step(group: str, method: str, tier: str) -> float:
    (row,) = [r for r in ROWS if (r.group, r.method, r.tier, r.way) == (group, method, tier, "step")]
    return row.median_us


@pytest.mark.parametrize(
    ("group", "reference", "tier", "quoted"),
    [
        ("table3-minimum-norm", "minimum-norm-svd", "numpy", 0.85),
        ("table3-minimum-norm", "minimum-norm-cholesky", "numpy", 1.23),
        ("table3-minimum-norm", "minimum-norm-svd", "compiled", 1.04),
        ("table3-minimum-norm", "minimum-norm-cholesky", "compiled", 1.06),
        ("table4-joint-limit", "nullspace-gradient-svd", "numpy", 0.81),
        ("table4-joint-limit", "nullspace-gradient-cholesky", "numpy", 0.95),
        ("table4-joint-limit", "nullspace-gradient-svd", "compiled", 1.01),
        ("table4-joint-limit", "nullspace-gradient-cholesky", "compiled", 1.22),
    ],
)
def test_the_quoted_full_step_ratios(group: str, reference: str, tier: str, quoted: float) -> None:
    ratio = _step(group, "snac", tier) / _step(group, reference, tier)
    assert round(ratio, 2) == quoted
    paper = bench_report.TIER_REFERENCES[group][1]
    assert ratio > paper  # missed: no within-tier ratio reaches the paper's


def test_the_steps_within_three_times_the_bare_kinematics() -> None:
    position = bench_report.kinematics_median(ROWS)
    pose = bench_report.kinematics_median(ROWS, bench_report.POSE_KINEMATICS)
    assert position is not None and pose is not None
    compiled = [r for r in ROWS if r.tier == "compiled" and r.way == "step"]
    within_position = [r.median_us / position <= 3 for r in compiled if r.group != bench_report.POSE]
    within_pose = [r.median_us / pose <= 3 for r in compiled if r.group == bench_report.POSE]
    assert (sum(within_position), len(within_position)) == (9, 9)
    assert (sum(within_pose), len(within_pose)) == (7, 9)
    assert META["commit_info"]["id"].startswith("cb8f74d")

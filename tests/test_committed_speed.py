"""The ratios docs/speed.md and docs/results.md read off the committed benchmark run.

``docs/results/benchmark-steps.json`` is a ``--benchmark-json`` file compacted by
``bench-report FILE --compact OUT``; its tables are generated when the docs are built.
The pages quote the within-tier full-step ratios of Tables III and IV and how many
compiled steps are within 3 x the bare kinematics: this test recomputes them from the
file, so a new run that moves one fails here until the pages say the new figure.
"""

from __future__ import annotations

import json
import statistics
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
        ("table3-minimum-norm", "minimum-norm-svd", "numpy", 0.95),
        ("table3-minimum-norm", "minimum-norm-cholesky", "numpy", 0.79),
        ("table3-minimum-norm", "minimum-norm-svd", "compiled", 0.57),
        ("table3-minimum-norm", "minimum-norm-cholesky", "compiled", 0.91),
        ("table4-joint-limit", "nullspace-gradient-svd", "numpy", 1.03),
        ("table4-joint-limit", "nullspace-gradient-cholesky", "numpy", 1.15),
        ("table4-joint-limit", "nullspace-gradient-svd", "compiled", 0.90),
        ("table4-joint-limit", "nullspace-gradient-cholesky", "compiled", 0.77),
    ],
)
def test_the_quoted_full_step_ratios(group: str, reference: str, tier: str, quoted: float) -> None:
    ratio = _step(group, "snac", tier) / _step(group, reference, tier)
    assert round(ratio, 2) == quoted
    paper = bench_report.TIER_REFERENCES[group][1]
    # The pages: only the compiled quadratic step against the Jacobi-SVD minimum norm reaches the paper's.
    reached = (group, reference, tier) == ("table3-minimum-norm", "minimum-norm-svd", "compiled")
    assert (ratio <= paper) is reached


def test_the_first_run_agrees_on_what_reaches_the_paper_and_on_the_pose_steps_over_three_times() -> None:
    """docs/speed.md: the first of the two runs: the same ratio reaches the paper's (0.61), and the same
    two pose steps (and the nullspace gradient) are over 3 x the bare 6-D kinematics."""
    first, _ = bench_report.load(EXTRA_FILE.parent / "benchmark-steps-first.json")

    def step(method: str, group: str = "table3-minimum-norm") -> float:
        (row,) = [
            r for r in first if (r.group, r.method, r.tier, r.way) == (group, method, "compiled", "step")
        ]
        return row.median_us

    assert round(step("snac") / step("minimum-norm-svd"), 2) == 0.61
    pose = bench_report.kinematics_median(first, bench_report.POSE_KINEMATICS)
    assert pose is not None
    over = {
        r.method
        for r in first
        if r.group == bench_report.POSE
        and r.tier == "compiled"
        and r.way == "step"
        and r.median_us / pose > 3
    }
    assert over == {"weighted-least-norm-svd", "snac-rpc-joint-limit", "nullspace-gradient-svd"}


def test_the_steps_within_three_times_the_bare_kinematics() -> None:
    position = bench_report.kinematics_median(ROWS)
    pose = bench_report.kinematics_median(ROWS, bench_report.POSE_KINEMATICS)
    assert position is not None and pose is not None
    compiled = [r for r in ROWS if r.tier == "compiled" and r.way == "step"]
    within_position = [r.median_us / position <= 3 for r in compiled if r.group != bench_report.POSE]
    within_pose = [r.median_us / pose <= 3 for r in compiled if r.group == bench_report.POSE]
    assert (sum(within_position), len(within_position)) == (9, 9)
    assert (sum(within_pose), len(within_pose)) == (7, 9)
    assert META["commit_info"]["id"].startswith("323bff3")


EXTRA_FILE = Path(__file__).resolve().parents[1] / "docs" / "results" / "benchmark-extra.json"
EXTRA, _ = bench_report.load(EXTRA_FILE)


def test_the_compiled_snac_law_grows_by_the_smaller_factor_and_the_numpy_minima_are_flat() -> None:
    """docs/speed.md: compiled, SNAC's law grows less from 7 to 100 joints than the SVD pseudoinverse's;
    in numpy the fastest call of SNAC's law is within 10 % at every size (the medians are noise)."""
    law = {(r.method, r.extra["dof"]): r.median_us for r in EXTRA if r.group == "dof-scaling"}
    growth = {m: law[(m, 100)] / law[(m, 7)] for m in ("snac-compiled", "pinv-compiled")}
    assert growth["snac-compiled"] < growth["pinv-compiled"]
    slope = {m: (law[(m, 100)] - law[(m, 7)]) / 93 for m in ("snac-compiled", "pinv-compiled")}
    assert slope["snac-compiled"] < slope["pinv-compiled"]
    document = json.loads(EXTRA_FILE.read_text(encoding="utf-8"))
    fastest = [b["stats"]["min"] for b in document["benchmarks"] if b["name"].endswith("-snac-numpy]")]
    assert len(fastest) == 5 and max(fastest) < 1.1 * min(fastest)


def test_the_clearance_cost_trains_slower_and_every_scene_step_costs_more() -> None:
    """docs/obstacles.md: a scene makes every clearance-aware step dearer, and the training with it."""
    training = {r.method: r.median_us for r in EXTRA if r.group == "clearance-training"}
    assert training["train-clearance"] > training["train-joint-limit"]
    steps = {(r.method, r.extra["scene"]): r.median_us for r in EXTRA if r.group == "clearance-steps"}
    methods = {method for method, _ in steps}
    assert len(methods) >= 4
    assert all(steps[(m, "scene")] > steps[(m, "scene-free")] for m in methods)


@pytest.mark.parametrize(("run", "clears"), [("benchmark-engine", True), ("benchmark-engine-rerun", False)])
def test_the_engine_speedups_the_benchmark_page_reads(run: str, clears: bool) -> None:
    """docs/benchmark.md: the first run's 2-worker speedups clear 1.7 in both benchmarks; the rerun's not."""
    rows, _ = bench_report.load(EXTRA_FILE.parent / f"{run}.json")
    speedups = [r.extra["speedup_vs_1_worker"] for r in rows if "speedup_vs_1_worker" in r.extra]
    assert len(speedups) == 2
    assert all(s >= 1.7 for s in speedups) is clears
    assert any(s >= 1.7 for s in speedups) is clears


def _pair_speedups(runs: list[str]) -> dict[str, list[float]]:
    """Every pair's speedup by benchmark group, over the committed runs ``runs``."""
    speedups: dict[str, list[float]] = {}
    for run in runs:
        rows, _ = bench_report.load(EXTRA_FILE.parent / f"{run}.json")
        for r in rows:
            if "speedup_vs_1_worker" in r.extra:
                speedups.setdefault(r.group, []).append(r.extra["speedup_vs_1_worker"])
    return speedups


THROUGHPUT_RUNS = [f"benchmark-throughput-{i}" for i in (1, 2, 3)]


def test_the_throughput_pairs_the_benchmark_page_reads() -> None:
    """docs/benchmark.md: over the 15 pairs, the engine 1.64, the sweep and the plain pool of the
    same blocks 1.44, pure arithmetic 1.69; the engine's median clears 1.7 in the first run only."""
    pairs = _pair_speedups(THROUGHPUT_RUNS)
    pooled = {group: statistics.median(s) for group, s in pairs.items()}
    assert {group: len(s) for group, s in pairs.items()} == dict.fromkeys(
        ["engine", "benchmark-sweep", "process-pool", "process-pool-spin"], 15
    )
    assert {group: round(m, 2) for group, m in pooled.items()} == {
        "engine": 1.64,
        "benchmark-sweep": 1.44,
        "process-pool": 1.44,
        "process-pool-spin": 1.69,
    }
    assert pooled["engine"] >= pooled["process-pool"]  # the engine loses nothing to a bare pool
    assert max(pooled.values()) < 1.7  # not even bare arithmetic reaches 1.7 x on this machine
    engine = [statistics.median(_pair_speedups([run])["engine"]) for run in THROUGHPUT_RUNS]
    assert [round(m, 2) for m in engine] == [1.80, 1.58, 1.61]

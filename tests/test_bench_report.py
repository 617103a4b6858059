"""bench_report: the README tables from a (synthetic) pytest-benchmark JSON file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import powercube_snac as ps
from powercube_snac.commands import bench_report


def entry(group: str, method: str, way: str, median_us: float, **extra: object) -> dict[str, object]:
    return {
        "group": group,
        "name": f"test_{group}[{method}-{way}]",
        "params": {"method": method, "way": way},
        "extra_info": {"method": method, "way": way, **extra},
        "stats": {
            "median": median_us * 1e-6,
            "mean": 1.1 * median_us * 1e-6,
            "stddev": 0.2e-6,
            "rounds": 12600,
        },
    }


@pytest.fixture()
def run_file(tmp_path: Path) -> Path:
    benchmarks = [
        entry("table3-minimum-norm", "snac", "law", 0.4),
        entry("table3-minimum-norm", "minimum_norm", "law", 8.0),
        entry("table3-minimum-norm", "snac", "step", 4.0),
        entry("table3-minimum-norm", "minimum_norm", "step", 12.0),
        entry("table3-minimum-norm", "qp", "step", 600.0),
        entry("table4-joint-limit", "snac", "step", 5.0),
        entry("table4-joint-limit", "nullspace_gradient", "step", 20.0),
        entry("dof-scaling", "snac", "law", 0.4, dof=7),
        entry("dof-scaling", "snac", "law", 0.5, dof=100),
        entry("dof-scaling", "pinv", "law", 7.0, dof=7),
        entry("dof-scaling", "pinv", "law", 14.0, dof=100),
        entry("training", "snac", "training", 2e6, cost="quadratic", targets=2000, targets_per_s=1000.0),
    ]
    meta = {
        "machine_info": {"python_version": "3.11.7", "cpu": {"brand_raw": "Test CPU", "count": 2}},
        "commit_info": {"id": "0123456789abcdef", "dirty": True},
        "datetime": "2026-01-01T00:00:00",
    }
    path = tmp_path / "run.json"
    path.write_text(json.dumps({"benchmarks": benchmarks, **meta}))
    return path


def test_untiered_files_keep_the_old_tables(run_file: Path) -> None:
    rows, meta = bench_report.load(run_file)
    text = bench_report.render(rows, meta)
    assert text.startswith(
        "Machine: Test CPU, 2 cores; Python 3.11.7; 2026-01-01T00:00:00; commit 0123456789 (dirty)"
    )
    assert "| snac | law | 0.40 | 0.44 | 0.20 | 12600 |" in text
    assert "| qp | step | 600 | 660 | 0.20 | 12600 |" in text
    paper3 = ps.paper.TABLE_III_US["snac"] / ps.paper.TABLE_III_US["pinv"]
    assert f"| snac / minimum_norm | law | 0.050 | 0.050 | {paper3:.3f} |" in text
    assert f"| snac / minimum_norm | step | 0.333 | 0.333 | {paper3:.3f} |" in text
    assert "| snac / nullspace_gradient | step | 0.250 | 0.250 | 0.751 |" in text
    assert "| growth 7 -> 100 | x1.250 | x2.000 |" in text
    assert "| ns per extra joint | 1.1 | 75.3 |" in text
    assert "| quadratic | 2000 | 2.00 | 1000 | 12600 |" in text


@pytest.fixture()
def tiered_file(tmp_path: Path) -> Path:
    t3, t4 = "table3-minimum-norm", "table4-joint-limit"
    benchmarks = [entry("kinematics", "pinocchio-fk-jacobian", "kinematics", 1.0, tier="pinocchio")]
    for tier, scale in (("numpy", 10.0), ("compiled", 1.0)):
        for method, law, step in (
            ("snac", 0.4, 2.0),
            ("minimum-norm-svd", 0.8, 2.5),
            ("minimum-norm-cholesky", 0.2, 4.0),
        ):
            benchmarks += [
                entry(t3, method, "law", scale * law, tier=tier),
                entry(t3, method, "step", scale * step, tier=tier),
            ]
        benchmarks += [
            entry(t4, "snac", "step", scale * 3.0, tier=tier),
            entry(t4, "nullspace-gradient-svd", "step", scale * 2.0, tier=tier),
        ]
    benchmarks.append(entry(t3, "qp", "step", 600.0, tier="qp"))
    path = tmp_path / "tiered.json"
    path.write_text(json.dumps({"benchmarks": benchmarks}))
    return path


def test_tier_tables_within_and_cross_tier_ratios(tiered_file: Path) -> None:
    rows, meta = bench_report.load(tiered_file)
    assert {r.tier for r in rows} == {"pinocchio", "numpy", "compiled", "qp"}
    text = bench_report.render(rows, meta)
    table3 = text.split("### table3-minimum-norm")[1].split("### table4")[0]
    assert table3.index("numpy tier:") < table3.index("compiled tier:") < table3.index("qp tier:")
    # Per tier: law and step medians and means, and the step over the bare kinematics (1 us).
    assert "| snac | 4.00 | 20.00 | 4.40 | 22.00 | 20.00 |" in table3
    assert "| snac | 0.40 | 2.00 | 0.44 | 2.20 | 2.00 |" in table3
    assert "| qp |  | 600 |  | 660 | 600.00 |" in table3
    paper3 = ps.paper.TABLE_III_US["snac"] / ps.paper.TABLE_III_US["pinv"]
    # Within a tier, against both pseudoinverse variants; equal in both tiers by construction here.
    for tier in ("numpy", "compiled"):
        assert f"| {tier} | snac / minimum-norm-svd | law | 0.500 | 0.500 | {paper3:.3f} |" in table3
        assert f"| {tier} | snac / minimum-norm-svd | step | 0.800 | 0.800 | {paper3:.3f} |" in table3
        assert f"| {tier} | snac / minimum-norm-cholesky | law | 2.000 | 2.000 | {paper3:.3f} |" in table3
        assert f"| {tier} | snac / minimum-norm-cholesky | step | 0.500 | 0.500 | {paper3:.3f} |" in table3
    # Cross-tier ratios only under their own label.
    assert "Cross-tier ratios (different implementation tiers):" in table3
    assert "| cross-tier: snac (compiled) / minimum-norm-svd (numpy) | step | 0.080 | 0.080 |" in table3
    assert "| cross-tier: snac (numpy) / minimum-norm-cholesky (compiled) | step | 5.000 | 5.000 |" in table3
    assert "| compiled | snac / nullspace-gradient-svd | step | 1.500 | 1.500 | 0.751 |" in text
    goal = text.split("### full step against the bare kinematics")[1]
    assert "Bare Pinocchio FK + Jacobian (`robot.kinematics(q, check=False)`): 1.00 us median." in goal
    assert "| table3-minimum-norm | snac | 2.00 | 2.00 | yes |" in goal
    assert "| table3-minimum-norm | minimum-norm-cholesky | 4.00 | 4.00 | no |" in goal
    assert "numpy" not in goal  # the goal is the compiled tier's


def test_main_prints_the_report(run_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert bench_report.main([str(run_file)]) == 0
    assert "### dof-scaling" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "cannot read it"),
        ("{not json", "not JSON"),
        ('{"results": []}', "no 'benchmarks' list; write it with --benchmark-json"),
        ('{"benchmarks": [{"name": "x", "stats": {}}]}', "benchmark 'x' lacks stats"),
    ],
)
def test_bad_files(
    tmp_path: Path, content: str | None, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(ps.BenchmarkFileError, match=message):
        bench_report.load(path)
    assert bench_report.main([str(path)]) == 2
    assert message in capsys.readouterr().err


def test_pose_steps_over_the_bare_6d_kinematics(tmp_path: Path) -> None:
    benchmarks = [
        entry("kinematics", "pinocchio-fk-jacobian", "kinematics", 1.0, tier="pinocchio"),
        entry("pose-kinematics", "pinocchio-frame-jacobian-placement", "kinematics", 2.0, tier="pinocchio"),
        entry("pose", "snac", "step", 5.0, tier="compiled"),
        entry("pose", "minimum-norm-svd", "step", 7.0, tier="compiled"),
        entry("pose", "minimum-norm-svd", "step", 140.0, tier="numpy"),
        entry("pose", "pink", "step", 300.0, tier="qp"),
    ]
    path = tmp_path / "pose.json"
    path.write_text(json.dumps({"benchmarks": benchmarks}))
    text = bench_report.render(*bench_report.load(path))
    pose = text.split("### pose\n")[1].split("### pose step against")[0]
    assert pose.index("numpy tier:") < pose.index("compiled tier:") < pose.index("qp tier:")
    assert "| minimum-norm-svd |  | 140 |  | 154 | 70.00 |" in pose  # over the 6-D kinematics (2 us)
    assert "| pink |  | 300 |  | 330 | 150.00 |" in pose
    goal = text.split("### pose step against the bare 6-D kinematics")[1]
    assert "Bare Pinocchio 6-D kinematics (`computeFrameJacobian`, `updateFramePlacement`): 2.00 us" in goal
    assert "| pose | snac | 5.00 | 2.50 | yes |" in goal
    assert "| pose | minimum-norm-svd | 7.00 | 3.50 | no |" in goal
    assert "numpy" not in goal and "pose-kinematics" not in text  # the yardstick has no table of its own


def test_compact_drops_the_rounds_and_keeps_the_report(
    run_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    document = json.loads(run_file.read_text())
    for entry_ in document["benchmarks"]:
        entry_["stats"]["data"] = [1e-6] * 1000
    run_file.write_text(json.dumps(document))
    compact = tmp_path / "compact.json"
    assert bench_report.main([str(run_file), "--compact", str(compact)]) == 0
    printed = capsys.readouterr().out
    kept = json.loads(compact.read_text())
    assert all("data" not in entry_["stats"] for entry_ in kept["benchmarks"])
    assert kept["commit_info"] == document["commit_info"]
    assert len(kept["benchmarks"]) == len(document["benchmarks"])
    assert bench_report.render(*bench_report.load(compact)) == printed
    assert compact.stat().st_size < run_file.stat().st_size / 5


def test_compact_of_a_bad_file_writes_nothing(tmp_path: Path) -> None:
    bad, out = tmp_path / "bad.json", tmp_path / "out.json"
    bad.write_text('{"results": []}')
    assert bench_report.main([str(bad), "--compact", str(out)]) == 2
    with pytest.raises(ps.BenchmarkFileError):
        bench_report.write_compact(bad, out)
    assert not out.exists()


def test_clearance_sections_over_their_own_references(tmp_path: Path) -> None:
    benchmarks = [
        entry("clearance", "pinocchio-fk-jacobian", "reference", 5.0, pairs=0),
        entry("clearance", "powercube-obstacles", "clearance", 40.0, pairs=33),
        entry("clearance-training", "train-joint-limit", "training", 5e6, pairs=0),
        entry("clearance-training", "train-clearance", "training", 21e6, pairs=75),
        entry("clearance-steps", "snac", "step", 20.0, scene="scene-free"),
        entry("clearance-steps", "snac", "step", 1100.0, scene="scene"),
        entry("clearance-steps", "qp", "step", 7000.0, scene="scene-free"),
        entry("clearance-steps", "qp", "step", 14000.0, scene="scene"),
    ]
    path = tmp_path / "scene.json"
    path.write_text(json.dumps({"benchmarks": benchmarks}))
    queries, _ = bench_report.section(path, "clearance")
    assert "| powercube-obstacles | clearance | 33 | 40.00 | 8.0 |" in queries
    training, _ = bench_report.section(path, "clearance-training")
    assert training[2:] == ["| clearance | 21.0 | 4.2 |", "| joint-limit | 5.0 | 1.0 |"]
    steps, _ = bench_report.section(path, "scene-steps")
    assert steps[2:] == ["| snac | 20.00 | 1100 | 55.0 |", "| qp | 7000 | 14000 | 2.0 |"]
    report = bench_report.render(*bench_report.load(path))
    assert "### steps in a scene" in report and "### clearance-steps" not in report


def test_a_section_not_in_the_run_or_unknown_is_refused(run_file: Path) -> None:
    with pytest.raises(ps.BenchmarkFileError, match="section 'scene-steps'"):
        bench_report.section(run_file, "scene-steps")
    with pytest.raises(ps.InvalidInputError, match="the sections are dof-scaling"):
        bench_report.section(run_file, "tables")
    growth, _ = bench_report.section(run_file, "dof-scaling")
    assert growth[0].startswith("| DOF | snac [us]")


def test_the_throughput_section_shows_the_speedup_and_the_load(tmp_path: Path) -> None:
    benchmarks = [
        entry(
            "engine", "engine", "", 4e6, workers=2, jobs=8, load_average_before=0.3, speedup_vs_1_worker=1.9
        ),
        entry("engine", "engine", "", 7.6e6, workers=1, jobs=8, load_average_before=0.2),
    ]
    path = tmp_path / "engine.json"
    path.write_text(json.dumps({"benchmarks": benchmarks}))
    table, _ = bench_report.section(path, "throughput")
    assert table[2:] == ["| engine | 0 | 8 | 7.60 | 4.00 | 1.90 | 0.20 / 0.30 |"]


def test_the_throughput_section_gives_every_pair_its_speedup_and_their_median(tmp_path: Path) -> None:
    rounds = {(0, 1): 6.0, (0, 2): 3.0, (1, 2): 4.0, (1, 1): 6.0, (2, 1): 9.0, (2, 2): 5.0}
    benchmarks = [
        entry("engine", "engine", "", seconds * 1e6, pair=pair, workers=workers, load_average_before=1)
        for (pair, workers), seconds in rounds.items()
    ]
    path = tmp_path / "engine.json"
    path.write_text(json.dumps({"benchmarks": benchmarks}))
    table, _ = bench_report.section(path, "throughput")
    speedups = [line.split(" | ")[5] for line in table[2:]]
    assert speedups == ["2.00", "1.50", "1.80", "**1.80**"]  # each pair's own ratio, then the median

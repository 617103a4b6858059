"""bench_report: the README tables from a (synthetic) pytest-benchmark JSON file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import powercube_snac as ps
from powercube_snac import bench_report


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


def test_tables_ratios_and_growth(run_file: Path) -> None:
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

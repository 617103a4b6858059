"""The examples run (with small budgets; the README quotes the full runs)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.tables import load_tables

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(script: str, *args: str) -> str:
    command = [sys.executable, str(EXAMPLES / script), *args]
    done = subprocess.run(command, capture_output=True, text=True, check=False, timeout=900)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.slow
def test_panda_example(tmp_path: Path) -> None:
    out = run("panda.py", "--targets", "1000", "--runs", "3", "--out", str(tmp_path))
    assert "quadratic: 1000 targets" in out and "joint-limit: 1000 targets" in out
    assert "error after 30 steps:" in out and "robot panda" in out
    for section in ("== fixed-target ==", "== random-targets ==", "== ellipse =="):
        assert section in out
    panda = ps.robots.example_robot("panda")
    assert ps.SNAC.load(tmp_path / "panda-joint-limit.npz", panda).cost.name == "joint-limit"


@pytest.mark.slow
def test_any_robot_example() -> None:
    out = run("any_robot.py", "so101", "--targets", "300", "--runs", "5")
    assert "'robot': 'so101', 'joints': 5" in out and "'median_error_after_30_mm'" in out


def test_quickstart_example() -> None:
    out = run("quickstart.py")
    assert "tip at q = 0: [0.0, 0.0, 1.3236] m, J is 3 x 7" in out
    errors = [float(v) for v in out.split("after 10, 20, 40, 60 steps: ")[1].split("\n")[0].split()]
    assert errors == sorted(errors, reverse=True) and errors[-1] < 0.1


def test_pose_example() -> None:
    out = run("pose.py", "--targets", "2000")
    lines = dict(line.split(": ", 1) for line in out.strip().splitlines())
    start = float(lines["start"].split()[0])
    for name in ("snac after 60 steps", "minimum-norm after 60 steps"):
        position_mm, angle_mrad = (float(v) for v in lines[name].replace(",", "").split()[::2])
        assert position_mm < 0.1 * start and np.isfinite(angle_mrad)


def test_obstacles_example(tmp_path: Path) -> None:
    out = run("obstacles.py", "--configurations", "3", "--json", str(tmp_path / "checks.json"))
    assert "powercube: 12 shapes, 42 self pairs, 86 pairs in the scene" in out
    assert "vs MuJoCo: distances of" in out and "Panda capsules below the meshes" in out
    written = load_tables(tmp_path / "checks.json")
    assert len(written.table("checks").rows) == 4 and written.figures["configurations"] == 3


RUNS = EXAMPLES.parent / "docs" / "runs"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("script", "args", "table", "rows"),
    [
        ("training_variants.py", ["--targets", "300", "--sweep-targets", "300"], "training-variants", 14),
        ("tracking_variants.py", ["--targets", "300"], "tracking-variants", 5),
    ],
)
def test_the_docs_runs_write_their_table_files(
    tmp_path: Path, script: str, args: list[str], table: str, rows: int
) -> None:
    """The scripts behind the docs' variant tables, with tiny budgets: a table file of every row."""
    out = tmp_path / "t.json"
    command = [sys.executable, str(RUNS / script), *args, "--json", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, check=False, timeout=900, cwd=RUNS)
    assert done.returncode == 0, done.stderr
    written = load_tables(out)
    assert len(written.table(table).rows) == rows
    assert written.command == f"python docs/runs/{script} {' '.join(args)} --json {out}"


def test_the_any_robot_example_writes_a_table_file(tmp_path: Path) -> None:
    out = tmp_path / "robots.json"
    run("any_robot.py", "so101", "ur5", "--targets", "300", "--runs", "3", "--json", str(out))
    robots = load_tables(out).table("robots")
    assert [row[0] for row in robots.rows] == ["so101 (5)", "ur5 (6)"]
    assert robots.columns[3].header == "median error after 30 steps [mm]"

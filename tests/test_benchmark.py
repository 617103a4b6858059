"""The benchmark of every arm: its grid, its runs, its metrics, its outputs, its command (in-process).

The same results on clusters and after SIGKILL: ``test_benchmark_cluster.py`` (slow).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from powercube_snac.benchmarking import (
    BLOCK,
    FORMAT,
    Optimum,
    RunRecord,
    Settings,
    block_draws,
    cell_metrics,
    load_arms,
    load_json,
    make_arm,
    markdown,
    run_to_tolerance,
    without_timing,
)
from powercube_snac.benchmarking.plan import blocks
from powercube_snac.commands import COMMANDS
from powercube_snac.commands.benchmark import main
from powercube_snac.controllers import make_controller
from powercube_snac.exceptions import BenchmarkFileError, InvalidInputError, UnknownNameError
from powercube_snac.robots.examples import example_robot
from powercube_snac.tasks import as_task

#: A small grid of the command: one group, a baseline with its tuning, the shipped SNAC, the optimum.
SMALL = [
    "--robots",
    "powercube",
    "--tasks",
    "position",
    "--costs",
    "quadratic",
    "--controllers",
    "minimum-norm,snac",
    "--targets",
    "3",
    "--steps",
    "40",
    "--optimal-targets",
    "1",
    "--tuning-runs",
    "1",
    "--in-process",
    "--no-progress",
]


@pytest.mark.parametrize(
    "changes",
    [{"targets": 0}, {"steps": 1}, {"seed": -1}, {"optimal_targets": 1.5}, {"tuning_runs": True}],
)
def test_settings_refuse_bad_sizes(changes: dict) -> None:
    with pytest.raises(InvalidInputError):
        Settings(**changes)


def test_blocks_cover_the_targets_and_the_subsample() -> None:
    planned = blocks(Settings(targets=BLOCK + 7, optimal_targets=BLOCK + 2))
    assert [(b.index, b.count, b.full) for b in planned] == [(0, BLOCK, BLOCK), (1, 7, 2)]
    assert Settings(targets=3, optimal_targets=5).optimal_runs == 3


def test_a_target_is_the_same_whatever_the_number_of_targets(robot, quadratic) -> None:
    arm = make_arm(robot, paper=True)
    task = as_task("position")
    few, many = (blocks(Settings(targets=n))[0] for n in (3, 40))
    assert (few.seed, few.index, few.size) == (many.seed, many.index, many.size)
    starts, targets = block_draws(robot, task, quadratic, arm.setup.box, 0, 0, BLOCK)
    lower, upper = quadratic.joint_bounds(robot)
    assert np.all((starts >= lower) & (starts <= upper))
    inside = (targets >= arm.setup.box[0]) & (targets <= arm.setup.box[1])
    assert inside.all() and not np.allclose(starts[0], starts[1])
    again = block_draws(robot, task, quadratic, arm.setup.box, 0, 0, BLOCK)
    assert np.array_equal(again[1], targets)
    other = block_draws(robot, task, quadratic, arm.setup.box, 0, 1, BLOCK)
    assert not np.allclose(other[1], targets)


def test_a_whole_horizon_run_reports_what_the_stopped_run_does(robot, quadratic) -> None:
    arm = make_arm(robot, paper=True)
    task = as_task("position")
    starts, targets = block_draws(robot, task, quadratic, arm.setup.box, 0, 0, BLOCK)
    controller = make_controller("minimum-norm", robot, quadratic, task=task)
    stopped = run_to_tolerance(controller, quadratic, starts[0], targets[0], 120)
    whole = run_to_tolerance(controller, quadratic, starts[0], targets[0], 120, full=True)
    assert stopped.reached is not None and stopped.steps == stopped.reached < 120
    assert stopped.errors["position"] < task.measures[0].tolerance
    same = ("reached", "steps", "errors", "touched_limit", "failure")
    assert [getattr(stopped, f) for f in same] == [getattr(whole, f) for f in same]
    assert stopped.cost is None and whole.cost is not None and whole.cost > 0
    assert whole.path is not None and whole.path.shape == (121, robot.nq)


def _record(reached: int | None, error: float, cost: float | None = None) -> RunRecord:
    return RunRecord(reached, reached or 40, {"position": error}, reached is None, cost=cost)


def test_cell_metrics_from_records() -> None:
    runs = [_record(10, 1e-5, 2.0), _record(20, 2e-5, np.inf), _record(None, 0.01), _record(30, 5e-5)]
    optima = [Optimum(1.0, True), Optimum(1.0, True), Optimum(1.0, True), None]
    metrics = cell_metrics(as_task("position"), runs, optima)
    assert metrics["success_rate"] == 0.75
    assert (metrics["steps_median"], metrics["steps_p95"]) == (20.0, 29.0)
    assert metrics["position_error_mm_p90"] == pytest.approx(np.percentile([0.01, 0.02, 10.0, 0.05], 90))
    assert metrics["joint_limit_runs_percent"] == 25.0
    assert (metrics["optimal_runs"], metrics["infinite_cost_runs"]) == (2, 1)
    assert metrics["cost_ratio_to_optimal_median"] == 2.0


def test_arms_are_named_once_and_known() -> None:
    with pytest.raises(UnknownNameError):
        load_arms(["nope"])
    with pytest.raises(InvalidInputError):
        load_arms(["powercube", "powercube"])


def test_an_arm_not_redundant_for_a_task_says_why() -> None:
    arm = make_arm(example_robot("ur5"))
    assert arm.not_redundant(as_task("position")) is None
    assert "6 joints" in arm.not_redundant(as_task("pose"))


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, str]:
    """The small grid run once by the command (its JSON file, its document, its Markdown)."""
    folder = tmp_path_factory.mktemp("benchmark")
    out, table = folder / "b.json", folder / "b.md"
    argv = [*SMALL, "--json", str(out), "--markdown", str(table), "--plot", str(folder / "b.png")]
    assert main(argv) == 0
    return out, json.loads(out.read_text()), table.read_text()


def test_the_command_writes_every_cell(small: tuple[Path, dict, str]) -> None:
    out, document, table = small
    assert (document["format"], document["format_version"]) == (FORMAT, 1)
    rows = [(c["controller"], c["settings"]) for c in document["cells"]]
    assert rows == [("minimum-norm", "paper"), ("snac", "paper"), ("minimum-norm", "tuned")]
    assert document["cells"][1]["critic"] == {"source": "shipped", "name": "quadratic"}
    assert document["tuned"][0]["candidates"] > 1
    for cell in document["cells"]:
        metrics = cell["metrics"]
        assert metrics["runs"] == 3 and metrics["optimal_runs"] == 1
        assert metrics["cost_ratio_to_optimal_median"] >= 1.0 - 1e-6  # the best optimum found is no worse
    assert document["meta"]["jobs"]["computed"] == 5  # 3 cells, 1 tuning, 1 optimum
    assert table == markdown(document) and "| powercube | quadratic | minimum-norm (tuned) |" in table
    assert (out.parent / "b.png").read_bytes()[:4] == b"\x89PNG"
    assert (out.parent / "b.store" / "results").is_dir()  # the store, next to --json by default


def test_load_json_reads_the_document_back(small: tuple[Path, dict, str]) -> None:
    out, document, _ = small
    assert load_json(out) == document


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "cannot read it"),
        ("{not json", "not JSON"),
        ('{"format": "powercube-snac-benchmark", "format_version": 2}', "not a powercube-snac-benchmark v1"),
        ('{"format": "powercube-snac-benchmark", "format_version": 1, "cells": []}', "lacks settings, arms"),
    ],
)
def test_load_json_refuses_what_is_not_a_benchmark_document(
    tmp_path: Path, content: str | None, message: str
) -> None:
    path = tmp_path / "b.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(BenchmarkFileError, match=message):
        load_json(path)


def test_load_json_names_the_cell_that_lacks_a_key(small: tuple[Path, dict, str], tmp_path: Path) -> None:
    document = json.loads(small[0].read_text())
    del document["cells"][1]["metrics"]
    path = tmp_path / "b.json"
    path.write_text(json.dumps(document))
    with pytest.raises(BenchmarkFileError, match=r"lacks cells\[1\]\.metrics"):
        load_json(path)


def test_a_rerun_reuses_every_stored_result(small: tuple[Path, dict, str], capsys) -> None:
    out, document, _ = small
    again = out.with_name("again.json")
    assert (
        COMMANDS["benchmark"]([*SMALL, "--json", str(again), "--store", str(out.with_suffix(".store"))]) == 0
    )
    rerun = json.loads(again.read_text())
    assert rerun["meta"]["jobs"] == {"computed": 0, "reused": 5}
    assert without_timing(rerun) == without_timing(document)
    assert rerun["cells"] == document["cells"]  # reused: even the step times are the stored ones
    assert rerun["meta"]["executor"].startswith("in-process")
    capsys.readouterr()


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["--tip", "tool"], "--tip needs --urdf"), (["--urdf", "arm.urdf"], "--urdf needs --tip")],
)
def test_the_command_refuses_half_a_urdf_arm(argv: list[str], message: str, capsys) -> None:
    assert main([*SMALL, *argv]) != 0
    assert message in capsys.readouterr().err

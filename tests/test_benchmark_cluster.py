"""The benchmark on real clusters: the same JSON on any of them, and a run that survives SIGKILL.

Slow (each test starts Python processes that import the package); CI runs them.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from clusters import environment, kill_repeatedly, ran_once
from powercube_snac.benchmarking import Settings, load_arms, run_benchmark, to_json, without_timing
from powercube_snac.commands.benchmark import main
from powercube_snac.engine import (
    CLUSTER_VARIABLE,
    ENGINE_MISSING,
    InProcess,
    Ledger,
    ResultStore,
    make_executor,
)
from powercube_snac.engine.keys import package_version
from powercube_snac.tasks import as_task

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(ENGINE_MISSING is not None, reason="the distributed extra is not installed"),
]

#: The grid: 2 groups x (3 paper cells, 2 tunings, 2 tuned cells, 1 optimum) = 16 jobs.
GRID = {"tasks": ["position"], "costs": ["quadratic", "joint-limit"]}
CONTROLLERS = ["minimum-norm", "damped-least-squares", "snac"]
SETTINGS = Settings(targets=3, steps=40, optimal_targets=1, tuning_runs=1)
JOBS = 16
#: The same grid as the command's options.
ARGV = [
    "--robots",
    "powercube",
    "--tasks",
    ",".join(GRID["tasks"]),
    "--costs",
    ",".join(GRID["costs"]),
    "--controllers",
    ",".join(CONTROLLERS),
    "--targets",
    str(SETTINGS.targets),
    "--steps",
    str(SETTINGS.steps),
    "--optimal-targets",
    str(SETTINGS.optimal_targets),
    "--tuning-runs",
    str(SETTINGS.tuning_runs),
    "--no-progress",
]


def _document(executor) -> dict:
    """The grid's JSON without timing, as the command writes it and reads back."""
    bench = run_benchmark(
        load_arms(["powercube"]),
        tasks=[as_task(name) for name in GRID["tasks"]],
        costs=GRID["costs"],
        controllers=CONTROLLERS,
        settings=SETTINGS,
        executor=executor,
    )
    assert bench.jobs == {"computed": JOBS, "reused": 0}
    return json.loads(json.dumps(without_timing(to_json(bench, executor="", package=package_version()))))


@pytest.fixture(scope="module")
def expected() -> dict:
    return _document(InProcess())


@pytest.mark.parametrize("workers", [1, 2])
def test_a_local_cluster_gives_the_in_process_table(workers: int, expected: dict) -> None:
    with make_executor("dask", workers=workers) as executor:
        assert executor.workers == workers
        assert _document(executor) == expected


def test_a_two_node_cluster_joined_by_address_gives_the_in_process_table(
    two_nodes: str, expected: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CLUSTER_VARIABLE, two_nodes)
    with make_executor() as executor:
        assert executor.describe() == f"dask: cluster at {two_nodes}, 1 worker(s)"
        assert _document(executor) == expected


def _command(store: Path, out: Path, log: Path) -> subprocess.Popen[bytes]:
    """``python -m powercube_snac.benchmark`` on the grid, in-process, as a user runs it."""
    argv = [*ARGV, "--in-process", "--store", str(store), "--json", str(out)]
    with log.open("ab") as stream:
        return subprocess.Popen(
            [sys.executable, "-m", "powercube_snac.benchmark", *argv],
            env=environment(),
            stdout=stream,
            stderr=stream,
            start_new_session=True,
        )


def test_a_benchmark_killed_at_random_restarts_to_the_uninterrupted_json(tmp_path: Path) -> None:
    store, out, log = tmp_path / "store", tmp_path / "b.json", tmp_path / "b.log"
    start = time.perf_counter()
    assert main([*ARGV, "--in-process", "--json", str(tmp_path / "whole.json")]) == 0
    job_s = (time.perf_counter() - start) / JOBS  # to kill at random points within a job
    uninterrupted = json.loads((tmp_path / "whole.json").read_text())
    ledger = Ledger(store / "ledger.jsonl")
    kill_repeatedly(lambda: _command(store, out, log), ledger, 10, job_s, most=1)
    assert not out.exists()
    process = _command(store, out, log)
    assert process.wait(600) == 0, log.read_text()
    final = json.loads(out.read_text())
    assert without_timing(final) == without_timing(uninterrupted)
    # Nothing lost, nothing computed twice: every result stored once, none submitted after it was.
    assert len(ResultStore(store).keys()) == JOBS
    finished = ran_once(ledger)
    assert JOBS - 10 <= sum(finished.values()) <= JOBS  # a kill between a write and its line loses the line
    assert final["meta"]["jobs"]["computed"] + final["meta"]["jobs"]["reused"] == JOBS
    assert final["meta"]["jobs"]["computed"] < JOBS - 1  # the kills left finished jobs to reuse

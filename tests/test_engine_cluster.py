"""The engine on real clusters: the same results on any of them, and sweeps that survive SIGKILL.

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
from engine_workload import comparable, jobs
from powercube_snac.engine import (
    CLUSTER_VARIABLE,
    ENGINE_MISSING,
    InProcess,
    Job,
    Ledger,
    ResultStore,
    make_executor,
    run_jobs,
)

distributed = pytest.importorskip("distributed")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(ENGINE_MISSING is not None, reason="the distributed extra is not installed"),
]

#: The sweep command of engine_workload, as a user runs it.
SWEEP = "import sys, engine_workload; sys.exit(engine_workload.main())"
#: Jobs of the kill-and-restart sweeps: 10 kills, each after at most 3 more finished jobs, leave some.
KILL_JOBS = 40


def _plain(results: list) -> list[dict]:
    """Results as the JSON the sweep command writes reads back."""
    return json.loads(json.dumps([comparable(r) for r in results]))


@pytest.fixture(scope="module")
def blocks() -> list[Job]:
    return jobs(6, runs=2, steps=40)


@pytest.fixture(scope="module")
def expected(blocks: list[Job]) -> list[dict]:
    return _plain(run_jobs(blocks, executor=InProcess()))


@pytest.mark.parametrize("workers", [1, 2])
def test_a_local_cluster_gives_the_in_process_results(
    workers: int, blocks: list[Job], expected: list
) -> None:
    with make_executor("dask", workers=workers) as executor:
        assert (executor.workers, executor.describe().startswith("dask: local cluster")) == (workers, True)
        assert _plain(run_jobs(blocks, executor=executor)) == expected


def test_two_executors_open_at_once_each_watch_their_own_futures(
    blocks: list[Job], expected: list, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Distributed's ``as_completed`` watches futures on the newest client's event loop unless told:
    with two clusters open, the older executor's results came only on a poll (a 1-worker round of
    the throughput benchmark took 5.0 s where it takes 1.5 s alone)."""
    loops = []
    watch = distributed.as_completed

    def spy(futures: list, *args: object, **kwargs: object) -> object:
        loops.append(kwargs.get("loop"))
        return watch(futures, *args, **kwargs)

    monkeypatch.setattr(distributed, "as_completed", spy)
    with make_executor("dask", workers=1) as older, make_executor("dask", workers=1) as newer:
        assert _plain(run_jobs(blocks, executor=older)) == expected
        assert loops and all(loop is older.client.loop for loop in loops)
        assert older.client.loop is not newer.client.loop


def test_a_two_node_cluster_joined_by_address_gives_the_in_process_results(
    two_nodes: str, blocks: list[Job], expected: list, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CLUSTER_VARIABLE, two_nodes)
    with make_executor() as executor:
        assert executor.describe() == f"dask: cluster at {two_nodes}, 1 worker(s)"
        assert _plain(run_jobs(blocks, executor=executor)) == expected


def _sweep(store: Path, out: Path, options: tuple[str, ...], log: Path) -> subprocess.Popen[bytes]:
    argv = [
        "--jobs",
        str(KILL_JOBS),
        "--runs",
        "2",
        "--steps",
        "40",
        "--store",
        str(store),
        "--json",
        str(out),
    ]
    with log.open("ab") as stream:
        return subprocess.Popen(
            [sys.executable, "-c", SWEEP, *argv, *options],
            env=environment(),
            stdout=stream,
            stderr=stream,
            start_new_session=True,
        )


@pytest.mark.parametrize(
    ("options", "kills"),
    [(("--in-process",), 10), (("--workers", "2"), 3)],
    ids=["in-process-10-kills", "local-cluster-3-kills"],
)
def test_a_sweep_killed_at_random_restarts_to_the_uninterrupted_result(
    tmp_path: Path, options: tuple[str, ...], kills: int
) -> None:
    store, out, log = tmp_path / "store", tmp_path / "results.json", tmp_path / "sweep.log"
    ledger = Ledger(store / "ledger.jsonl")
    blocks = jobs(KILL_JOBS, runs=2, steps=40)
    start = time.perf_counter()
    expected = _plain(run_jobs(blocks, executor=InProcess()))
    job_s = (time.perf_counter() - start) / KILL_JOBS  # to kill at random points within a job
    kill_repeatedly(lambda: _sweep(store, out, options, log), ledger, kills, job_s)
    assert not out.exists()
    process = _sweep(store, out, options, log)
    assert process.wait(600) == 0, log.read_text()
    assert json.loads(out.read_text()) == expected
    # Nothing lost, nothing computed twice: every result stored once, none submitted after it was.
    assert ResultStore(store).keys() == sorted(job.key for job in blocks)
    finished = ran_once(ledger)
    assert sum(finished.values()) >= KILL_JOBS - kills  # a kill between a write and its line loses the line
    last = [e for e in ledger.entries() if e.run == ledger.entries()[-1].run]
    assert sum(e.event in ("reuse", "submit") for e in last) == KILL_JOBS

"""The engine on real clusters: the same results on any of them, and sweeps that survive SIGKILL.

Slow (each test starts Python processes that import the package); CI runs them.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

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

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(ENGINE_MISSING is not None, reason="the distributed extra is not installed"),
]

TESTS = Path(__file__).parent
#: The sweep command of engine_workload, as a user runs it.
SWEEP = "import sys, engine_workload; sys.exit(engine_workload.main())"
#: Jobs of the kill-and-restart sweeps: 10 kills, each after at most 3 more finished jobs, leave some.
KILL_JOBS = 40


def _environment() -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    env.pop(CLUSTER_VARIABLE, None)
    return env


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


def _stop(process: subprocess.Popen[bytes]) -> None:
    """End ``process`` and its session: SIGTERM, then SIGKILL after 20 s."""
    for sig, wait in ((signal.SIGTERM, 20), (signal.SIGKILL, 20)):
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            return
        try:
            process.wait(wait)
            return
        except subprocess.TimeoutExpired:
            continue


@pytest.fixture(scope="module")
def two_nodes(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A scheduler process and a worker process joined by its address, as a user starts them."""
    folder = tmp_path_factory.mktemp("cluster")
    dask = str(Path(sys.executable).with_name("dask"))
    started: list[subprocess.Popen[bytes]] = []

    def start(name: str, *argv: str) -> None:
        log = (folder / f"{name}.log").open("wb")
        started.append(
            subprocess.Popen(
                [dask, *argv], env=_environment(), stdout=log, stderr=log, start_new_session=True
            )
        )

    try:
        file = folder / "scheduler.json"
        start(
            "scheduler",
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(file),
        )
        deadline = time.monotonic() + 120
        while not file.exists() and time.monotonic() < deadline and started[0].poll() is None:
            time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        start(
            "worker",
            "worker",
            address,
            "--nworkers",
            "1",
            "--nthreads",
            "1",
            "--no-dashboard",
            "--name",
            "node-2",
        )
        yield address
    finally:
        for process in reversed(started):
            _stop(process)


def test_a_two_node_cluster_joined_by_address_gives_the_in_process_results(
    two_nodes: str, blocks: list[Job], expected: list, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CLUSTER_VARIABLE, two_nodes)
    with make_executor() as executor:
        assert executor.describe() == f"dask: cluster at {two_nodes}, 1 worker(s)"
        assert _plain(run_jobs(blocks, executor=executor)) == expected


def _survivors(session: int) -> list[int]:
    """Processes still in ``session`` (the sweep's workers must not outlive it)."""
    alive = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if os.getsid(int(entry.name)) == session:
                    alive.append(int(entry.name))
            except ProcessLookupError:
                continue
    return alive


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
            env=_environment(),
            stdout=stream,
            stderr=stream,
            start_new_session=True,
        )


def _kill_at_random(
    process: subprocess.Popen[bytes], ledger: Ledger, rng: np.random.Generator, job_s: float
) -> bool:
    """SIGKILL the sweep after 0-2 more finished jobs and a random part of a job (``job_s``); if it ran."""
    wanted = sum(e.event == "finish" for e in ledger.entries()) + int(rng.integers(0, 3))
    deadline = time.monotonic() + 300
    while process.poll() is None and time.monotonic() < deadline:
        if sum(e.event == "finish" for e in ledger.entries()) >= wanted:
            break
        time.sleep(0.05)
    time.sleep(float(rng.uniform(0.0, job_s)))
    running = process.poll() is None
    process.send_signal(signal.SIGKILL)
    process.wait(60)
    return running


@pytest.mark.parametrize(
    ("options", "kills"),
    [(("--in-process",), 10), (("--workers", "2"), 3)],
    ids=["in-process-10-kills", "local-cluster-3-kills"],
)
def test_a_sweep_killed_at_random_restarts_to_the_uninterrupted_result(
    tmp_path: Path, options: tuple[str, ...], kills: int
) -> None:
    store, out, log = tmp_path / "store", tmp_path / "results.json", tmp_path / "sweep.log"
    ledger, rng = Ledger(store / "ledger.jsonl"), np.random.default_rng(26)
    blocks = jobs(KILL_JOBS, runs=2, steps=40)
    start = time.perf_counter()
    expected = _plain(run_jobs(blocks, executor=InProcess()))
    job_s = (time.perf_counter() - start) / KILL_JOBS  # to kill at random points within a job
    for _ in range(kills):
        process = _sweep(store, out, options, log)
        try:
            assert _kill_at_random(process, ledger, rng, job_s), "the sweep finished before it was killed"
            deadline = time.monotonic() + 60
            while _survivors(process.pid) and time.monotonic() < deadline:
                time.sleep(0.2)
            assert _survivors(process.pid) == [], "a worker outlived the killed sweep"
        finally:
            _stop(process)
    assert not out.exists()
    process = _sweep(store, out, options, log)
    assert process.wait(600) == 0, log.read_text()
    assert json.loads(out.read_text()) == expected
    # Nothing lost, nothing computed twice: every result stored once, none submitted after it was.
    assert ResultStore(store).keys() == sorted(job.key for job in blocks)
    finished = ledger.counts("finish")
    assert ledger.reruns() == []
    assert max(finished.values()) == 1
    assert sum(finished.values()) >= KILL_JOBS - kills  # a kill between a write and its line loses the line
    assert ledger.counts("corrupt") == {}  # atomic writes: no kill left half a result
    last = [e for e in ledger.entries() if e.run == ledger.entries()[-1].run]
    assert sum(e.event in ("reuse", "submit") for e in last) == KILL_JOBS

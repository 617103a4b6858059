"""Processes for the cluster tests: a two-node Dask cluster, commands to kill at random, their leftovers.

Shared by the engine's and the benchmark's cluster tests (a module of ``tests/``,
imported by name, as ``engine_workload``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from powercube_snac.engine import CLUSTER_VARIABLE, Ledger

TESTS = Path(__file__).parent


def environment() -> dict[str, str]:
    """This environment with ``tests/`` on the path and no cluster address set."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    env.pop(CLUSTER_VARIABLE, None)
    return env


def stop(process: subprocess.Popen[bytes]) -> None:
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
            subprocess.Popen([dask, *argv], env=environment(), stdout=log, stderr=log, start_new_session=True)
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
            stop(process)


def survivors(session: int) -> list[int]:
    """Processes still in ``session`` (a sweep's workers must not outlive it)."""
    alive = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if os.getsid(int(entry.name)) == session:
                    alive.append(int(entry.name))
            except ProcessLookupError:
                continue
    return alive


def kill_at_random(
    process: subprocess.Popen[bytes], ledger: Ledger, rng: np.random.Generator, job_s: float, most: int = 2
) -> bool:
    """SIGKILL the sweep after 0-``most`` more finished jobs and a random part of a job; if it ran."""
    wanted = sum(e.event == "finish" for e in ledger.entries()) + int(rng.integers(0, most + 1))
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


def kill_repeatedly(
    start: Callable[[], subprocess.Popen[bytes]], ledger: Ledger, kills: int, job_s: float, most: int = 2
) -> None:
    """Start and SIGKILL a sweep ``kills`` times at random points (seed 26); none leaves a process behind."""
    rng = np.random.default_rng(26)
    for _ in range(kills):
        process = start()
        try:
            assert kill_at_random(process, ledger, rng, job_s, most), (
                "the sweep finished before it was killed"
            )
            deadline = time.monotonic() + 60
            while survivors(process.pid) and time.monotonic() < deadline:
                time.sleep(0.2)
            assert survivors(process.pid) == [], "a worker outlived the killed sweep"
        finally:
            stop(process)


def ran_once(ledger: Ledger) -> Counter[str]:
    """The finish count of each job the ledger saw, checked: no finished job submitted or finished again."""
    finished = ledger.counts("finish")
    assert ledger.reruns() == []
    assert max(finished.values()) == 1
    assert ledger.counts("corrupt") == {}  # atomic writes: no kill left half a result
    return finished

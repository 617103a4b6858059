"""Throughput of the engine: the same jobs on a local cluster of 2 workers against 1, in one session.

Each job is CPU-bound package work (seeded random-target runs of the minimum-norm
baseline on the PowerCube, built in the worker). Both clusters are started before
the timing and warmed by one untimed round (the workers' imports); the benchmarks
then time them in interleaved pairs (:mod:`throughput`), so a round times the
:data:`JOBS` jobs, their pickling and the scheduling. The second benchmark of each
pair carries ``extra_info["speedup_vs_1_worker"]``, the ratio of the pair's medians
(the issue asks >= 1.7 on 2 cores); the load average before and after each benchmark
is recorded beside it, since other processes on the machine take cores from the
workers. Beside them, the machine's own ceiling: the same jobs, then pure Python
arithmetic (:func:`spin`), on a plain process pool of 1 and 2 processes (groups
``process-pool`` and ``process-pool-spin``), timed in the same pairs::

    pytest benchmarks/test_engine_throughput.py --benchmark-only --benchmark-json engine.json
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from multiprocessing import get_context

import pytest

import powercube_snac as ps
from powercube_snac.engine import ENGINE_MISSING, Executor
from powercube_snac.experiments.positioning import random_targets
from throughput import IDS, ORDER, ROUNDS, WORKERS, Pairs, clusters

pytestmark = [
    pytest.mark.benchmark(group="engine", disable_gc=False),
    pytest.mark.skipif(ENGINE_MISSING is not None, reason="the distributed extra is not installed"),
]

#: Jobs per round (even: both workers get the same share).
JOBS = 8
#: Random-target runs of 150 steps per job.
RUNS = 16
#: Iterations of :func:`spin`.
SPIN = 1_500_000

_PAIRS = Pairs()


def block(seed: int) -> float:
    """``RUNS`` seeded minimum-norm random-target runs; their total integral cost."""
    robot = ps.powercube()
    result = random_targets(ps.baselines.MinimumNorm(robot), ps.QuadraticCost(robot.nq), runs=RUNS, seed=seed)
    return float(sum(t.cost for t in result.trajectories))


def one_round(executor: Executor) -> list[float]:
    """The :data:`JOBS` jobs on ``executor``."""
    return executor.map(block, list(range(JOBS)))


def spin(seed: int) -> int:
    """Pure Python arithmetic of the same order of time as a block: no numpy, no memory traffic."""
    total = seed
    for i in range(SPIN):
        total += i * i
    return total


def pool_round(pool: ProcessPoolExecutor, job: Callable[[int], object]) -> list[object]:
    """The :data:`JOBS` jobs ``job(0..JOBS-1)`` on ``pool``, handed out one at a time."""
    return list(pool.map(job, range(JOBS), chunksize=1))


@pytest.fixture(scope="module")
def executors() -> Iterator[dict[int, Executor]]:
    with clusters(one_round) as started:
        yield started


@pytest.mark.parametrize(("pair", "workers"), ORDER, ids=IDS)
def test_local_cluster_throughput(benchmark, executors: dict[int, Executor], pair: int, workers: int) -> None:
    load_before = os.getloadavg()[0]
    results = benchmark.pedantic(one_round, args=(executors[workers],), rounds=ROUNDS, iterations=1)
    _PAIRS.record(
        benchmark,
        pair,
        workers,
        results,
        jobs=JOBS,
        runs_per_job=RUNS,
        jobs_per_s=JOBS / benchmark.stats.stats.median,
        load_average_before=load_before,
    )


@pytest.fixture(scope="module")
def pools() -> Iterator[dict[int, ProcessPoolExecutor]]:
    """A plain process pool per worker count (spawned, warmed): the machine's own ceiling, no engine."""
    with ExitStack() as stack:
        started = {
            n: stack.enter_context(ProcessPoolExecutor(n, mp_context=get_context("spawn"))) for n in WORKERS
        }
        for pool in started.values():
            pool_round(pool, block)
            pool_round(pool, spin)
        yield started


_POOL_PAIRS = {"process-pool": Pairs(), "process-pool-spin": Pairs()}


@pytest.mark.parametrize("group", list(_POOL_PAIRS))
@pytest.mark.parametrize(("pair", "workers"), ORDER, ids=IDS)
def test_process_pool_throughput(
    benchmark, pools: dict[int, ProcessPoolExecutor], group: str, pair: int, workers: int
) -> None:
    """The ceiling: the same blocks, then pure arithmetic, on 1 and 2 bare processes of this machine.

    If 2 processes of pure arithmetic with nothing to share are not 1.7 x one, no engine's
    workers can be: the machine's two cores do not run two processes at twice one's speed.
    """
    benchmark.group = group
    job = block if group == "process-pool" else spin
    load_before = os.getloadavg()[0]
    results = benchmark.pedantic(pool_round, args=(pools[workers], job), rounds=ROUNDS, iterations=1)
    _POOL_PAIRS[group].record(
        benchmark, pair, workers, results, jobs=JOBS, job=job.__name__, load_average_before=load_before
    )
    if group == "process-pool" and _PAIRS.results:
        assert results == _PAIRS.results[ORDER[0]]  # the engine's numbers, computed without it

"""Throughput of the benchmark command's sweep: a local cluster of 2 workers against 1, in one session.

Each round runs the same small grid (:data:`GRID`: the PowerCube, the position
task, both costs, four controllers with their tuning, the optimum of one target per
group) through :func:`~powercube_snac.benchmarking.run_benchmark` with no store. Both
clusters are started before the timing and warmed by one untimed round, then timed
in interleaved pairs (:mod:`throughput`). So a round times the sweep as the command
runs it: its three rounds of jobs (the tuned cells wait for their tuning), the
pickling and the scheduling. The second benchmark of each pair carries
``extra_info["speedup_vs_1_worker"]``, the ratio of the pair's medians (the issue
asks >= 1.7 on 2 cores); the load average before and after is recorded beside it::

    pytest benchmarks/test_benchmark_throughput.py --benchmark-only --benchmark-json sweep.json
"""

from __future__ import annotations

import functools
import json
import os
from collections.abc import Iterator

import pytest

from powercube_snac.benchmarking import (
    Arm,
    Benchmark,
    Settings,
    load_arms,
    run_benchmark,
    to_json,
    without_timing,
)
from powercube_snac.engine import ENGINE_MISSING, Executor
from powercube_snac.tasks import as_task
from throughput import IDS, ORDER, ROUNDS, Pairs, clusters

pytestmark = [
    pytest.mark.benchmark(group="benchmark-sweep", disable_gc=False),
    pytest.mark.skipif(ENGINE_MISSING is not None, reason="the distributed extra is not installed"),
]

#: The grid timed.
GRID = {
    "tasks": [as_task("position")],
    "costs": ["quadratic", "joint-limit"],
    "controllers": ["minimum-norm", "damped-least-squares", "nullspace-gradient", "snac"],
    "settings": Settings(targets=20, steps=100, optimal_targets=1, tuning_runs=1),
}

_PAIRS = Pairs()


@functools.cache
def arms() -> list[Arm]:
    """The grid's arm, loaded once (by the untimed warm-up round)."""
    return load_arms(["powercube"])


def sweep(executor: Executor) -> Benchmark:
    """The grid's sweep on ``executor``."""
    return run_benchmark(arms(), **GRID, executor=executor)


@pytest.fixture(scope="module")
def executors() -> Iterator[dict[int, Executor]]:
    with clusters(sweep) as started:
        yield started


@pytest.mark.parametrize(("pair", "workers"), ORDER, ids=IDS)
def test_benchmark_sweep_throughput(
    benchmark, executors: dict[int, Executor], pair: int, workers: int
) -> None:
    load_before = os.getloadavg()[0]
    bench = benchmark.pedantic(sweep, args=(executors[workers],), rounds=ROUNDS, iterations=1)
    table = json.dumps(without_timing(to_json(bench, executor="", package="")), sort_keys=True)
    _PAIRS.record(
        benchmark,
        pair,
        workers,
        table,
        jobs=bench.jobs["computed"],
        cells=len(bench.cells),
        load_average_before=load_before,
    )

"""Throughput of the engine: the same jobs on a local cluster of 2 workers against 1, in one session.

Each job is CPU-bound package work (seeded random-target runs of the minimum-norm
baseline on the PowerCube, built in the worker). Each round maps the same
:data:`JOBS` jobs over a cluster started before the timing and warmed by one untimed
round (the workers' imports), so a round times the jobs, their pickling and the
scheduling. The 2-worker benchmark's ``extra_info["speedup_vs_1_worker"]`` is the
ratio of the medians (the issue asks >= 1.7 on 2 cores); the load average before and
after each benchmark is recorded beside it, since other processes on the machine
take cores from the workers::

    pytest benchmarks/test_engine_throughput.py --benchmark-only --benchmark-json engine.json
"""

from __future__ import annotations

import os

import pytest

import powercube_snac as ps
from powercube_snac.engine import ENGINE_MISSING, make_executor
from powercube_snac.experiments.positioning import random_targets

pytestmark = [
    pytest.mark.benchmark(group="engine", disable_gc=False),
    pytest.mark.skipif(ENGINE_MISSING is not None, reason="the distributed extra is not installed"),
]

#: Jobs per round (even: both workers get the same share).
JOBS = 8
#: Random-target runs of 150 steps per job.
RUNS = 16

#: Median round time [s] and results by worker count, in this session.
_MEDIANS: dict[int, float] = {}
_RESULTS: dict[int, list[float]] = {}


def block(seed: int) -> float:
    """``RUNS`` seeded minimum-norm random-target runs; their total integral cost."""
    robot = ps.powercube()
    result = random_targets(ps.baselines.MinimumNorm(robot), ps.QuadraticCost(robot.nq), runs=RUNS, seed=seed)
    return float(sum(t.cost for t in result.trajectories))


@pytest.mark.parametrize("workers", [1, 2])
def test_local_cluster_throughput(benchmark, workers: int) -> None:
    load_before = os.getloadavg()[0]
    with make_executor("dask", workers=workers) as executor:
        results = benchmark.pedantic(
            executor.map, args=(block, list(range(JOBS))), rounds=3, warmup_rounds=1, iterations=1
        )
    median = benchmark.stats.stats.median
    _MEDIANS[workers], _RESULTS[workers] = median, results
    benchmark.extra_info.update(
        {
            "workers": workers,
            "jobs": JOBS,
            "runs_per_job": RUNS,
            "jobs_per_s": JOBS / median,
            "cores": os.cpu_count(),
            "load_average_before": load_before,
            "load_average_after": os.getloadavg()[0],
        }
    )
    if workers > 1 and 1 in _MEDIANS:
        benchmark.extra_info["speedup_vs_1_worker"] = _MEDIANS[1] / median
        assert results == _RESULTS[1]  # the same numbers whatever the number of workers

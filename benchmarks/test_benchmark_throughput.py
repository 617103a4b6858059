"""Throughput of the benchmark command's sweep: a local cluster of 2 workers against 1, in one session.

Each round runs the same small grid (:data:`GRID`: the PowerCube, the position
task, both costs, four controllers with their tuning, the optimum of one target per
group) through :func:`~powercube_snac.benchmarking.run_benchmark` with no store, on a
cluster started before the timing and warmed by one untimed round. So a round times
the sweep as the command runs it: its three rounds of jobs (the tuned cells wait for
their tuning), the pickling and the scheduling. The 2-worker benchmark's
``extra_info["speedup_vs_1_worker"]`` is the ratio of the medians (the issue asks
>= 1.7 on 2 cores); the load average before and after is recorded beside it::

    pytest benchmarks/test_benchmark_throughput.py --benchmark-only --benchmark-json sweep.json
"""

from __future__ import annotations

import json
import os

import pytest

from powercube_snac.benchmarking import Settings, load_arms, run_benchmark, to_json, without_timing
from powercube_snac.engine import ENGINE_MISSING, make_executor
from powercube_snac.tasks import as_task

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

#: Median round time [s] and the table by worker count, in this session.
_MEDIANS: dict[int, float] = {}
_TABLES: dict[int, str] = {}


@pytest.mark.parametrize("workers", [1, 2])
def test_benchmark_sweep_throughput(benchmark, workers: int) -> None:
    arms = load_arms(["powercube"])
    load_before = os.getloadavg()[0]
    with make_executor("dask", workers=workers) as executor:
        bench = benchmark.pedantic(
            run_benchmark, args=(arms,), kwargs={**GRID, "executor": executor}, rounds=2, warmup_rounds=1
        )
    median = benchmark.stats.stats.median
    table = json.dumps(without_timing(to_json(bench, executor="", package="")), sort_keys=True)
    _MEDIANS[workers], _TABLES[workers] = median, table
    benchmark.extra_info.update(
        {
            "workers": workers,
            "jobs": bench.jobs["computed"],
            "cells": len(bench.cells),
            "cores": os.cpu_count(),
            "load_average_before": load_before,
            "load_average_after": os.getloadavg()[0],
        }
    )
    if workers > 1 and 1 in _MEDIANS:
        benchmark.extra_info["speedup_vs_1_worker"] = _MEDIANS[1] / median
        assert table == _TABLES[1]  # the same table whatever the number of workers

"""Interleaved pairs of rounds on local clusters of 1 and 2 workers: the throughput benchmarks' frame.

This virtual machine's speed per core drifts over minutes: four runs that timed
every 1-worker round first and every 2-worker round after put the 1-worker round
anywhere between 3.1 and 4.5 s, and that drift went straight into the ratio. So a
throughput module starts both clusters once, warms each with one untimed round, and
times them in :data:`PAIRS` pairs of benchmarks, one per worker count, the order
alternating from pair to pair (1 then 2 workers, then 2 then 1, ...) so a steady
drift favours neither. A pair's speedup is the ratio of its two medians, timed
seconds apart; ``bench-report`` prints every pair and their median.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from typing import Any

from powercube_snac.engine import Executor, make_executor

#: Pairs of benchmarks per module (each pair: one on 1 worker, one on 2).
PAIRS = 5
#: Timed rounds per benchmark.
ROUNDS = 2
#: The worker counts compared.
WORKERS = (1, 2)
#: The benchmarks' order: pair by pair, the worker counts alternating which goes first.
ORDER = [(pair, n) for pair in range(PAIRS) for n in (WORKERS if pair % 2 == 0 else WORKERS[::-1])]
#: Their test ids.
IDS = [f"pair{pair}-{workers}w" for pair, workers in ORDER]


@contextmanager
def clusters(warm: Callable[[Executor], object]) -> Iterator[dict[int, Executor]]:
    """A local cluster per worker count, each warmed by one untimed ``warm(executor)``."""
    with ExitStack() as stack:
        started = {n: stack.enter_context(make_executor("dask", workers=n)) for n in WORKERS}
        for executor in started.values():
            warm(executor)
        yield started


class Pairs:
    """The medians and results of one module's benchmarks, by pair and worker count."""

    def __init__(self) -> None:
        self.medians: dict[tuple[int, int], float] = {}
        self.results: dict[tuple[int, int], Any] = {}

    def record(self, benchmark: Any, pair: int, workers: int, result: Any, **extra: Any) -> None:
        """Keep a finished benchmark's median and result; label it, and give the pair its speedup.

        The second benchmark of a pair carries ``extra_info["speedup_vs_1_worker"]``, the
        1-worker median over the 2-worker one. Every result must equal the first one:
        the same numbers whatever the number of workers.
        """
        median = benchmark.stats.stats.median
        self.medians[pair, workers], self.results[pair, workers] = median, result
        benchmark.extra_info.update(
            {
                "pair": pair,
                "workers": workers,
                "cores": os.cpu_count(),
                **extra,
                "load_average_after": os.getloadavg()[0],
            }
        )
        if all((pair, n) in self.medians for n in WORKERS):
            benchmark.extra_info["speedup_vs_1_worker"] = self.medians[pair, 1] / self.medians[pair, 2]
        first = self.results[ORDER[0]]
        assert result == first  # the same numbers whatever the number of workers

"""Run jobs on an executor through a result store: nothing lost, nothing computed twice.

:func:`run_jobs` loads every job's stored result that passes its checks, computes the
others on the executor, and stores each result (atomically) the moment it comes
back, before it counts as done. A run killed at any point (even by SIGKILL) loses
only the jobs still running; the next run with the same store reuses every finished
one. Jobs with the same key run once per call. The ledger (:mod:`.ledger`) records
what each run reused, submitted and finished.
"""

from __future__ import annotations

import contextlib
import sys
import uuid
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from tqdm import tqdm

from ..exceptions import EngineWarning, InvalidInputError
from .executor import Executor
from .keys import Job, run_job
from .registry import make_executor
from .store import ResultStore, Status


def run_jobs(
    jobs: Iterable[Job],
    *,
    executor: Executor | None = None,
    store: ResultStore | str | Path | None = None,
    progress: bool | None = None,
    desc: str = "jobs",
    on_result: Callable[[str, bool], None] | None = None,
) -> list[Any]:
    """Every job's result, in job order: reused from ``store`` where valid, else computed.

    Args:
        jobs: The jobs (:class:`~powercube_snac.engine.Job`); the order of the results.
        executor: Where to compute (default: :func:`~powercube_snac.engine.make_executor`,
            started only if a job is left to compute, and closed at the end).
        store: A :class:`ResultStore` or its folder; ``None``: keep nothing.
        progress: Show jobs done / total and the time left on stderr (default: when
            stderr is a terminal), under one line saying what computes them.
        desc: Label of the progress bar.
        on_result: Called as ``on_result(key, reused)`` once per distinct job when its result is
            known: the stored ones first (``reused``), then each computed one as it is stored.

    Raises:
        InvalidInputError: An item of ``jobs`` is not a job.
        ResultStoreError: The store is a file, or another run is using it.
    """
    jobs = list(jobs)
    bad = [i for i, job in enumerate(jobs) if not isinstance(job, Job)]
    if bad:
        raise InvalidInputError(
            f"jobs {bad} are not powercube_snac.engine.Job; build each with Job.of(f, **inputs)"
        )
    if store is not None and not isinstance(store, ResultStore):
        store = ResultStore(store)
    show = sys.stderr.isatty() if progress is None else bool(progress)
    unique: dict[str, Job] = {}
    for job in jobs:
        unique.setdefault(job.key, job)
    with store.lock() if store is not None else contextlib.nullcontext():
        run = uuid.uuid4().hex[:12]
        results = _reuse(store, unique, run) if store is not None else {}
        if on_result is not None:
            for key in results:
                on_result(key, True)
        pending = [job for key, job in unique.items() if key not in results]
        if pending:
            owned = executor is None
            executor = executor if executor is not None else make_executor()
            try:
                computing = executor.start()
                bar = tqdm(total=len(unique), initial=len(results), unit="job", desc=desc, disable=not show)
                if show:
                    bar.write(computing.describe(), file=sys.stderr)
                _compute(computing, pending, store, run, results, bar, on_result)
                bar.close()
            finally:
                if owned:
                    executor.close()
    return [results[job.key] for job in jobs]


def _reuse(store: ResultStore, jobs: dict[str, Job], run: str) -> dict[str, Any]:
    """The valid stored results by key; a corrupt one is reported, left out and recomputed."""
    results, corrupt = {}, []
    store.ledger.record(run, "start")
    store.remove_partial()
    for key, job in jobs.items():
        stored = store.load(job)
        if stored.status is Status.VALID:
            results[key] = stored.value
        elif stored.status is Status.CORRUPT:
            corrupt.append(key)
            warnings.warn(
                EngineWarning(
                    f"stored result {store.path(key)} is corrupt: {stored.reason}; computing it again"
                ),
                stacklevel=3,
            )
    store.ledger.record(run, "reuse", list(results))
    store.ledger.record(run, "corrupt", corrupt)
    return results


def _compute(
    executor: Executor,
    pending: list[Job],
    store: ResultStore | None,
    run: str,
    results: dict[str, Any],
    bar: tqdm,
    on_result: Callable[[str, bool], None] | None,
) -> None:
    """Compute ``pending`` on ``executor``; store and record each result as it comes back."""
    if store is not None:
        store.ledger.record(run, "submit", [job.key for job in pending])
    for index, result in executor.as_completed(run_job, pending):
        job = pending[index]
        if store is not None:
            store.save(job, result)
            store.ledger.record(run, "finish", [job.key])
        results[job.key] = result
        bar.update(1)
        if on_result is not None:
            on_result(job.key, False)

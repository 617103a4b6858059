"""The interface every executor shares: run a function over items, results in item order."""

from __future__ import annotations

import abc
from collections.abc import Callable, Iterator, Sequence
from types import TracebackType
from typing import Any, ClassVar


class Executor(abc.ABC):
    """Runs ``function(item)`` for every item, somewhere: in this process or on a cluster's workers.

    Subclasses implement :meth:`as_completed`; :meth:`map` puts its results back in
    item order. The function must be a top-level function of an importable module and
    the items picklable: every executor runs each call on a pickled copy of its item
    (as a worker does), so that a call that changes its item changes its own copy only
    and a result never depends on where or after what it was computed.

    Use an executor as a context manager (or call :meth:`close`) to release its workers.

    Attributes:
        workers: Calls that run at the same time.
    """

    #: Name in the registry (:data:`powercube_snac.engine.EXECUTORS`) and in reports.
    name: ClassVar[str]

    workers: int

    @abc.abstractmethod
    def as_completed(self, function: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, function(items[index]))`` as each call finishes, every index once.

        A call that raises stops the iteration with its exception; calls not yet
        finished are then cancelled.
        """

    def map(self, function: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
        """``[function(item) for item in items]``, computed by the executor, in item order."""
        results: dict[int, Any] = dict(self.as_completed(function, items))
        return [results[i] for i in range(len(items))]

    def start(self) -> Executor:
        """The executor that computes: this one (a :class:`~.lazy.LazyExecutor` makes its own now).

        :func:`~powercube_snac.engine.run_jobs` calls it once a job is left to compute.
        """
        return self

    def describe(self) -> str:
        """One line: what runs the calls (shown above the progress bar)."""
        return f"{self.name}: {self.workers} worker(s)"

    def close(self) -> None:  # noqa: B027 - a hook: in-process execution holds nothing
        """Release the workers (the executor cannot be used afterwards)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.close()

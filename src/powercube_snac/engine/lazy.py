"""An executor made on first use: a rerun whose every result is stored starts no cluster."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

from .executor import Executor


class LazyExecutor(Executor):
    """Makes its executor (a local cluster, a connection to a cluster) when a job is left to compute.

    :func:`~powercube_snac.engine.run_jobs` calls :meth:`start` only when a job's
    result is not in its store, so a sweep whose results are all stored starts no
    worker; several calls share the one executor, closed with this one.

    Attributes:
        planned: What :meth:`describe` says before the executor is made.
        on_start: Called with the executor once it is made (e.g. to print what computes).
    """

    name = "lazy"

    def __init__(
        self,
        make: Callable[[], Executor],
        *,
        planned: str,
        on_start: Callable[[Executor], None] | None = None,
    ) -> None:
        """Create the executor; ``make()`` builds the real one on first use.

        Args:
            make: Builds the executor (its errors are raised by :meth:`start`).
            planned: One line saying what ``make`` will start.
            on_start: Called with the executor once it is made.
        """
        self._make = make
        self._made: Executor | None = None
        self.planned = planned
        self.on_start = on_start

    @property
    def started(self) -> bool:
        """Whether the executor was made."""
        return self._made is not None

    @property
    def workers(self) -> int:  # type: ignore[override]  # read-only: the made executor's
        """Calls that run at the same time (makes the executor)."""
        return self.start().workers

    def start(self) -> Executor:
        """The executor, made now if it was not."""
        if self._made is None:
            self._made = self._make()
            if self.on_start is not None:
                self.on_start(self._made)
        return self._made

    def as_completed(self, function: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """The made executor's :meth:`~Executor.as_completed` (made now if need be)."""
        return self.start().as_completed(function, items)

    def describe(self) -> str:
        """The made executor's line, or what it will be (and that it has not started)."""
        if self._made is None:
            return f"{self.planned} (not started: nothing computed yet)"
        return self._made.describe()

    def close(self) -> None:
        """Close the made executor, if any."""
        if self._made is not None:
            self._made.close()

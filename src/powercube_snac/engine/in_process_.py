"""The executor without an engine: every call in this process, one after the other."""

from __future__ import annotations

import pickle
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from .executor import Executor


class InProcess(Executor):
    """Runs the calls here, in item order, each on a pickled copy of its item (as a worker would).

    The copy keeps this executor's results equal to a cluster's: a call that changes
    its item (a controller's counters, a critic) cannot reach the next call, and an
    item that cannot travel to a worker fails here too.

    Attributes:
        note: Why the calls run here, shown by :meth:`describe` (``None``: asked for).
    """

    name = "in-process"

    def __init__(self, *, note: str | None = None) -> None:
        """Create the executor.

        Args:
            note: Why the calls run here (e.g. the engine is not installed).
        """
        self.workers = 1
        self.note = note

    def as_completed(self, function: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, function(copy of items[index]))`` in item order."""
        for index, item in enumerate(items):
            yield index, function(pickle.loads(pickle.dumps(item, protocol=pickle.HIGHEST_PROTOCOL)))

    def describe(self) -> str:
        """One line: in this process, and why."""
        return "in-process: 1 worker (this process)" + (f"; {self.note}" if self.note else "")

"""The ledger of a result store: what each run reused, submitted and finished, one JSON line each.

A line is ``{"run": RUN, "event": EVENT, "key": KEY}`` (``key`` is ``null`` for
``start``), appended with one ``write`` per batch of lines and flushed, so that a run
killed at any point leaves every line it wrote whole (the reader skips a torn last
line all the same). Events, in the order a run writes them:

* ``start``: a run began (its ``run`` id is new);
* ``reuse``: a job's stored result was valid and is used as it is;
* ``corrupt``: a job's stored result failed its checks and is recomputed;
* ``submit``: a job was handed to the executor;
* ``finish``: its result was stored (written before this line: a result is never
  announced before it is safe).

So a job whose ``finish`` line is followed by its ``submit`` line ran twice; the
store's tests count them.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

#: The events, in the order a run writes them.
EVENTS = ("start", "reuse", "corrupt", "submit", "finish")


class LedgerEntry(NamedTuple):
    """One line of the ledger.

    Attributes:
        run: Id of the run that wrote it.
        event: One of :data:`EVENTS`.
        key: The job's key (``None`` for ``start``).
    """

    run: str
    event: str
    key: str | None


class Ledger:
    """Append-only record of a store's runs (module docstring).

    Attributes:
        path: The JSON-lines file.
    """

    def __init__(self, path: str | Path) -> None:
        """Use (or create on first record) the ledger at ``path``."""
        self.path = Path(path)

    def record(self, run: str, event: str, keys: Iterable[str | None] = (None,)) -> None:
        """Append one ``event`` line per key, in one write."""
        if event not in EVENTS:
            raise ValueError(f"unknown ledger event {event!r}; one of {EVENTS}")
        text = "".join(json.dumps({"run": run, "event": event, "key": key}) + "\n" for key in keys)
        if text:
            with self.path.open("a", encoding="utf-8") as stream:
                stream.write(text)

    def entries(self) -> list[LedgerEntry]:
        """Every whole line, in the order written (a torn or foreign line is skipped)."""
        if not self.path.exists():
            return []
        out = []
        for line in self.path.read_text(encoding="utf-8", errors="replace").splitlines():
            try:
                item = json.loads(line)
                out.append(LedgerEntry(str(item["run"]), str(item["event"]), item["key"]))
            except (ValueError, KeyError, TypeError):
                continue
        return out

    def counts(self, event: str) -> Counter[str]:
        """How many ``event`` lines each key has, over every run."""
        return Counter(e.key for e in self.entries() if e.event == event and e.key is not None)

    def reruns(self) -> list[str]:
        """Keys submitted again after their result was stored (a finished job that ran twice)."""
        stored: set[str] = set()
        twice = []
        for entry in self.entries():
            if entry.event == "finish" and entry.key is not None:
                stored.add(entry.key)
            elif entry.event == "submit" and entry.key in stored:
                twice.append(entry.key)
        return twice

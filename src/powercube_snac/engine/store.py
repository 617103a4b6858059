"""A folder of job results, one file per job key, written atomically and checked on load.

Layout of a store folder::

    results/<key>.result   one job's result (format below)
    ledger.jsonl           what each run did (:mod:`.ledger`)
    lock                   held by the run using the store (one run at a time)

A result file is one line of JSON (the header), a newline, then the payload::

    {"format": "powercube-snac-result", "format_version": 1, "key": KEY,
     "job": <the job's document, whose canonical JSON hashes to KEY>,
     "payload": {"encoding": "pickle", "bytes": N, "sha256": HEX}}

The payload is the result pickled (the results are the package's own records: numpy
arrays in dataclasses). On load every part is checked: the header, the format, the
key against the file's name and against the hash of the job document, the payload's
length and SHA-256, and the unpickling; a file that fails any check is *corrupt*, and
its job is computed again (never trusted). Like any pickle, a store is only as
trustworthy as whoever wrote it: use your own.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import pickle
from collections.abc import Iterator
from enum import Enum
from pathlib import Path
from typing import Any, BinaryIO, NamedTuple

from ..exceptions import ResultStoreError
from ..files import write_atomically
from .keys import Job, document_key
from .ledger import Ledger

try:  # POSIX: one run at a time per store
    import fcntl
except ImportError:  # pragma: no cover - Windows: no lock
    fcntl = None  # type: ignore[assignment]

#: Name and version of the result file format.
RESULT_FORMAT, RESULT_FORMAT_VERSION = "powercube-snac-result", 1


class Status(Enum):
    """What :meth:`ResultStore.load` found."""

    MISSING = "missing"
    VALID = "valid"
    CORRUPT = "corrupt"


class Stored(NamedTuple):
    """A job's stored result as loaded.

    Attributes:
        status: Missing, valid or corrupt.
        value: The result (``None`` unless valid).
        reason: Why it is corrupt (``None`` otherwise).
    """

    status: Status
    value: Any = None
    reason: str | None = None


class _Corrupt(Exception):
    """A result file failed a check (the message says which)."""


class ResultStore:
    """Job results by key in a folder (module docstring).

    Attributes:
        directory: The store's folder.
        ledger: What each run did.
    """

    def __init__(self, directory: str | Path) -> None:
        """Use the store in ``directory`` (created if missing).

        Raises:
            ResultStoreError: ``directory`` is a file, or cannot be created.
        """
        self.directory = Path(directory)
        try:
            (self.directory / "results").mkdir(parents=True, exist_ok=True)
        except (FileExistsError, NotADirectoryError) as exc:
            raise ResultStoreError(str(directory), "is a file, not a folder; give a folder") from exc
        except OSError as exc:
            raise ResultStoreError(str(directory), f"cannot be created ({exc})") from exc
        self.ledger = Ledger(self.directory / "ledger.jsonl")

    def path(self, key: str) -> Path:
        """The result file of ``key``."""
        return self.directory / "results" / f"{key}.result"

    def keys(self) -> list[str]:
        """Keys of the result files present (valid or not), sorted."""
        return sorted(p.stem for p in (self.directory / "results").glob("*.result"))

    def remove_partial(self) -> list[Path]:
        """Delete the temporary files of writes a killed run left half done; return them.

        Call it only while holding :meth:`lock` (another run's writes are in flight otherwise).
        """
        partial = sorted((self.directory / "results").glob(".*.tmp"))
        for path in partial:
            path.unlink(missing_ok=True)
        return partial

    def save(self, job: Job, result: Any) -> Path:
        """Store ``result`` as ``job``'s, atomically (a reader never sees half a file)."""
        payload = pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL)
        header = {
            "format": RESULT_FORMAT,
            "format_version": RESULT_FORMAT_VERSION,
            "key": job.key,
            "job": job.document,
            "payload": {
                "encoding": "pickle",
                "bytes": len(payload),
                "sha256": hashlib.sha256(payload).hexdigest(),
            },
        }

        def write(stream: BinaryIO) -> None:
            stream.write(json.dumps(header, sort_keys=True).encode("utf-8") + b"\n")
            stream.write(payload)

        return write_atomically(self.path(job.key), write)

    def load(self, job: Job) -> Stored:
        """``job``'s stored result, checked (module docstring); corrupt says why."""
        try:
            data = self.path(job.key).read_bytes()
        except FileNotFoundError:
            return Stored(Status.MISSING)
        except OSError as exc:
            return Stored(Status.CORRUPT, reason=f"unreadable ({exc})")
        try:
            return Stored(Status.VALID, _decode(data, job.key))
        except _Corrupt as exc:
            return Stored(Status.CORRUPT, reason=str(exc))

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the store for one run; another run gets :class:`~powercube_snac.ResultStoreError`."""
        path = self.directory / "lock"
        with path.open("a+", encoding="utf-8") as stream:
            if fcntl is not None:
                try:
                    fcntl.flock(stream.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError as exc:
                    stream.seek(0)
                    holder = stream.read().strip() or "unknown"
                    raise ResultStoreError(
                        str(self.directory),
                        f"another run (process {holder}) is using it; wait for it to end or give "
                        "another store folder",
                    ) from exc
            stream.seek(0)
            stream.truncate()
            stream.write(str(os.getpid()))
            stream.flush()
            yield


def _decode(data: bytes, key: str) -> Any:
    """The result in a result file's bytes, or :class:`_Corrupt` saying which check failed."""
    line, newline, payload = data.partition(b"\n")
    if not newline:
        raise _Corrupt("no header line (the file is truncated or not a result file)")
    try:
        header = json.loads(line)
        kind, version = header["format"], header["format_version"]
        stored_key, document, about = header["key"], header["job"], header["payload"]
        size, checksum = int(about["bytes"]), str(about["sha256"])
        document_matches = document_key(document) == key
    except (ValueError, KeyError, TypeError) as exc:
        raise _Corrupt(f"unreadable header ({exc})") from exc
    if (kind, version) != (RESULT_FORMAT, RESULT_FORMAT_VERSION):
        raise _Corrupt(f"format {kind!r} version {version!r}, not {RESULT_FORMAT!r} {RESULT_FORMAT_VERSION}")
    if stored_key != key or not document_matches:
        raise _Corrupt("it holds another job's result (its key or job document does not match its name)")
    if len(payload) != size:
        raise _Corrupt(f"the payload has {len(payload)} bytes, its header says {size} (truncated)")
    if hashlib.sha256(payload).hexdigest() != checksum:
        raise _Corrupt("the payload's SHA-256 does not match its header (the file was changed)")
    try:
        return pickle.loads(payload)
    except Exception as exc:
        raise _Corrupt(f"the payload does not unpickle ({type(exc).__name__}: {exc})") from exc

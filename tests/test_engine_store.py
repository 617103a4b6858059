"""The result store and the runner over it: kept, reused, checked, never trusted when corrupt."""

from __future__ import annotations

import hashlib
import json
import pickle
import re
from collections.abc import Callable
from pathlib import Path

import pytest

import powercube_snac as ps
from engine_workload import comparable, jobs
from powercube_snac.engine import InProcess, Job, Ledger, ResultStore, Status, run_jobs


@pytest.fixture(scope="module")
def blocks() -> list[Job]:
    return jobs(3, runs=2, steps=20)


@pytest.fixture(scope="module")
def expected(blocks: list[Job]) -> list[dict]:
    return [comparable(r) for r in run_jobs(blocks, executor=InProcess(), progress=False)]


def run(blocks: list[Job], store: ResultStore | Path) -> list[dict]:
    return [comparable(r) for r in run_jobs(blocks, executor=InProcess(), store=store, progress=False)]


def test_a_stored_run_equals_an_unstored_one_and_a_rerun_computes_nothing(
    tmp_path: Path, blocks: list[Job], expected: list[dict]
) -> None:
    assert run(blocks, tmp_path) == expected
    store = ResultStore(tmp_path)
    assert store.keys() == sorted(job.key for job in blocks)
    assert run(blocks, tmp_path) == expected
    first, second = _runs(store.ledger)
    assert [e for e, _ in first] == ["start", "submit", "submit", "submit", "finish", "finish", "finish"]
    assert [e for e, _ in second] == ["start", "reuse", "reuse", "reuse"]
    assert store.ledger.reruns() == []


def test_jobs_with_one_key_run_once_and_results_keep_job_order(
    tmp_path: Path, blocks: list[Job], expected: list[dict]
) -> None:
    twice = [blocks[2], blocks[0], blocks[2]]
    assert run(twice, tmp_path) == [expected[2], expected[0], expected[2]]
    assert sorted(ResultStore(tmp_path).ledger.counts("submit").values()) == [1, 1]


def _runs(ledger: Ledger) -> list[list[tuple[str, str | None]]]:
    runs: dict[str, list[tuple[str, str | None]]] = {}
    for entry in ledger.entries():
        runs.setdefault(entry.run, []).append((entry.event, entry.key))
    return list(runs.values())


def _truncate(data: bytes) -> bytes:
    return data[: len(data) - 10]


def _flip_payload_byte(data: bytes) -> bytes:
    return data[:-5] + bytes([data[-5] ^ 0x01]) + data[-4:]


def _garbage_header(data: bytes) -> bytes:
    return b"{not json" + data[data.index(b"\n") :]


def _no_newline(data: bytes) -> bytes:
    return data[: data.index(b"\n")]


def _other_job(data: bytes) -> bytes:
    line, _, payload = data.partition(b"\n")
    header = json.loads(line)
    header["job"]["inputs"]["seed"] += 1
    return json.dumps(header).encode() + b"\n" + payload


def _repickled_other_payload(data: bytes) -> bytes:
    line, _, _ = data.partition(b"\n")
    header = json.loads(line)
    payload = pickle.dumps("not the result")[:-1]  # consistent header, payload cut short of STOP
    header["payload"] = {
        "encoding": "pickle",
        "bytes": len(payload),
        "sha256": hashlib.sha256(payload).hexdigest(),
    }
    return json.dumps(header).encode() + b"\n" + payload


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (_truncate, "the payload has .* bytes, its header says .* \\(truncated\\)"),
        (_flip_payload_byte, "SHA-256 does not match"),
        (_garbage_header, "unreadable header"),
        (_no_newline, "no header line"),
        (_other_job, "holds another job's result"),
        (_repickled_other_payload, "does not unpickle"),
        (lambda data: b"", "no header line"),
    ],
)
def test_a_corrupt_stored_result_is_recomputed_and_said_so(
    tmp_path: Path, blocks: list[Job], expected: list[dict], damage: Callable[[bytes], bytes], reason: str
) -> None:
    run(blocks, tmp_path)
    store = ResultStore(tmp_path)
    path = store.path(blocks[1].key)
    path.write_bytes(damage(path.read_bytes()))
    loaded = store.load(blocks[1])
    assert loaded.status is Status.CORRUPT
    assert loaded.value is None
    message = f"stored result {re.escape(str(path))} is corrupt: .*{reason}.*; computing it again"
    with pytest.warns(ps.exceptions.EngineWarning, match=message):
        assert run(blocks, tmp_path) == expected
    assert store.load(blocks[1]).status is Status.VALID
    last = _runs(store.ledger)[-1]
    assert ("corrupt", blocks[1].key) in last
    assert [e for e, k in last if k == blocks[1].key] == ["corrupt", "submit", "finish"]
    assert [e for e, k in last if k == blocks[0].key] == ["reuse"]


def test_a_missing_result_is_missing_not_corrupt(tmp_path: Path, blocks: list[Job]) -> None:
    assert ResultStore(tmp_path).load(blocks[0]).status is Status.MISSING


def test_a_result_file_names_its_job_and_checksum(tmp_path: Path, blocks: list[Job]) -> None:
    run(blocks[:1], tmp_path)
    data = ResultStore(tmp_path).path(blocks[0].key).read_bytes()
    header = json.loads(data.partition(b"\n")[0])
    assert header["format"] == "powercube-snac-result"
    assert header["key"] == blocks[0].key
    assert header["job"] == blocks[0].document
    assert header["payload"]["encoding"] == "pickle"
    assert header["payload"]["bytes"] == len(data.partition(b"\n")[2])


def test_half_written_files_of_a_killed_run_are_removed(tmp_path: Path, blocks: list[Job]) -> None:
    store = ResultStore(tmp_path)
    partial = store.path(blocks[0].key).with_name(f".{blocks[0].key}.result.x1y2.tmp")
    partial.write_bytes(b"half")
    run(blocks[:1], tmp_path)
    assert not partial.exists()
    assert store.keys() == [blocks[0].key]


def test_one_run_at_a_time_per_store(tmp_path: Path, blocks: list[Job]) -> None:
    store = ResultStore(tmp_path)
    busy = r"another run \(process \d+\) is using it"
    with store.lock(), pytest.raises(ps.exceptions.ResultStoreError, match=busy):
        run(blocks[:1], ResultStore(tmp_path))


def test_a_file_is_not_a_store(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(ps.exceptions.ResultStoreError, match="is a file, not a folder"):
        ResultStore(tmp_path / "file")


def test_only_jobs_are_run(tmp_path: Path) -> None:
    with pytest.raises(ps.InvalidInputError, match=r"jobs \[0\] are not powercube_snac.engine.Job"):
        run_jobs([print], executor=InProcess())  # type: ignore[list-item]


def test_the_ledger_skips_a_torn_line_and_counts_reruns(tmp_path: Path) -> None:
    ledger = Ledger(tmp_path / "ledger.jsonl")
    ledger.record("r1", "submit", ["a", "b"])
    ledger.record("r1", "finish", ["a"])
    ledger.record("r2", "submit", ["a"])
    with ledger.path.open("a") as stream:
        stream.write('{"run": "r2", "event": "fin')
    assert [e.event for e in ledger.entries()] == ["submit", "submit", "finish", "submit"]
    assert ledger.counts("submit") == {"a": 2, "b": 1}
    assert ledger.reruns() == ["a"]
    with pytest.raises(ValueError, match="unknown ledger event"):
        ledger.record("r3", "ran")

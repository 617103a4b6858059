"""Atomic writes: all or nothing, and the permissions an ordinary file would get."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from powercube_snac.files import write_atomically, write_text_atomically


def test_writes_and_replaces(tmp_path: Path) -> None:
    path = write_text_atomically(tmp_path / "sub" / "report.json", "one")
    assert path.read_text() == "one"
    write_text_atomically(path, "two")
    assert path.read_text() == "two"
    assert sorted(p.name for p in path.parent.iterdir()) == ["report.json"]


def test_failure_leaves_the_old_file_and_no_debris(tmp_path: Path) -> None:
    path = write_text_atomically(tmp_path / "critic.npz", "old")

    def explode(stream: object) -> None:
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError, match="disk on fire"):
        write_atomically(path, explode)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["critic.npz"]


def test_mode_follows_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        path = write_text_atomically(tmp_path / "plot.png", "x")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644

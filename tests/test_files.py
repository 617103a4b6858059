"""Atomic writes: all or nothing (also when the writer is killed), and an ordinary file's permissions."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from powercube_snac.critic import FuzzyCritic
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


def _child(script: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)


def test_a_writer_killed_mid_write_leaves_the_old_file(tmp_path: Path) -> None:
    path = write_text_atomically(tmp_path / "report.json", "old")
    child = _child(
        "import sys, time\n"
        "from powercube_snac.files import write_atomically\n"
        "def slow(stream):\n"
        "    stream.write(b'x' * 1_000_000); stream.flush()\n"
        "    print('half written', flush=True); time.sleep(60)\n"
        f"write_atomically({str(path)!r}, slow)\n"
    )
    assert child.stdout is not None and child.stdout.readline().strip() == "half written"
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=30)
    assert path.read_text() == "old"
    # The kill leaves the half-written temporary file (hidden, beside it), never in its place.
    debris = [p for p in tmp_path.iterdir() if p != path]
    assert len(debris) == 1 and debris[0].name.startswith(".report.json.") and debris[0].stat().st_size > 0


def test_a_critic_saved_in_a_loop_and_killed_anywhere_still_loads(tmp_path: Path) -> None:
    path = tmp_path / "critic.npz"
    # Two critics of ~5 MB saved in turn, each save a few ms: the kill lands at a random point.
    child = _child(
        "import numpy as np\n"
        "from powercube_snac.critic import FuzzyCritic\n"
        "critics = [FuzzyCritic(np.full((40, 40, 40, 3, 3), float(v)), robot_identity='arm')\n"
        "           for v in (1, 2)]\n"
        "k = 0\n"
        "while True:\n"
        f"    critics[k % 2].save({str(path)!r}); k += 1\n"
        "    if k == 2: print('saving', flush=True)\n"
    )
    assert child.stdout is not None and child.stdout.readline().strip() == "saving"
    time.sleep(float(np.random.default_rng(14).uniform(0.05, 0.3)))
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=30)
    weights = FuzzyCritic.load(path).weights
    assert weights.shape == (40, 40, 40, 3, 3) and np.unique(weights).size == 1

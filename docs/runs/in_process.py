"""What the scripts of ``docs/runs/`` share: a package command run in this process, quietly."""

from __future__ import annotations

import contextlib
import io
import shlex
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from powercube_snac.tables import Table, write_tables


def run_quietly(main: Callable[[Sequence[str]], int], name: str, argv: Sequence[str]) -> str:
    """Run the command ``python -m powercube_snac.NAME ARGV`` through its ``main(argv)``; what it printed.

    Raises:
        SystemExit: The command failed (its status and command line).
    """
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = main(list(argv))
    if status != 0:
        raise SystemExit(f"python -m powercube_snac.{name} {shlex.join(argv)} exited with {status}")
    return printed.getvalue()


#: The repository's root, from which the docs give every command.
ROOT = Path(__file__).resolve().parents[2]


def from_root(argument: str) -> str:
    """``argument``, if it names a file inside the repository, relative to its root; else as it is."""
    if argument.startswith("-") or not Path(argument).suffix[1:].isalpha():
        return argument
    path = Path(argument).resolve()
    inside = path.is_relative_to(ROOT) and path.parent.exists()
    return path.relative_to(ROOT).as_posix() if inside else argument


def command_line(script: str, argv: Sequence[str]) -> str:
    """The command line that reruns ``docs/runs/SCRIPT`` with ``argv`` from the repository's root."""
    return shlex.join(["python", f"docs/runs/{script}", *map(from_root, argv)])


def write_run(path: Path, script: str, argv: Sequence[str], name: str, table: Table, started: float) -> None:
    """Write the table file of a run of ``docs/runs/SCRIPT ARGV`` begun at ``started`` (``perf_counter``).

    The file holds the table ``name``, the command that reruns the run and the run's minutes.
    """
    minutes = (time.perf_counter() - started) / 60
    write_tables(path, command_line(script, argv), {name: table}, figures={"run_minutes": round(minutes, 1)})
    print(f"wrote {path} in {minutes:.1f} min")

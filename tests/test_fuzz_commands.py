"""Fuzzing the two commands with bad arguments: exit status 2, one line on stderr, no traceback.

Each argument list holds one bad argument (at a random place) among good ones
for other options, so that no example starts a real run.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fuzzing import call, fuzz, run_main
from powercube_snac.commands.train import main as train_main
from powercube_snac.compare import main as compare_main

Main = Callable[[Sequence[str] | None], int]
Arguments = dict[str, st.SearchStrategy[list[str]]]


def _words(*choices: list[str]) -> st.SearchStrategy[list[str]]:
    return st.sampled_from(list(choices))


_GARBAGE = str(Path(__file__).resolve())  # a file that is not a critic
_COMMON_BAD: Arguments = {
    "--seed": _words(["--seed", "-1"], ["--seed", "abc"], ["--seed", "1.5"], ["--seed"]),
    "--urdf": _words(
        ["--urdf", "missing.urdf", "--tip", "t"], ["--urdf", _GARBAGE, "--tip", "t"], ["--urdf", "x"]
    ),
    "--tip": _words(["--tip", "tool0"]),
    "unknown": _words(["--bogus"], ["-x"], ["extra"], ["--seed=1=2"], ["--"]),
}
COMMANDS: dict[str, tuple[Main, Arguments, Arguments]] = {
    "compare": (
        compare_main,
        {
            **_COMMON_BAD,
            "--runs": _words(["--runs", "0"], ["--runs", "-3"], ["--runs", "x"]),
            "--steps": _words(["--steps", "0"], ["--steps", "1e3"]),
            "--costs": _words(["--costs", "cubic"], ["--costs"]),
            "--experiments": _words(["--experiments", "circle"]),
            "--controllers": _words(["--controllers", "pid"]),
            "--critic": _words(["--critic", "missing.npz"], ["--critic", _GARBAGE]),
            "--json": _words(["--json", "."], ["--json", ""]),
            "--plots": _words(["--plots", _GARBAGE]),
        },
        {
            "--seed": _words(["--seed", "3"]),
            "--runs": _words(["--runs", "2"]),
            "--steps": _words(["--steps", "5"]),
            "--costs": _words(["--costs", "quadratic"]),
            "--experiments": _words(["--experiments", "fixed-target"]),
            "--controllers": _words(["--controllers", "minimum-norm"]),
            "--quick": _words(["--quick"]),
            "--no-optimal": _words(["--no-optimal"]),
            "--no-progress": _words(["--no-progress"]),
        },
    ),
    "training": (
        train_main,
        {
            **_COMMON_BAD,
            "--targets": _words(["--targets", "0"], ["--targets", "-5"], ["--targets", "1e5"]),
            "--grid": _words(["--grid", "1"], ["--grid", "0"], ["--grid", "two"]),
            "--K": _words(["--K", "0"], ["--K", "2"], ["--K", "nan"], ["--K", "inf"], ["--K", "-0.5"]),
            "--learning-rate": _words(["--learning-rate", "0"], ["--learning-rate", "nan"]),
            "--batch": _words(["--batch", "0"], ["--batch", "-1"]),
            "--cube": _words(
                ["--cube", "1", "2", "3"],
                ["--cube", *["0.7", "0.25", "0.3", "0.2", "-0.25", "0"]],
                ["--cube", *["0", "0", "nan", "1", "1", "1"]],
            ),
            "--cost": _words(["--cost", "cubic"]),
            "--out": _words(["--out", "."]),
            "--report": _words(["--report", ""]),
        },
        {
            "--seed": _words(["--seed", "1"]),
            "--grid": _words(["--grid", "3"]),
            "--cost": _words(["--cost", "joint-limit"]),
            "--batch": _words(["--batch", "8"]),
            "--K": _words(["--K", "0.5"]),
            "--normalized": _words(["--normalized"]),
            "--no-progress": _words(["--no-progress"]),
        },
    ),
}


@st.composite
def bad_argv(draw: st.DrawFn, command: str) -> list[str]:
    _, bad, good = COMMANDS[command]
    option = draw(st.sampled_from(sorted(bad)))
    parts = [draw(good[name]) for name in sorted(good) if name != option and draw(st.booleans())]
    parts.insert(draw(st.integers(0, len(parts))), draw(bad[option]))
    return [word for part in parts for word in part]


@pytest.mark.parametrize("command", sorted(COMMANDS))
@fuzz(300)
@given(data=st.data())
def test_bad_arguments_exit_2_with_one_line(command: str, data: st.DataObject) -> None:
    argv = data.draw(bad_argv(command))
    main = COMMANDS[command][0]
    (status, out, err), _ = call(f"python -m powercube_snac.{command}", lambda: run_main(main, argv))
    assert status == 2, (argv, out, err)
    assert err.startswith("error: ") and err.endswith("\n") and err.count("\n") == 1, (argv, err)
    assert "Traceback" not in err and out == "", argv


@pytest.mark.parametrize(
    ("module", "argv", "message"),
    [
        ("powercube_snac.compare", ["--seed", "-1"], "error: argument --seed: must be an integer >= 0"),
        ("powercube_snac.training", ["--K", "nan"], "error: argument --K: must be a finite number"),
        ("powercube_snac.training", ["--targets", "0"], "error: targets must be a positive integer, got 0"),
    ],
)
def test_the_process_exits_2(module: str, argv: list[str], message: str) -> None:
    done = subprocess.run([sys.executable, "-m", module, *argv], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith(message) and done.stderr.count("\n") == 1, done.stderr

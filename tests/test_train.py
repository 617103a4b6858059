"""The training command line, ``python -m powercube_snac.training``, on URDF arms."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.commands.train import main
from powercube_snac.robots.examples import EXAMPLE_ROBOTS, example_robot, example_robot_data_path

SMALL = ["--targets", "300", "--seed", "2"]


def urdf(name: str) -> list[str]:
    path, tip = EXAMPLE_ROBOTS[name]
    return ["--urdf", str(example_robot_data_path(path)), "--tip", tip]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_trains_a_urdf_arm_end_to_end(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, report = tmp_path / "critic.npz", tmp_path / "report.json"
    argv = [*urdf(name), "--cost", "joint-limit", *SMALL, "--out", str(out), "--report", str(report)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "training joint-limit" in captured.err and "300/300" in captured.err  # the progress bar
    assert f"{name} joint-limit: 300 targets" in captured.out and f"wrote {out}" in captured.out
    robot = example_robot(name)
    snac = ps.SNAC.load(out, robot)
    assert snac.cost.name == "joint-limit" and snac.critic.robot_name == name
    np.testing.assert_array_equal(snac.cost.upper, robot.upper)  # URDF limits
    written = json.loads(report.read_text())
    assert written["episodes"] == 300 and written["config"]["seed"] == 2
    assert written == snac.critic.info["training"]
    # Same command, same seed: the same critic, bit for bit.
    again = tmp_path / "again.npz"
    assert main([*urdf(name), "--cost", "joint-limit", *SMALL, "--out", str(again), "--no-progress"]) == 0
    assert ps.SNAC.load(again, robot).critic.weights.tobytes() == snac.critic.weights.tobytes()


@pytest.mark.slow
def test_runs_as_a_module(tmp_path: Path) -> None:
    out = tmp_path / "c.npz"
    command = [sys.executable, "-m", "powercube_snac.training", *urdf("ur5"), *SMALL, "--out", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, check=False, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "ur5 quadratic: 300 targets" in done.stdout and "training quadratic" in done.stderr
    assert ps.SNAC.load(out, example_robot("ur5")).critic.robot_name == "ur5"


def test_box_option(tmp_path: Path) -> None:
    out = tmp_path / "c.npz"
    cube = ["--cube", "0.3", "-0.2", "0.2", "0.6", "0.2", "0.45"]
    assert main([*urdf("panda"), *SMALL, *cube, "--out", str(out), "--no-progress"]) == 0
    critic = ps.SNAC.load(out, example_robot("panda")).critic
    np.testing.assert_array_equal(critic.lower, [0.3, -0.2, 0.2])
    np.testing.assert_array_equal(critic.upper, [0.6, 0.2, 0.45])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--urdf", "x.urdf"], "--urdf needs --tip FRAME"),
        (["--tip", "tool0"], "--tip needs --urdf"),
        (["--urdf", "missing.urdf", "--tip", "t"], "cannot load URDF missing.urdf: no such file"),
        ([*urdf("panda")[:3], "nope"], "frame 'nope' is not in the robot model; pass one of:"),
        ([*urdf("panda")[:3], "panda_link0"], "'panda_link0' is fixed to the world"),
        ([*urdf("panda")[:3], "panda_link3"], "the chain has 3 joints; a 3-D position task needs at least 4"),
        ([*urdf("panda"), "--targets", "0"], "targets must be a positive integer, got 0"),
        ([*urdf("panda"), "--targets", "-3"], "targets must be a positive integer, got -3"),
        ([*urdf("panda"), "--cube", "2", "2", "2", "3", "3", "3"], "outside or at the edge of the reachable"),
    ],
)
def test_bad_input_exits_with_a_message(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err


def test_ps_train_is_the_function_after_importing_the_command() -> None:
    import powercube_snac.commands.train

    assert ps.train is powercube_snac.training.loop.train
    assert callable(ps.train) and not isinstance(ps.train, type(powercube_snac))

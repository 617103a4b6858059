"""The shipped critics: what they hold, and that one command regenerates them bit for bit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from subprocess import STDOUT

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.controllers.shipped import pretrained_path
from powercube_snac.critic import FuzzyCritic
from powercube_snac.environment import describe_environment

COSTS = ("quadratic", "joint-limit")


@pytest.mark.parametrize("name", COSTS)
def test_shipped_critic_contents(name: str, robot: ps.Robot) -> None:
    snac = ps.pretrained(name)
    critic = snac.critic
    assert critic.robot_identity == robot.identity and critic.robot_name == "powercube"
    assert critic.weights.shape == (5, 5, 5, 3, 3)
    np.testing.assert_array_equal(critic.lower, ps.paper.CUBE_LOWER)
    np.testing.assert_array_equal(critic.upper, ps.paper.CUBE_UPPER)
    assert critic.feedback_gain == (0.5 if name == "quadratic" else 0.1)
    assert snac.cost.name == name
    report = critic.info["training"]
    assert report["config"]["targets"] == 500_000 and report["config"]["seed"] == 0


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Both shipped critics retrained by the README's command, the two runs side by side.

    Each is a separate process, so on a machine with two cores the two 500 000-target
    trainings share the wall time instead of adding up; the command and its output are the
    ones a user runs (``python -m powercube_snac.training --cost NAME --out FILE``).
    """
    out = tmp_path_factory.mktemp("regenerated")
    files = {name: out / f"{name}.npz" for name in COSTS}
    command = [sys.executable, "-m", "powercube_snac.training", "--no-progress", "--cost"]
    logs = {name: (out / f"{name}.log").open("w") for name in COSTS}
    runs = {
        name: subprocess.Popen([*command, name, "--out", str(file)], stdout=logs[name], stderr=STDOUT)
        for name, file in files.items()
    }
    failures = {}
    for name, run in runs.items():
        run.wait()
        logs[name].close()
        if run.returncode != 0:
            failures[name] = (out / f"{name}.log").read_text()
    assert not failures, failures
    return files


@pytest.mark.slow
@pytest.mark.parametrize("name", COSTS)
def test_one_command_regenerates_the_shipped_critic(name: str, regenerated: dict[str, Path]) -> None:
    shipped = FuzzyCritic.load(pretrained_path(name))
    fresh = FuzzyCritic.load(regenerated[name])
    recorded = {k: v for k, v in shipped.info.get("environment", {}).items() if k != "cores"}
    here = {k: v for k, v in describe_environment().items() if k != "cores"}
    if recorded == here:
        # Same CPU and numeric libraries as when the file was made: the very same bits.
        assert fresh.weights.tobytes() == shipped.weights.tobytes()
        assert fresh.info["training"]["steps"] == shipped.info["training"]["steps"]
    else:
        # LAPACK kernels and numpy's SIMD loops are picked by CPU, so other machines round
        # differently; the training must still land on a critic of the same quality.
        before, after = fresh.info["training"]["residual_before"], fresh.info["training"]["residual_after"]
        assert before == pytest.approx(shipped.info["training"]["residual_before"], rel=1e-6)
        assert after == pytest.approx(shipped.info["training"]["residual_after"], abs=0.02)

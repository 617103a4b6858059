"""The shipped critics: what they hold, and that one command regenerates them bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.commands.train import main as train_main
from powercube_snac.controllers.shipped import pretrained_path
from powercube_snac.critic import FuzzyCritic
from powercube_snac.environment import describe_environment


@pytest.mark.parametrize("name", ["quadratic", "joint-limit"])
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


def _regenerate(name: str, tmp_path: Path) -> FuzzyCritic:
    out = tmp_path / f"{name}.npz"
    assert train_main(["--cost", name, "--out", str(out), "--no-progress"]) == 0
    return FuzzyCritic.load(out)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["quadratic", "joint-limit"])
def test_one_command_regenerates_the_shipped_critic(name: str, tmp_path: Path) -> None:
    shipped = FuzzyCritic.load(pretrained_path(name))
    fresh = _regenerate(name, tmp_path)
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

"""Adding a third cost touches the cost family and its registry only.

``MidRangeCost`` weighs each joint by how far it is from mid-range,
R_i = 1 + c (theta_i - mid_i)^2 / span_i^2: a configuration-dependent,
stateless R. It is defined here and registered in ``powercube_snac.costs.COSTS``
for the test; nothing else in the package learns of it. It then trains, steps,
saves and reloads, runs every experiment with every controller, is chosen by
name on the command line, and gets its optimum.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.compare import main as compare_main
from powercube_snac.comparison import Settings, run_comparison
from powercube_snac.costs import COSTS, Cost, InputWeights, SmoothWeights, make_cost
from powercube_snac.experiments import paper_setup
from powercube_snac.optimal import NAME as OPTIMAL


class MidRangeCost(Cost):
    """R_i = 1 + c ((theta_i - mid_i) / span_i)^2 on the robot's limits."""

    name = "mid-range"

    def __init__(
        self, lower: np.ndarray, upper: np.ndarray, *, c: float = 4.0, feedback_gain: float = 0.5
    ) -> None:
        super().__init__(len(lower), feedback_gain)
        self.lower, self.upper, self.c = np.asarray(lower, float), np.asarray(upper, float), float(c)

    @classmethod
    def for_robot(cls, robot: ps.Robot, **params: Any) -> Cost:
        return cls(robot.lower, robot.upper, **params)

    @classmethod
    def from_params(cls, nq: int, params: dict[str, Any]) -> Cost:
        rest = {k: v for k, v in params.items() if k not in ("lower", "upper")}
        return cls(np.asarray(params["lower"]), np.asarray(params["upper"]), **rest)

    def params(self) -> dict[str, Any]:
        return {
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "c": self.c,
            "feedback_gain": self.feedback_gain,
        }

    def _scaled(self, q: np.ndarray) -> np.ndarray:
        return (np.asarray(q, float) - 0.5 * (self.lower + self.upper)) / (self.upper - self.lower)

    def input_weights(self, q: np.ndarray, state: Any) -> InputWeights:
        return InputWeights(1.0 + self.c * self._scaled(q) ** 2, None)

    def smooth_weights(self, Q: np.ndarray, switch: float | str) -> SmoothWeights:
        u = self._scaled(Q)
        sqrt_R = np.sqrt(1.0 + self.c * u**2)
        d_this = self.c * u / (sqrt_R * (self.upper - self.lower))
        return SmoothWeights(sqrt_R, d_this, np.zeros_like(sqrt_R))


@pytest.fixture()
def registered(monkeypatch: pytest.MonkeyPatch) -> type[Cost]:
    monkeypatch.setitem(COSTS, MidRangeCost.name, MidRangeCost)
    return MidRangeCost


TINY = {"targets": 300, "pool": 300, "held_out": 50, "targets_per_pass": 100, "progress": False}


def test_a_registered_cost_trains_steps_saves_and_reloads(
    registered: type[Cost], robot: ps.Robot, tmp_path: Path
) -> None:
    snac = ps.train(robot, "mid-range", cube=paper_setup().box, seed=0, **TINY)
    assert snac.cost.name == "mid-range" and snac.cost.constant_R is None
    q = robot.solve_position([0.45, 0.0, 0.15], np.full(robot.nq, 0.3))
    dq = snac.step(q, [0.40, 0.05, 0.15])
    R = snac.cost.input_weights(q, None).R
    _, J = robot.kinematics(q)
    # eq. (13) with this cost's R: dq = R^-1 J^T lambda, so R dq lies in the row space of J.
    assert np.linalg.matrix_rank(np.vstack([J, R * dq]), tol=1e-9) == 3
    loaded = ps.SNAC.load(snac.save(tmp_path / "mid.npz"), robot)
    assert type(loaded.cost) is MidRangeCost and loaded.cost.params() == snac.cost.params()
    assert np.array_equal(loaded.step(q, [0.40, 0.05, 0.15]), dq)


def test_a_registered_cost_runs_every_experiment_and_gets_its_optimum(
    registered: type[Cost], robot: ps.Robot
) -> None:
    cost = make_cost(robot, "mid-range")
    snac = ps.train(robot, cost, cube=paper_setup().box, seed=0, **TINY)
    settings = Settings(runs=2, steps=30, cycles=1)
    comparison = run_comparison(
        robot,
        [cost],
        critics=lambda c: ps.SNAC(robot, snac.critic, c),
        experiments=["fixed-target", "ellipse"],
        controllers=["snac", "minimum-norm", "weighted-least-norm", "qp"],
        settings=settings,
    )
    reference = comparison.find("fixed-target", "mid-range", OPTIMAL)
    assert reference is not None
    optimum = np.array([t.cost for t in reference.trajectories])
    for name in ("snac", "minimum-norm", "weighted-least-norm", "qp"):
        run = comparison.find("fixed-target", "mid-range", name)
        assert run is not None and np.all(
            np.array([t.cost for t in run.trajectories]) >= optimum * (1 - 1e-9)
        )
    assert comparison.find("ellipse", "mid-range", "snac") is not None


def test_the_command_offers_a_registered_cost(
    registered: type[Cost], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["--costs", "mid-range", "--experiments", "fixed-target", "--controllers", "minimum-norm"]
    assert compare_main([*argv, "--quick", "--no-optimal", "--no-progress"]) == 0
    assert "mid-range" in capsys.readouterr().out
    with pytest.raises(ps.UnknownNameError, match="mid-range"):  # the registry names it in errors
        make_cost(ps.powercube(), "no-such-cost")

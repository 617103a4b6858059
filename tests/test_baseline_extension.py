"""Adding a controller touches its own module and the controller registry only.

``JacobianTranspose`` (Wolovich and Elliott's Jacobian-transpose method) steps
along J^T K e by the length that minimises the linearised error. It is defined
here and registered in ``powercube_snac.controllers.CONTROLLERS`` for the test;
nothing else in the package learns of it. It is then built by name with its
paper setting and its gains, chosen on the command line, run by ``compare``
through every positioning experiment (JSON rows, table columns, the ratio to the
optimum) and searched by the tuning.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.commands.compare import main as compare_main
from powercube_snac.comparison.tuning import grid, tune
from powercube_snac.controller import Controller
from powercube_snac.controllers import CONTROLLERS, available_controllers, make_controller
from powercube_snac.tasks import Task


class JacobianTranspose(Controller):
    """Dtheta = a J^T K e, a = (K e)^T J J^T (K e) / ||J J^T K e||^2."""

    name = "jacobian-transpose"
    paper_params: ClassVar[Mapping[str, float]] = {"gain": ps.paper.K_QUADRATIC}
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {"gain": (0.25, 0.5, 1.0)}

    def __init__(
        self, robot: ps.Robot, *, gain: float = 0.5, kernel: str = "auto", task: str | Task = "position"
    ) -> None:
        super().__init__(robot, kernel=kernel, task=task)
        self.gain = float(gain)

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        v = self.gain * (x_d - x)
        u = J.T @ v
        moved = J @ u
        length = float(moved @ moved)
        return u * (float(v @ moved) / length) if length > 0.0 else u


@pytest.fixture()
def registered(monkeypatch: pytest.MonkeyPatch) -> type[Controller]:
    monkeypatch.setitem(CONTROLLERS, JacobianTranspose.name, JacobianTranspose)
    return JacobianTranspose


def test_a_registered_controller_is_built_by_name_with_its_gains(
    registered: type[Controller], robot: ps.Robot, quadratic: ps.QuadraticCost
) -> None:
    assert "jacobian-transpose" in available_controllers()
    controller = make_controller("jacobian-transpose", robot, quadratic, params={"gain": 0.25})
    assert isinstance(controller, JacobianTranspose) and controller.gain == 0.25
    q = np.full(robot.nq, 0.3)
    x_d = np.array([0.45, 0.05, 0.15])
    x, J = robot.kinematics(q)
    dq = controller.step(q, x_d)
    # J^T e scaled: a descent step of the linearised error.
    assert np.linalg.matrix_rank(np.vstack([J.T @ (x_d - x), dq]), tol=1e-12) == 1
    assert np.linalg.norm(x_d - x - J @ dq) < np.linalg.norm(x_d - x)
    with pytest.raises(ps.InvalidInputError, match=r"jacobian-transpose has no gain\(s\) \['k0'\]"):
        make_controller("jacobian-transpose", robot, quadratic, params={"k0": 0.1})
    assert grid("jacobian-transpose") == [{"gain": 0.25}, {"gain": 0.5}, {"gain": 1.0}]
    choice = tune(
        robot,
        quadratic,
        "jacobian-transpose",
        "fixed-target",
        settings=ps.experiments.Settings(runs=2, steps=30, optimal=False),
    )
    assert choice.params in grid("jacobian-transpose") and choice.candidates == 3


def test_compare_runs_a_registered_controller_end_to_end(
    registered: type[Controller], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "compare.json"
    argv = ["--experiments", "fixed-target", "random-targets", "--controllers", "jacobian-transpose"]
    argv += ["minimum-norm", "--costs", "quadratic", "--quick", "--runs", "3", "--steps", "40"]
    assert compare_main([*argv, "--no-tuned", "--no-progress", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["results"]
    mine = [r for r in rows if r["controller"] == "jacobian-transpose"]
    assert {r["experiment"] for r in mine} == {"fixed-target", "random-targets"}
    for row in mine:
        assert row["params"] == {"gain": 0.5} and row["settings"] == "paper"
        assert row["metrics"]["cost_ratio_to_optimal_min"] >= 1.0 - 1e-9  # the optimum found for it too
    table = capsys.readouterr().out
    assert "jacobian-transpose" in table and "cost/best-found mean (max)" in table

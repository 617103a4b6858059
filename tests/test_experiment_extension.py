"""Adding an experiment touches its own module and the experiment registry only.

``reach-and-return`` is a new kind: each run reaches a random target of the
controller's task, then returns to where it started. It is defined here, with
its runner, its metrics record, its columns and its caption, and registered in
``powercube_snac.experiments.EXPERIMENTS`` for the test; nothing else in the
package learns of it. It is then chosen on the command line and run by
``compare`` for every task it declares (JSON rows, the table's columns, the
caption) beside the paper's experiments.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.columns import Column, Figure
from powercube_snac.commands.compare import main as compare_main
from powercube_snac.controller import Controller
from powercube_snac.costs import Cost
from powercube_snac.experiments import EXPERIMENTS, Experiment, ExperimentResult, Metrics, Settings, row_name
from powercube_snac.experiments.common import common_metrics
from powercube_snac.experiments.positioning import run_positioning, starts_in_box
from powercube_snac.tasks import Task


@dataclass(frozen=True)
class ReturnMetrics(Metrics):
    """How far the tool is from each target at the end of each half [mm], median over the runs."""

    out_error_mm_median: float | None = None
    return_error_mm_median: float | None = None


def reach_and_return(controller: Controller, cost: Cost, settings: Settings) -> ExperimentResult:
    """Each run: to a random target of the task in ``steps // 2`` steps, then back to the start's."""
    robot, task = controller.robot, controller.task
    half = max(settings.steps // 2, 1)
    starts = starts_in_box(controller, cost, settings.runs, settings.seed, settings.box)
    rng = np.random.default_rng([settings.seed, 7])
    targets = task.random_targets(robot, settings.runs, rng, settings.box, cost.joint_bounds(robot))
    runs, out, back = [], [], []
    for q0, target in zip(starts, targets):
        going = run_positioning(controller, cost, q0, target, steps=half)
        home = task.path_targets(robot, robot.positions(q0[None]), q0, np.zeros(1))[0]
        coming = run_positioning(controller, cost, going.q[-1], home, steps=half)
        runs += [going, coming]
        out.append(1e3 * going.error_norm[-1])
        back.append(1e3 * coming.error_norm[-1])
    lower, upper = cost.joint_bounds(robot)
    metrics = ReturnMetrics(
        out_error_mm_median=float(np.median(out)),
        return_error_mm_median=float(np.median(back)),
        steps_budget=half,
        success_rate=float(np.mean(np.array(back) < 0.1)),
        **common_metrics(runs, lower, upper, controller),  # type: ignore[arg-type]
    )
    name = row_name(task, "reach-and-return")
    return ExperimentResult(name, cost.name, controller.name, tuple(runs), metrics, task=task)


def return_columns(task: Task) -> list[Column]:
    return [
        Figure("out [mm] median", "out_error_mm_median", 3),
        Figure("back [mm] median", "return_error_mm_median", 3),
        Figure("violations", "limit_violations"),
        Figure("integral cost", "integral_cost", 4),
    ]


REACH_AND_RETURN = Experiment(
    "reach-and-return",
    reach_and_return,
    return_columns,
    captions={"position": "to a random target and back to the start", "pose": "as reach-and-return"},
)


@pytest.fixture()
def registered(monkeypatch: pytest.MonkeyPatch) -> Experiment:
    monkeypatch.setitem(EXPERIMENTS, REACH_AND_RETURN.name, REACH_AND_RETURN)
    return REACH_AND_RETURN


@pytest.mark.parametrize("task", ["position", "pose"])
def test_compare_runs_a_registered_experiment_for_every_task(
    registered: Experiment, task: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert row_name(ps.tasks.as_task(task), "reach-and-return") in ps.experiments.available_experiments(task)
    out = tmp_path / "compare.json"
    argv = ["--task", task, "--experiments", "reach-and-return", "--controllers", "minimum-norm", "qp"]
    argv += ["--costs", "quadratic", "--runs", "2", "--steps", "40", "--no-tuned", "--no-progress"]
    assert compare_main([*argv, "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["results"]
    expected = ("pose-" if task == "pose" else "") + "reach-and-return"
    assert {(r["experiment"], r["controller"], r["task"]) for r in rows} == {
        (expected, "minimum-norm", task),
        (expected, "qp", task),
    }
    for row in rows:
        metrics = row["metrics"]
        assert metrics["return_error_mm_median"] < metrics["out_error_mm_median"] + 100.0
        assert metrics["steps_to_0.1mm_median"] is None  # a SPEC section 8 field this kind does not fill
    text = capsys.readouterr().out
    assert f"== {expected} ==" in text and "back [mm] median" in text
    assert ("as reach-and-return" if task == "pose" else "to a random target and back") in text


def test_an_experiment_without_columns_is_refused(registered: Experiment) -> None:
    """A missing column set is an error, not a fallback: the record requires them."""
    with pytest.raises(TypeError):
        Experiment("no-columns", reach_and_return)  # type: ignore[call-arg]

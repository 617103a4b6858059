"""Adding a task touches its own module and the task registry only.

``TipAxisTask`` is a 5-D task: the tip position and the direction of the tool's
z axis (a drill, a spray nozzle: the roll about the axis is free). The error is
``e = [p_d - p, l B_d^T (a_d - a)]`` with ``B_d`` an orthonormal basis of the
plane normal to the target axis ``a_d``, so its Jacobian is exact:
``J = [J_v; -l B_d^T [a]_x J_w]`` (the axis moves by ``w x a``). It is defined
here, with its targets, error measures, metrics, columns and training space, and
registered in ``powercube_snac.tasks.TASKS`` for the test; nothing else in the
package learns of it. A SNAC is then trained for it, steps, saves and reloads,
and ``compare --task tip-axis`` runs it beside the baselines (JSON rows, the
table's columns, the optimum of the 5-D error).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.columns import Column, Figure
from powercube_snac.commands.compare import main as compare_main
from powercube_snac.experiments import paper_setup
from powercube_snac.tasks import POSITION, TASKS, ErrorMeasure, ErrorRecord, PoseTask, Task, TrainingSpace
from powercube_snac.tasks.task import steps_summary
from powercube_snac.validation import as_vector

#: The angle between the tool axis and the target axis [rad]: reached below 1 mrad.
AXIS = ErrorMeasure("axis", "mrad", 1e3, 1e-3, 0.01)


def normal_basis(axis: np.ndarray) -> np.ndarray:
    """Two orthonormal rows spanning the plane normal to the unit ``axis``, ``(2, 3)``."""
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    first = np.cross(axis, helper)
    first /= np.linalg.norm(first)
    return np.stack([first, np.cross(axis, first)])


class TipAxisTask(Task):
    """Tip position and tool axis (the z axis of the tip frame), 5-D; targets ``[p_d, a_d]``."""

    name = "tip-axis"
    dim = 5
    measures = (POSITION, AXIS)
    experiment_prefix = "axis-"

    def __init__(self, length: float = 1.0) -> None:
        self.length = float(length)

    def params(self) -> dict[str, object]:
        return {"name": self.name, "length": self.length}

    def check_target(self, target: object) -> np.ndarray:
        value = as_vector(target, 6, "tip-axis target [p_d, a_d]").copy()
        norm = float(np.linalg.norm(value[3:]))
        if not norm > 0.0:
            raise ps.InvalidInputError("the target axis must not be zero")
        value[3:] /= norm
        return value

    def _frame(self, robot: ps.Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        placement, J6 = robot.pose_kinematics(q, check=False)
        return np.array(placement.translation), np.array(placement.rotation[:, 2]), J6

    def kinematics(self, robot: ps.Robot, q: np.ndarray, target: object) -> tuple[np.ndarray, ...]:  # type: ignore[override]
        goal = np.asarray(target)
        p, a, J6 = self._frame(robot, q)
        B = normal_basis(goal[3:])
        skew = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        x = np.concatenate([p, self.length * (B @ a)])
        x_d = np.concatenate([goal[:3], self.length * (B @ goal[3:])])
        J = np.vstack([J6[:3], -self.length * (B @ skew @ J6[3:])])
        return x, J, x_d

    def errors(self, robot: ps.Robot, q: object, target: object) -> dict[str, float]:
        goal = self.check_target(target)
        p, a, _ = self._frame(robot, robot.check_configuration(q))
        return {
            "position": float(np.linalg.norm(goal[:3] - p)),
            "axis": float(np.arccos(np.clip(a @ goal[3:], -1.0, 1.0))),
        }

    def _of(self, placements: Sequence[Any]) -> np.ndarray:
        return np.array([np.concatenate([t.translation, t.rotation[:, 2]]) for t in placements])

    def fixed_target(self, robot, position, bounds, box):  # type: ignore[no-untyped-def]
        homogeneous = PoseTask().fixed_target(robot, position, bounds, box)
        return np.concatenate([homogeneous[:3, 3], homogeneous[:3, 2]])

    def random_targets(self, robot, n, rng, box, bounds):  # type: ignore[no-untyped-def]
        return self._of(PoseTask().random_targets(robot, n, rng, box, bounds))

    def path_targets(self, robot, points, q0, angles):  # type: ignore[no-untyped-def]
        axis = np.array(robot.pose_kinematics(q0)[0].rotation[:, 2])
        return np.array([np.concatenate([p, axis]) for p in points])

    def positioning_fields(self, runs: Sequence[ErrorRecord]) -> dict[str, Any]:
        steps = steps_summary(runs, self.measures)
        axis30 = [1e3 * run.errors["axis"][min(30, len(run.errors["axis"]) - 1)] for run in runs]
        return {
            "steps_to_tip_and_axis_median": float(np.median(steps))
            if np.isfinite(np.median(steps))
            else None,
            "axis_error_after_30_steps_mrad_median": float(np.median(axis30)),
            "success_rate": float(np.isfinite(steps).mean()),
        }

    def positioning_columns(self) -> list[Column]:
        return [
            Figure("steps to 0.1 mm + 1 mrad (median)", "steps_to_tip_and_axis_median", 1),
            Figure("axis @30 [mrad]", "axis_error_after_30_steps_mrad_median", 3),
            Figure("success", "success_rate", 2),
        ]

    def training_space(self, robot: ps.Robot) -> TrainingSpace:
        return TipAxisSpace(self, robot)


class TipAxisSpace(TrainingSpace):
    """Targets ``[p, a]`` of the start pool's placements whose tip lies in the ball."""

    goal_shape = (6,)

    def prepare(self, pool: np.ndarray) -> None:
        self._goals = self.current_goals(pool)

    def ball_targets(self, rng, n, lower, upper, centre, radius):  # type: ignore[no-untyped-def]
        inside = np.flatnonzero(np.linalg.norm(self._goals[:, :3] - centre, axis=1) < radius)
        inside = inside if inside.size else np.array([0])
        return self._goals[inside[rng.integers(0, len(inside), size=n)]]

    def held_out_targets(self, rng, n, lower, upper, joint_lower, joint_upper):  # type: ignore[no-untyped-def]
        Q = self.robot.sample_configurations(
            n, lower, upper, seed=rng, joint_lower=joint_lower, joint_upper=joint_upper
        )
        return self.current_goals(Q)

    def kinematics_into(self, Q, goals, X, J):  # type: ignore[no-untyped-def]
        X_d = np.empty_like(X)
        for i, (q, goal) in enumerate(zip(Q, goals)):
            X[i], J[i], X_d[i] = self.task.kinematics(self.robot, q, goal)
        return X_d

    def current_goals(self, Q: np.ndarray) -> np.ndarray:
        return self.task._of([self.robot.pose_kinematics(q, check=False)[0] for q in Q])  # type: ignore[attr-defined]


@pytest.fixture()
def registered(monkeypatch: pytest.MonkeyPatch) -> type[Task]:
    monkeypatch.setitem(TASKS, TipAxisTask.name, TipAxisTask)
    return TipAxisTask


TINY = {"targets": 300, "pool": 300, "held_out": 50, "targets_per_pass": 100, "progress": False}


def test_the_jacobian_is_the_derivative_of_the_task_value(registered: type[Task], robot: ps.Robot) -> None:
    task = ps.tasks.as_task("tip-axis", length=0.5)
    rng = np.random.default_rng(3)
    q = rng.uniform(-1.0, 1.0, size=robot.nq)
    goal = task.check_target([0.45, 0.0, 0.15, 0.0, 0.0, 1.0])
    _, J, _ = task.kinematics(robot, q, goal)
    h = 1e-6
    numeric = np.array(
        [
            (task.kinematics(robot, q + d, goal)[0] - task.kinematics(robot, q - d, goal)[0]) / (2 * h)
            for d in np.eye(robot.nq) * h
        ]
    ).T
    np.testing.assert_allclose(J, numeric, atol=1e-7)


def test_a_registered_task_trains_steps_saves_and_reloads(
    registered: type[Task], robot: ps.Robot, tmp_path: Path
) -> None:
    snac = ps.train(robot, "quadratic", task="tip-axis", cube=paper_setup().box, seed=0, **TINY)
    assert snac.task.name == "tip-axis" and snac.critic.weights.shape[3:] == (5, 5)
    q = robot.sample_configurations(1, *paper_setup().box, seed=2)[0]
    target = TipAxisTask()._of(ps.tasks.pose_targets(robot, 1, *paper_setup().box, seed=5))[0]  # reachable
    dq = snac.step(q, target)
    assert dq.shape == (robot.nq,) and np.isfinite(dq).all()
    loaded = ps.SNAC.load(snac.save(tmp_path / "axis.npz"), robot)
    assert loaded.task == snac.task and np.array_equal(loaded.step(q, target), dq)
    baseline = ps.baselines.MinimumNorm(robot, task="tip-axis")
    for _ in range(40):
        q = np.clip(q + baseline.step(q, target), robot.lower, robot.upper)
    errors = baseline.task.errors(robot, q, target)
    assert errors["position"] < 1e-3 and errors["axis"] < 1e-2


def test_compare_runs_a_registered_task_end_to_end(
    registered: type[Task], robot: ps.Robot, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    critic = ps.train(robot, "quadratic", task="tip-axis", cube=paper_setup().box, seed=0, **TINY).save(
        tmp_path / "axis.npz"
    )
    out = tmp_path / "compare.json"
    argv = ["--task", "tip-axis", "--experiments", "fixed-target", "random-targets", "--costs", "quadratic"]
    argv += ["--controllers", "snac", "minimum-norm", "pink", "--critic", str(critic), "--runs", "2"]
    argv += ["--steps", "40", "--no-tuned", "--no-progress", "--json", str(out)]
    assert compare_main(argv) == 0
    document = json.loads(out.read_text())
    rows = {(r["experiment"], r["controller"]): r for r in document["results"]}
    assert set(rows) == {
        (e, c)
        for e in ("axis-fixed-target", "axis-random-targets")
        for c in ("snac", "minimum-norm", "optimal")
    }
    for (_, controller), row in rows.items():
        assert row["task"] == "tip-axis" and row["task_params"] == {"length": 1.0}
        assert "axis_error_after_30_steps_mrad_median" in row["metrics"]
        if controller != "optimal":
            assert row["metrics"]["cost_ratio_to_optimal_min"] >= 1.0 - 1e-9
    assert any("pink" in reason and "tool-frame task" in reason for reason in document["skipped"])
    text = capsys.readouterr().out
    assert "== axis-random-targets ==" in text and "axis @30 [mrad]" in text

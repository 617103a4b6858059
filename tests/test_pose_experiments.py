"""Pose experiments: fixed and random reachable poses, the pose ellipse, ``compare --task pose``."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac import paper
from powercube_snac.compare import main
from powercube_snac.comparison.report import render
from powercube_snac.comparison.run import Comparison, run_comparison
from powercube_snac.controller import Controller
from powercube_snac.controllers import make_controller
from powercube_snac.experiments import (
    EllipsePath,
    Settings,
    available_experiments,
    ellipse,
    find_experiment,
    fixed_target,
    random_targets,
)
from powercube_snac.tasks import ORIENTATION, POSITION, PoseTask
from powercube_snac.tasks.task import steps_within


def fixed_pose(controller: Controller, cost: ps.Cost, position: object) -> np.ndarray:
    """The pose task's fixed target at ``position``, inside the cost's bounds, tips in the paper's cube."""
    robot = controller.robot
    return PoseTask().fixed_target(
        robot, position, cost.joint_bounds(robot), (paper.CUBE_LOWER, paper.CUBE_UPPER)
    )


def ellipse_poses(path: EllipsePath, robot: ps.Robot, q0: np.ndarray, turn: float) -> list[pin.SE3]:
    """The pose task's targets along the path's first cycle, turned by ``turn`` over it."""
    k = np.arange(path.instants_per_cycle + 1)
    return PoseTask().path_targets(robot, path.point(k), q0, turn * k / path.instants_per_cycle)


class PoseMinimumNorm(Controller):
    """J^+ K e on the 6-D pose error (until the baselines take task=)."""

    name = "minimum-norm"

    def __init__(self, robot: ps.Robot, gain: float = 0.5) -> None:
        super().__init__(robot, task="pose")
        self.gain = gain

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        return np.linalg.pinv(J) @ (self.gain * (x_d - x))


@pytest.fixture(scope="module")
def controller(robot: ps.Robot) -> PoseMinimumNorm:
    return PoseMinimumNorm(robot)


def test_random_pose_targets_are_reached_and_measured(
    controller: PoseMinimumNorm, quadratic: ps.QuadraticCost
) -> None:
    result = random_targets(controller, quadratic, runs=4, steps=60, seed=3)
    again = random_targets(controller, quadratic, runs=4, steps=60, seed=3)
    assert [t.cost for t in result.trajectories] == [t.cost for t in again.trajectories]
    assert result.experiment == "pose-random-targets" and result.task == PoseTask()
    m = result.metrics
    for t in result.trajectories:
        assert t.task_errors["orientation"].shape == (61,)
        goal = pin.SE3(t.target[:3, :3], t.target[:3, 3])
        # The recorded errors are the task's, instant by instant.
        errors = PoseTask().errors(controller.robot, t.q[30], goal)
        assert (errors["position"], errors["orientation"]) == pytest.approx(
            (t.error_norm[30], t.task_errors["orientation"][30]), rel=1e-12
        )
        assert np.all(t.target[:3, 3] >= paper.CUBE_LOWER) and np.all(t.target[:3, 3] <= paper.CUBE_UPPER)
    reached = [steps_within(t, (POSITION, ORIENTATION)) for t in result.trajectories]
    assert m.success_rate == np.mean([r is not None for r in reached]) and m.success_rate > 0
    assert m["steps_to_0.1mm_0.1mrad_median"] == np.median([np.inf if r is None else r for r in reached])
    rotation30 = [t.task_errors["orientation"][30] * 1e3 for t in result.trajectories]
    assert m["orientation_error_after_30_steps_mrad_max"] == pytest.approx(max(rotation30))
    assert (
        m["orientation_error_after_60_steps_mrad_median"] < m["orientation_error_after_30_steps_mrad_median"]
    )
    row = result.to_json()
    assert (
        row["task"] == "pose"
        and row["metrics"]["steps_to_0.1mm_0.1mrad_max"] == m["steps_to_0.1mm_0.1mrad_max"]
    )
    # The integral cost charges the 6-D error of every step taken.
    t = result.trajectories[0]
    goal = PoseTask().check_target(t.target)
    task = PoseTask()
    e = []
    for q in t.q[:-1]:
        x, _, x_d = task.kinematics(controller.robot, q, task.check_target(t.target))
        e.append(x_d - x)
    assert t.cost == pytest.approx(quadratic.trajectory_cost(t.q[:-1], np.array(e), t.dq), rel=1e-12)


def test_fixed_pose_is_reachable_and_shared(
    controller: PoseMinimumNorm, joint_limit: ps.JointLimitCost
) -> None:
    target = fixed_pose(controller, joint_limit, paper.FIXED_TARGET)
    np.testing.assert_allclose(target[:3, 3], paper.FIXED_TARGET, atol=1e-9)
    result = fixed_target(controller, joint_limit, starts=3, steps=30, seed=1)
    assert {t.target.tobytes() for t in result.trajectories} == {target.tobytes()}
    lower, upper = joint_limit.joint_bounds(controller.robot)
    assert all(np.all((lower < t.q[0]) & (t.q[0] < upper)) for t in result.trajectories)
    assert result.experiment == "pose-fixed-target"
    assert result.metrics["position_error_after_30_steps_mm_median"] is not None
    shifted = fixed_target(controller, joint_limit, position=[0.4, 0.15, 0.2], starts=1, steps=2)
    np.testing.assert_allclose(shifted.trajectories[0].target[:3, 3], [0.4, 0.15, 0.2], atol=1e-9)


def test_an_experiment_runs_the_controllers_task_and_says_which_it_runs_for() -> None:
    assert available_experiments("pose") == [
        "pose-fixed-target",
        "pose-random-targets",
        "pose-ellipse",
        "pose-ellipse-turning",
    ]
    assert find_experiment("pose-ellipse", "pose") is find_experiment("ellipse", "pose")
    with pytest.raises(ps.UnknownNameError, match="pose-fixed-target"):
        find_experiment("stereo-ellipse", "pose")


def test_position_rows_carry_their_task_and_no_pose_fields(
    robot: ps.Robot, quadratic: ps.QuadraticCost
) -> None:
    result = random_targets(make_controller("minimum-norm", robot, quadratic), quadratic, runs=2, steps=20)
    row = result.to_json()
    assert row["task"] == "position" and "task_params" not in row
    assert not any("mrad" in key or "after_30" in key for key in row["metrics"])


def test_pose_ellipse_holds_or_turns_the_orientation(
    controller: PoseMinimumNorm, quadratic: ps.QuadraticCost
) -> None:
    path = EllipsePath()
    q0 = ps.experiments.ellipse_start(controller.robot)
    start = controller.robot.pose_kinematics(q0)[0]
    poses = ellipse_poses(path, controller.robot, q0, turn=np.pi / 2)
    relative = poses[-1].rotation @ start.rotation.T
    np.testing.assert_allclose(pin.log3(relative), [0.0, 0.0, np.pi / 2], atol=1e-12)
    np.testing.assert_allclose([p.translation for p in poses], path.point(np.arange(len(poses))))
    # The first 12 instants of the paper's ellipse (the arm leaves theta_4's range later on).
    short = EllipsePath(instants_per_cycle=12)
    held = ellipse(controller, quadratic, path=short)
    turning = ellipse(controller, quadratic, path=short, turn=0.5)
    assert (held.experiment, turning.experiment) == ("pose-ellipse", "pose-ellipse-turning")
    for result in (held, turning):
        t = result.trajectories[0]
        assert t.task_errors["orientation"][0] < 1e-12 and len(t.q) == 13
        m = result.metrics
        assert m.success_rate == 1.0 and m["tracking_error_mm_max"] < 10.0
        assert m["tracking_orientation_error_mrad_max"] == pytest.approx(
            1e3 * t.task_errors["orientation"][1:].max()
        )
        assert m["tracking_error_mm_max"] == pytest.approx(1e3 * t.error_norm[1:].max())
        assert result.to_json()["task"] == "pose"
    # Turning, the tool's orientation lags behind its target by more than when held.
    assert (
        turning.metrics["tracking_orientation_error_mrad_max"]
        > held.metrics["tracking_orientation_error_mrad_max"]
    )
    with pytest.raises(ps.InvalidInputError, match="turn must be finite"):
        ellipse(controller, quadratic, turn=np.nan)


def test_report_puts_mrad_beside_mm(controller: PoseMinimumNorm, quadratic: ps.QuadraticCost) -> None:
    comparison = Comparison(controller.robot.name, Settings(runs=2, steps=30), task="pose")
    comparison.results.append(random_targets(controller, quadratic, runs=2, steps=30))
    text = render(comparison)
    assert "task pose" in text.splitlines()[0]
    assert "pos @30 [mm] med/max" in text and "rot @30 [mrad] med/max" in text
    m = comparison.results[0].metrics
    median, worst = (
        m["orientation_error_after_30_steps_mrad_median"],
        m["orientation_error_after_30_steps_mrad_max"],
    )
    assert f"{median:.3f} / {worst:.3f}" in text


def test_pose_comparison_builds_pose_controllers_or_says_why(
    robot: ps.Robot, quadratic: ps.QuadraticCost
) -> None:
    comparison = run_comparison(
        robot,
        [quadratic],
        critics=None,
        controllers=["minimum-norm"],
        settings=Settings(runs=2, steps=30, optimal=False, ellipse=EllipsePath(instants_per_cycle=5)),
        task="pose",
    )
    assert comparison.task == "pose"
    assert [r.experiment for r in comparison.results] == available_experiments("pose")
    assert all(r.task.name == "pose" for r in comparison.results)
    with pytest.raises(ps.UnknownNameError, match="pose-fixed-target"):
        run_comparison(robot, [quadratic], critics=None, experiments=["stereo-ellipse"], task="pose")


def test_compare_task_pose_command(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "pose.json"
    argv = [
        "--task",
        "pose",
        "--quick",
        "--runs",
        "2",
        "--steps",
        "20",
        "--no-progress",
        "--costs",
        "quadratic",
        "--train-targets",
        "2000",
    ]
    assert (
        main(
            [
                *argv,
                "--experiments",
                "pose-fixed-target",
                "--controllers",
                "snac",
                "minimum-norm",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    document = json.loads(out.read_text())
    assert all(row["task"] == "pose" for row in document["results"])
    text = capsys.readouterr().out
    assert "task pose" in text
    assert {row["controller"] for row in document["results"]} >= {"snac", "minimum-norm"}
    assert main([*argv, "--experiments", "stereo-ellipse"]) != 0
    assert "do not run for --task pose" in capsys.readouterr().err


def test_the_pose_task_never_moves_the_powercube_elbow(robot: ps.Robot) -> None:
    """Why the held-orientation ellipse is out of reach: theta_4 is a function of the pose alone."""
    rng = np.random.default_rng(11)
    for q in rng.uniform(robot.lower * 0.8, robot.upper * 0.8, size=(5, robot.nq)):
        J6 = robot.pose_kinematics(q)[1]
        null = np.linalg.svd(J6)[2][-1]
        assert abs(null[3]) < 1e-9 and np.abs(J6 @ null).max() < 1e-9
        assert np.abs(null).max() > 0.1
    start = ps.experiments.ellipse_start(robot)
    goals = ellipse_poses(EllipsePath(), robot, start, turn=0.0)
    # The pose IK along the path (limits ignored) needs theta_4 beyond its hardware limit.
    task, q, theta4 = PoseTask(), start.copy(), []
    for goal in goals[1:]:
        for _ in range(30):
            x, J, x_d = task.kinematics(robot, q, goal)
            q = q + np.linalg.lstsq(J, x_d - x, rcond=None)[0]
        theta4.append(q[3])
    assert max(theta4) > robot.upper[3] + 0.5


def test_fixed_pose_outside_reach_is_explained(
    controller: PoseMinimumNorm, quadratic: ps.QuadraticCost
) -> None:
    with pytest.raises(ps.WorkspaceError, match=r"tip at \[3.0, 0.0, 0.0\] .* pass a reachable pose"):
        fixed_pose(controller, quadratic, [3.0, 0.0, 0.0])

"""The task layer: pose targets, the 6-D error and its Jacobian."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac.tasks import PoseTask, PositionTask, Task, as_task, pose_targets


@pytest.fixture(scope="module")
def robot() -> ps.Robot:
    return ps.powercube()


def test_as_task_names_and_errors() -> None:
    assert as_task().name == "position" and as_task("pose").dim == 6
    assert as_task({"name": "pose", "length": 0.5}) == PoseTask(0.5)
    assert as_task(PoseTask(2.0).params()).length == 2.0
    with pytest.raises(ps.UnknownNameError, match="valid tasks: pose, position"):
        as_task("orientation")
    with pytest.raises(ps.InvalidInputError, match="positive number of metres"):
        PoseTask(0.0)
    with pytest.raises(ps.InvalidInputError, match="takes no parameters"):
        as_task("position", length=1.0)


@pytest.mark.parametrize(
    ("target", "match"),
    [
        (np.zeros(3), r"4 x 4 .*task='position'"),
        (np.eye(4) * np.nan, "finite"),
        (np.diag([1.0, 1.0, 1.0, 2.0]), "last row"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "not a rotation"),
        (np.diag([1.1, 1.0, 1.0, 1.0]), "not a rotation"),
        (np.eye(4) * 1j, "real"),
        ("pose", "homogeneous transform"),
    ],
)
def test_bad_pose_targets_are_refused(target: object, match: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=match):
        PoseTask().check_target(target)


def test_se3_and_matrix_targets_agree(robot: ps.Robot) -> None:
    placement = pose_targets(robot, 1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=3)[0]
    task = PoseTask(0.5)
    q = np.full(robot.nq, 0.2)
    a = task.kinematics(robot, q, task.check_target(placement))
    b = task.kinematics(robot, q, task.check_target(placement.homogeneous))
    for u, v in zip(a, b):
        np.testing.assert_array_equal(u, v)


def test_error_is_target_minus_value_and_jacobian_is_first_order(robot: ps.Robot) -> None:
    """e = x_d - x = [p_d - p, l log3(R_d R^T)]; ||e|| changes by -e^T J dq / ||e|| to first order."""
    rng = np.random.default_rng(0)
    task = PoseTask(0.7)
    q = np.full(robot.nq, 0.3)
    goal = task.check_target(robot.pose_kinematics(q + 0.05 * rng.normal(size=robot.nq))[0])
    x, J, x_d = task.kinematics(robot, q, goal)
    placement, J6 = robot.pose_kinematics(q)
    np.testing.assert_array_equal(x[:3], placement.translation)
    np.testing.assert_array_equal(x[3:], 0.0)
    np.testing.assert_allclose(x_d[3:], 0.7 * pin.log3(goal.rotation @ placement.rotation.T))
    np.testing.assert_allclose(J, np.vstack([J6[:3], 0.7 * J6[3:]]))
    e = x_d - x
    dq = 1e-6 * rng.normal(size=robot.nq)
    x2, _, x_d2 = task.kinematics(robot, q + dq, goal)
    change = np.linalg.norm(x_d2 - x2) - np.linalg.norm(e)
    assert change == pytest.approx(-(e @ J @ dq) / np.linalg.norm(e), rel=1e-3)
    # Small errors: the whole vector to first order (log3's Jacobian is the identity at 0).
    assert np.abs((x_d2 - x2) - (e - J @ dq)).max() < 0.1 * np.abs(J @ dq).max()


def test_errors_and_targets_are_reachable(robot: ps.Robot) -> None:
    targets = pose_targets(robot, 4, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=1)
    again = pose_targets(robot, 4, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=1)
    assert all(a.isApprox(b, 0.0) for a, b in zip(targets, again))
    for t in targets:
        assert np.all(t.translation >= ps.paper.CUBE_LOWER) and np.all(t.translation <= ps.paper.CUBE_UPPER)
    q = np.zeros(robot.nq)
    placement = robot.pose_kinematics(q)[0]
    assert PoseTask().errors(robot, q, placement) == {"position": 0.0, "orientation": 0.0}
    position, angle = PoseTask().errors(robot, q, targets[0]).values()
    assert position > 0.0 and 0.0 < angle <= np.pi


@pytest.mark.parametrize("length", [1.0, 0.4])
def test_pose_error_jacobian_is_the_exact_derivative(robot: ps.Robot, length: float) -> None:
    """-de/dq = [J_v; l Jlog3(R_d R^T) J_w] at large errors, unlike the task's first-order J."""
    rng = np.random.default_rng(7)
    task = PoseTask(length)
    Q = rng.uniform(-1.0, 1.0, size=(3, robot.nq))
    goal = task.check_target(robot.pose_kinematics(rng.uniform(-1.0, 1.0, size=robot.nq))[0])
    E, G = task.error_jacobian_batch(robot, Q, goal)
    np.testing.assert_allclose(E, task.error_batch(robot, Q, goal))
    h = 1e-6
    for q, e, g in zip(Q, E, G):
        x, J, x_d = task.kinematics(robot, q, goal)
        np.testing.assert_allclose(e, x_d - x)
        numeric = np.array(
            [
                -(
                    task.error_batch(robot, (q + d)[None], goal)[0]
                    - task.error_batch(robot, (q - d)[None], goal)[0]
                )
                / (2 * h)
                for d in np.eye(robot.nq) * h
            ]
        ).T
        np.testing.assert_allclose(g, numeric, atol=1e-7)
        assert np.abs(J[3:] - numeric[3:]).max() > 1e-3  # the plain J_w is not the derivative here
    assert task.target_position(goal).tolist() == goal.translation.tolist()


def test_position_error_batch_is_the_tip_error(robot: ps.Robot) -> None:
    task = as_task("position")
    Q = np.random.default_rng(8).uniform(-1.0, 1.0, size=(4, robot.nq))
    target = task.check_target(ps.paper.FIXED_TARGET)
    np.testing.assert_array_equal(task.error_batch(robot, Q, target), target - robot.positions(Q))
    E, J = task.error_jacobian_batch(robot, Q, target)
    np.testing.assert_array_equal(E, target - robot.positions(Q))
    np.testing.assert_array_equal(J, robot.kinematics_batch(Q)[1])
    assert task.target_position(target).tolist() == ps.paper.FIXED_TARGET.tolist()


def test_a_new_task_gets_the_optimums_errors_from_its_kinematics(robot: ps.Robot) -> None:
    """A task that defines only the abstract methods: the defaults loop over its kinematics."""

    class Tip(Task):
        name = "tip"
        dim = 3
        fixed_target = PositionTask.fixed_target
        random_targets = PositionTask.random_targets
        path_targets = PositionTask.path_targets
        positioning_fields = PositionTask.positioning_fields
        positioning_columns = PositionTask.positioning_columns
        training_space = PositionTask.training_space

        def check_target(self, target: object) -> np.ndarray:
            return np.asarray(target, dtype=float)

        def kinematics(self, robot: ps.Robot, q: np.ndarray, target: object):  # type: ignore[no-untyped-def]
            x, J = robot.kinematics(q)
            return x, J, target

        def errors(self, robot: ps.Robot, q: object, target: object) -> dict[str, float]:
            return {"position": float(np.linalg.norm(np.asarray(target) - robot.position(q)))}

    Q = np.random.default_rng(9).uniform(-1.0, 1.0, size=(3, robot.nq))
    target = ps.paper.FIXED_TARGET
    E, G = Tip().error_jacobian_batch(robot, Q, target)
    E_position, G_position = as_task("position").error_jacobian_batch(robot, Q, target)
    np.testing.assert_allclose(E, E_position, atol=1e-15)
    np.testing.assert_allclose(G, G_position, atol=1e-15)
    np.testing.assert_allclose(Tip().error_batch(robot, Q, target), E_position, atol=1e-15)
    assert Tip().target_position(target).tolist() == target.tolist()

"""Robot: Pinocchio kinematics against an independent DH computation, and bad input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.robots.examples import example_robot, example_robot_data_path
from powercube_snac.robots.powercube import POWERCUBE_DH


def dh_forward(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip position and Jacobian from Table I with plain numpy (independent of the package)."""
    T = np.eye(4)
    axes, origins = [], []
    for theta, link in zip(q, POWERCUBE_DH):
        axes.append(T[:3, 2].copy())
        origins.append(T[:3, 3].copy())
        ct, st = math.cos(theta), math.sin(theta)
        ca, sa = math.cos(link.alpha), math.sin(link.alpha)
        A = np.array(
            [
                [ct, -st * ca, st * sa, link.a * ct],
                [st, ct * ca, -ct * sa, link.a * st],
                [0.0, sa, ca, link.d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        T = T @ A
    tip = T[:3, 3]
    J = np.column_stack([np.cross(z, tip - o) for z, o in zip(axes, origins)])
    return tip, J


def finite_difference_jacobian(robot: ps.Robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    columns = []
    for i in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[i] = h
        columns.append((robot.position(q + dq) - robot.position(q - dq)) / (2 * h))
    return np.column_stack(columns)


def test_zero_configuration_tip(robot: ps.Robot) -> None:
    x, J = robot.kinematics(np.zeros(7))
    np.testing.assert_allclose(x, [0.0, 0.0, 1.3236], atol=1e-12)
    assert J.shape == (3, 7)
    # theta_7 rolls the tool and never moves the tip.
    np.testing.assert_allclose(J[:, 6], 0.0, atol=1e-12)


def test_limits_from_table_ii(robot: ps.Robot) -> None:
    np.testing.assert_allclose(np.rad2deg(robot.upper), [160, 95, 160, 90, 160, 120, 720])
    np.testing.assert_allclose(robot.lower, -robot.upper)
    np.testing.assert_allclose(robot.velocity_limit, [2.618] * 5 + [4.189, 6.283])
    assert robot.nq == 7
    assert robot.joint_names == [f"joint{i}" for i in range(1, 8)]


def test_kinematics_match_dh_and_finite_differences(robot: ps.Robot) -> None:
    rng = np.random.default_rng(0)
    for q in rng.uniform(robot.lower, robot.upper, size=(300, 7)):
        x, J = robot.kinematics(q)
        x_ref, J_ref = dh_forward(q)
        np.testing.assert_allclose(x, x_ref, atol=1e-9, rtol=0)
        np.testing.assert_allclose(J, J_ref, atol=1e-9, rtol=0)
        np.testing.assert_allclose(J, finite_difference_jacobian(robot, q), atol=1e-9, rtol=0)
        np.testing.assert_allclose(robot.position(q), x, atol=1e-15)


def test_batch_kinematics_match_single(robot: ps.Robot) -> None:
    Q = np.random.default_rng(1).uniform(robot.lower, robot.upper, size=(20, 7))
    X, J = robot.kinematics_batch(Q)
    np.testing.assert_allclose(robot.positions(Q), X, atol=1e-15)
    np.testing.assert_array_equal(robot.positions(Q), [robot.position(q) for q in Q])  # bit for bit
    for q, x, j in zip(Q, X, J):
        x1, j1 = robot.kinematics(q)
        np.testing.assert_array_equal(x, x1)
        np.testing.assert_array_equal(j, j1)


def test_committed_urdf_loads_to_the_same_robot(robot: ps.Robot) -> None:
    from_file = ps.Robot.from_urdf(Path(__file__).parents[1] / "urdf" / "powercube.urdf", tip="tip")
    assert from_file.identity == robot.identity


def test_panda_with_fingers_locked(panda: ps.Robot) -> None:
    assert panda.nq == 7
    assert all(name.startswith("panda_joint") for name in panda.joint_names)
    rng = np.random.default_rng(2)
    for q in rng.uniform(panda.lower, panda.upper, size=(200, 7)):
        _, J = panda.kinematics(q)
        np.testing.assert_allclose(J, finite_difference_jacobian(panda, q), atol=1e-9, rtol=0)


def test_identity_tells_robots_apart(robot: ps.Robot, panda: ps.Robot) -> None:
    assert robot.identity != panda.identity
    assert ps.powercube().identity == robot.identity


def test_sampler_is_seeded_and_inside_the_box(robot: ps.Robot) -> None:
    lower, upper = ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER
    Q = robot.sample_configurations(40, lower, upper, seed=7)
    np.testing.assert_array_equal(Q, robot.sample_configurations(40, lower, upper, seed=7))
    assert not np.array_equal(Q, robot.sample_configurations(40, lower, upper, seed=8))
    X = robot.positions(Q)
    assert np.all((lower <= X) & (upper >= X))
    assert np.all((robot.lower <= Q) & (robot.upper >= Q))


def test_sampler_respects_joint_bounds(robot: ps.Robot) -> None:
    lower, upper = ps.joint_limit_bounds(robot)
    Q = robot.sample_configurations(
        30, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=3, joint_lower=lower, joint_upper=upper
    )
    assert np.all(np.abs(Q[:, 3]) < 1.25)


def test_unreachable_box_is_refused(robot: ps.Robot) -> None:
    with pytest.raises(ps.WorkspaceError, match="outside or at the edge of the reachable workspace"):
        robot.sample_configurations(5, [3.0, 3.0, 3.0], [3.1, 3.1, 3.1], max_draws=20000)


def test_solve_position_reaches_and_refuses(robot: ps.Robot) -> None:
    q = robot.solve_position([0.45, 0.0, 0.15], np.full(7, 0.3))
    np.testing.assert_allclose(robot.position(q), [0.45, 0.0, 0.15], atol=1e-9)
    with pytest.raises(ps.WorkspaceError, match="out of reach"):
        robot.solve_position([2.0, 0.0, 0.0], np.zeros(7))


@pytest.mark.parametrize(
    ("q", "message"),
    [
        (np.zeros(6), r"shape \(7,\)"),
        (np.zeros((7, 1)), r"shape \(7,\)"),
        ([0.0] * 6 + [float("nan")], "finite"),
        ([0.0] * 6 + [float("inf")], "finite"),
        ("seven", "vector of 7 numbers"),
    ],
)
def test_bad_configuration(robot: ps.Robot, q: object, message: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=message):
        robot.kinematics(q)


def test_missing_urdf(tmp_path: Path) -> None:
    with pytest.raises(ps.URDFError, match="no such file"):
        ps.Robot.from_urdf(tmp_path / "nothing.urdf", tip="tip")


def test_malformed_urdf(tmp_path: Path) -> None:
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(ps.URDFError, match="could not parse"):
        ps.Robot.from_urdf(path, tip="a")


def test_unknown_frame_lists_frames() -> None:
    with pytest.raises(ps.FrameNotFound) as info:
        ps.Robot.from_urdf_string(ps.powercube_urdf(), tip="gripper")
    assert "'gripper' is not in the robot model" in str(info.value)
    assert "tip" in info.value.frames and "link4" in info.value.frames
    assert isinstance(info.value, KeyError)


def test_frame_fixed_to_world_is_refused() -> None:
    with pytest.raises(ps.InvalidInputError, match="fixed to the world"):
        ps.Robot.from_urdf_string(ps.powercube_urdf(), tip="base_link")


def test_continuous_joint_is_refused() -> None:
    xml = ps.powercube_urdf().replace(
        '<joint name="joint7" type="revolute">', '<joint name="joint7" type="continuous">'
    )
    with pytest.raises(ps.JointLimitError, match="continuous") as info:
        ps.Robot.from_urdf_string(xml, tip="tip")
    assert info.value.joints[0].startswith("joint7")


def test_ur5_chain_from_example_robot_data() -> None:
    assert example_robot("ur5").nq == 6
    assert example_robot_data_path("panda_description/urdf/panda.urdf").is_file()

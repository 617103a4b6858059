"""SNAC on arms other than the PowerCube: train, drive, save, reload, refuse."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac.cli import load_robot
from powercube_snac.commands.compare import build_parser, snac_factory
from powercube_snac.costs import make_cost
from powercube_snac.exceptions import TipFrameError
from powercube_snac.experiments import EllipsePath, ellipse_start, random_targets
from powercube_snac.robots.examples import EXAMPLE_ROBOTS, example_robot, example_robot_data_path

#: Training budget [targets] per robot for the accuracy tests (measured; see the README).
BUDGET = {"panda": 80_000, "ur5": 40_000, "talos": 20_000}
#: A tiny budget for tests of the mechanics (files, errors), not of accuracy.
TINY = {"targets": 200, "pool": 200, "held_out": 50, "targets_per_pass": 100, "progress": False}


def panda_urdf() -> Path:
    return example_robot_data_path(EXAMPLE_ROBOTS["panda"][0])


@pytest.fixture(scope="module")
def arms() -> dict[str, ps.Robot]:
    return {name: example_robot(name) for name in ("panda", "ur5", "talos")}


@pytest.fixture(scope="module")
def tiny_critics(arms: dict[str, ps.Robot], tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("critics")
    return {
        name: ps.train(robot, "quadratic", seed=1, **TINY).save(folder / f"{name}.npz")
        for name, robot in arms.items()
    }


# -- files: reload bit for bit, refuse other robots and costs ------------------------------------------
@pytest.mark.parametrize("name", ["panda", "ur5", "talos"])
def test_reload_is_bit_for_bit(arms: dict[str, ps.Robot], tiny_critics: dict[str, Path], name: str) -> None:
    robot = arms[name]
    trained = ps.train(robot, "quadratic", seed=1, **TINY)
    loaded = ps.SNAC.load(tiny_critics[name], robot)
    assert loaded.critic.weights.tobytes() == trained.critic.weights.tobytes()
    np.testing.assert_array_equal(loaded.critic.lower, trained.critic.lower)
    np.testing.assert_array_equal(loaded.critic.upper, trained.critic.upper)
    assert loaded.cost.params() == trained.cost.params()
    q = robot.sample_configurations(5, loaded.critic.lower, loaded.critic.upper, seed=0)
    x_d = (loaded.critic.lower + loaded.critic.upper) / 2.0
    for q0 in q:
        assert loaded.step(q0, x_d).tobytes() == trained.step(q0, x_d).tobytes()


@pytest.mark.parametrize(
    ("trained_on", "loaded_on"), [("panda", "ur5"), ("ur5", "talos"), ("talos", "panda")]
)
def test_critic_of_another_robot_is_refused(
    arms: dict[str, ps.Robot], tiny_critics: dict[str, Path], trained_on: str, loaded_on: str
) -> None:
    with pytest.raises(ps.RobotMismatchError, match=f"trained for robot '{trained_on}'.*train one for it"):
        ps.SNAC.load(tiny_critics[trained_on], arms[loaded_on])


def test_critic_of_another_robot_is_refused_for_the_powercube(
    robot: ps.Robot, tiny_critics: dict[str, Path]
) -> None:
    with pytest.raises(ps.RobotMismatchError, match="trained for robot 'panda'"):
        ps.SNAC.load(tiny_critics["panda"], robot)
    with pytest.raises(ps.RobotMismatchError, match="trained for robot 'powercube'"):
        ps.SNAC.load(ps.controllers.shipped.pretrained_path("quadratic"), example_robot("panda"))


def test_critic_of_another_cost_is_refused(arms: dict[str, ps.Robot], tiny_critics: dict[str, Path]) -> None:
    panda = arms["panda"]
    joint_limit = make_cost(panda, "joint-limit")
    with pytest.raises(ps.RobotMismatchError, match="trained for the 'quadratic' cost, not 'joint-limit'"):
        ps.SNAC.load(tiny_critics["panda"], panda, cost=joint_limit)
    heavier = ps.QuadraticCost(panda.nq, R_gain=2.0)
    with pytest.raises(ps.RobotMismatchError, match=r"R_gain: trained 1\.0, given 2\.0"):
        ps.SNAC.load(tiny_critics["panda"], panda, cost=heavier)


def test_joint_limit_cost_uses_the_urdf_limits(arms: dict[str, ps.Robot]) -> None:
    for robot in arms.values():
        cost = make_cost(robot, "joint-limit")
        np.testing.assert_array_equal(cost.lower, robot.lower)
        np.testing.assert_array_equal(cost.upper, robot.upper)
    snac = ps.train(arms["ur5"], "joint-limit", seed=0, **TINY)
    assert snac.safeguard is not None and snac.critic.feedback_gain == ps.paper.K_JOINT_LIMIT


def test_box_is_sampled_and_exposed(arms: dict[str, ps.Robot]) -> None:
    snac = ps.train(arms["talos"], "quadratic", seed=0, **TINY)
    lower, upper = ps.robots.workspace_box(arms["talos"], seed=0)
    np.testing.assert_array_equal(snac.critic.lower, lower)
    np.testing.assert_array_equal(snac.critic.upper, upper)
    assert snac.critic.info["box"] == {"lower": lower.tolist(), "upper": upper.tolist()}


# -- bad input ---------------------------------------------------------------------------------------
def test_tip_fixed_to_the_world_is_refused() -> None:
    with pytest.raises(TipFrameError, match="'panda_link0' is fixed to the world: no joint moves it"):
        ps.Robot.from_urdf(panda_urdf(), tip="panda_link0")


def test_tip_on_another_branch_is_refused() -> None:
    model = pin.buildModelFromUrdf(str(panda_urdf()))  # fingers are a branch off the hand
    with pytest.raises(TipFrameError, match=r"\['panda_finger_joint1', 'panda_finger_joint2'\] do not move"):
        ps.Robot(model, "panda_hand_tcp")


def test_unknown_tip_lists_the_frames() -> None:
    message = r"'tool' is not in the robot model; pass one of: .*panda_hand_tcp"
    with pytest.raises(ps.FrameNotFound, match=message):
        ps.Robot.from_urdf(panda_urdf(), tip="tool")


def test_continuous_joints_are_refused() -> None:
    path = example_robot_data_path("kinova_description/robots/kinova.urdf")
    with pytest.raises(ps.JointLimitError, match="make continuous joints 'revolute'"):
        ps.Robot.from_urdf(path, tip="j2s6s200_end_effector")


def test_three_joint_chain_is_not_redundant() -> None:
    three = ps.Robot.from_urdf(panda_urdf(), tip="panda_link3")
    assert three.nq == 3
    message = "3 joints; a 3-D position task needs at least 4 to be redundant"
    with pytest.raises(ps.NotRedundantError, match=message):
        ps.train(three, "quadratic", **TINY)


def test_box_out_of_reach_is_refused(arms: dict[str, ps.Robot]) -> None:
    with pytest.raises(ps.WorkspaceError, match="outside or at the edge of the reachable workspace"):
        ps.train(arms["panda"], "quadratic", cube=([1.5, 1.5, 1.5], [2.0, 2.0, 1.8]), **TINY)
    with pytest.raises(ps.WorkspaceError, match=r"part of the box .* is outside the reachable workspace"):
        ps.train(arms["panda"], "quadratic", cube=([0.5, -0.25, 0.2], [1.5, 0.25, 0.5]), **TINY)


@pytest.mark.parametrize("targets", [0, -10])
def test_non_positive_budget_is_refused(arms: dict[str, ps.Robot], targets: int) -> None:
    with pytest.raises(ps.InvalidInputError, match=f"targets must be a positive integer, got {targets}"):
        ps.train(arms["ur5"], "quadratic", targets=targets, progress=False)


def test_cost_for_another_joint_count_is_refused(arms: dict[str, ps.Robot]) -> None:
    with pytest.raises(ps.InvalidInputError, match="the cost is for 7 joints, ur5 has 6"):
        ps.train(arms["ur5"], ps.QuadraticCost(7), **TINY)


# -- the ellipse start --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(EXAMPLE_ROBOTS))
def test_ellipse_start_in_the_fitted_ellipse(name: str) -> None:
    robot = example_robot(name)
    path = EllipsePath.fitted(*ps.robots.workspace_box(robot, samples=30_000))
    q0 = ellipse_start(robot, path)
    np.testing.assert_allclose(robot.position(q0), path.point(0), atol=1e-9)
    margin = np.minimum(q0 - robot.lower, robot.upper - q0) / (robot.upper - robot.lower)
    assert margin.min() >= 0.02


def test_ellipse_start_falls_back_to_sampled_seeds() -> None:
    tiago = example_robot("tiago")
    path = EllipsePath.fitted(*ps.robots.workspace_box(tiago, samples=30_000))
    with pytest.raises(ps.WorkspaceError):  # the middle of the joint range does not get there
        tiago.solve_position(path.point(0), (tiago.lower + tiago.upper) / 2.0)
    q0 = ellipse_start(tiago, path)
    np.testing.assert_allclose(tiago.position(q0), path.point(0), atol=1e-9)
    assert ellipse_start(tiago, path).tobytes() == q0.tobytes()  # seeded


def test_ellipse_out_of_reach_is_refused(arms: dict[str, ps.Robot]) -> None:
    far = EllipsePath(centre=(3.0, 0.0, 0.5), radii=(0.1, 0.1))
    message = r"ellipse's first point \[3\.1, 0\.0, 0\.5\].*EllipsePath\.fitted"
    with pytest.raises(ps.WorkspaceError, match=message):
        ellipse_start(arms["panda"], far)


# -- accuracy after training (slow) -------------------------------------------------------------------
@pytest.fixture(scope="module", params=sorted(BUDGET))
def trained(request: pytest.FixtureRequest, arms: dict[str, ps.Robot]) -> ps.SNAC:
    return ps.train(arms[request.param], "quadratic", targets=BUDGET[request.param], seed=0, progress=False)


@pytest.mark.slow
def test_trained_critic_reaches_random_targets_in_30_steps(trained: ps.SNAC, tmp_path: Path) -> None:
    box = (trained.critic.lower, trained.critic.upper)
    result = random_targets(trained, trained.cost, runs=100, steps=30, seed=11, box=box)
    errors = np.array([t.error_norm[30] for t in result.trajectories])
    assert all(len(t.error_norm) == 31 and t.failure is None for t in result.trajectories)
    assert np.median(errors) < 1e-3
    report = trained.critic.info["training"]
    assert report["residual_after"] < 0.8 * report["residual_before"]
    # The trained critic survives the file, bit for bit, and refuses the other arms.
    loaded = ps.SNAC.load(trained.save(tmp_path / "critic.npz"), trained.robot)
    assert loaded.critic.weights.tobytes() == trained.critic.weights.tobytes()
    for name in {"panda", "ur5", "talos"} - {trained.robot.name}:
        with pytest.raises(ps.RobotMismatchError):
            ps.SNAC.load(tmp_path / "critic.npz", example_robot(name))


def test_commands_load_an_example_arm_by_name() -> None:
    assert load_robot(None, None, "xarm7").nq == 7
    with pytest.raises(ps.InvalidInputError, match="either it or --urdf"):
        load_robot(Path("arm.urdf"), "tool", "panda")
    with pytest.raises(ps.UnknownNameError, match="valid example robots"):
        load_robot(None, None, "atlas")


def test_compare_fits_its_setup_to_an_example_arm() -> None:
    args = build_parser().parse_args(["--robot", "panda"])
    panda = load_robot(args.urdf, args.tip, args.robot)
    _, setup = snac_factory(panda, args)
    assert not np.array_equal(setup.box[0], ps.paper_setup().box[0])  # fitted, not the paper's cube

"""SNAC for the pose task: 6 x 6 zone weights, the m-D kernel law, training, files, refusals."""

from __future__ import annotations

import json
import multiprocessing
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

import powercube_snac as ps
from powercube_snac.commands.train import main
from powercube_snac.controllers.online import OnlineSNAC
from powercube_snac.critic import FuzzyCritic, riccati_weights
from powercube_snac.critic_file import file_checksum
from powercube_snac.kernels import numpy_ as numpy_kernel
from powercube_snac.tasks import pose_targets
from powercube_snac.training.config import TrainingReport
from powercube_snac.training.episodes import held_out_episodes, held_out_set
from test_kernel_laws import relative_error

#: A budget that trains in seconds (the held-out measure runs twice over held_out episodes).
SMALL = {"critic": "zone", "targets": 600, "held_out": 100, "targets_per_pass": 200, "seed": 0}


def random_pose_critic(grid: int = 5, seed: int = 0, **kwargs: object) -> FuzzyCritic:
    weights = np.random.default_rng(seed).normal(size=(grid, grid, grid, 6, 6))
    return FuzzyCritic(weights, **{"task": "pose", **kwargs})  # type: ignore[arg-type]


def pose_errors(
    snac: ps.SNAC, runs: int, steps: int, *, seed: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position [m] and orientation [rad] errors ``(runs, steps + 1)`` and the 0.1 mm / 0.1 mrad step.

    The third array holds, per run, the first step at which both errors are
    below 0.1 mm and 0.1 mrad (``-1`` if never within ``steps``).
    """
    robot, task = snac.robot, snac.task
    box = snac.critic.info["box"]
    q_lo, q_hi = snac.cost.joint_bounds(robot)
    bounds = {"joint_lower": q_lo, "joint_upper": q_hi}
    starts = robot.sample_configurations(runs, box["lower"], box["upper"], seed=seed, **bounds)
    goals = pose_targets(robot, runs, box["lower"], box["upper"], seed=seed + 1, **bounds)
    position = np.empty((runs, steps + 1))
    orientation = np.empty((runs, steps + 1))
    for i, (q0, goal) in enumerate(zip(starts, goals)):
        q = q0.copy()
        snac.reset()
        position[i, 0], orientation[i, 0] = task.errors(robot, q, goal).values()
        for k in range(1, steps + 1):
            q = np.clip(q + snac.step(q, goal), robot.lower, robot.upper)
            position[i, k], orientation[i, k] = task.errors(robot, q, goal).values()
    reached = (position < 1e-4) & (orientation < 1e-4)
    first = np.where(reached.any(axis=1), reached.argmax(axis=1), -1)
    return position, orientation, first


@pytest.fixture(scope="module")
def trained(robot: ps.Robot) -> ps.SNAC:
    setup = ps.paper_setup()
    return ps.train(
        robot, setup.cost(robot, "quadratic"), task="pose", cube=setup.box, progress=False, **SMALL
    )


@pytest.fixture(scope="module")
def goal(robot: ps.Robot) -> pin.SE3:
    return pose_targets(robot, 1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=5)[0]


# -- the critic ---------------------------------------------------------------------
def test_pose_costate_is_eq_12_with_6_x_6_zones() -> None:
    critic = random_pose_critic(feedback_gain=0.5)
    rng = np.random.default_rng(1)
    _, cells = critic.kernel_inputs()
    assert cells.shape == (64, 8, 36)
    for _ in range(50):
        x = np.concatenate([rng.uniform(critic.lower - 0.05, critic.upper + 0.05), np.zeros(3)])
        e = rng.normal(size=6) * 0.1
        firing = critic.firing(x[:3])
        by_hand = np.einsum("r,rij,j->i", firing.weights, critic.flat_weights[firing.zones], 0.5 * e)
        np.testing.assert_allclose(critic.costate(x, e), by_hand, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(critic.costate_point(x, e), by_hand, rtol=1e-12, atol=1e-15)


def test_the_kernel_law_on_a_6_d_error_is_eq_13() -> None:
    critic = random_pose_critic(feedback_gain=0.5)
    params, cells = critic.kernel_inputs()
    rng = np.random.default_rng(5)
    J, R = rng.normal(size=(6, 7)), rng.uniform(1.0, 2.0, size=7)
    for _ in range(20):
        x = np.concatenate([rng.uniform(ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER), np.zeros(3)])
        x_d = x + rng.normal(size=6) * 0.1
        lam = critic.costate(x, x_d - x)
        for inverse, weights in ((True, 1.0 / R), (False, R)):
            dq, _ = numpy_kernel.snac_law(params, cells, x, x_d, J, weights, inverse)
            np.testing.assert_allclose(dq, (lam @ J) / R, rtol=1e-12, atol=1e-15)


def test_update_on_6_d_errors_descends_the_residual() -> None:
    critic = random_pose_critic(feedback_gain=0.5)
    x, e = np.array([[0.42, 0.03, 0.11, 0, 0, 0]]), np.array([[0.02, -0.01, 0.03, 0.1, -0.2, 0.05]])
    target = np.array([[0.1, 0.2, -0.1, 0.3, 0.0, -0.2]])
    before = np.linalg.norm(target - critic.costate(x, e))
    firing = critic.firing(x)
    critic.update(firing, e, target - critic.costate_from_firing(firing, e), np.array([10.0]))
    assert np.linalg.norm(target - critic.costate(x, e)) < before
    assert critic.version == 1


def test_riccati_weights_of_the_6_x_nq_linearisation(robot: ps.Robot) -> None:
    space = ps.tasks.as_task("pose").training_space(robot)
    J = space.jacobian(np.array([0.1, 0.7, 0.0, 1.1, 0.2, 0.5, 0.0]))
    assert J.shape == (6, 7)
    R = np.full(7, 2.0)
    W = riccati_weights(J, R)
    assert W.shape == (6, 6)
    P = scipy.linalg.solve_discrete_are(np.eye(6), -J, np.eye(6), np.diag(R))
    closed_loop = np.eye(6) - J @ np.diag(1 / R) @ J.T @ W
    np.testing.assert_allclose(W, P @ closed_loop, atol=1e-10)
    np.testing.assert_allclose(P, np.eye(6) + P @ closed_loop, atol=1e-10)
    assert np.max(np.abs(np.linalg.eigvals(closed_loop))) < 1.0  # the linear loop converges


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"weights": np.zeros((5, 5, 5, 3, 3)), "task": "pose"}, r"pose critic .* \(gx, gy, gz, 6, 6\)"),
        ({"weights": np.zeros((5, 5, 5, 6, 6))}, r"position critic .* \(gx, gy, gz, 3, 3\)"),
    ],
)
def test_weights_must_match_the_task(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=message):
        FuzzyCritic(**kwargs)  # type: ignore[arg-type]
    with pytest.raises(ps.UnknownNameError, match="'orientation'"):
        FuzzyCritic(np.zeros((2, 2, 2, 3, 3)), task="orientation")


# -- files --------------------------------------------------------------------------
def test_save_load_round_trip_bit_for_bit(tmp_path: Path) -> None:
    critic = random_pose_critic(task=ps.PoseTask(length=0.5), robot_identity="abc", robot_name="arm")
    path = critic.save(tmp_path / "pose.npz")
    loaded = FuzzyCritic.load(path, robot_identity="abc", task=ps.PoseTask(length=0.5))
    assert loaded.weights.tobytes() == critic.weights.tobytes()
    assert loaded.task == ps.PoseTask(length=0.5) and loaded.dim == 6


def test_the_task_is_checksummed(tmp_path: Path) -> None:
    path = random_pose_critic(robot_identity="abc").save(tmp_path / "pose.npz")
    with np.load(path) as npz:
        fields = dict(npz)
    fields["task"] = np.array('{"length": 2.0, "name": "pose"}')
    np.savez(tmp_path / "edited.npz", **fields)
    with pytest.raises(ps.CriticFileError, match="checksum mismatch"):
        FuzzyCritic.load(tmp_path / "edited.npz")


def test_a_file_without_a_task_is_a_position_critic(tmp_path: Path) -> None:
    """Files written before pose tasks (the shipped ones were) load as position critics."""
    weights = np.random.default_rng(0).normal(size=(5, 5, 5, 3, 3))
    path = FuzzyCritic(weights, robot_identity="abc").save(tmp_path / "c.npz")
    with np.load(path) as npz:
        fields = {k: v for k, v in npz.items() if k != "task"}
    fields["checksum"] = np.array(file_checksum(fields))
    np.savez(tmp_path / "old.npz", **fields)
    old = FuzzyCritic.load(tmp_path / "old.npz", task="position")
    assert old.task == ps.PositionTask() and old.weights.tobytes() == weights.tobytes()


def test_a_critic_of_the_other_task_is_refused(tmp_path: Path, robot: ps.Robot, trained: ps.SNAC) -> None:
    pose_file = trained.save(tmp_path / "pose.npz")
    with pytest.raises(
        ps.TaskMismatchError, match=r"trained for the task PoseTask\(length=1.0\), not PositionTask"
    ):
        FuzzyCritic.load(pose_file, task="position")
    with pytest.raises(ps.TaskMismatchError, match=r"--task"):
        ps.SNAC.load(pose_file, robot, task="position")
    with pytest.raises(ps.TaskMismatchError, match=r"PoseTask\(length=1.0\), not PoseTask\(length=0.5\)"):
        ps.SNAC(robot, trained.critic, task=ps.PoseTask(length=0.5))
    position = ps.pretrained("quadratic").critic
    with pytest.raises(ps.TaskMismatchError, match=r"task PositionTask\(\), not PoseTask") as caught:
        ps.SNAC(robot, position, task="pose")
    assert isinstance(caught.value, ps.RobotMismatchError)  # an ordinary mismatch too
    assert ps.SNAC.load(pose_file, robot, task="pose").task == ps.PoseTask()


# -- the controller -----------------------------------------------------------------
def test_step_is_eq_13_on_the_6_d_error(robot: ps.Robot, trained: ps.SNAC, goal: pin.SE3) -> None:
    q = np.array([0.1, 0.7, 0.0, 1.1, 0.2, 0.5, 0.0])
    x, J, x_d = trained.task.kinematics(robot, q, goal)
    lam = trained.critic.costate(x[:3], x_d - x)
    np.testing.assert_allclose(trained.step(q, goal), J.T @ lam, rtol=1e-12, atol=1e-15)  # R = I
    np.testing.assert_array_equal(trained.step(q, goal.homogeneous), trained.step(q, goal))


def test_pose_snac_runs_in_either_kernel(robot: ps.Robot, trained: ps.SNAC, goal: pin.SE3) -> None:
    kernels = ps.kernels.available_kernels()
    assert trained.kernel.name == kernels[0] and trained.task.name == "pose"
    assert "task='pose'" in repr(trained)
    q = np.array([0.1, 0.7, 0.0, 1.1, 0.2, 0.5, 0.0])
    steps = {k: ps.SNAC(robot, trained.critic, kernel=k).step(q, goal) for k in kernels}
    for dq in steps.values():  # eq. (13) at the 6-D error in both kernels: the law's bound at m = 6
        assert relative_error(dq, steps["numpy"]) <= 1e-12


@pytest.mark.parametrize(
    ("target", "message"),
    [
        (np.array([0.4, 0.1, 0.2]), r"4 x 4 .* got shape \(3,\); for a position target use task='position'"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "not a rotation"),
        (np.diag([2.0, 1.0, 1.0, 1.0]), "orthonormalise it first"),
        (np.vstack([np.eye(4)[:3], [0.0, 0.0, 1.0, 1.0]]), r"last row must be \[0, 0, 0, 1\]"),
    ],
)
def test_bad_targets_are_refused(trained: ps.SNAC, target: np.ndarray, message: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=message):
        trained.step(np.zeros(7), target)


def test_the_overshoot_guard_acts_on_the_6_d_error(robot: ps.Robot, trained: ps.SNAC, goal: pin.SE3) -> None:
    guarded = ps.SNAC(robot, trained.critic, overshoot_guard=True)
    q = np.array([0.1, 0.7, 0.0, 1.1, 0.2, 0.5, 0.0])
    x, J, x_d = trained.task.kinematics(robot, q, goal)
    full, short = trained.step(q, goal), guarded.step(q, goal)
    # The guarded step lowers the linearised 6-D error at least as much as the plain one.
    assert np.linalg.norm(x_d - x - J @ short) <= np.linalg.norm(x_d - x - J @ full) + 1e-15
    assert np.linalg.norm(x_d - x - J @ short) < np.linalg.norm(x_d - x)


# -- training -----------------------------------------------------------------------
def test_training_lowers_the_held_out_residual_and_is_seeded(robot: ps.Robot, trained: ps.SNAC) -> None:
    report = trained.critic.info["training"]
    assert trained.critic.weights.shape == (5, 5, 5, 6, 6) and trained.task == ps.PoseTask()
    assert report["residual_after"] < report["residual_before"]
    assert report["learning_rate"] == pytest.approx(0.8 / 8)  # the pose task's default scale
    setup = ps.paper_setup()
    again = ps.train(
        robot, setup.cost(robot, "quadratic"), task="pose", cube=setup.box, progress=False, **SMALL
    )
    assert again.critic.weights.tobytes() == trained.critic.weights.tobytes()


def test_the_batch_pose_kinematics_is_the_tasks(robot: ps.Robot) -> None:
    space = ps.tasks.as_task(ps.PoseTask(length=0.3)).training_space(robot)
    starts, goals = held_out_set(
        robot, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, ps.QuadraticCost(7), 20, space=space
    )
    assert goals.shape == (20, 4, 4)
    X, J = np.empty((20, 6)), np.empty((20, 6, 7))
    X_d = space.kinematics_into(starts, goals, X, J)
    for i in range(20):
        x, j, x_d = space.task.kinematics(robot, starts[i], pin.SE3(goals[i]))
        np.testing.assert_allclose(X[i], x, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(J[i], j, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(X_d[i], x_d, rtol=1e-14, atol=1e-15)


def test_pose_targets_of_training_are_reachable_and_in_the_ball(robot: ps.Robot) -> None:
    space = ps.tasks.as_task("pose").training_space(robot)
    rng = np.random.default_rng(0)
    lower, upper = ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER
    space.prepare(robot.sample_configurations(500, lower, upper, seed=rng))
    centre = (lower + upper) / 2
    goals = space.ball_targets(rng, 100, lower, upper, centre, 0.1)
    tips = goals[:, :3, 3]
    assert np.all(np.linalg.norm(tips - centre, axis=1) < 0.1)
    assert np.all((tips >= lower) & (tips <= upper))
    for goal in goals[:5]:
        ps.PoseTask().check_target(goal)  # a proper rotation


def test_held_out_episodes_default_to_the_critics_task(robot: ps.Robot, trained: ps.SNAC) -> None:
    space = ps.tasks.as_task("pose").training_space(robot)
    starts, goals = held_out_set(
        robot, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, trained.cost, 30, space=space
    )
    measure = {"epsilon_e": 5e-4, "n_max": 20}
    explicit = held_out_episodes(
        robot, trained.critic, trained.cost, starts, goals, space=space, **measure
    ).residual
    assert (
        held_out_episodes(robot, trained.critic, trained.cost, starts, goals, **measure).residual == explicit
    )
    assert 0.0 < explicit < 1.0


@pytest.mark.parametrize(
    ("targets", "after_30_bound", "after_60_bound"),
    [
        (3000, (33.0, 42.0), (15.0, 19.0)),
        pytest.param(30_000, (19.5, 33.0), (8.0, 10.7), marks=pytest.mark.slow),
    ],
)
def test_a_trained_pose_snac_reaches_random_reachable_pose_targets(
    robot: ps.Robot,
    targets: int,
    after_30_bound: tuple[float, float],
    after_60_bound: tuple[float, float],
) -> None:
    """PowerCube, quadratic cost: 100 seeded starts to random reachable pose targets.

    Measured by this test (printed with ``-s``), median position [mm] /
    orientation [mrad] errors, from 250 / 1851:

    * the Riccati start of the 3 000 run: 58.7 / 114.8 after 30 steps, 27.4 / 58.2 after 60;
    * 3 000 targets: 27.5 / 34.9 and 12.6 / 15.8;
    * 30 000 targets: 16.0 / 27.5 and 6.6 / 8.9.

    The bounds leave ~20 % room; the Riccati start the training began from
    must be clearly worse (printed with ``-s``).
    """
    setup = ps.paper_setup()
    cost = setup.cost(robot, "quadratic")
    snac = ps.train(
        robot, cost, task="pose", critic="zone", cube=setup.box, targets=targets, held_out=500, progress=False
    )
    position, orientation, _ = pose_errors(snac, 100, 60)
    after_30 = 1e3 * np.median(position[:, 30]), 1e3 * np.median(orientation[:, 30])
    after_60 = 1e3 * np.median(position[:, 60]), 1e3 * np.median(orientation[:, 60])
    assert after_30[0] < after_30_bound[0] and after_30[1] < after_30_bound[1], after_30
    assert after_60[0] < after_60_bound[0] and after_60[1] < after_60_bound[1], after_60
    start = ps.SNAC(robot, _riccati_start(robot, snac), cost)
    position0, orientation0, _ = pose_errors(start, 100, 60)
    print(
        f"trained: {after_30} after 30 steps, {after_60} after 60 [mm, mrad]; Riccati start: "
        f"{1e3 * np.median(position0[:, 30]):.1f}, {1e3 * np.median(orientation0[:, 30]):.1f} and "
        f"{1e3 * np.median(position0[:, 60]):.1f}, {1e3 * np.median(orientation0[:, 60]):.1f}"
    )
    assert np.median(position[:, 60]) < 0.8 * np.median(position0[:, 60])
    assert np.median(orientation[:, 60]) < 0.5 * np.median(orientation0[:, 60])


def _riccati_start(robot: ps.Robot, snac: ps.SNAC) -> FuzzyCritic:
    """The critic the training of ``snac`` started from: every zone at its Riccati W."""
    theta_f0 = np.array(snac.critic.info["theta_f0"])
    J = ps.tasks.as_task("pose").training_space(robot).jacobian(theta_f0)
    R, _ = snac.cost.input_weights(theta_f0, snac.cost.initial_state())
    W = riccati_weights(J, np.asarray(R))
    box = snac.critic.info["box"]
    start = FuzzyCritic.uniform(W, lower=box["lower"], upper=box["upper"], feedback_gain=0.5, task="pose")
    start.info["box"] = box
    return start


def test_joint_limit_pose_training_keeps_the_bound(robot: ps.Robot) -> None:
    setup = ps.paper_setup()
    cost = setup.cost(robot, "joint-limit")
    snac = ps.train(robot, cost, task="pose", cube=setup.box, progress=False, **SMALL)
    assert snac.safeguard is not None and snac.critic.cost["name"] == "joint-limit"
    q_lo, q_hi = cost.joint_bounds(robot)
    position, orientation, _ = pose_errors(snac, 10, 60)
    error = np.hypot(position, orientation)  # the norm of the 6-D error at l = 1 m
    assert np.median(error[:, -1]) < 0.1 * np.median(error[:, 0])  # measured: 2.3 -> 0.075
    # pose_errors clips to the robot's limits only: the safeguard keeps theta_4 inside the cost's.
    box = snac.critic.info["box"]
    starts = robot.sample_configurations(
        5, box["lower"], box["upper"], seed=1, joint_lower=q_lo, joint_upper=q_hi
    )
    goals = pose_targets(robot, 5, box["lower"], box["upper"], seed=2, joint_lower=q_lo, joint_upper=q_hi)
    for q, target in zip(starts, goals):
        snac.reset()
        for _ in range(30):
            q = q + snac.step(q, target)
            assert np.all((q > q_lo) & (q < q_hi))


def test_pose_training_clips_its_steps_unless_told_not_to(robot: ps.Robot) -> None:
    cost = ps.paper_setup().cost(robot, "joint-limit")
    box = ps.paper_setup().box
    guarded = TrainingReport.from_json(
        ps.train(robot, cost, task="pose", cube=box, progress=False, **SMALL).critic.info["training"]
    )
    free = TrainingReport.from_json(
        ps.train(robot, cost, task="pose", cube=box, progress=False, safeguard=False, **SMALL).critic.info[
            "training"
        ]
    )
    assert guarded.config.safeguard is True and guarded.outside_bounds == 0.0
    assert free.config.safeguard is False and free.outside_bounds > 0.0
    for report in (guarded, free):
        assert 0.0 < report.held_out_error_after < report.held_out_start_error


def _train_joint_limit_pose(safeguard: bool) -> tuple[list[str], dict, float]:
    """One zone pose critic at 50 000 targets (seed 0): its training warnings, report and largest weight."""
    robot, setup = ps.powercube(), ps.paper_setup()
    cost = setup.cost(robot, "joint-limit")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ps.TrainingWarning)
        snac = ps.train(
            robot, cost, task="pose", critic="zone", cube=setup.box, targets=50_000, seed=0,
            progress=False, safeguard=safeguard,
        )  # fmt: skip
    said = [str(w.message) for w in caught if issubclass(w.category, ps.TrainingWarning)]
    return said, snac.critic.info["training"], float(np.abs(snac.critic.weights).max())


@pytest.mark.slow
def test_unclipped_joint_limit_pose_training_runs_away_and_says_so() -> None:
    """The zone critic's pose training at 50 000 targets (seed 0), with and without the clip.

    Unclipped, more and more training steps end at a joint bound, where the arm
    stalls and lambda_d = e + lambda_hat(e) is met by ever larger weights: the
    closed loop ends farther from the target than it started, and training
    warns. Clipped as the controller is (the pose task's default), it does not.
    The two trainings run side by side in two processes (two cores, half the wall time).
    """
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        (free_said, free_json, free_max), (said, report_json, guarded_max) = pool.map(
            _train_joint_limit_pose, (False, True)
        )
    assert any("runs away; train with safeguard=True, " in message for message in free_said), free_said
    assert said == []
    free_report = TrainingReport.from_json(free_json)
    report = TrainingReport.from_json(report_json)
    print(
        f"unclipped: residual {free_report.residual_after:.3f}, held-out error "
        f"{free_report.held_out_start_error:.3f} -> {free_report.held_out_error_after:.3f}; "
        f"clipped: residual {report.residual_after:.3f}, error {report.held_out_start_error:.3f} -> "
        f"{report.held_out_error_before:.3f} (Riccati start) -> {report.held_out_error_after:.3f}"
    )
    # The relative residual rewards the runaway: it is the lower of the two.
    assert free_report.residual_after < report.residual_after
    assert free_report.held_out_error_after > free_report.held_out_start_error
    assert report.held_out_error_after < report.held_out_error_before
    assert free_max > guarded_max


def test_the_online_snac_refuses_a_pose_critic(robot: ps.Robot, trained: ps.SNAC) -> None:
    with pytest.raises(ps.TaskMismatchError, match="learns from measured tip positions"):
        OnlineSNAC(robot, trained.critic)


def test_bad_task_names_are_refused(robot: ps.Robot) -> None:
    with pytest.raises(ps.UnknownNameError, match="'orientation'"):
        ps.train(robot, "quadratic", task="orientation", targets=10)


def test_the_command_trains_a_pose_critic(
    tmp_path: Path, robot: ps.Robot, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "pose.npz"
    argv = [
        *["--task", "pose", "--critic", "zone", "--length", "0.5", "--targets", "200"],
        "--no-progress",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    assert "quadratic PoseTask(length=0.5): 200 targets" in capsys.readouterr().out
    snac = ps.SNAC.load(out, robot, task=ps.PoseTask(length=0.5))
    assert snac.critic.weights.shape[3:] == (6, 6)
    report = tmp_path / "report.json"
    common = [
        "--task",
        "pose",
        "--critic",
        "zone",
        "--cost",
        "joint-limit",
        "--targets",
        "100",
        "--no-progress",
    ]
    for flag, clipped in (([], True), (["--no-safeguard"], False)):
        assert main([*common, *flag, "--report", str(report)]) == 0
        assert json.loads(report.read_text())["config"]["safeguard"] is clipped
    assert "median error" in capsys.readouterr().out
    assert main(["--task", "position", "--length", "0.5", "--targets", "10"]) == 2
    assert "the 'position' task takes no parameters ['length']" in capsys.readouterr().err


@pytest.mark.skipif("compiled" not in ps.kernels.available_kernels(), reason="compiled kernel not built")
def test_training_gives_the_same_critic_in_both_kernels(robot: ps.Robot, trained: ps.SNAC) -> None:
    """The batched kernels (firing + costate, update, the pose inputs) train the numpy kernel's critic.

    Judged as tests/test_kernel_batch.py judges one batch (1e-12 of the weights' scale); on the
    machines measured the two are equal bit for bit.
    """
    setup = ps.paper_setup()
    cost = setup.cost(robot, "quadratic")
    runs = {
        kernel: ps.train(robot, cost, task="pose", cube=setup.box, progress=False, kernel=kernel, **SMALL)
        for kernel in ("numpy", "compiled")
    }
    reference = runs["numpy"].critic.weights
    assert trained.critic.info["training"]["config"]["kernel"] == "auto"
    for snac in (runs["compiled"], trained):  # "auto" is the compiled kernel here
        scale = float(np.abs(reference).max())
        assert float(np.abs(snac.critic.weights - reference).max()) <= 1e-12 * scale

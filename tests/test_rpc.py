"""The fitted Rayleigh-premise pose critic (rpc, issue 22): its fit, its file, its law, its closed loop."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.cli import load_robot
from powercube_snac.commands import compare
from powercube_snac.commands.train import main as train_main
from powercube_snac.controllers.shipped import SHIPPED, pretrained_path
from powercube_snac.critic import FuzzyCritic, riccati_weights
from powercube_snac.critic_rpc import RpcCritic
from powercube_snac.critics import load_critic
from powercube_snac.environment import describe_environment
from powercube_snac.tasks import pose_targets
from powercube_snac.training import rpc_fit

POSE_SHIPPED = sorted(key for key in SHIPPED if key[1] == "pose")


@pytest.fixture(scope="module")
def fitted(robot: ps.Robot) -> ps.SNAC:
    """The PowerCube's quadratic pose critic as ``ps.train`` fits it in the paper's cube (seed 0)."""
    setup = ps.paper_setup()
    return ps.train(
        robot, setup.cost(robot, "quadratic"), task="pose", cube=setup.box, seed=0, progress=False
    )


def _arm(name: str) -> ps.Robot:
    return ps.powercube() if name == "powercube" else ps.robots.example_robot(name)


# -- the fit ------------------------------------------------------------------------
def test_pose_defaults_to_the_fitted_critic_and_the_fit_is_seeded(robot: ps.Robot, fitted: ps.SNAC) -> None:
    critic = fitted.critic
    assert isinstance(critic, RpcCritic) and critic.task == ps.PoseTask()
    assert critic.coefficients.shape == (len(rpc_fit.CENTRES), rpc_fit.DEGREE + 1)
    assert critic.info["training"]["samples"] == rpc_fit.SAMPLES
    shipped = RpcCritic.load(pretrained_path("quadratic", "powercube", "pose"))
    recorded = {k: v for k, v in shipped.info.get("environment", {}).items() if k != "cores"}
    here = {k: v for k, v in describe_environment().items() if k != "cores"}
    if recorded == here:  # the shipped file is this fit, bit for bit
        assert critic.coefficients.tobytes() == shipped.coefficients.tobytes()
    mu = np.logspace(-5, np.log10(critic.scale), 600)
    for rho in (1e-4, 1e-2, 1.0):
        np.testing.assert_allclose(critic.gains(mu, rho), shipped.gains(mu, rho), atol=1e-3)
    panda = ps.robots.example_robot("panda")
    runs = [ps.train(panda, "joint-limit", task="pose", seed=s, targets=300).critic for s in (0, 0, 1)]
    assert runs[0].coefficients.tobytes() == runs[1].coefficients.tobytes()
    assert runs[2].coefficients.tobytes() != runs[0].coefficients.tobytes()


def test_the_lqr_target_is_the_riccati_start(robot: ps.Robot) -> None:
    """w(M) is the matrix function the Riccati start eq. (10) is: the fit's target is exact."""
    space = ps.tasks.as_task("pose").training_space(robot)
    for q in robot.sample_configurations(5, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=4):
        J, R = space.jacobian(q), np.linspace(1.0, 3.0, robot.nq)
        mu, V = np.linalg.eigh((J / R) @ J.T)
        np.testing.assert_allclose(
            V @ np.diag(rpc_fit.w_function(mu)) @ V.T, riccati_weights(J, R), atol=1e-7
        )


@pytest.mark.parametrize("key", POSE_SHIPPED, ids=lambda k: f"{k[0]}-{k[2]}")
def test_every_mode_contracts(key: tuple[str, str, str]) -> None:
    """The gain mu p(mu) of every zone, and of blends between zones, lies in (0, 2): |1 - g| < 1."""
    critic = load_critic(pretrained_path(key[2], key[0], "pose"))
    assert isinstance(critic, RpcCritic)
    mu = np.logspace(-5, np.log10(critic.scale), 10_000)
    for rho in np.logspace(-5, 1, 61):
        gain = critic.gains(mu, float(rho))
        assert gain.min() > 0.0 and gain.max() < 2.0
    fit_grid = np.logspace(-5, np.log10(critic.scale), rpc_fit.GRID)
    for centre in critic.centres:  # the fit's bounds, on the fit's grid
        gain = critic.gains(fit_grid, 10.0**centre)
        assert np.all(gain <= rpc_fit.GAIN_MAX + 1e-7) and np.all(
            gain >= rpc_fit.GAIN_MIN_SHARE * fit_grid - 1e-7
        )


def test_zone_options_are_refused_for_the_fitted_critic(robot: ps.Robot) -> None:
    for options in ({"learning_rate": 0.1}, {"grid": 4}, {"K": 0.5}, {"normalized": True}):
        with pytest.raises(ps.InvalidInputError, match="apply to critic='zone'"):
            ps.train(robot, "quadratic", task="pose", **options)  # type: ignore[arg-type]
    with pytest.raises(ps.UnknownNameError, match="critic kind"):
        ps.train(robot, "quadratic", task="pose", critic="fuzzy")
    with pytest.raises(ps.InvalidInputError, match="targets"):
        ps.train(robot, "quadratic", task="pose", targets=0)


# -- the file -----------------------------------------------------------------------
def test_save_load_round_trip_and_the_file_names_its_kind(
    robot: ps.Robot, fitted: ps.SNAC, tmp_path: Path
) -> None:
    path = fitted.save(tmp_path / "rpc.npz")
    loaded = load_critic(path, robot_identity=robot.identity, task="pose")
    assert isinstance(loaded, RpcCritic)
    assert loaded.coefficients.tobytes() == fitted.critic.coefficients.tobytes()
    assert loaded.scale == fitted.critic.scale and loaded.cost == fitted.critic.cost
    again = ps.SNAC.load(path, robot)
    q = np.full(robot.nq, 0.2)
    target = pose_targets(robot, 1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=3)[0]
    assert np.array_equal(again.step(q, target), fitted.step(q, target))
    with pytest.raises(ps.CriticFileError, match="holds a 'rpc' critic, not a 'zone' one"):
        FuzzyCritic.load(path)
    assert isinstance(load_critic(pretrained_path("quadratic")), FuzzyCritic)  # a file without a kind


def _same_critic(a: object, b: object) -> bool:
    names = ("coefficients", "centres", "scale", "lower", "upper", "degree", "cost", "robot_identity", "info")
    return all(
        np.array_equal(np.asarray(getattr(a, n), dtype=object), np.asarray(getattr(b, n), dtype=object))
        if isinstance(getattr(a, n), np.ndarray)
        else getattr(a, n) == getattr(b, n)
        for n in names
    )


def _data_bytes(path: Path) -> set[int]:
    """Offsets of the bytes of the arrays themselves in an ``.npz`` (not the zip's headers)."""
    raw, inside = path.read_bytes(), set()
    with zipfile.ZipFile(path) as archive:
        for member in archive.infolist():
            start = (
                member.header_offset
                + 30
                + int.from_bytes(raw[member.header_offset + 26 : member.header_offset + 28], "little")
            )
            start += int.from_bytes(raw[member.header_offset + 28 : member.header_offset + 30], "little")
            inside.update(range(start, start + member.compress_size))
    return inside


def test_a_corrupted_or_edited_file_is_refused(fitted: ps.SNAC, tmp_path: Path) -> None:
    path = fitted.save(tmp_path / "rpc.npz")
    original, data, arrays = load_critic(path), path.read_bytes(), _data_bytes(path)
    assert len(arrays) > len(data) / 2  # the arrays are most of the file
    broken = tmp_path / "broken.npz"
    # One byte flipped at every 7th offset: in an array's bytes it is refused (the member's CRC,
    # then the file's checksum); elsewhere it is refused or changes nothing that is read (zip
    # fields such as a local header's CRC or time, which the central directory overrides).
    # Never a critic other than the one saved.
    for offset in range(0, len(data), 7):
        broken.write_bytes(data[:offset] + bytes([data[offset] ^ 0xFF]) + data[offset + 1 :])
        try:
            loaded = load_critic(broken)
        except ps.CriticFileError:
            continue
        assert offset not in arrays, offset
        assert _same_critic(loaded, original), offset
    with np.load(path) as npz:
        fields = {k: npz[k] for k in npz.files}
    edited = tmp_path / "edited.npz"
    np.savez(edited, **{**fields, "coefficients": fields["coefficients"] * 2.0})
    with pytest.raises(ps.CriticFileError, match="checksum mismatch"):
        load_critic(edited)
    unknown = tmp_path / "unknown.npz"
    np.savez(unknown, **{**fields, "kind": np.array("neural")})
    with pytest.raises(ps.CriticFileError, match="unknown critic kind"):
        load_critic(unknown)
    assert zipfile.is_zipfile(path)


def test_the_wrong_robot_is_refused(fitted: ps.SNAC, tmp_path: Path) -> None:
    panda = ps.robots.example_robot("panda")
    with pytest.raises(ps.RobotMismatchError, match="made for robot 'powercube'"):
        ps.SNAC.load(fitted.save(tmp_path / "rpc.npz"), panda)
    with pytest.raises(ps.RobotMismatchError):
        ps.SNAC(panda, fitted.critic)
    with pytest.raises(ps.TaskMismatchError):
        load_critic(tmp_path / "rpc.npz", task="position")
    with pytest.raises(ps.InvalidInputError, match="not trained that way"):
        ps.OnlineSNAC(panda, ps.train(panda, "quadratic", critic="rpc", targets=200).critic)


@pytest.mark.parametrize("key", POSE_SHIPPED, ids=lambda k: f"{k[0]}-{k[2]}")
def test_the_shipped_pose_critics_load_for_their_arm(key: tuple[str, str, str]) -> None:
    arm, _, cost = key
    snac = ps.pretrained(cost, robot=_arm(arm), task="pose", kernel="numpy")
    assert isinstance(snac.critic, RpcCritic) and snac.cost.name == cost and snac.robot.name == arm


def test_the_command_fits_a_pose_critic(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "panda.npz"
    argv = [
        "--robot",
        "panda",
        "--task",
        "pose",
        "--cost",
        "joint-limit",
        "--targets",
        "300",
        "--out",
        str(out),
    ]
    assert train_main([*argv, "--no-progress"]) == 0
    assert "rpc critic fitted on 300 configurations" in capsys.readouterr().out
    assert ps.SNAC.load(out, ps.robots.example_robot("panda")).cost.name == "joint-limit"
    assert train_main([*argv, "--learning-rate", "0.1"]) == 2
    assert "apply to critic='zone'" in capsys.readouterr().err


# -- the law and its closed loop ------------------------------------------------------
def test_a_blocked_joint_is_taken_out_of_the_law(robot: ps.Robot, fitted: ps.SNAC) -> None:
    critic = fitted.critic
    assert isinstance(critic, RpcCritic)
    law = critic.snac_law(robot, ps.make_kernel("numpy"))
    q = np.clip(np.full(robot.nq, 0.3), robot.lower, robot.upper)
    x, J = robot.kinematics(q)
    x6, J6 = np.r_[x, 0.0, 0.0, 0.0], np.vstack([J, J[:3] * 0.5])
    ones = np.ones(robot.nq)
    free, _ = law(q, x6, x6 + 0.01, J6, ones, True)
    joint = int(np.argmax(np.abs(free)))
    q[joint] = robot.upper[joint] if free[joint] > 0 else robot.lower[joint]
    blocked, _ = law(q, x6, x6 + 0.01, J6, ones, True)
    assert blocked[joint] == 0.0
    expected = critic.step(J6, np.where(np.arange(robot.nq) == joint, 0.0, ones), (x6 + 0.01) - x6)
    np.testing.assert_allclose(blocked, expected, rtol=0, atol=0)


def _reached(snac: ps.SNAC, robot: ps.Robot, starts: np.ndarray, goals: list[object]) -> int:
    """Runs within 0.1 mm and 0.1 mrad after 150 steps (the compare tables' tolerance)."""
    task, count = ps.tasks.as_task("pose"), 0
    for q, goal in zip(starts, goals):
        snac.reset()
        for _ in range(150):
            q = q + snac.step(q, goal)
        errors = task.errors(robot, q, goal)
        count += errors["position"] < 1e-4 and errors["orientation"] < 1e-4
    return count


def test_the_rpc_pose_snac_reaches_targets_the_zone_critic_misses(robot: ps.Robot, fitted: ps.SNAC) -> None:
    """Five seeded pose targets: the rpc SNAC reaches at least 3, the zone critic (600 targets) fewer.

    Thresholds fixed before the run: 3 of 5, and strictly fewer for the zone critic.
    """
    setup = ps.paper_setup()
    starts = robot.sample_configurations(5, *setup.box, seed=21)
    goals = list(pose_targets(robot, 5, *setup.box, seed=22))
    zone = ps.train(
        robot,
        setup.cost(robot, "quadratic"),
        task="pose",
        critic="zone",
        cube=setup.box,
        seed=0,
        targets=600,
        held_out=100,
        targets_per_pass=200,
        progress=False,
    )
    rpc = _reached(fitted, robot, starts, goals)
    assert rpc >= 3
    assert _reached(zone, robot, starts, goals) < rpc


@pytest.mark.parametrize("arm", ["powercube", "panda", "xarm7"])
def test_compare_pose_loads_the_shipped_critics_and_trains_nothing(
    arm: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("compare --task pose trained a critic")

    monkeypatch.setattr(compare, "train", refuse)
    args = compare.build_parser().parse_args(
        ["--task", "pose", *([] if arm == "powercube" else ["--robot", arm])]
    )
    args.controllers = compare.chosen_controllers(args)
    robot = load_robot(args.urdf, args.tip, args.robot)
    factory, setup = compare.snac_factory(robot, args)
    for cost in ("quadratic", "joint-limit"):
        snac = factory(setup.cost(robot, cost))
        shipped = RpcCritic.load(pretrained_path(cost, arm, "pose"))
        assert isinstance(snac.critic, RpcCritic)
        assert snac.critic.coefficients.tobytes() == shipped.coefficients.tobytes()

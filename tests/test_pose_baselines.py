"""Every baseline on the pose task (6-D error), and the position path they keep.

The convergence bars were set before measuring, from the laws' rates near the
target: the exact solves (minimum norm, nullspace gradient, weighted least norm)
remove K = 0.5 of the linearised error per step, so after 60 steps an episode
that converges at all is at rounding (0.5^60 ~ 1e-18 of the start); 0.1 mm and
0.1 mrad leave room for a slow start from far away. The damped least squares
(d = 0.05) and the QP (R = 1e-3 I, about a damping of 0.03) slow the directions
whose singular value is near the damping, to a rate of about
1 - K sigma^2 / (sigma^2 + d^2); with sigma down to d this is 0.75 per step, or
3e-8 of the start after 60 steps, so they get a bar ten times looser, 1 mm and
1 mrad. The median over the episodes lets a start that a joint limit or a
singularity traps not decide the result.
"""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import lapack

import powercube_snac as ps
from powercube_snac.controllers import CONTROLLERS, controller_class, default_controllers, make_controller
from powercube_snac.controllers.peers import PEERS, TOOL_SITE, mujoco_xml
from powercube_snac.robots.examples import example_robot
from powercube_snac.tasks import PoseTask, pose_targets
from test_kernel_laws import compiled_only, relative_error
from test_kernel_laws_pose import tolerance

EPISODES = 8
STEPS = 60

#: (position [m], orientation [rad]) bars on the median error after 60 steps (module docstring).
EXACT = (1e-4, 1e-4)
DAMPED = (1e-3, 1e-3)

BASELINES = [
    ("minimum-norm", {}, EXACT),
    ("minimum-norm", {"method": "cholesky"}, EXACT),
    ("nullspace-gradient", {}, EXACT),
    ("weighted-least-norm", {}, EXACT),
    ("damped-least-squares", {}, DAMPED),
    ("qp", {}, DAMPED),
]


@pytest.fixture(scope="module")
def robot() -> ps.Robot:
    return ps.powercube()


@pytest.fixture(scope="module")
def episodes(robot: ps.Robot) -> list[tuple[np.ndarray, pin.SE3]]:
    """Seeded random starts in the paper's cube, each with a seeded reachable pose target."""
    starts = robot.sample_configurations(EPISODES, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=11)
    targets = pose_targets(robot, EPISODES, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=12)
    return list(zip(starts, targets))


def _classes() -> dict[str, type[ps.Controller]]:
    return {
        cls.name: cls
        for cls in (
            ps.baselines.MinimumNorm,
            ps.baselines.DampedLeastSquares,
            ps.baselines.NullspaceGradient,
            ps.baselines.WeightedLeastNorm,
            ps.baselines.QP,
        )
    }


def run(controller: ps.Controller, q0: np.ndarray, target: pin.SE3, steps: int = STEPS) -> np.ndarray:
    controller.reset()
    q = q0.copy()
    for _ in range(steps):
        q = q + controller.step(q, target.homogeneous)
    return q


@pytest.mark.parametrize(("name", "options", "bar"), BASELINES, ids=lambda v: str(v) if v else "")
def test_every_baseline_reaches_pose_targets(robot, episodes, name, options, bar) -> None:
    controller = _classes()[name](robot, task="pose", **options)
    assert controller.task == PoseTask() and controller.kernel.name == ps.kernels.available_kernels()[0]
    errors = np.array(
        [list(PoseTask().errors(robot, run(controller, q0, t), t).values()) for q0, t in episodes]
    )
    starts = np.array([list(PoseTask().errors(robot, q0, t).values()) for q0, t in episodes])
    assert np.median(starts[:, 0]) > 0.05 and np.median(starts[:, 1]) > 0.3  # far away to begin with
    median = np.median(errors, axis=0)
    assert median[0] < bar[0] and median[1] < bar[1], (name, median)


def test_the_registry_builds_pose_baselines_and_keeps_the_position_rows(robot, episodes) -> None:
    cost = ps.QuadraticCost(robot.nq)
    q0, target = episodes[0]
    for name in _classes():
        pose = make_controller(name, robot, cost, task="pose")
        position = make_controller(name, robot, cost)
        assert pose.task == PoseTask() and position.task.name == "position"
        direct = _classes()[name](robot, task="pose", **_bounds_of(name, robot, cost))
        np.testing.assert_array_equal(pose.step(q0, target), direct.step(q0, target))
        x_d = target.translation
        np.testing.assert_array_equal(
            position.step(q0, x_d), _classes()[name](robot, **_bounds_of(name, robot, cost)).step(q0, x_d)
        )
    with pytest.raises(ps.InvalidInputError, match="snac factory built a SNAC for the 'position' task"):
        make_controller("snac", robot, cost, critics=lambda c: ps.pretrained(c.name, robot), task="pose")


def _bounds_of(name: str, robot: ps.Robot, cost: ps.Cost) -> dict[str, object]:
    if name in ("minimum-norm", "damped-least-squares"):
        return {}
    lower, upper = cost.joint_bounds(robot)
    return {"lower": lower, "upper": upper}


def test_pose_step_is_the_law_on_the_six_dimensional_error(robot, episodes) -> None:
    """Minimum norm: J dq = K e exactly (6 rows, 7 joints); DLS: J^T (J J^T + d^2 I)^-1 K e."""
    q0, target = episodes[1]
    task = PoseTask(0.5)
    x, J, x_d = task.kinematics(robot, q0, task.check_target(target))
    e = 0.5 * (x_d - x)
    dq = ps.baselines.MinimumNorm(robot, task=task).step(q0, target)
    np.testing.assert_allclose(J @ dq, e, atol=1e-12)
    dls = ps.baselines.DampedLeastSquares(robot, task=task, damping=0.05).step(q0, target)
    np.testing.assert_allclose(dls, J.T @ np.linalg.solve(J @ J.T + 0.05**2 * np.eye(6), e), rtol=1e-10)
    assert not np.allclose(dls, dq)  # the damping shows


def test_position_dls_solves_the_same_normal_equations_as_before(robot, episodes) -> None:
    """The numpy DLS adds d^2 on the diagonal in place: bit for bit the 3 x 3 solve of J J^T + d^2 I."""
    controller = ps.baselines.DampedLeastSquares(robot, kernel="numpy")
    for q0, target in episodes:
        x, J = robot.kinematics(q0)
        v = controller.gain * (target.translation - x)
        _, y, info = lapack.dposv(J @ J.T + np.eye(3) * controller.damping**2, v)
        assert info == 0
        np.testing.assert_array_equal(controller.step(q0, target.translation), y @ J)


@pytest.mark.parametrize("name", ["minimum-norm", "damped-least-squares", "qp"])
@pytest.mark.parametrize(
    ("target", "match"),
    [
        (np.zeros(3), r"4 x 4 .*task='position'"),
        (np.eye(3), r"4 x 4"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "not a rotation.*orthonormalise"),
        (np.diag([1.0, 2.0, 1.0, 1.0]), "not a rotation"),
    ],
)
def test_bad_pose_targets_are_refused(robot, name, target, match) -> None:
    controller = _classes()[name](robot, task="pose")
    with pytest.raises(ps.InvalidInputError, match=match):
        controller.step(np.zeros(robot.nq), target)


@pytest.mark.parametrize("name", list(_classes()))
def test_both_kernels_take_the_pose_task(robot, name) -> None:
    kernels = ps.kernels.available_kernels()
    assert _classes()[name](robot, task="pose").kernel.name == kernels[0]  # "auto": the preferred one
    for kernel in kernels:
        assert _classes()[name](robot, task="pose", kernel=kernel).kernel.name == kernel


def test_a_task_larger_than_the_compiled_laws_is_refused() -> None:
    if "compiled" not in ps.kernels.available_kernels():
        pytest.skip("compiled kernel not built")
    compiled = ps.kernels.make_kernel("compiled")
    assert compiled.max_task_dim == 6 and compiled.solves(6) and not compiled.solves(7)
    with pytest.raises(ps.InvalidInputError, match=r"up to 6 dimensions, not 7; use kernel='numpy'"):
        ps.kernels.make_kernel("compiled", dim=7)
    assert ps.kernels.make_kernel("auto", dim=7).name == "numpy"


@compiled_only
@pytest.mark.parametrize(
    ("name", "options"),
    [("minimum-norm", {}), ("minimum-norm", {"method": "cholesky"}), ("damped-least-squares", {})],
    ids=["svd", "cholesky", "damped"],
)
def test_compiled_pose_steps_are_the_numpy_ones(robot, episodes, name, options) -> None:
    """Along the numpy controller's episodes the compiled one steps alike (the 6-D laws' bounds)."""
    cls = _classes()[name]
    numpy_, compiled = (cls(robot, task="pose", kernel=k, **options) for k in ("numpy", "compiled"))
    damped, task = name == "damped-least-squares", PoseTask()
    for q0, target in episodes[:3]:
        q = q0.copy()
        for _ in range(20):
            ref, dq = numpy_.step(q, target.homogeneous), compiled.step(q, target.homogeneous)
            J = task.kinematics(robot, q, target)[1]
            bound = 1e-12 if damped else tolerance(J, squared=bool(options))
            assert relative_error(dq, ref) <= bound, (name, options)
            q = q + ref


@pytest.mark.parametrize("kernel", ps.kernels.available_kernels())
def test_a_target_array_changed_in_place_is_read_anew(robot, episodes, kernel) -> None:
    controller = ps.baselines.MinimumNorm(robot, task="pose", kernel=kernel)
    (q0, first), (_, second) = episodes[:2]
    target = first.homogeneous
    before = controller.step(q0, target)
    target[:] = second.homogeneous  # the same object, new values
    np.testing.assert_array_equal(controller.step(q0, target), controller.step(q0, second.homogeneous))
    assert not np.array_equal(controller.step(q0, target), before)
    target[0, 0] = 2.0  # and still checked at every step
    with pytest.raises(ps.InvalidInputError, match="not a rotation"):
        controller.step(q0, target)


@pytest.mark.parametrize("kernel", ps.kernels.available_kernels())
def test_an_se3_target_is_still_checked(robot, episodes, kernel) -> None:
    controller = ps.baselines.MinimumNorm(robot, task="pose", kernel=kernel)
    q0, goal = episodes[0]
    np.testing.assert_array_equal(controller.step(q0, goal), controller.step(q0, goal.homogeneous))
    bad = pin.SE3(goal)
    bad.rotation = 2.0 * goal.rotation
    with pytest.raises(ps.InvalidInputError, match="not a rotation"):
        controller.step(q0, bad)


# -- the peers: Pink and mink as controllers ----------------------------------------------------------

PEER_MODULES = {"pink": ("pink",), "mink": ("mink", "mujoco")}


def _peer(name: str, robot: ps.Robot, **kwargs: object) -> ps.Controller:
    for module in PEER_MODULES[name]:
        pytest.importorskip(module)
    return PEERS[name](robot, **kwargs)


def test_mink_plans_on_the_same_kinematics_as_pinocchio(robot) -> None:
    mujoco = pytest.importorskip("mujoco")
    mink = pytest.importorskip("mink")
    configuration = mink.Configuration(mujoco.MjModel.from_xml_string(mujoco_xml(robot)))
    for q in np.random.default_rng(5).uniform(robot.lower, robot.upper, size=(5, robot.nq)):
        configuration.update(q)
        transform = configuration.get_transform_frame_to_world(TOOL_SITE, "site").as_matrix()
        np.testing.assert_allclose(transform, robot.pose_kinematics(q)[0].homogeneous, atol=1e-12)


@pytest.mark.parametrize("name", list(PEER_MODULES))
@pytest.mark.parametrize(
    "task", [PoseTask(), PoseTask(0.5), "position"], ids=["pose", "pose-l0.5", "position"]
)
def test_peer_steps_agree_with_minimum_norm_to_first_order(robot, name, task) -> None:
    """Near the target, the peer's QP and the minimum-norm step solve the same problem.

    Their errors (SE(3) log in the tool frame against world-frame position and
    log3) differ at second order, and the light posture task adds a Tikhonov
    term of 1e-6: the relative difference of the steps must be below
    3 eps + 1e-4 for a target eps rad of joint motion away (measured: at most
    1.9 eps + 2e-5).
    """
    peer = _peer(name, robot, task=task)
    reference = ps.baselines.MinimumNorm(robot, task=task)
    rng = np.random.default_rng(22)
    for q in robot.sample_configurations(4, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=21):
        direction = rng.normal(size=robot.nq)
        direction /= np.linalg.norm(direction)
        for eps in (1e-2, 1e-3, 1e-4):
            placement = robot.pose_kinematics(q + eps * direction)[0]
            target = placement.translation if task == "position" else placement
            expected = reference.step(q, target)
            difference = np.linalg.norm(peer.step(q, target) - expected) / np.linalg.norm(expected)
            assert difference < 3 * eps + 1e-4, (eps, difference)


@pytest.mark.parametrize("name", list(PEER_MODULES))
def test_peers_reach_pose_targets(robot, episodes, name) -> None:
    """The peers are QPs with joint and speed limits, as the QP baseline: its bar, 1 mm and 1 mrad."""
    peer = _peer(name, robot, task="pose")
    errors = np.array([list(PoseTask().errors(robot, run(peer, q0, t), t).values()) for q0, t in episodes])
    median = np.median(errors, axis=0)
    assert median[0] < DAMPED[0] and median[1] < DAMPED[1], (name, median)
    # The law on (x, J, x_d) rebuilds the same target: the same step as step().
    q0, target = episodes[2]
    x, J, x_d = peer.task.kinematics(robot, q0, peer.task.check_target(target))
    np.testing.assert_allclose(peer.control_law(q0, x, J, x_d), peer.step(q0, target), atol=1e-12)


@pytest.mark.parametrize(("name", "module"), [("pink", "pink"), ("mink", "mink"), ("mink", "mujoco")])
def test_a_missing_peer_says_how_to_install_it(robot, monkeypatch, name, module) -> None:
    monkeypatch.setitem(sys.modules, module, None)  # import of it now raises ImportError
    with pytest.raises(ps.PeerDependencyError, match=r'pip install "powercube-snac\[bench\]"') as info:
        PEERS[name](robot, task="pose")
    assert isinstance(info.value, ImportError) and info.value.name == module


def test_peers_refuse_bad_pose_targets_and_settings(robot) -> None:
    peer = _peer("pink", robot, task="pose")
    with pytest.raises(ps.InvalidInputError, match=r"4 x 4 .*task='position'"):
        peer.step(np.zeros(robot.nq), np.zeros(3))
    with pytest.raises(ps.InvalidInputError, match="not a rotation"):
        peer.step(np.zeros(robot.nq), np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ps.SolverNotFound, match="not-a-solver"):
        _peer("pink", robot, solver="not-a-solver")
    with pytest.raises(ps.InvalidInputError, match="dt and posture_cost must be positive"):
        _peer("pink", robot, dt=0.0)


@pytest.mark.parametrize("name", list(PEER_MODULES))
def test_a_peer_outside_the_joint_limits_says_so(robot, name) -> None:
    """2 rad beyond a bound, the share of the way back the limits ask for (Pink 0.5, mink 0.95)
    exceeds one period's speed limit (0.52 rad): no feasible step."""
    peer = _peer(name, robot, task="pose")
    q = np.zeros(robot.nq)
    q[3] = robot.upper[3] + 2.0
    target = robot.pose_kinematics(np.full(robot.nq, 0.2))[0]
    with pytest.raises(ps.SolverError, match=r"joints \['joint4'\] are outside their limits"):
        peer.step(q, target)


@pytest.mark.parametrize("arm", ["panda", "z1"])
def test_peers_on_other_arms(arm) -> None:
    """The MuJoCo model of any arm has Pinocchio's kinematics, and both peers plan the same step.

    The Z1's tip name is a joint's and a body's (ambiguous for Pink's frame lookup):
    the peers track the added tool frame instead.
    """
    mujoco = pytest.importorskip("mujoco")
    mink = pytest.importorskip("mink")
    other = example_robot(arm)
    configuration = mink.Configuration(mujoco.MjModel.from_xml_string(mujoco_xml(other)))
    rng = np.random.default_rng(6)
    for q in rng.uniform(other.lower, other.upper, size=(3, other.nq)):
        configuration.update(q)
        transform = configuration.get_transform_frame_to_world(TOOL_SITE, "site").as_matrix()
        np.testing.assert_allclose(transform, other.pose_kinematics(q)[0].homogeneous, atol=1e-12)
    q = (other.lower + other.upper) / 2
    target = other.pose_kinematics(q + 1e-3 * rng.normal(size=other.nq))[0]
    steps = [_peer(name, other, task="pose").step(q, target) for name in PEER_MODULES]
    reference = ps.baselines.MinimumNorm(other, task="pose").step(q, target)
    np.testing.assert_allclose(steps[0], steps[1], atol=1e-9)
    assert np.linalg.norm(steps[0] - reference) < 1e-2 * np.linalg.norm(reference)


@pytest.mark.parametrize("name", list(PEER_MODULES))
def test_the_registry_builds_the_peers_outside_the_comparison_names(robot, name) -> None:
    # A peer; in a comparison by default where the task asks (pose), not in the paper's position rows.
    assert name in CONTROLLERS and name in default_controllers("pose") and name not in default_controllers()
    for module in PEER_MODULES[name]:
        pytest.importorskip(module)
    cost = ps.QuadraticCost(robot.nq)
    peer = make_controller(name, robot, cost, task="pose", params={"gain": 0.3})
    assert isinstance(peer, PEERS[name]) and peer.task == PoseTask() and peer.gain == 0.3
    assert controller_class(name).report_params(cost) == {"gain": ps.paper.K_QUADRATIC, "posture_cost": 1e-3}
    with pytest.raises(ps.InvalidInputError, match=r"has no gain\(s\) \['damping'\]"):
        make_controller(name, robot, cost, params={"damping": 0.1})

"""Pose tasks: time per full step of every baseline, the peers (Pink, mink) and the pose SNAC.

The operating points: seeded random starts in the paper's cube, each with a
seeded reachable pose target (``tasks.pose_targets``), and the configurations
the nullspace-gradient pose controller passes through on its way there (the
first ``STEPS`` steps of each episode, from far away to close by; its safeguard
keeps them inside the joint limits, which the peers' QPs need). Every benchmarked
call is one full ``step(q, T_d)`` (input checks, the kinematics, the law) at
one point, cycling through the points, so the statistics are per point. The
targets are the ``pinocchio.SE3`` objects ``pose_targets`` gives (the
comparison's); ``test_pose_array_target`` times the same steps with 4 x 4 arrays.

Tiers as in Tables III/IV: the SNAC and the pseudoinverse baselines run in the
numpy and in the compiled tier, the QP and the peers are ``qp``. In the same
run, group ``pose-kinematics`` times the bare 6-D kinematics every step is
judged against: Pinocchio's ``computeFrameJacobian`` + ``updateFramePlacement``
at the same points (``python -m powercube_snac bench-report`` prints each step
over it). The zone pose SNAC (``snac``) is ``ps.train(..., task="pose", critic="zone")``
with a small seeded budget (the budget changes its weights, not its cost per
step); ``snac-rpc`` and ``snac-rpc-joint-limit`` are the shipped rpc pose critics
(``ps.pretrained(cost, task="pose")``, the default pose SNAC), in both tiers
(``Kernel.rpc_law``), beside ``minimum-norm-cholesky`` of the same tier and run:
issue 22 asks for at most 2 x its step. Pink and mink need the
``bench`` extra. Run with ``pytest benchmarks --benchmark-only -k pose``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from operating_points import describe
from powercube_snac.controllers.peers import PEERS
from powercube_snac.kernels import available_kernels
from powercube_snac.tasks import pose_targets

#: Episodes and steps per episode of the operating points.
EPISODES = 20
STEPS = 30

#: Pose targets of the SNAC's training (a small budget: this times the step, not its quality).
SNAC_TRAINING_TARGETS = 2000

POSE_BENCHMARK = {"warmup": True, "disable_gc": True, "max_time": 1.0, "min_rounds": EPISODES * STEPS}

pytestmark = pytest.mark.benchmark(group="pose", **POSE_BENCHMARK)


@dataclass(frozen=True)
class PosePoints:
    """(q, T_d) operating points of pose episodes.

    Attributes:
        q: Configurations [rad], ``(n, nq)``.
        targets: The episode's pose target at each point.
    """

    q: np.ndarray
    targets: list[pin.SE3]

    def __len__(self) -> int:
        return len(self.q)


@pytest.fixture(scope="module")
def pose_points(robot: ps.Robot) -> PosePoints:
    lower, upper = ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER
    starts = robot.sample_configurations(EPISODES, lower, upper, seed=31)
    goals = pose_targets(robot, EPISODES, lower, upper, seed=32)
    controller = ps.baselines.NullspaceGradient(robot, task="pose")
    q_points, target_points = [], []
    for q, goal in zip(starts, goals):
        for _ in range(STEPS):
            q_points.append(q)
            target_points.append(goal)
            q = q + controller.step(q, goal)
    Q = np.array(q_points)
    assert np.all((robot.lower <= Q) & (robot.upper >= Q))
    return PosePoints(Q, target_points)


@pytest.fixture(scope="module")
def pose_snac(robot: ps.Robot) -> ps.SNAC:
    """The zone pose SNAC of a small seeded budget (trained once per module)."""
    return ps.train(
        robot, "quadratic", task="pose", critic="zone", targets=SNAC_TRAINING_TARGETS, seed=0, progress=False
    )


#: (method, builder) of every pose controller timed in the numpy and the compiled tier.
TIERED: list[tuple[str, Callable[..., ps.Controller]]] = [
    ("minimum-norm-svd", lambda r, k: ps.baselines.MinimumNorm(r, task="pose", method="svd", kernel=k)),
    (
        "minimum-norm-cholesky",
        lambda r, k: ps.baselines.MinimumNorm(r, task="pose", method="cholesky", kernel=k),
    ),
    ("damped-least-squares", lambda r, k: ps.baselines.DampedLeastSquares(r, task="pose", kernel=k)),
    ("nullspace-gradient-svd", lambda r, k: ps.baselines.NullspaceGradient(r, task="pose", kernel=k)),
    ("weighted-least-norm-svd", lambda r, k: ps.baselines.WeightedLeastNorm(r, task="pose", kernel=k)),
]
#: (method, builder) of the pose controllers of the ``qp`` tier.
QP_METHODS: list[tuple[str, Callable[[ps.Robot], ps.Controller]]] = [
    ("qp", lambda r: ps.baselines.QP(r, task="pose")),
    ("pink", lambda r: _peer("pink", r)),
    ("mink", lambda r: _peer("mink", r)),
]
#: The tiers of the SNAC and of :data:`TIERED`.
TIERS = tuple(k for k in ("numpy", "compiled") if k in available_kernels())


def _peer(name: str, robot: ps.Robot) -> ps.Controller:
    for module in {"pink": ("pink",), "mink": ("mink", "mujoco")}[name]:
        pytest.importorskip(module)
    return PEERS[name](robot, task="pose")


def _time_steps(benchmark, controller: ps.Controller, method: str, tier: str, points, targets) -> None:
    """Time ``controller.step`` cycling through the points (``targets``: the point's target each)."""
    controller.reset()
    step, cycle = controller.step, itertools.cycle(list(zip(points.q, targets)))
    describe(benchmark, method, "step", points, tier=tier, kernel=controller.kernel.name, task="pose")
    dq = benchmark(lambda: step(*next(cycle)))
    assert dq.shape == (points.q.shape[1],) and np.isfinite(dq).all()


@pytest.mark.parametrize("tier", TIERS)
@pytest.mark.parametrize(("method", "build"), TIERED, ids=[m for m, _ in TIERED])
def test_pose(benchmark, method, build, tier, robot, pose_points) -> None:
    controller = build(robot, tier)
    assert controller.kernel.name == tier
    _time_steps(benchmark, controller, method, tier, pose_points, pose_points.targets)


@pytest.mark.parametrize("tier", TIERS)
def test_pose_snac(benchmark, tier, robot, pose_snac, pose_points) -> None:
    controller = ps.SNAC(robot, pose_snac.critic, pose_snac.cost, kernel=tier)
    _time_steps(benchmark, controller, "snac", tier, pose_points, pose_points.targets)


@pytest.mark.parametrize("tier", TIERS)
@pytest.mark.parametrize(
    ("method", "cost"),
    [("snac-rpc", "quadratic"), ("snac-rpc-joint-limit", "joint-limit")],
    ids=["quadratic", "joint-limit"],
)
def test_pose_snac_rpc(benchmark, method, cost, tier, robot, pose_points) -> None:
    """The shipped rpc pose SNAC (the default pose SNAC), beside minimum norm's Cholesky step of its tier."""
    controller = ps.pretrained(cost, robot, task="pose", kernel=tier)
    _time_steps(benchmark, controller, method, tier, pose_points, pose_points.targets)


@pytest.mark.parametrize(("method", "build"), QP_METHODS, ids=[m for m, _ in QP_METHODS])
def test_pose_qp(benchmark, method, build, robot, pose_points) -> None:
    _time_steps(benchmark, build(robot), method, "qp", pose_points, pose_points.targets)


@pytest.mark.parametrize(("method", "build"), TIERED[1:2], ids=[m for m, _ in TIERED[1:2]])
def test_pose_array_target(benchmark, method, build, robot, pose_points) -> None:
    """A compiled step given the target as a float64 4 x 4 array (checked by ``check_pose`` where it lies)."""
    tier = TIERS[-1]
    arrays = [target.homogeneous for target in pose_points.targets]
    _time_steps(benchmark, build(robot, tier), f"{method}-array-target", tier, pose_points, arrays)


@pytest.mark.benchmark(group="pose-kinematics", **POSE_BENCHMARK)
def test_pose_kinematics(benchmark, robot, pose_points) -> None:
    """The yardstick: Pinocchio's bare 6-D frame Jacobian and placement at the same points."""
    model, data, frame, world = robot.model, robot.data, robot._frame_id, pin.LOCAL_WORLD_ALIGNED
    compute, update = pin.computeFrameJacobian, pin.updateFramePlacement
    cycle = itertools.cycle(pose_points.q)

    def call() -> np.ndarray:
        J = compute(model, data, next(cycle), frame, world)
        update(model, data, frame)
        return J

    describe(benchmark, "pinocchio-frame-jacobian-placement", "kinematics", pose_points, tier="pinocchio")
    assert benchmark(call).shape == (6, robot.nq)

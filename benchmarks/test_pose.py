"""Pose tasks: time per full step of every baseline, the peers (Pink, mink) and the pose SNAC.

The operating points: seeded random starts in the paper's cube, each with a
seeded reachable pose target (``tasks.pose_targets``), and the configurations
the nullspace-gradient pose controller passes through on its way there (the
first ``STEPS`` steps of each episode, from far away to close by; its safeguard
keeps them inside the joint limits, which the peers' QPs need). Every benchmarked
call is one full ``step(q, T_d)`` (input checks, the kinematics, the law) at
one point, cycling through the points, so the statistics are per point.

Tiers as in Tables III/IV: the pseudoinverse baselines run in the numpy tier
(the compiled kernel solves position tasks only), the QP and the peers are
``qp``. The pose SNAC is ``ps.train(..., task="pose")`` with a small seeded
budget (the budget changes its weights, not its cost per step). Pink and mink
need the ``bench`` extra. Run with ``pytest benchmarks --benchmark-only -k pose``.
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


def _snac(robot: ps.Robot) -> ps.Controller:
    return ps.train(robot, "quadratic", task="pose", targets=SNAC_TRAINING_TARGETS, seed=0, progress=False)


#: (method, tier, builder) of every pose controller.
METHODS: list[tuple[str, str, Callable[[ps.Robot], ps.Controller]]] = [
    ("snac", "numpy", _snac),
    ("minimum-norm-svd", "numpy", lambda r: ps.baselines.MinimumNorm(r, task="pose", method="svd")),
    ("minimum-norm-cholesky", "numpy", lambda r: ps.baselines.MinimumNorm(r, task="pose", method="cholesky")),
    ("damped-least-squares", "numpy", lambda r: ps.baselines.DampedLeastSquares(r, task="pose")),
    ("nullspace-gradient-svd", "numpy", lambda r: ps.baselines.NullspaceGradient(r, task="pose")),
    ("weighted-least-norm-svd", "numpy", lambda r: ps.baselines.WeightedLeastNorm(r, task="pose")),
    ("qp", "qp", lambda r: ps.baselines.QP(r, task="pose")),
    ("pink", "qp", lambda r: _peer("pink", r)),
    ("mink", "qp", lambda r: _peer("mink", r)),
]


def _peer(name: str, robot: ps.Robot) -> ps.Controller:
    for module in {"pink": ("pink",), "mink": ("mink", "mujoco")}[name]:
        pytest.importorskip(module)
    return PEERS[name](robot, task="pose")


@pytest.mark.parametrize(("method", "tier", "build"), METHODS, ids=[m for m, _, _ in METHODS])
def test_pose(benchmark, method, tier, build, robot, pose_points) -> None:
    controller = build(robot)
    controller.reset()
    step, cycle = controller.step, itertools.cycle(list(zip(pose_points.q, pose_points.targets)))
    describe(benchmark, method, "step", pose_points, tier=tier, kernel=controller.kernel.name, task="pose")
    dq = benchmark(lambda: step(*next(cycle)))
    assert dq.shape == (robot.nq,) and np.isfinite(dq).all()

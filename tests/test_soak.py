"""Soak: every controller x cost on the PowerCube and the Panda, thousands of seeded episodes.

Episodes start on joint limits and in singular configurations (stretched
elbow, aligned wrist axes) as well as inside the box; targets lie in the box,
on the workspace boundary and beyond it, and jump mid-run. Every step must be
finite and within its controller's step limit (:func:`step_limit`, stated
before the runs, from each method's construction); limit-aware controllers
must keep every joint strictly inside the bounds; every run ends in a status
(:func:`powercube_snac.experiments.status.run_status`).
"""

from __future__ import annotations

import copy
from collections import Counter
from collections.abc import Callable

import numpy as np
import pytest

import powercube_snac as ps
import soaking
from conftest import every_controller
from powercube_snac.baselines import QP, DampedLeastSquares, MinimumNorm
from powercube_snac.controllers import default_controllers
from powercube_snac.controllers.online import OnlineLearner
from powercube_snac.costs import make_cost
from powercube_snac.experiments import paper_setup
from powercube_snac.experiments.common import move
from powercube_snac.experiments.records import Trajectory
from powercube_snac.experiments.status import RunStatus, arm_reach_of, run_status
from powercube_snac.robots.examples import example_robot

#: The controllers of a position comparison (the peers join only the pose task's).
CONTROLLER_NAMES = default_controllers()

pytestmark = pytest.mark.soak

STEPS = 60
EPISODES = {"powercube": 120, "panda": 60}
#: Budget of the Panda's critics, trained in the session (the shipped ones are the PowerCube's).
PANDA_TARGETS = 10_000
KINDS = ("box", "on-limits", "singular", "boundary-target", "beyond-target", "jump")
COSTS = ("quadratic", "joint-limit")
#: Rounding and solver slack on the step limits [rad] (OSQP solves to ~1e-5).
SLACK = 1e-4


#: Each robot's costs: the paper's setup (theta_4 in (-1.25, 1.25)) for the PowerCube, else the URDF's limits.
COST_OF = {"powercube": paper_setup().cost, "panda": make_cost}


@pytest.fixture(scope="session")
def soak_controllers(robot: ps.Robot) -> dict[str, Callable[[], list[ps.Controller]]]:
    panda = example_robot("panda")
    critics = {c: ps.train(panda, c, targets=PANDA_TARGETS, seed=0, progress=False).critic for c in COSTS}
    return {
        "powercube": lambda: every_controller(
            robot, lambda c: ps.pretrained(c.name, robot), COST_OF["powercube"]
        ),
        "panda": lambda: every_controller(
            panda, lambda cost: ps.SNAC(panda, copy.deepcopy(critics[cost.name]), cost)
        ),
    }


def limit_aware(controller: ps.Controller) -> bool:
    """Controllers that promise to keep the joints inside the bounds: safeguarded ones and the QP."""
    return isinstance(controller, QP) or getattr(controller, "safeguard", None) is not None


def step_limit(controller: ps.Controller, cost: ps.Cost, J: np.ndarray, e: np.ndarray) -> tuple[str, object]:
    """The documented bound on one step: ``("per-joint", |dq_i| max)`` or ``("norm", ||dq|| max)``.

    * safeguarded (nullspace gradient, weighted least norm, SNAC with the joint-limit
      cost): each joint covers at most ``fraction`` of its way to a bound,
      so ``|dq_i| <= fraction (upper_i - lower_i)``;
    * QP: the speed limits, ``|dq_i| <= v_i dt``;
    * minimum norm: ``||dq|| <= K ||e|| / max(sigma_min, rcond sigma_max)``;
    * damped least squares: ``||dq|| <= K ||e|| / (2 damping)``;
    * SNAC, constant R: lambda_hat is a convex combination of ``W_i K e``, so
      ``||dq|| <= sigma_max(J) max_i ||W_i|| K ||e|| / R_gain``.
    """
    safeguard = getattr(controller, "safeguard", None)
    if safeguard is not None:
        return "per-joint", safeguard.fraction * (safeguard.upper - safeguard.lower + 2e-3)
    if isinstance(controller, QP):
        return "per-joint", controller.robot.velocity_limit * controller.dt
    s = np.linalg.svd(J, compute_uv=False)
    error = float(np.linalg.norm(e))
    if isinstance(controller, MinimumNorm):
        return "norm", controller.gain * error / max(s[-1], controller.rcond * s[0])
    if isinstance(controller, DampedLeastSquares):
        return "norm", controller.gain * error / (2.0 * controller.damping)
    critic = controller.critic  # type: ignore[attr-defined]
    largest = float(np.linalg.norm(critic.flat_weights, ord=2, axis=(1, 2)).max())
    constant_R = cost.constant_R
    assert constant_R is not None  # a varying R(theta) comes with the safeguard (the first case)
    return "norm", s[0] * largest * critic.feedback_gain * error / float(np.min(constant_R))


def episodes(robot: ps.Robot, cost: ps.Cost, box: tuple[np.ndarray, np.ndarray], n: int, seed: int):
    """``n`` seeded (start, target, jump target or None, kind), the kinds in turn."""
    rng = np.random.default_rng([seed, 14])
    lower, upper = cost.joint_bounds(robot)
    span = upper - lower
    starts = robot.sample_configurations(n, *box, seed=rng, joint_lower=lower, joint_upper=upper)
    targets = rng.uniform(*box, size=(2, n, 3))
    reach = arm_reach_of(robot)
    for i in range(n):
        kind, q0, x_d, jump = KINDS[i % len(KINDS)], starts[i].copy(), targets[0, i], None
        if kind == "on-limits":  # 1-3 joints a hair inside a bound
            joints = rng.choice(robot.nq, size=rng.integers(1, 4), replace=False)
            side = rng.integers(0, 2, size=len(joints)).astype(bool)
            q0[joints] = np.where(
                side, upper[joints] - 1e-9 * span[joints], lower[joints] + 1e-9 * span[joints]
            )
        elif kind == "singular":  # elbow and wrist joints at their value nearest 0: stretched, axes aligned
            q0[1::2] = np.clip(0.0, lower[1::2] + 1e-9 * span[1::2], upper[1::2] - 1e-9 * span[1::2])
        elif kind in ("boundary-target", "beyond-target"):
            u = rng.normal(size=3)
            distance = reach.reach * (1.0 if kind == "boundary-target" else rng.uniform(1.2, 10.0))
            x_d = reach.shoulder + distance * u / np.linalg.norm(u)
        elif kind == "jump":
            jump = targets[1, i]
        yield q0, x_d, jump, kind


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
@pytest.mark.parametrize("cost_name", COSTS)
@pytest.mark.parametrize("robot_name", sorted(EPISODES))
def test_soak(
    robot_name: str,
    cost_name: str,
    name: str,
    soak_controllers: dict[str, Callable[[], list[ps.Controller]]],
) -> None:
    controller = soak_controllers[robot_name]()[
        COSTS.index(cost_name) * len(CONTROLLER_NAMES) + CONTROLLER_NAMES.index(name)
    ]
    robot = controller.robot
    cost = COST_OF[robot_name](robot, cost_name)
    assert controller.name == name
    lower, upper = cost.joint_bounds(robot)
    critic = getattr(controller, "critic", None)
    box = (critic.lower, critic.upper) if critic is not None else (ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER)
    if robot_name == "panda" and critic is None:
        box = (soak_controllers["panda"]()[0].critic.lower, soak_controllers["panda"]()[0].critic.upper)
    aware = limit_aware(controller)
    statuses: Counter[str] = Counter()
    non_finite = violations = over_limit = steps = 0
    max_step = 0.0
    for q0, target, jump, _kind in episodes(robot, cost, box, EPISODES[robot_name], seed=len(name)):
        controller.reset()
        q, x_d = q0, target
        Q, X, XD, DQ = [q], [robot.position(q)], [x_d], []
        for k in range(STEPS):
            if jump is not None and k == STEPS // 2:
                x_d = jump
            x, J = robot.kinematics(q)
            dq = controller.step(q, x_d)
            steps += 1
            if not np.isfinite(dq).all():
                non_finite += 1
                break
            kind_of_limit, limit = step_limit(controller, cost, J, x_d - x)
            size = np.abs(dq) if kind_of_limit == "per-joint" else float(np.linalg.norm(dq))
            over_limit += int(np.any(size > np.asarray(limit) * (1 + 1e-9) + SLACK))
            max_step = max(max_step, float(np.abs(dq).max()))
            q = move(robot, q, dq)
            if isinstance(controller, OnlineLearner):
                controller.observe(robot.position(q), x_d)
            violations += int(aware and not np.all((lower < q) & (q < upper)))
            Q.append(q), X.append(robot.position(q)), XD.append(x_d), DQ.append(dq)
        run = Trajectory(np.array(Q), np.array(X), np.array(XD), np.array(DQ), np.zeros(len(DQ)), 0.0)
        statuses[run_status(run, robot, lower, upper).status.value] += 1
    soaking.SOAKED[f"{robot_name}/{cost_name}/{name}"] = {
        "episodes": EPISODES[robot_name],
        "steps": steps,
        "non_finite": non_finite,
        "violations": violations if aware else None,
        "over_step_limit": over_limit,
        "max_step_rad": max_step,
        "statuses": dict(sorted(statuses.items())),
    }
    assert non_finite == 0
    assert violations == 0
    assert over_limit == 0
    assert sum(statuses.values()) == EPISODES[robot_name] and RunStatus.FAILED.value not in statuses

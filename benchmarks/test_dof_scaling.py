"""DOF scaling: the SNAC law against the SVD pseudoinverse law on synthetic chains of N revolute joints.

Both laws in both tiers (numpy kernel with LAPACK, compiled kernel).

The paper's flop counts (SPEC section 6): the critic costs N_r (n^2 + n) + N (n + 1),
linear in N; the pseudoinverse 3 N n^2 + n^3 + 3/2 N^2 n - N n / 2, quadratic
in N (n = 3). The critic is untrained (every zone holds the Riccati weights at
one configuration): training changes the numbers in the weights, not the work.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import powercube_snac as ps
from operating_points import POINT_BENCHMARK
from powercube_snac.critic import riccati_weights
from powercube_snac.robots.dh import DHLink
from powercube_snac.robots.urdf import dh_urdf, urdf_string

pytestmark = pytest.mark.benchmark(group="dof-scaling", **{**POINT_BENCHMARK, "min_rounds": 1000})

DOFS = [7, 14, 28, 50, 100]
#: Operating points per chain: random configurations, targets 1 cm away. Few
#: enough that their Jacobians stay in cache at 100 joints, as the Jacobian
#: Pinocchio has just computed does in a real step.
POINTS = 64


def chain(dof: int) -> ps.Robot:
    """A DH chain of ``dof`` revolute joints with alternating twists, about 1.3 m long."""
    length = 1.3 / dof
    links = [
        DHLink(alpha=(-1) ** i * math.pi / 2, a=0.2 * length, d=length, lower=-2.8, upper=2.8, velocity=2.6)
        for i in range(dof)
    ]
    return ps.Robot.from_urdf_string(urdf_string(dh_urdf(links, name=f"chain{dof}")), tip="tip")


@pytest.fixture(scope="module", params=DOFS, ids=lambda dof: f"dof{dof}")
def setting(request: pytest.FixtureRequest) -> tuple[ps.Robot, list[tuple[np.ndarray, ...]], ps.FuzzyCritic]:
    dof = request.param
    robot = chain(dof)
    rng = np.random.default_rng(dof)
    Q = rng.uniform(-1.0, 1.0, size=(POINTS, dof))
    arguments = []
    for q in Q:
        x, J = robot.kinematics(q)
        arguments.append((q, x, J, x + rng.normal(scale=0.01, size=3)))
    X = np.array([a[1] for a in arguments])
    _, J0 = robot.kinematics(Q[0])
    critic = ps.FuzzyCritic.uniform(
        riccati_weights(J0, np.ones(dof)), lower=X.min(axis=0) - 0.01, upper=X.max(axis=0) + 0.01
    )
    return robot, arguments, critic


@pytest.mark.parametrize("tier", ["numpy", "compiled"])
@pytest.mark.parametrize("method", ["snac", "pinv"])
def test_dof_scaling(benchmark, method, tier, setting) -> None:
    robot, arguments, critic = setting
    if method == "snac":
        controller: ps.Controller = ps.SNAC(robot, critic, ps.QuadraticCost(robot.nq), kernel=tier)
    else:
        controller = ps.baselines.MinimumNorm(robot, kernel=tier)
    benchmark.extra_info.update(
        {"method": f"{method}-{tier}", "tier": tier, "way": "law", "dof": robot.nq, "points": len(arguments)}
    )
    law, cycle = controller.control_law, itertools.cycle(arguments)
    dq = benchmark(lambda: law(*next(cycle)))
    assert dq.shape == (robot.nq,)
    assert critic.clamped_count == 0

"""External reference: Pink's differential IK (``solve_ik``) on the same operating points.

The step a user of Pink would otherwise take: a position-only ``FrameTask``
(gain K = 0.5, as the baselines) and a light ``PostureTask``, with Pink's
default configuration and velocity limits over one 200 ms period, solved by
DAQP and by OSQP through qpsolvers. Pink does its own kinematics
(``Configuration.update``), so only the full step is timed; the SNAC and
minimum-norm full steps run in the same group for the ratio. Needs the
``bench`` extra (pin-pink, daqp).
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest

import powercube_snac as ps
from operating_points import POINT_BENCHMARK, describe, per_point

pink = pytest.importorskip("pink")
pin = pytest.importorskip("pinocchio")
qpsolvers = pytest.importorskip("qpsolvers")

pytestmark = pytest.mark.benchmark(group="external", **POINT_BENCHMARK)


def pink_step(robot: ps.Robot, points, solver: str):
    from pink.tasks import FrameTask, PostureTask

    if solver not in qpsolvers.available_solvers:
        pytest.skip(f"QP solver {solver} not installed")
    configuration = pink.Configuration(robot.model, robot.model.createData(), points.q[0])
    frame = FrameTask(robot.tip, position_cost=1.0, orientation_cost=0.0, gain=ps.paper.K_QUADRATIC)
    posture = PostureTask(cost=1e-3)
    posture.set_target(points.q[0])
    tasks = [frame, posture]
    targets = [pin.SE3(np.eye(3), x_d) for x_d in points.x_d]
    cycle = itertools.cycle(list(zip(points.q, targets)))
    dt = ps.paper.SAMPLING_PERIOD

    def step() -> np.ndarray:
        q, target = next(cycle)
        configuration.update(q)
        frame.set_target(target)
        return pink.solve_ik(configuration, tasks, dt, solver=solver) * dt

    return step


@pytest.mark.parametrize("method", ["pink_daqp", "pink_osqp", "snac", "minimum_norm"])
def test_external(benchmark, method, robot, points) -> None:
    if method.startswith("pink_"):
        run = pink_step(robot, points, method.removeprefix("pink_"))
    elif method == "snac":
        run = per_point(ps.pretrained("quadratic", robot), points, "step")
    else:
        run = per_point(ps.baselines.MinimumNorm(robot), points, "step")
    describe(benchmark, method, "step", points)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # qpsolvers' note that OSQP prefers sparse matrices, every call
        dq = benchmark(run)
    assert dq.shape == (robot.nq,)

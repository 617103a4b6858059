"""The step of each clearance-aware controller in a scene, beside its step without one.

The scene is the ``ellipse-obstacle`` experiment's: a 50 mm ball on the way the
elbow takes along the paper's ellipse. The operating points are those of
Table III (the minimum-norm controller's ellipse run) that are clear of the
ball, so that close pairs get damper rows at some points and none at others.
Each controller is timed twice in the same run: under the joint-limit cost (no
scene: the obstacle-free step) and under the clearance cost in the scene (its
clearance term, damper rows and safeguard); the report reads the ratio.

Run: ``pytest benchmarks/test_clearance_steps.py --benchmark-only``.
"""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from operating_points import OperatingPoints, describe, per_point
from powercube_snac.controllers import CONTROLLERS, SNAC, make_controller
from powercube_snac.experiments import Settings, paper_setup
from powercube_snac.experiments.obstacles import elbow_ball
from powercube_snac.experiments.paths import ellipse_start

pytestmark = pytest.mark.benchmark(group="clearance-steps", warmup=True, max_time=1.0, min_rounds=50)

#: Every controller that keeps clear of a scene (the peers skip where their library is missing).
AWARE = [name for name, cls in CONTROLLERS.items() if cls.keeps_clearance] + ["snac"]


@pytest.fixture(scope="module")
def ball(robot: ps.Robot) -> ps.scenes.Scene:
    setup = paper_setup()
    s = Settings.of(setup)
    points = s.ellipse.point(np.arange(s.ellipse.instants_per_cycle + 1))
    return elbow_ball(robot, points, ellipse_start(robot, s.ellipse), setup.scene_bounds, s.box).scene


@pytest.fixture(scope="module")
def clear_points(robot: ps.Robot, points: OperatingPoints, ball: ps.scenes.Scene) -> OperatingPoints:
    world = ball.world(robot)
    keep = np.array([world.clearance(q) >= 0.0 for q in points.q])
    return OperatingPoints(
        points.q[keep], points.x_d[keep], points.x[keep], [J for J, k in zip(points.J, keep) if k]
    )


@pytest.mark.parametrize("where", ["scene-free", "scene"])
@pytest.mark.parametrize("name", AWARE)
def test_clearance_step(benchmark, robot, clear_points, ball, name: str, where: str) -> None:
    setup = paper_setup()
    cost = (
        setup.cost(robot, "joint-limit")
        if where == "scene-free"
        else setup.cost(robot, "clearance", scene=ball)
    )

    def snac(c: ps.Cost) -> SNAC:
        return SNAC(robot, ps.pretrained(c.scene_free().name, robot).critic, c)

    try:
        controller = make_controller(name, robot, cost, critics=snac)
    except ps.PeerDependencyError as exc:
        pytest.skip(str(exc))
    describe(benchmark, name, "step", clear_points, scene=where, pairs=len(ball.world(robot).pairs))
    dq = benchmark(per_point(controller, clear_points, "step"))
    assert dq.shape == (robot.nq,)

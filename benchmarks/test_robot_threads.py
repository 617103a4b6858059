"""The single-thread hot path of the robot model, and the price of per-thread Pinocchio data.

``Robot`` keeps one Pinocchio ``Data`` per thread, so that one robot can be
shared by controllers stepped in several threads. ``shared_data`` is the same
method on one ``Data`` for all threads (the code before that change, unsafe
under threads), timed beside it in the same session:

    pytest benchmarks/test_robot_threads.py --benchmark-only
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps

pytestmark = pytest.mark.benchmark(group="kinematics", warmup=True, disable_gc=True, min_rounds=20_000)


class SharedDataRobot(ps.Robot):
    """The reference: ``kinematics`` on a single ``Data`` for every thread (not thread-safe)."""

    def __init__(self, robot: ps.Robot) -> None:
        self._shared = robot.model.createData()
        super().__init__(robot.model, robot.tip, name=robot.name)

    def kinematics(self, q: object, *, check: bool = True) -> tuple[np.ndarray, np.ndarray]:
        if check:
            q = self.check_configuration(q)
        model, data, frame_id = self.model, self._shared, self._frame_id
        pin.computeJointJacobians(model, data, q)
        x = pin.updateFramePlacement(model, data, frame_id).translation.copy()
        J = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
        return x, J


@pytest.fixture(scope="module")
def configurations(robot: ps.Robot) -> np.ndarray:
    return np.random.default_rng(7).uniform(robot.lower, robot.upper, size=(256, robot.nq))


@pytest.mark.parametrize("data", ["per_thread", "shared_data"])
def test_kinematics_unchecked(benchmark, data: str, robot: ps.Robot, configurations: np.ndarray) -> None:
    """``robot.kinematics(q, check=False)``: what ``Controller.step`` calls once per step."""
    model = robot if data == "per_thread" else SharedDataRobot(robot)
    benchmark.extra_info["data"] = data
    cycle = itertools.cycle(configurations)
    x, J = benchmark(lambda: model.kinematics(next(cycle), check=False))
    assert x.shape == (3,) and J.shape == (3, robot.nq)
    q = configurations[0]
    np.testing.assert_array_equal(robot.kinematics(q)[1], model.kinematics(q)[1])


def test_kinematics_into(benchmark, robot: ps.Robot, configurations: np.ndarray) -> None:
    """``robot.kinematics_into`` over 256 configurations (the training loop's batch call)."""
    X, J = np.empty((256, 3)), np.empty((256, 3, robot.nq))
    benchmark.pedantic(robot.kinematics_into, args=(configurations, X, J), rounds=300, warmup_rounds=5)
    assert np.isfinite(X).all()

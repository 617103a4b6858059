"""One robot shared by controllers stepped in several threads gives the sequential results, bit for bit."""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable, Iterator

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.controllers import default_controllers
from powercube_snac.controllers.online import OnlineLearner

#: The controllers of a position comparison (the peers join only the pose task's).
CONTROLLER_NAMES = default_controllers()

THREADS = 8
STEPS = 25


def _episode(controller: ps.Controller, seed: int) -> np.ndarray:
    """Steps from a seeded start toward a seeded target; every q and dq, as one array."""
    robot = controller.robot
    rng = np.random.default_rng([seed, 14])
    q = robot.sample_configurations(1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=rng)[0]
    x_d = rng.uniform(ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER)
    controller.reset()
    rows = []
    for _ in range(STEPS):
        dq = controller.step(q, x_d)
        q = np.clip(q + dq, robot.lower, robot.upper)
        if isinstance(controller, OnlineLearner):
            controller.observe(robot.position(q), x_d)
        rows += [dq, q]
    return np.concatenate(rows)


def _job(controllers: list[ps.Controller], seed: int) -> list[bytes]:
    return [_episode(c, seed).tobytes() for c in controllers]


@pytest.fixture()
def short_switch_interval() -> Iterator[None]:
    """Make the interpreter switch threads every microsecond (default: 5 ms)."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    yield
    sys.setswitchinterval(old)


def test_threads_sharing_a_robot_match_the_sequential_run(
    robot: ps.Robot, powercube_controllers: Callable[[], list[ps.Controller]], short_switch_interval: None
) -> None:
    sequential = [_job(powercube_controllers(), seed) for seed in range(THREADS)]
    results: dict[int, list[bytes]] = {}
    errors: list[BaseException] = []
    jobs = [powercube_controllers() for _ in range(THREADS)]
    assert all(c.robot is robot for job in jobs for c in job)  # one robot, shared by all threads
    start = threading.Barrier(THREADS)

    def work(seed: int) -> None:
        try:
            start.wait()
            results[seed] = _job(jobs[seed], seed)
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(seed,)) for seed in range(THREADS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    names = [f"{name}/{cost}" for cost in ("quadratic", "joint-limit") for name in CONTROLLER_NAMES]
    differing = [
        (seed, name)
        for seed in range(THREADS)
        for name, a, b in zip(names, sequential[seed], results[seed], strict=True)
        if a != b
    ]
    assert differing == [], f"(thread, controller) differing from the sequential run: {differing}"


def test_each_thread_gets_its_own_pinocchio_data(robot: ps.Robot) -> None:
    seen: list[object] = []
    thread = threading.Thread(target=lambda: seen.append(robot.data))
    thread.start()
    thread.join()
    assert seen[0] is not robot.data and robot.data is robot.data

"""One robot shared by controllers stepped in several threads gives the sequential results, bit for bit."""

from __future__ import annotations

import copy
import sys
import threading
from collections.abc import Callable, Iterator

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.controllers import default_controllers
from powercube_snac.controllers.online import OnlineLearner
from powercube_snac.experiments.setup import paper_setup
from powercube_snac.tasks import pose_targets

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


def _in_threads(work: Callable[[int], None]) -> None:
    """Run ``work(seed)`` for seeds 0 .. THREADS - 1, each in its own thread, and wait for all."""
    threads = [threading.Thread(target=work, args=(seed,)) for seed in range(THREADS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()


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

    _in_threads(work)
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


# -- one controller shared by threads: the second thread is refused, never a silent drift ----
def _shared_controllers(robot: ps.Robot) -> dict[str, ps.Controller]:
    """One controller of every stateful kind the README warns about, position and pose."""
    from powercube_snac.controllers import CONTROLLERS, make_controller

    setup = paper_setup()
    joint_limit = setup.cost(robot, "joint-limit")
    out: dict[str, ps.Controller] = {
        "snac/joint-limit/position": ps.pretrained("joint-limit", robot),
        "weighted-least-norm/pose": make_controller("weighted-least-norm", robot, joint_limit, task="pose"),
        "snac/joint-limit/pose": ps.train(
            robot, joint_limit, task="pose", cube=setup.box, seed=0, **TINY_POSE
        ),
    }
    for peer in ("pink", "mink"):
        if CONTROLLERS[peer].available():
            out[f"{peer}/pose"] = make_controller(peer, robot, joint_limit, task="pose")
    return out


TINY_POSE = {
    "critic": "zone",
    "targets": 200,
    "pool": 200,
    "held_out": 50,
    "targets_per_pass": 100,
    "progress": False,
}


def _pose_or_position_episode(controller: ps.Controller, seed: int) -> np.ndarray:
    robot = controller.robot
    rng = np.random.default_rng([seed, 15])
    q = robot.sample_configurations(1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=rng)[0]
    target: object = rng.uniform(ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER)
    if controller.task.dim == 6:
        target = pose_targets(robot, 1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=rng)[0]
    controller.reset()
    rows = []
    for _ in range(STEPS):
        dq = controller.step(q, target)
        q = np.clip(q + dq, robot.lower, robot.upper)
        rows += [dq, q]
    return np.concatenate(rows)


@pytest.fixture(scope="module")
def shared(robot: ps.Robot) -> dict[str, ps.Controller]:
    return _shared_controllers(robot)


@pytest.mark.parametrize(
    "kind",
    [
        "snac/joint-limit/position",
        "weighted-least-norm/pose",
        "snac/joint-limit/pose",
        "pink/pose",
        "mink/pose",
    ],
)
def test_a_controller_shared_by_eight_threads_refuses_the_second_thread(
    kind: str, shared: dict[str, ps.Controller], short_switch_interval: None
) -> None:
    if kind not in shared:
        pytest.skip(f"{kind.split('/')[0]} is not installed")
    controller = shared[kind]
    sequential = {seed: _pose_or_position_episode(controller, seed).tobytes() for seed in range(THREADS)}
    controller.reset()  # the main thread lets go: the first worker thread to step takes it
    results: dict[int, bytes] = {}
    refused: list[int] = []
    others: list[BaseException] = []
    start = threading.Barrier(THREADS)

    def work(seed: int) -> None:
        start.wait()
        try:
            for _ in range(3):  # keep stepping: every other thread must meet the held controller
                results[seed] = _pose_or_position_episode(controller, seed).tobytes()
        except ps.ConcurrentUseError:
            refused.append(seed)
        except BaseException as exc:  # pragma: no cover - reported below
            others.append(exc)

    _in_threads(work)
    assert others == []
    # Each finished run is the sequential one: a run that another thread's reset interrupts
    # is refused mid-way, never finished on mixed state.
    assert results and all(results[seed] == sequential[seed] for seed in results)
    assert len(refused) >= 1 and set(refused) | set(results) == set(range(THREADS))


def test_the_error_says_what_to_do_and_reset_hands_the_controller_over(robot: ps.Robot) -> None:
    controller = ps.baselines.WeightedLeastNorm(robot, task="pose")
    target = pose_targets(robot, 1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=3)[0]
    q = robot.sample_configurations(1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=3)[0]
    controller.step(q, target)  # held by the main thread
    caught: list[BaseException] = []
    thread = threading.Thread(target=lambda: _catch(caught, lambda: controller.step(q, target)))
    thread.start()
    thread.join()
    assert len(caught) == 1 and isinstance(caught[0], ps.ConcurrentUseError)
    assert isinstance(caught[0], RuntimeError) and "one controller per thread" in str(caught[0])
    caught.clear()
    thread = threading.Thread(target=lambda: _catch(caught, controller.reset))
    thread.start()
    thread.join()
    assert len(caught) == 1 and isinstance(caught[0], ps.ConcurrentUseError)  # not its run to reset
    controller.reset()  # handed over by its holder: the next thread to step takes it
    done: list[BaseException] = []
    thread = threading.Thread(target=lambda: _catch(done, lambda: controller.step(q, target)))
    thread.start()
    thread.join()
    assert done == []
    with pytest.raises(ps.ConcurrentUseError):  # now the worker thread holds it
        controller.step(q, target)
    other = copy.copy(controller)  # a copy belongs to no thread
    assert np.isfinite(other.step(q, target)).all()


def _catch(caught: list[BaseException], call: Callable[[], object]) -> None:
    try:
        call()
    except BaseException as exc:
        caught.append(exc)

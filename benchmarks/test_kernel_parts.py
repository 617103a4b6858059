"""The pose step's parts and training's batched parts, per kernel: what each kernel call saves.

Group ``kernel-parts``; every benchmark's ``extra_info`` has ``method`` (the
part), ``way`` (``part``, ``step``, ``kinematics`` or ``batch``) and ``tier``
(``numpy``, ``compiled``, or ``today`` for the code path the package runs
now). Ratios are meaningful within one run only. The operating points are
seeded configurations in the paper's cube with seeded reachable pose targets.

* ``part``: one call at one point (the target check, the pose inputs, log3,
  each 6-D law);
* ``step``: the whole compiled pose step as stage 2 of issue 23 would glue
  it (input checks, one Pinocchio pass, the pose inputs, the law), without a
  controller object around it, beside ``kinematics``, the bare
  ``computeFrameJacobian`` + ``updateFramePlacement`` pair it is judged against;
* ``batch``: one lock step of pose training on ``BATCH`` episodes (the
  firing and costate, the update, the pose inputs, the Pinocchio loop).

Run with ``pytest benchmarks/test_kernel_parts.py --benchmark-only``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac import kernels
from powercube_snac.critic import FuzzyCritic
from powercube_snac.kernels.data_views import DataViews, data_views
from powercube_snac.tasks import ROTATION_TOLERANCE, PoseTask, pose_targets

pytestmark = [
    pytest.mark.benchmark(group="kernel-parts", warmup=True, disable_gc=True, max_time=0.5, min_rounds=200),
    pytest.mark.skipif("compiled" not in kernels.available_kernels(), reason="compiled kernel not built"),
]

#: Points of the per-call benchmarks, and episodes of one training lock step.
POINTS = 200
BATCH = 256
TIERS = ("numpy", "compiled")
WORLD = pin.LOCAL_WORLD_ALIGNED


def label(benchmark: object, method: str, way: str, tier: str, **extra: object) -> None:
    benchmark.extra_info.update({"method": method, "way": way, "tier": tier, **extra})  # type: ignore[attr-defined]


@pytest.fixture(scope="module")
def points(robot: ps.Robot) -> tuple[np.ndarray, list[pin.SE3]]:
    lower, upper = ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER
    return robot.sample_configurations(POINTS, lower, upper, seed=71), pose_targets(
        robot, POINTS, lower, upper, seed=72
    )


def cycle(values: list[tuple[object, ...]]) -> Callable[[], tuple[object, ...]]:
    return itertools.cycle(values).__next__


def test_bare_kinematics(benchmark, robot, points) -> None:
    model, data, frame = robot.model, robot.data, robot._frame_id
    following = cycle([(q,) for q in points[0]])

    def call() -> None:
        (q,) = following()
        pin.computeFrameJacobian(model, data, q, frame, WORLD)
        pin.updateFramePlacement(model, data, frame)

    label(benchmark, "pinocchio-frame-jacobian-placement", "kinematics", "pinocchio")
    benchmark(call)


# -- the target check and the pose inputs ---------------------------------------------------
@pytest.mark.parametrize("tier", ["today", *TIERS])
def test_target_check(benchmark, tier, points) -> None:
    targets = [goal.homogeneous for goal in points[1]]
    if tier == "today":
        check = PoseTask().check_target
        following = cycle([(H,) for H in targets])
        label(benchmark, "check-target", "part", tier)
        benchmark(lambda: check(*following()))
        return
    check_pose = kernels.make_kernel(tier).check_pose
    following = cycle([(H, ROTATION_TOLERANCE) for H in targets])
    label(benchmark, "check-target", "part", tier)
    assert benchmark(lambda: check_pose(*following())) is not None


@pytest.mark.parametrize("tier", ["today", *TIERS])
def test_pose_inputs(benchmark, tier, robot, points) -> None:
    """The task inputs after the Pinocchio pass (today: PoseTask.kinematics, its Pinocchio pass included)."""
    task = PoseTask()
    if tier == "today":
        following = cycle([(q, task.check_target(goal)) for q, goal in zip(*points)])
        label(benchmark, "pose-inputs-with-pinocchio", "part", tier)
        benchmark(lambda: task.kinematics(robot, *following()))
        return
    pose_inputs = kernels.make_kernel(tier).pose_inputs
    prepared = []
    for q, goal in zip(*points):
        placement, J = robot.pose_kinematics(q)
        prepared.append((placement.homogeneous, J, goal.homogeneous))
    following = cycle(prepared)
    x, x_d = np.empty(6), np.empty(6)

    def call() -> None:
        H, J, T = following()
        pose_inputs(H, J, T, 1.0, x, x_d)

    label(benchmark, "pose-inputs", "part", tier)
    benchmark(call)


@pytest.mark.parametrize("tier", ["today", "compiled"])
def test_log3(benchmark, tier, points) -> None:
    log3 = pin.log3 if tier == "today" else kernels.make_kernel("compiled").log3
    following = cycle([(np.array(goal.rotation),) for goal in points[1]])
    label(benchmark, "log3", "part", tier)
    benchmark(lambda: log3(*following()))


# -- the 6-D laws ----------------------------------------------------------------------------
#: name -> (weights?, damping_sq, cholesky)
LAWS = {
    "minimum-norm-svd": (False, 0.0, False),
    "minimum-norm-cholesky": (False, 0.0, True),
    "damped-least-squares": (False, 0.0025, True),
    "weighted-least-norm-svd": (True, 0.0, False),
}


def pose_rows(robot: ps.Robot, points: tuple[np.ndarray, list[pin.SE3]]) -> list[tuple[np.ndarray, ...]]:
    task = PoseTask()
    return [(q, *task.kinematics(robot, q, task.check_target(goal))) for q, goal in zip(*points)]


@pytest.mark.parametrize("tier", TIERS)
@pytest.mark.parametrize("law", list(LAWS))
def test_task_law(benchmark, law, tier, robot, points) -> None:
    weighted, damping_sq, cholesky = LAWS[law]
    task_step = kernels.make_kernel(tier).task_step
    W = np.linspace(1.0, 3.0, robot.nq) if weighted else None
    following = cycle([(x, x_d, J) for _, x, J, x_d in pose_rows(robot, points)])

    def call() -> np.ndarray:
        x, x_d, J = following()
        return task_step(x, x_d, 0.5, J, W, damping_sq, 1e-10, cholesky)

    label(benchmark, law, "law", tier, task="pose")
    benchmark(call)


@pytest.mark.parametrize("tier", TIERS)
def test_nullspace_law(benchmark, tier, robot, points, joint_limit) -> None:
    nullspace_step = kernels.make_kernel(tier).nullspace_step
    table = joint_limit.kernel_table
    following = cycle([(x, x_d, J, q) for q, x, J, x_d in pose_rows(robot, points)])

    def call() -> np.ndarray:
        x, x_d, J, q = following()
        return nullspace_step(x, x_d, 0.5, J, table, q, 0.01, 0.05, 1e-10, False)

    label(benchmark, "nullspace-gradient-svd", "law", tier, task="pose")
    benchmark(call)


def pose_critic(robot: ps.Robot) -> FuzzyCritic:
    W = np.eye(6) + 0.01 * np.random.default_rng(73).normal(size=(6, 6))
    return FuzzyCritic.uniform(W, task="pose", feedback_gain=0.5)


@pytest.mark.parametrize("tier", TIERS)
def test_snac_law(benchmark, tier, robot, points) -> None:
    law = kernels.make_kernel(tier).snac_law
    params, cells = pose_critic(robot).kernel_inputs()
    inverse_R = np.ones(robot.nq)
    following = cycle([(x, x_d, J) for _, x, J, x_d in pose_rows(robot, points)])

    def call() -> tuple[np.ndarray, bool]:
        x, x_d, J = following()
        return law(params, cells, x, x_d, J, inverse_R, True)

    label(benchmark, "snac", "law", tier, task="pose")
    benchmark(call)


# -- the whole compiled pose step, glued as stage 2 would -------------------------------------
def views_of(robot: ps.Robot) -> DataViews:
    views = data_views(robot.model, robot._frame_id)
    assert views is not None
    return views


@pytest.mark.parametrize("glue", ["homogeneous", "data-views"])
@pytest.mark.parametrize("law", ["snac", *LAWS])
def test_compiled_pose_step(benchmark, law, glue, robot, points) -> None:
    """check_vector(q), check_pose(T), one Pinocchio pass, the pose inputs, the law: no controller around it.

    ``homogeneous``: ``computeFrameJacobian`` and ``updateFramePlacement(...).homogeneous``, then
    ``pose_inputs``; ``data-views``: ``computeJointJacobians`` and ``updateFramePlacement``, then
    ``pose_inputs_from_data`` reading the Data through views taken once (no copy out of Pinocchio).
    """
    kernel = kernels.make_kernel("compiled")
    model, frame, nq = robot.model, robot._frame_id, robot.nq
    data, joint_jacobians, rotation, translation, columns = views_of(robot)
    check_vector, check_pose = kernel.check_vector, kernel.check_pose
    pose_inputs, from_data = kernel.pose_inputs, kernel.pose_inputs_from_data
    params, cells = pose_critic(robot).kernel_inputs()
    inverse_R = np.ones(nq)
    weighted, damping_sq, cholesky = LAWS.get(law, (False, 0.0, False))
    W = np.linspace(1.0, 3.0, nq) if weighted else None
    snac_law, task_step = kernel.snac_law, kernel.task_step
    following = cycle([(q, goal.homogeneous) for q, goal in zip(*points)])
    J_buffer, x, x_d = np.empty((6, nq)), np.empty(6), np.empty(6)

    def kinematics(q: np.ndarray, T: np.ndarray) -> np.ndarray:
        if glue == "homogeneous":
            J = pin.computeFrameJacobian(model, data, q, frame, WORLD)
            pose_inputs(pin.updateFramePlacement(model, data, frame).homogeneous, J, T, 1.0, x, x_d)
            return J
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, frame)
        from_data(joint_jacobians, rotation, translation, columns, T, 1.0, J_buffer, x, x_d, None)
        return J_buffer

    def step() -> np.ndarray:
        q, T = following()
        q, T = check_vector(q, nq), check_pose(T, ROTATION_TOLERANCE)
        J = kinematics(q, T)
        if law == "snac":
            return snac_law(params, cells, x, x_d, J, inverse_R, True)[0]
        return task_step(x, x_d, 0.5, J, W, damping_sq, 1e-10, cholesky)

    label(benchmark, law, "step", "compiled", task="pose", glue=glue)
    assert np.isfinite(benchmark(step)).all()


# -- one lock step of pose training -------------------------------------------------------------
@pytest.fixture(scope="module")
def lock_step(robot: ps.Robot) -> dict[str, np.ndarray]:
    """BATCH episodes' configurations, goals and kinematics, as a training lock step holds them."""
    lower, upper = ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER
    space = ps.tasks.as_task("pose").training_space(robot)
    Q = robot.sample_configurations(BATCH, lower, upper, seed=74)
    goals = space.current_goals(robot.sample_configurations(BATCH, lower, upper, seed=75))
    X, J = np.empty((BATCH, 6)), np.empty((BATCH, 6, robot.nq))
    X_d = space.kinematics_into(Q, goals, X, J)
    return {"Q": Q, "goals": goals, "X": X, "J": J, "E": X_d - X, "H": space.current_goals(Q)}


@pytest.mark.parametrize("tier", ["today", *TIERS])
def test_batch_costate(benchmark, tier, robot, lock_step) -> None:
    critic = pose_critic(robot)
    X, E = lock_step["X"], lock_step["E"]
    label(benchmark, "firing-and-costate", "batch", tier, rows=BATCH)
    if tier == "today":
        benchmark(lambda: critic.costate_from_firing(critic.firing(X), E))
        return
    costate_batch = kernels.make_kernel(tier).costate_batch
    params, _ = critic.kernel_inputs()
    zones, memberships = np.empty((BATCH, 8), np.int64), np.empty((BATCH, 8))
    clamped, lam = np.empty(BATCH, bool), np.empty((BATCH, 6))
    benchmark(lambda: costate_batch(params, critic.flat_weights, X, E, 0.5, zones, memberships, clamped, lam))


@pytest.mark.parametrize("tier", ["today", *TIERS])
def test_batch_update(benchmark, tier, robot, lock_step) -> None:
    critic = pose_critic(robot)
    X, E = lock_step["X"], lock_step["E"]
    firing = critic.firing(X)
    residual, step = 1e-9 * E, np.full(BATCH, 1e-3)  # tiny: the weights barely move over the rounds
    label(benchmark, "update", "batch", tier, rows=BATCH)
    if tier == "today":
        benchmark(lambda: critic.update(firing, E, residual, step))
        return
    update_batch = kernels.make_kernel(tier).update_batch
    weights = critic.flat_weights
    benchmark(lambda: update_batch(weights, firing.zones, firing.weights, E, residual, step, 0.5))


@pytest.mark.parametrize("tier", ["today", *TIERS])
def test_batch_pose_inputs(benchmark, tier, robot, lock_step) -> None:
    """The work after the Pinocchio loop (today: PoseSpace.kinematics_into minus pose_kinematics_into)."""
    H, goals, J0 = lock_step["H"], lock_step["goals"], lock_step["J"]
    X, X_d, J = np.empty((BATCH, 6)), np.empty((BATCH, 6)), J0.copy()
    label(benchmark, "pose-inputs", "batch", tier, rows=BATCH)
    if tier == "today":
        rotations = np.ascontiguousarray(H[:, :3, :3])

        def today() -> None:  # PoseSpace.kinematics_into's lines after its Pinocchio loop
            X[:, 3:] = 0.0
            J[:, 3:] *= 1.0
            X_d[:, :3] = goals[:, :3, 3]
            relative = goals[:, :3, :3] @ rotations.transpose(0, 2, 1)
            for i, rotation in enumerate(relative):
                X_d[i, 3:] = pin.log3(rotation)
            X_d[:, 3:] *= 1.0

        benchmark(today)
        return
    batch = kernels.make_kernel(tier).pose_inputs_batch
    benchmark(lambda: batch(H, J, goals, 1.0, X, X_d))


@pytest.mark.parametrize("loop", ["today", "frame-jacobian-homogeneous", "data-views"])
def test_batch_pinocchio_loop(benchmark, loop, robot, lock_step) -> None:
    """The Pinocchio pass over a batch: Robot.pose_kinematics_into, and the loops stage 2 could use.

    ``data-views`` includes the pose inputs (``pose_inputs_from_data`` row by row), the others do not.
    """
    Q = lock_step["Q"]
    P, rotations, H = np.empty((BATCH, 3)), np.empty((BATCH, 3, 3)), np.empty((BATCH, 4, 4))
    J = np.empty((BATCH, 6, robot.nq))
    model, data, frame = robot.model, robot.data, robot._frame_id
    label(benchmark, f"pinocchio-loop-{loop}", "batch", "pinocchio", rows=BATCH)
    if loop == "today":
        benchmark(lambda: robot.pose_kinematics_into(Q, P, rotations, J))
        return
    if loop == "data-views":
        data, joint_jacobians, rotation, translation, columns = views_of(robot)
        from_data, goals = kernels.make_kernel("compiled").pose_inputs_from_data, lock_step["goals"]
        X, X_d = np.empty((BATCH, 6)), np.empty((BATCH, 6))

        def in_place() -> None:
            for i, q in enumerate(Q):
                pin.computeJointJacobians(model, data, q)
                pin.updateFramePlacement(model, data, frame)
                from_data(joint_jacobians, rotation, translation, columns, goals, 1.0, J, X, X_d, i)

        benchmark(in_place)
        return

    def tight() -> None:
        for i, q in enumerate(Q):
            J[i] = pin.computeFrameJacobian(model, data, q, frame, WORLD)
            H[i] = pin.updateFramePlacement(model, data, frame).homogeneous

    benchmark(tight)

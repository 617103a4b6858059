"""The pose task's kernels: the target check, log3 and the pose inputs, compiled against numpy.

The numpy twins are the reference the pose tables were computed with
(``PoseTask.check_target``'s expressions, Pinocchio's ``log3``, the arithmetic
of ``PoseTask.kinematics`` and ``PoseSpace.kinematics_into``); the compiled
twins implement Pinocchio's ``log3`` formulas and must agree with it to about
an ulp in every regime (random rotations, tiny angles, both sides of its
branch near pi, exact identities and half turns).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac import kernels
from powercube_snac.kernels import numpy_
from powercube_snac.kernels.data_views import DataViews, data_views
from powercube_snac.tasks import ROTATION_TOLERANCE, PoseTask, pose_targets
from test_kernel_laws import EPS, compiled_only, relative_error

#: Norm-wise relative agreement required of the pose inputs (rounding of O(1) quantities).
RTOL = 1e-12


def rotation(rng: np.random.Generator, angle: float | None = None) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return np.asarray(pin.exp3((rng.uniform(0.0, np.pi) if angle is None else angle) * axis))


def transform(R: np.ndarray, p: object = (0.4, -0.1, 0.2)) -> np.ndarray:
    H = np.eye(4)
    H[:3, :3], H[:3, 3] = R, p
    return H


def slow_accepts(value: object) -> bool:
    try:
        PoseTask().check_target(value)
    except ps.InvalidInputError:
        return False
    return True


# -- check_pose ------------------------------------------------------------------------
class Subclass(np.ndarray):
    """An ndarray subclass: the fast check leaves it to the validator (as check_vector does)."""


def pose_candidates(rng: np.random.Generator) -> list[object]:
    """Targets the check must accept and refuse, around each of its conditions."""
    good = [transform(rotation(rng), rng.uniform(-1, 1, 3)) for _ in range(40)]
    out: list[object] = list(good)
    for H in good[:20]:
        # R^T R off by 2 a + a^2 for a = factor * tolerance: 0.2 .. 10 x the tolerance, off the boundary.
        for factor in (0.1, 0.4, 0.45, 0.55, 1.0, 5.0):
            bad = H.copy()
            bad[:3, :3] = H[:3, :3] @ (np.eye(3) + factor * ROTATION_TOLERANCE * np.diag([1.0, -1.0, 0.0]))
            out.append(bad)
        reflected = H.copy()
        reflected[:3, 0] *= -1.0  # orthonormal, det R = -1
        out.append(reflected)
        scaled = H.copy()
        scaled[:3, :3] *= 1.0 + 3 * ROTATION_TOLERANCE
        out.append(scaled)
    H = good[0]
    for i, j, value in [(3, 0, 1e-300), (3, 3, 1.0 + EPS), (3, 1, -0.0), (0, 0, np.nan), (1, 3, np.inf)]:
        bad = H.copy()
        bad[i, j] = value
        out.append(bad)
    for t in (1e150, 1.0000001e150, 1e200):
        far = H.copy()
        far[2, 3] = -t
        out.append(far)
    out += [
        H.astype(complex),
        H.tolist(),
        np.asfortranarray(H),
        np.eye(4, dtype=int),
        H.astype(">f8"),
        H[:3],
        H[None],
        H.astype(np.float32),
        H.view(Subclass),
        [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]],  # ragged
        "eye",
        None,
        pin.SE3(H),
    ]
    wide = np.zeros((8, 8))
    wide[::2, ::2] = H
    out.append(wide[::2, ::2])  # a strided view: checked where it lies
    return out


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_check_pose_decides_as_check_target(kernel: str, rng: np.random.Generator) -> None:
    check = kernels.make_kernel(kernel).check_pose
    accepted = refused = 0
    for value in pose_candidates(rng):
        out = check(value, ROTATION_TOLERANCE)
        fast_path = type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (4, 4)
        if not fast_path:
            assert out is None, value  # not converted: the slow validator's job
            continue
        assert out is None or out is value  # never a copy
        assert (out is not None) == slow_accepts(value), value
        accepted += out is not None
        refused += out is None
    assert accepted > 40 and refused > 40


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_check_pose_refuses_a_bad_tolerance(kernel: str) -> None:
    check = kernels.make_kernel(kernel).check_pose
    for tolerance in (-1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="tolerance must be a finite number >= 0"):
            check(np.eye(4), tolerance)
    assert check(np.eye(4), 0.0) is not None


def test_check_pose_does_not_raise_on_ragged_input() -> None:
    ragged = [[1.0, 0.0], [0.0]]
    for kernel in kernels.available_kernels():
        assert kernels.make_kernel(kernel).check_pose(ragged, ROTATION_TOLERANCE) is None


def test_the_slow_validator_explains_a_ragged_target() -> None:
    with pytest.raises(ps.InvalidInputError, match="4 x 4 homogeneous transform"):
        PoseTask().check_target([[1.0, 0.0], [0.0]])
    with pytest.raises(ps.InvalidInputError, match="must be real"):
        PoseTask().check_target(np.eye(4) * (1 + 0j))


# -- log3 ----------------------------------------------------------------------------------
def log3_regimes(rng: np.random.Generator) -> dict[str, list[np.ndarray]]:
    """Rotations in every branch of Pinocchio's log3 (its precision there is eps^(1/3))."""
    pi = np.pi
    return {
        "random": [rotation(rng) for _ in range(3000)],
        "tiny": [rotation(rng, 10 ** rng.uniform(-15, -5)) for _ in range(1000)],
        "small": [rotation(rng, 10 ** rng.uniform(-5, -2)) for _ in range(1000)],
        # cos theta >= -1 + eps^(1/3) (acos and theta / sin theta) ...
        "below pi": [rotation(rng, pi - rng.uniform(4e-3, 0.2)) for _ in range(1000)],
        # ... and below it (the axis from the largest diagonal entry)
        "near pi": [rotation(rng, pi - 10 ** rng.uniform(-12, -2.5)) for _ in range(1000)],
        "half turns": [rotation(rng, pi) for _ in range(300)],
        "exact": [np.eye(3), *(np.diag(d) for d in ([1.0, -1, -1], [-1.0, 1, -1], [-1.0, -1, 1]))],
    }


@compiled_only
def test_log3_is_pinocchios(rng: np.random.Generator) -> None:
    """The compiled log3 agrees with pin.log3 to an ulp in every regime (measured: bit for bit)."""
    compiled = kernels.make_kernel("compiled")
    for regime, rotations in log3_regimes(rng).items():
        for R in rotations:
            w, ref = compiled.log3(R), pin.log3(R)
            assert float(np.linalg.norm(w - ref)) <= EPS * float(np.linalg.norm(ref)), (regime, R, w, ref)
        assert np.array_equal(numpy_.log3(rotations[0]), pin.log3(rotations[0]))


@compiled_only
def test_log3_reads_any_layout_and_refuses_other_shapes(rng: np.random.Generator) -> None:
    log3 = kernels.make_kernel("compiled").log3
    R = rotation(rng)
    wide = np.zeros((6, 6))
    wide[::2, ::2] = R
    for view in (np.asfortranarray(R), wide[::2, ::2], R.tolist()):
        np.testing.assert_array_equal(log3(view), pin.log3(R))
    with pytest.raises(ValueError, match=r"rotation must have shape \(3, 3\)"):
        log3(np.eye(4))
    with pytest.raises(TypeError, match="takes 1 arguments"):
        log3(R, R)


# -- pose_inputs ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pose_points(robot: ps.Robot) -> tuple[np.ndarray, list[pin.SE3]]:
    lower, upper = ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER
    Q = robot.sample_configurations(150, lower, upper, seed=41)
    Q = np.concatenate([Q, 1e-7 * np.random.default_rng(3).normal(size=(10, robot.nq))])  # near-stretched
    goals = pose_targets(robot, len(Q), lower, upper, seed=42)
    # A half turn away from the placement at Q[0] (log3 at pi), and the placement at Q[1] itself (at 0).
    here = robot.pose_kinematics(Q[0])[0]
    goals[0] = pin.SE3(np.diag([1.0, -1.0, -1.0]) @ here.rotation, goals[0].translation)
    goals[1] = robot.pose_kinematics(Q[1])[0]
    return Q, goals


@pytest.mark.parametrize("kernel", kernels.available_kernels())
@pytest.mark.parametrize("length", [1.0, 0.35])
def test_pose_inputs_are_pose_task_kinematics(
    kernel: str, length: float, robot: ps.Robot, pose_points: tuple[np.ndarray, list[pin.SE3]]
) -> None:
    pose_inputs = kernels.make_kernel(kernel).pose_inputs
    task = PoseTask(length)
    x, x_d = np.empty(6), np.empty(6)
    for q, goal in zip(*pose_points):
        x_ref, J_ref, x_d_ref = task.kinematics(robot, q, task.check_target(goal))
        placement, J = robot.pose_kinematics(q)
        assert pose_inputs(placement.homogeneous, J, goal.homogeneous, length, x, x_d) is None
        np.testing.assert_array_equal(x, x_ref)  # copies and zeros
        np.testing.assert_array_equal(J, J_ref)  # one product per entry
        assert relative_error(x_d, x_d_ref) <= RTOL


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_pose_inputs_read_the_target_every_call(kernel: str, robot: ps.Robot) -> None:
    """A mutated target (same object, new values) gives new inputs: nothing is cached."""
    pose_inputs = kernels.make_kernel(kernel).pose_inputs
    q = robot.sample_configurations(1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=7)[0]
    placement, J = robot.pose_kinematics(q)
    target = np.array(placement.homogeneous)
    x, x_d = np.empty(6), np.empty(6)
    pose_inputs(placement.homogeneous, J.copy(), target, 1.0, x, x_d)
    np.testing.assert_allclose(x_d - x, 0.0, atol=1e-12)
    target[:3, :3] = target[:3, :3] @ np.asarray(pin.exp3(np.array([0.0, 0.0, 0.3])))
    target[0, 3] += 0.05
    pose_inputs(placement.homogeneous, J.copy(), target, 1.0, x, x_d)
    assert abs(x_d[0] - x[0] - 0.05) <= 1e-12
    assert abs(float(np.linalg.norm(x_d[3:])) - 0.3) <= 1e-12


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_pose_inputs_batch_is_the_training_space(
    kernel: str, robot: ps.Robot, pose_points: tuple[np.ndarray, list[pin.SE3]]
) -> None:
    batch = kernels.make_kernel(kernel).pose_inputs_batch
    Q, goals = pose_points
    space = PoseTask(0.5).training_space(robot)
    G = np.array([goal.homogeneous for goal in goals])
    X_ref, J_ref = np.empty((len(Q), 6)), np.empty((len(Q), 6, robot.nq))
    X_d_ref = space.kinematics_into(Q, G, X_ref, J_ref)
    H = space.current_goals(Q)
    J = np.empty_like(J_ref)
    P, rotations = np.empty((len(Q), 3)), np.empty((len(Q), 3, 3))
    robot.pose_kinematics_into(Q, P, rotations, J)
    X, X_d = np.empty((len(Q), 6)), np.empty((len(Q), 6))
    assert batch(H, J, G, 0.5, X, X_d) is None
    np.testing.assert_array_equal(X, X_ref)
    np.testing.assert_array_equal(J, J_ref)
    for row, ref in zip(X_d, X_d_ref):
        assert relative_error(row, ref) <= RTOL
    single = kernels.make_kernel(kernel).pose_inputs
    x, x_d = np.empty(6), np.empty(6)
    J_row = np.empty((6, robot.nq))
    robot.pose_kinematics_into(Q[:1], P[:1], rotations[:1], J_row[None])
    single(H[0], J_row, G[0], 0.5, x, x_d)
    assert relative_error(x_d, X_d[0]) <= RTOL  # the batch is the single call, row by row
    np.testing.assert_array_equal(J_row, J[0])


@compiled_only
def test_compiled_pose_inputs_refuse_what_they_cannot_write() -> None:
    compiled = kernels.make_kernel("compiled")
    H, J, x, x_d = np.eye(4), np.zeros((6, 7)), np.empty(6), np.empty(6)
    read_only = np.empty(6)
    read_only.setflags(write=False)
    cases = [
        ((H, J, H, 1.0, read_only, x_d), "x must be a writable, aligned 1-D float64 array"),
        ((H, J, H, 1.0, x, np.empty(6, dtype=int)), "x_d must be a writable"),
        ((H, J.tolist(), H, 1.0, x, x_d), "J must be a writable"),
        ((H, np.zeros((3, 7)), H, 1.0, x, x_d), "J must have 6 rows"),
        ((H, J, H, 1.0, np.empty(3), x_d), "x must have length 6"),
        ((H, J, H, 1.0, x, x), "x and x_d must be distinct arrays"),
        ((np.eye(3), J, H, 1.0, x, x_d), r"placement must have shape \(4, 4\)"),
        ((H, J, np.eye(4)[:3], 1.0, x, x_d), r"target must have shape \(4, 4\)"),
    ]
    for args, message in cases:
        with pytest.raises(ValueError, match=message):
            compiled.pose_inputs(*args)
    with pytest.raises(TypeError, match="takes 6 arguments"):
        compiled.pose_inputs(H, J, H, 1.0, x)
    G, X = np.tile(np.eye(4), (5, 1, 1)), np.empty((5, 6))
    with pytest.raises(ValueError, match=r"goals must have shape \(n, 4, 4\)"):
        compiled.pose_inputs_batch(G, np.zeros((5, 6, 7)), G[:4], 1.0, X, np.empty((5, 6)))
    with pytest.raises(ValueError, match=r"J must have shape \(n, 6, nq\)"):
        compiled.pose_inputs_batch(G, np.zeros((5, 3, 7)), G, 1.0, X, np.empty((5, 6)))
    with pytest.raises(ValueError, match="X and X_d must be distinct"):
        compiled.pose_inputs_batch(G, np.zeros((5, 6, 7)), G, 1.0, X, X)


# -- pose_inputs_from_data -----------------------------------------------------------------
def views_of(robot: ps.Robot) -> DataViews:
    views = data_views(robot.model, robot._frame_id)
    assert views is not None, "Pinocchio's bindings no longer hand out views of the Data"
    return views


def test_data_views_follow_the_data(robot: ps.Robot) -> None:
    views = views_of(robot)
    rng = np.random.default_rng(13)
    for q in rng.uniform(robot.lower, robot.upper, size=(50, robot.nq)):
        pin.computeJointJacobians(robot.model, views.data, q)
        placement = pin.updateFramePlacement(robot.model, views.data, robot._frame_id)
        np.testing.assert_array_equal(views.rotation, placement.rotation)
        np.testing.assert_array_equal(views.translation, placement.translation)
        np.testing.assert_array_equal(views.joint_jacobians, np.array(views.data.J))
    np.testing.assert_array_equal(views.columns, np.arange(robot.nq))


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_pose_inputs_from_data_are_pose_task_kinematics(
    kernel: str, robot: ps.Robot, pose_points: tuple[np.ndarray, list[pin.SE3]]
) -> None:
    """One Pinocchio pass and the kernel reading the Data's views give PoseTask.kinematics (J bit for bit)."""
    from_data = kernels.make_kernel(kernel).pose_inputs_from_data
    task = PoseTask(0.6)
    model, frame = robot.model, robot._frame_id
    data, joint_jacobians, rotation, translation, columns = views_of(robot)
    J, x, x_d = np.empty((6, robot.nq)), np.empty(6), np.empty(6)
    for q, goal in zip(*pose_points):
        x_ref, J_ref, x_d_ref = task.kinematics(robot, q, task.check_target(goal))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, frame)
        from_data(joint_jacobians, rotation, translation, columns, goal.homogeneous, 0.6, J, x, x_d, None)
        np.testing.assert_array_equal(J, J_ref)
        np.testing.assert_array_equal(x, x_ref)
        assert relative_error(x_d, x_d_ref) <= RTOL


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_pose_inputs_from_data_write_one_row(kernel: str, robot: ps.Robot) -> None:
    from_data = kernels.make_kernel(kernel).pose_inputs_from_data
    model, frame = robot.model, robot._frame_id
    data, joint_jacobians, rotation, translation, columns = views_of(robot)
    Q = robot.sample_configurations(6, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=9)
    space = ps.tasks.as_task("pose").training_space(robot)
    goals = space.current_goals(Q[::-1])
    X_ref, J_ref = np.empty((6, 6)), np.empty((6, 6, robot.nq))
    X_d_ref = space.kinematics_into(Q, goals, X_ref, J_ref)
    X, X_d, J = np.full((6, 6), np.nan), np.full((6, 6), np.nan), np.full((6, 6, robot.nq), np.nan)
    for i, q in enumerate(Q):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, frame)
        from_data(joint_jacobians, rotation, translation, columns, goals, 1.0, J, X, X_d, i)
        assert np.isnan(X[i + 1 :]).all()  # only row i is written
    np.testing.assert_array_equal(J, J_ref)
    np.testing.assert_array_equal(X, X_ref)
    for row, ref in zip(X_d, X_d_ref):
        assert relative_error(row, ref) <= RTOL
    # Columns of joints that do not move the frame are 0.
    from_data(joint_jacobians, rotation, translation, columns[:4], goals, 1.0, J, X, X_d, 0)
    assert not J[0][:, 4:].any()
    np.testing.assert_array_equal(J[0][:, :4], J_ref[-1][:, :4])  # the Data holds the last q


@compiled_only
def test_compiled_pose_inputs_from_data_refuse_bad_arguments(robot: ps.Robot) -> None:
    from_data = kernels.make_kernel("compiled").pose_inputs_from_data
    _, joint_jacobians, rotation, translation, columns = views_of(robot)
    T, J, x, x_d = np.eye(4), np.empty((6, robot.nq)), np.empty(6), np.empty(6)
    good = [joint_jacobians, rotation, translation, columns, T, 1.0, J, x, x_d, None]
    cases = [
        (3, np.array([0, 7]), "columns\\[1\\] = 7 is not a column of the 7"),
        (6, np.empty((6, 6)), r"J must have shape \(6, nv\)"),
        (0, joint_jacobians[:3], r"joint_jacobians must have shape \(6, nv\)"),
        (4, np.eye(3), r"target must have shape \(4, 4\)"),
        (8, x, "x and x_d must be distinct"),
        (9, 0, "goals must be a 3-D array of floats"),  # a row: the batch arrays
    ]
    for index, value, message in cases:
        args = list(good)
        args[index] = value
        with pytest.raises(ValueError, match=message):
            from_data(*args)
    G, JJ, X, X_d = np.tile(T, (3, 1, 1)), np.empty((3, 6, robot.nq)), np.empty((3, 6)), np.empty((3, 6))
    with pytest.raises(ValueError, match="row 3 is not a row of the 3"):
        from_data(joint_jacobians, rotation, translation, columns, G, 1.0, JJ, X, X_d, 3)

"""The 6-D laws in the compiled kernel against the numpy tier (LAPACK), as test_kernel_laws.py does for 3-D.

The compiled ``task_step`` and ``nullspace_step`` solve an m x m Cholesky
and a one-sided Jacobi SVD of an m x N Jacobian for any m <= 6; the SNAC law
and the overshoot guard take m from their inputs. Agreement is judged as in
``tests/test_kernel_laws.py`` (its module docstring derives the bounds):
``100 eps kappa`` for the SVD route, ``100 eps kappa^2`` for the normal
equations, 1e-12 for the damped system, on seeded random 6 x 7 Jacobians,
near-singular ones and the PowerCube's pose Jacobians (random configurations
and ever nearer the stretched, singular arm). A Jacobian with a singular
value within a factor 2 of the cutoff ``rcond * sigma_max`` is left out of the
agreement test: there the two SVDs may round to opposite sides of it (a
decision, tested apart on values clear of the cutoff).
"""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac import kernels
from powercube_snac.critic import FuzzyCritic
from powercube_snac.kernels import numpy_
from powercube_snac.kernels.numpy_pinv import pinv_solve
from powercube_snac.tasks import PoseTask, pose_targets
from test_kernel_laws import CASES, EPS, compiled_only, relative_error

RCOND = 1e-10


def tolerance(J: np.ndarray, squared: bool) -> float:
    """100 eps kappa over the singular values the SVD's cutoff keeps; 100 eps kappa(J)^2 for Cholesky."""
    s = np.linalg.svd(J, compute_uv=False)
    if squared:  # the normal equations drop nothing: their conditioning is all of J's
        kappa = s[0] / s[-1] if s[-1] > 0 else np.inf
        return max(1e-12, 100 * EPS * kappa**2)
    kept = s[s > RCOND * s[0]]
    return max(1e-12, 100 * EPS * kept[0] / kept[-1])


def near_cutoff(J: np.ndarray) -> bool:
    s = np.linalg.svd(J, compute_uv=False)
    return bool(np.any((s > 0.5 * RCOND * s[0]) & (s < 2.0 * RCOND * s[0])))


def jacobian_with(smallest: float, rng: np.random.Generator, m: int = 6, nq: int = 7) -> np.ndarray:
    """A random m x nq matrix with singular values 1, m - 2 in (0.1, 1), and ``smallest``."""
    U, _ = np.linalg.qr(rng.normal(size=(m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(nq, m)))
    return U @ np.diag([1.0, *rng.uniform(0.1, 1.0, m - 2), smallest]) @ V.T


def pose_jacobians(robot: ps.Robot, seed: int) -> list[np.ndarray]:
    """The PowerCube's 6 x 7 pose Jacobians: random, near the stretched arm, and at it (rank 3)."""
    rng = np.random.default_rng(seed)
    Q = [rng.uniform(robot.lower, robot.upper) for _ in range(80)]
    Q += [scale * rng.normal(size=robot.nq) for scale in (1e-2, 1e-4, 1e-6) for _ in range(15)]
    Q.append(np.zeros(robot.nq))
    return [robot.pose_kinematics(q)[1] for q in Q]


@pytest.fixture(scope="module")
def jacobians(robot: ps.Robot) -> list[np.ndarray]:
    rng = np.random.default_rng(61)
    out = pose_jacobians(robot, seed=62)
    out += [jacobian_with(s, rng) for s in (1e-3, 1e-6, 1e-9, 1e-12, 0.0) for _ in range(15)]
    out += [rng.normal(size=(6, 7)) for _ in range(30)]
    return [J for J in out if not near_cutoff(J)]


@compiled_only
@pytest.mark.parametrize("case", list(CASES))
def test_task_step_agrees_with_numpy_at_m6(case: str, jacobians: list[np.ndarray]) -> None:
    weighted, damping_sq, cholesky, squared = CASES[case]
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(63)
    for J in jacobians:
        x, x_d = rng.normal(size=6), rng.normal(size=6)
        W = rng.uniform(1.0, 30.0, J.shape[1]) if weighted else None
        args = (W, damping_sq, RCOND, cholesky)
        dq = compiled.task_step(x, x_d, 0.5, J, *args)
        ref = numpy_.task_step(x, x_d, 0.5, J, *args)
        Jw = J if W is None else J / np.sqrt(W)
        bound = 1e-12 if damping_sq else tolerance(Jw, squared)
        assert relative_error(dq, ref) <= bound, (case, relative_error(dq, ref), bound)


@compiled_only
@pytest.mark.parametrize("m", [1, 2, 4, 5])
def test_task_step_takes_any_task_dimension(m: int) -> None:
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(m)
    for nq in (m, m + 1, 9):
        for _ in range(20):
            J, x_d = rng.normal(size=(m, nq)), rng.normal(size=m)
            for cholesky in (False, True):
                dq = compiled.task_step(np.zeros(m), x_d, 1.0, J, None, 0.0, RCOND, cholesky)
                ref = numpy_.task_step(np.zeros(m), x_d, 1.0, J, None, 0.0, RCOND, cholesky)
                assert relative_error(dq, ref) <= tolerance(J, cholesky)


@compiled_only
def test_the_svd_cutoff_and_the_cholesky_fallback_decide_alike() -> None:
    """Singular values below rcond * sigma_max are dropped by both; a failed Cholesky answers by the SVD."""
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(64)
    for smallest, dropped in ((1e-9, False), (1e-11, True), (1e-14, True), (0.0, True)):
        J = jacobian_with(smallest, rng)
        v = rng.normal(size=6)
        dq = compiled.task_step(np.zeros(6), v, 1.0, J, None, 0.0, RCOND, False)
        ref = pinv_solve(J, v)
        assert relative_error(dq, ref) <= tolerance(J, False)
        # Dropped: the step has no component along the smallest singular direction (else ~ 1 / smallest).
        assert (float(np.linalg.norm(dq)) < 1e3) is dropped
    rank_deficient = np.zeros((6, 8))
    rank_deficient[:4, :4] = np.diag([1.0, 2.0, 4.0, 8.0])
    rank_deficient[4] = rank_deficient[0]  # J J^T singular: the Cholesky pivots fail
    for kernel in kernels.available_kernels():
        law = kernels.make_kernel(kernel).task_step
        for weights in (None, np.full(8, 4.0)):
            dq = law(np.zeros(6), np.ones(6), 1.0, rank_deficient, weights, 0.0, RCOND, True)
            svd = law(np.zeros(6), np.ones(6), 1.0, rank_deficient, weights, 0.0, RCOND, False)
            np.testing.assert_allclose(dq, svd, rtol=1e-12, atol=1e-15)


@compiled_only
def test_many_joints_use_the_heap_path_at_m6() -> None:
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(65)
    J, v = rng.normal(size=(6, 100)), rng.normal(size=6)
    for cholesky in (False, True):
        dq = compiled.task_step(np.zeros(6), v, 1.0, J, None, 0.0, RCOND, cholesky)
        assert relative_error(dq, np.linalg.pinv(J) @ v) <= 1e-12


@compiled_only
def test_nullspace_step_agrees_with_numpy_at_m6(
    jacobians: list[np.ndarray], joint_limit: ps.JointLimitCost
) -> None:
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(66)
    table = joint_limit.kernel_table
    saturated = 0
    for J in jacobians:
        q = rng.uniform(joint_limit.lower, joint_limit.upper)
        x, x_d = rng.normal(size=6), rng.normal(size=6)
        for cholesky in (False, True):
            args = (x, x_d, 0.5, J, table, q, 0.01, 0.05, RCOND, cholesky)
            dq, ref = compiled.nullspace_step(*args), numpy_.nullspace_step(*args)
            assert relative_error(dq, ref) <= tolerance(J, cholesky)
        saturated += float(np.max(np.abs(0.01 * joint_limit.gradient(q)))) > 0.05
    assert 0 < saturated < len(jacobians)  # both branches of the saturation ran


@compiled_only
def test_overshoot_guard_decides_alike_at_m6(rng: np.random.Generator) -> None:
    compiled = kernels.make_kernel("compiled")
    counts = {"refused": 0, "shortened": 0, "kept": 0}
    for _ in range(2000):
        J = rng.normal(size=(6, 7))
        dq = rng.normal(size=7) * rng.uniform(0.0, 2.0)
        x = rng.normal(size=6)
        x_d = x + rng.normal(size=6) * rng.uniform(0.0, 3.0)
        mine, theirs = compiled.overshoot_guard(x, x_d, J, dq), numpy_.overshoot_guard(x, x_d, J, dq)
        assert (mine is dq) == (theirs is dq) and (mine is None) == (theirs is None)
        if mine is None:
            counts["refused"] += 1
        elif mine is dq:
            counts["kept"] += 1
        else:
            counts["shortened"] += 1
            np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=0.0)
    assert min(counts.values()) > 100, counts  # every branch ran


@compiled_only
@pytest.mark.parametrize("nq", [6, 7, 12])
def test_snac_law_agrees_with_numpy_at_m6(nq: int) -> None:
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(nq)
    critic = FuzzyCritic(rng.normal(size=(4, 5, 3, 6, 6)), feedback_gain=0.3, task="pose")
    params, cells = critic.kernel_inputs()
    assert cells.shape[1:] == (8, 36)
    span = critic.upper - critic.lower
    clamped_seen = 0
    for k in range(600):
        x = np.concatenate([rng.uniform(critic.lower - 0.3 * span, critic.upper + 0.3 * span), np.zeros(3)])
        x_d = x + rng.normal(scale=0.05, size=6)
        J, R = rng.normal(size=(6, nq)), rng.uniform(1.0, 30.0, size=nq)
        inverse = k % 2 == 0
        dq, clamped = compiled.snac_law(params, cells, x, x_d, J, R, inverse)
        ref, ref_clamped = numpy_.snac_law(params, cells, x, x_d, J, R, inverse)
        assert clamped is ref_clamped
        assert relative_error(dq, ref) <= 1e-12
        lam, _ = compiled.snac_law(params, cells, x, x_d, None, None, False)
        assert relative_error(lam, critic.costate(x, x_d - x)) <= 1e-12
        clamped_seen += clamped
    assert 0.2 * 600 < clamped_seen < 0.8 * 600


@compiled_only
def test_6d_laws_refuse_bad_arguments() -> None:
    compiled = kernels.make_kernel("compiled")
    critic = FuzzyCritic(np.zeros((3, 3, 3, 6, 6)), task="pose")
    params, cells = critic.kernel_inputs()
    x, J, R = np.full(6, 0.3), np.ones((6, 7)), np.ones(7)
    with pytest.raises(ValueError, match="x must have length 6"):
        compiled.snac_law(params, cells, x[:3], x, J, R, False)
    with pytest.raises(ValueError, match="J must have 6 rows"):
        compiled.snac_law(params, cells, x, x, J[:3], R, False)
    with pytest.raises(ValueError, match=r"\(n, 8, 36\) for the pose"):
        compiled.snac_law(params, np.zeros((8, 8, 49)), np.ones(7), np.ones(7), np.ones((7, 7)), R, False)
    with pytest.raises(ValueError, match="x must have length 1 to 6"):
        compiled.task_step(np.ones(7), np.ones(7), 0.5, np.ones((7, 7)), None, 0.0, RCOND, False)
    with pytest.raises(ValueError, match="J must have 6 rows"):
        compiled.task_step(x, x, 0.5, J[:5], None, 0.0, RCOND, False)
    with pytest.raises(ValueError, match="J must have length 6"):
        compiled.overshoot_guard(x, x, J[:3], R)


@compiled_only
@pytest.mark.parametrize("case", list(CASES))
def test_pose_steps_agree_along_closed_loops(case: str, robot: ps.Robot) -> None:
    """A closed pose loop (one Pinocchio pass, the pose inputs, the law) steps alike in both kernels.

    Both kernels step from the numpy run's configurations, as in tests/test_kernels.py.
    """
    weighted, damping_sq, cholesky, squared = CASES[case]
    numpy_kernel, compiled = kernels.make_kernel("numpy"), kernels.make_kernel("compiled")
    task = PoseTask()
    lower, upper = ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER
    starts = robot.sample_configurations(8, lower, upper, seed=67)
    goals = pose_targets(robot, 8, lower, upper, seed=68)
    W = np.linspace(1.0, 5.0, robot.nq) if weighted else None
    x, x_d = np.empty(6), np.empty(6)
    for q, goal in zip(starts, goals):
        target = compiled.check_pose(goal.homogeneous, 1e-6)
        assert target is not None
        for _ in range(25):
            placement, J = robot.pose_kinematics(q)
            compiled.pose_inputs(placement.homogeneous, J, target, task.length, x, x_d)
            ref_x, ref_J, ref_x_d = task.kinematics(robot, q, task.check_target(goal))
            args = (W, damping_sq, RCOND, cholesky)
            ref = numpy_kernel.task_step(ref_x, ref_x_d, 0.5, ref_J, *args)
            dq = compiled.task_step(x, x_d, 0.5, J, *args)
            Jw = J if W is None else J / np.sqrt(W)
            assert relative_error(dq, ref) <= (1e-12 if damping_sq else tolerance(Jw, squared))
            q = np.clip(q + ref, robot.lower, robot.upper)


@compiled_only
def test_weights_over_many_decades_agree_with_numpy_at_m6(jacobians: list[np.ndarray]) -> None:
    """Joint weights near a limit span decades: whichever route answers, the step is numpy's to rounding.

    (The QR route takes a weighted step only where its R proves no singular value of
    J W^-1/2 would be dropped; where the weights make that matrix ill-conditioned it
    declines and the Jacobi SVD answers.)
    """
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(69)
    for J in jacobians:
        for span in (1.0, 4.0, 8.0, 12.0):
            W = 10.0 ** rng.permutation(np.linspace(0.0, span, J.shape[1]))
            Jw = J / np.sqrt(W)
            if near_cutoff(Jw):
                continue
            v = rng.normal(size=6)
            dq = compiled.task_step(np.zeros(6), v, 1.0, J, W, 0.0, RCOND, False)
            ref = numpy_.task_step(np.zeros(6), v, 1.0, J, W, 0.0, RCOND, False)
            assert relative_error(dq, ref) <= tolerance(Jw, False), (span, relative_error(dq, ref))

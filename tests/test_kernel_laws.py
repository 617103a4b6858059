"""The baselines' laws in both kernels: the compiled twins against numpy, and both against the textbook.

The compiled ``task_step`` solves through its own 3 x 3 Cholesky and a
one-sided Jacobi SVD for 3 x N; the numpy twin through LAPACK (``dposv``,
``dgesdd``). Two correct solvers of the same problem agree to rounding times
the problem's sensitivity: ``c eps kappa(J)`` for the SVD pseudoinverse and
``c eps kappa(J)^2`` for the normal equations (the condition number of J J^T),
with ``kappa(J) = sigma_max / sigma_min``. The tolerances below are those
bounds with c = 100 and a floor of 1e-12 (well-conditioned cases). The
scaling is textbook perturbation theory; the factor 100 was fixed after a
first look at the measured agreement, which stays at least 10 times inside it.
"""

from __future__ import annotations

import importlib
import sys
import types

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac import kernels
from powercube_snac.baselines import DampedLeastSquares, MinimumNorm, NullspaceGradient, WeightedLeastNorm
from powercube_snac.experiments import ellipse_start, paper_setup, run_ellipse
from powercube_snac.kernels import numpy_
from powercube_snac.kernels.numpy_pinv import pinv_solve

compiled_only = pytest.mark.skipif(
    "compiled" not in kernels.available_kernels(),
    reason=f"compiled kernel not built: {kernels.compiled_import_error}",
)

EPS = np.finfo(float).eps
ZERO = np.zeros(3)


def relative_error(actual: np.ndarray, expected: np.ndarray) -> float:
    return float(np.linalg.norm(actual - expected) / max(float(np.linalg.norm(expected)), 1e-300))


def tolerance(J: np.ndarray, squared: bool) -> float:
    s = np.linalg.svd(J, compute_uv=False)
    kappa = s[0] / s[-1] if s[-1] > 0 else np.inf
    return max(1e-12, 100 * EPS * (kappa**2 if squared else kappa))


def jacobian_with(smallest: float, rng: np.random.Generator, nq: int = 7) -> np.ndarray:
    """A random 3 x nq matrix with singular values 1, in (0.1, 1), and ``smallest``."""
    U, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V, _ = np.linalg.qr(rng.normal(size=(nq, 3)))
    return U @ np.diag([1.0, rng.uniform(0.1, 1.0), smallest]) @ V.T


def powercube_jacobians(robot: ps.Robot, seed: int) -> list[np.ndarray]:
    """Jacobians at random configurations and ever nearer the stretched (singular) arm at q = 0."""
    rng = np.random.default_rng(seed)
    Q = [rng.uniform(robot.lower, robot.upper) for _ in range(100)]
    Q += [scale * rng.normal(size=robot.nq) for scale in (1e-2, 1e-4, 1e-6) for _ in range(20)]
    return [np.array(robot.kinematics(q)[1]) for q in Q]


#: (weights?, damping_sq, cholesky, tolerance squares kappa?)
CASES = {
    "svd": (False, 0.0, False, False),
    "cholesky": (False, 0.0, True, True),
    "damped": (False, 0.0025, True, False),
    "weighted-svd": (True, 0.0, False, False),
    "weighted-cholesky": (True, 0.0, True, True),
}


@compiled_only
@pytest.mark.parametrize("case", list(CASES))
def test_task_step_agrees_with_numpy(case: str, robot: ps.Robot) -> None:
    weighted, damping_sq, cholesky, squared = CASES[case]
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(21)
    jacobians = powercube_jacobians(robot, seed=3)
    jacobians += [jacobian_with(s, rng) for s in (1e-3, 1e-6, 1e-9) for _ in range(20)]
    for J in jacobians:
        x, x_d = rng.normal(size=3), rng.normal(size=3)
        W = rng.uniform(1.0, 30.0, robot.nq) if weighted else None
        args = (W, damping_sq, 1e-10, cholesky)
        dq = compiled.task_step(x, x_d, 0.5, J, *args)
        ref = numpy_.task_step(x, x_d, 0.5, J, *args)
        Jw = J if W is None else J / np.sqrt(W)
        # The damped system is conditioned by d^2, not by kappa(J).
        bound = 1e-12 if damping_sq else tolerance(Jw, squared)
        assert relative_error(dq, ref) <= bound, (case, relative_error(dq, ref), bound)


@compiled_only
def test_svd_route_drops_what_the_lapack_svd_drops() -> None:
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(5)
    for smallest in (1e-11, 1e-14, 0.0):  # below rcond * sigma_max = 1e-10: dropped by both
        J = jacobian_with(smallest, rng)
        v = rng.normal(size=3)
        dq = compiled.task_step(ZERO, v, 1.0, J, None, 0.0, 1e-10, False)
        assert relative_error(dq, pinv_solve(J, v)) <= 1e-12
    J = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_allclose(
        compiled.task_step(ZERO, np.ones(3), 1.0, J, None, 0.0, 1e-10, False), [1.0, 0.5, 0.0, 0.0]
    )


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_cholesky_falls_back_to_the_svd_where_it_fails(kernel: str) -> None:
    law = kernels.make_kernel(kernel).task_step
    J = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])  # J J^T singular
    dq = law(ZERO, np.ones(3), 1.0, J, None, 0.0, 1e-10, True)
    np.testing.assert_allclose(dq, [1.0, 0.5, 0.0, 0.0])
    assert np.isfinite(law(ZERO, np.ones(3), 1.0, J, np.full(4, 2.0), 0.0, 1e-10, True)).all()


@compiled_only
def test_many_joints_use_the_heap_path() -> None:
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(9)
    J, v = rng.normal(size=(3, 100)), rng.normal(size=3)
    for cholesky in (False, True):
        dq = compiled.task_step(ZERO, v, 1.0, J, None, 0.0, 1e-10, cholesky)
        assert relative_error(dq, np.linalg.pinv(J) @ v) <= 1e-12


@compiled_only
def test_nullspace_step_agrees_with_numpy(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(4)
    table = joint_limit.kernel_table
    saturated = 0
    for J in powercube_jacobians(robot, seed=8):
        q = rng.uniform(joint_limit.lower, joint_limit.upper)
        x, x_d = rng.normal(size=3), rng.normal(size=3)
        for cholesky in (False, True):
            args = (x, x_d, 0.5, J, table, q, 0.01, 0.05, 1e-10, cholesky)
            dq, ref = compiled.nullspace_step(*args), numpy_.nullspace_step(*args)
            assert relative_error(dq, ref) <= tolerance(J, cholesky)
        saturated += float(np.max(np.abs(0.01 * joint_limit.gradient(q)))) > 0.05
    assert 0 < saturated < 160  # both branches of the saturation ran


@compiled_only
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_check_vector_agrees_with_numpy() -> None:
    compiled = kernels.make_kernel("compiled")
    good = np.array([0.1, -0.2, 0.3])
    bad = [
        [0.1, 0.2, 0.3],
        np.array([1, 2, 3]),
        np.ones(4),
        np.ones((3, 1)),
        np.array([np.nan, 0.0, 0.0]),
        np.array([np.inf, 0.0, 0.0]),
        np.array([1e200, 0.0, 0.0]),  # as_vector refuses it too (its dot product overflows)
        np.ones(3).astype(">f8"),
        None,
    ]
    for check in (compiled.check_vector, numpy_.check_vector):
        assert check(good, 3) is good
        assert check(np.ones(6)[::2], 3) is not None  # strided views pass as they are
        for value in bad:
            assert check(value, 3) is None, value


@compiled_only
def test_overshoot_guard_agrees_with_numpy(rng: np.random.Generator) -> None:
    compiled = kernels.make_kernel("compiled")
    shortened = refused = 0
    for _ in range(2000):
        J = rng.normal(size=(3, 7))
        dq = rng.normal(size=7) * rng.uniform(0.0, 2.0)
        x = rng.normal(size=3)
        x_d = x + rng.normal(size=3) * rng.uniform(0.0, 3.0)
        mine, theirs = compiled.overshoot_guard(x, x_d, J, dq), numpy_.overshoot_guard(x, x_d, J, dq)
        assert (mine is dq) == (theirs is dq)  # the same decision: shorten, keep or refuse
        assert (mine is None) == (theirs is None) == (float((x_d - x) @ (J @ dq)) <= 0.0)
        if mine is None:
            refused += 1
            continue
        np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=0.0)
        if mine is not dq:
            shortened += 1
            e, moved = x_d - x, J @ mine
            # the shortened step is the minimiser of the linearised error along dq
            assert abs(float((e - moved) @ moved)) <= 1e-9 * float(np.abs(e) @ np.abs(moved))
    assert 100 < shortened < 1900 and 100 < refused < 1900  # every branch is exercised


@compiled_only
@pytest.mark.parametrize("name", ["task_step", "nullspace_step"])
def test_compiled_laws_refuse_bad_arguments(name: str, joint_limit: ps.JointLimitCost) -> None:
    law = getattr(kernels.make_kernel("compiled"), name)
    x, J = np.zeros(3), np.ones((3, 7))
    tail = (
        (None, 0.0, 1e-10, False)
        if name == "task_step"
        else (joint_limit.kernel_table, np.zeros(7), 0.01, 0.05, 1e-10, False)
    )
    with pytest.raises(ValueError, match="J must have 3 rows"):
        law(x, x, 0.5, np.ones((2, 7)), *tail)
    with pytest.raises(ValueError, match="x_d must have length 3"):
        law(x, np.ones(4), 0.5, J, *tail)
    with pytest.raises(TypeError, match="takes"):
        law(x, x, 0.5, J)
    if name == "task_step":
        with pytest.raises(ValueError, match="weights must have length 7"):
            law(x, x, 0.5, J, np.ones(6), 0.0, 1e-10, False)
    else:
        with pytest.raises(ValueError, match="J has 4 columns, the table 7 joints"):
            law(x, x, 0.5, np.ones((3, 4)), *tail)


# -- the baselines on both kernels, against the textbook formulas ----------------------------
def textbook(
    name: str, J: np.ndarray, v: np.ndarray, W: np.ndarray | None, z: np.ndarray | None
) -> np.ndarray:
    if name == "damped-least-squares":
        return J.T @ np.linalg.solve(J @ J.T + 0.05**2 * np.eye(3), v)
    if name == "weighted-least-norm":
        Winv = np.diag(1.0 / W)
        return Winv @ J.T @ np.linalg.solve(J @ Winv @ J.T, v)
    pinv = np.linalg.pinv(J, rcond=1e-10)
    if name == "nullspace-gradient":
        return pinv @ v + (np.eye(J.shape[1]) - pinv @ J) @ z
    return pinv @ v


@pytest.mark.parametrize("kernel", kernels.available_kernels())
@pytest.mark.parametrize("method", ["svd", "cholesky"])
@pytest.mark.parametrize(
    "cls", [MinimumNorm, DampedLeastSquares, NullspaceGradient, WeightedLeastNorm], ids=lambda c: c.name
)
def test_baselines_give_the_textbook_step(
    cls: type, method: str, kernel: str, robot: ps.Robot, joint_limit: ps.JointLimitCost
) -> None:
    if cls is DampedLeastSquares and method == "cholesky":
        pytest.skip("damped least squares has one method (Cholesky)")
    kwargs = {} if cls is DampedLeastSquares else {"method": method}
    if cls in (NullspaceGradient, WeightedLeastNorm):
        kwargs.update(lower=joint_limit.lower, upper=joint_limit.upper)
    controller = cls(robot, kernel=kernel, **kwargs)
    assert controller.kernel.name == kernel
    rng = np.random.default_rng(17)
    for q in rng.uniform(joint_limit.lower + 0.1, joint_limit.upper - 0.1, size=(50, robot.nq)):
        controller.reset()
        x_d = rng.uniform(ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER)
        x, J = robot.kinematics(q)
        v = 0.5 * (x_d - x)
        W = joint_limit.input_weights(q, joint_limit.initial_state())[0] if cls is WeightedLeastNorm else None
        z = controller.self_motion(q) if cls is NullspaceGradient else None
        dq = controller.control_law(q, x, J, x_d)
        safeguard = getattr(controller, "safeguard", None)
        if safeguard is not None and safeguard.activations:
            safeguard.activations = 0
            continue  # a clipped step is the safeguard's, not the law's
        squared = method == "cholesky" and cls is not DampedLeastSquares
        assert relative_error(dq, textbook(cls.name, J, v, W, z)) <= 1e3 * tolerance(J, squared)


@compiled_only
@pytest.mark.parametrize("name", ["quadratic", "joint-limit"])
def test_baselines_track_the_ellipse_alike_on_both_kernels(name: str, robot: ps.Robot) -> None:
    """The defaults moved to the compiled kernel: along closed loops it must give the numpy tier's run."""
    cost = paper_setup().cost(robot, name)
    bounds = {"lower": cost.lower, "upper": cost.upper} if name == "joint-limit" else {}
    builders = {
        "minimum-norm": lambda k: MinimumNorm(robot, kernel=k),
        "minimum-norm-cholesky": lambda k: MinimumNorm(robot, method="cholesky", kernel=k),
        "damped-least-squares": lambda k: DampedLeastSquares(robot, kernel=k),
        "nullspace-gradient": lambda k: NullspaceGradient(robot, kernel=k, **bounds),
        "weighted-least-norm": lambda k: WeightedLeastNorm(robot, kernel=k, **bounds),
    }
    q0 = ellipse_start(robot)
    for build in builders.values():
        (numpy_run, numpy_iterations), (compiled_run, compiled_iterations) = (
            run_ellipse(build(k), cost, q0) for k in ("numpy", "compiled")
        )
        assert float(np.max(np.abs(compiled_run.q - numpy_run.q))) <= 1e-12
        np.testing.assert_array_equal(compiled_iterations, numpy_iterations)


def test_methods_and_kernels_are_checked(robot: ps.Robot) -> None:
    with pytest.raises(ps.UnknownNameError, match="unknown method 'qr'; valid methods: cholesky, svd"):
        MinimumNorm(robot, method="qr")
    with pytest.raises(ps.UnknownNameError, match="unknown method 'lu'"):
        NullspaceGradient(robot, method="lu")
    with pytest.raises(ps.UnknownNameError, match="unknown kernel 'fortran'"):
        WeightedLeastNorm(robot, kernel="fortran")
    with pytest.raises(ps.UnknownNameError, match="unknown kernel 'fortran'"):
        ps.baselines.QP(robot, kernel="fortran")
    assert MinimumNorm(robot).method == "svd"
    assert MinimumNorm(robot).kernel is kernels.DEFAULT
    assert NullspaceGradient(robot, kernel="numpy").safeguard.kernel.name == "numpy"


def test_compiled_baseline_not_built_says_so(monkeypatch: pytest.MonkeyPatch, robot: ps.Robot) -> None:
    monkeypatch.setattr(kernels, "KERNELS", {"numpy": numpy_.KERNEL})
    monkeypatch.setattr(kernels, "compiled_import_error", "No module named '_snac'")
    for cls in (MinimumNorm, DampedLeastSquares, NullspaceGradient, WeightedLeastNorm, ps.baselines.QP):
        with pytest.raises(ps.KernelNotBuiltError, match="'compiled' kernel is not built"):
            cls(robot, kernel="compiled")


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_step_checks_input_on_every_kernel(kernel: str, robot: ps.Robot) -> None:
    controller = MinimumNorm(robot, kernel=kernel)
    q = np.zeros(robot.nq) + 0.3
    x_d = np.array([0.4, 0.1, 0.2])
    expected = controller.step(q, x_d)
    np.testing.assert_array_equal(controller.step(q.tolist(), x_d.tolist()), expected)  # converted
    np.testing.assert_array_equal(controller.step(np.repeat(q, 2)[::2], x_d), expected)  # a strided view
    zero = controller.step(np.zeros(robot.nq), x_d)
    np.testing.assert_array_equal(controller.step(np.zeros(robot.nq, dtype=int), x_d), zero)
    with pytest.raises(ps.InvalidInputError, match=r"configuration q must have shape \(7,\)"):
        controller.step(np.zeros(6), x_d)
    with pytest.raises(ps.InvalidInputError, match="target x_d must be finite"):
        controller.step(q, np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ps.InvalidInputError, match="configuration q must be finite"):
        controller.step(np.full(robot.nq, np.inf), x_d)


def test_a_stale_build_is_refused_not_half_used(monkeypatch: pytest.MonkeyPatch) -> None:
    stale = types.ModuleType("powercube_snac.kernels._snac")
    stale.snac_law = lambda *args: None  # an extension built before the baselines' laws existed
    monkeypatch.setitem(sys.modules, "powercube_snac.kernels._snac", stale)
    monkeypatch.setattr(kernels, "_snac", stale, raising=False)
    monkeypatch.delitem(sys.modules, "powercube_snac.kernels.compiled_", raising=False)
    with pytest.raises(
        ImportError, match=r"older than its source \(it lacks joint_limit_gradient.*pip install -e"
    ):
        importlib.import_module("powercube_snac.kernels.compiled_")

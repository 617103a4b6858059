"""Hot-path kernels: the registry, and the compiled kernel against the numpy reference."""

from __future__ import annotations

import shutil
import sysconfig

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac import kernels
from powercube_snac.critic import FuzzyCritic
from powercube_snac.experiments import ellipse_start, paper_setup
from powercube_snac.kernels import numpy_

compiled_only = pytest.mark.skipif(
    "compiled" not in kernels.available_kernels(),
    reason=f"compiled kernel not built: {kernels.compiled_import_error}",
)

#: Norm-wise relative agreement required between the backends.
RTOL = 1e-12


def assert_close(actual: np.ndarray, expected: np.ndarray) -> None:
    scale = max(float(np.linalg.norm(expected)), 1e-300)
    assert float(np.linalg.norm(actual - expected)) <= RTOL * scale, (actual, expected)


def random_critic(grid: tuple[int, int, int], seed: int, feedback_gain: float = 0.5) -> FuzzyCritic:
    weights = np.random.default_rng(seed).normal(size=(*grid, 3, 3))
    return FuzzyCritic(weights, feedback_gain=feedback_gain)


# -- registry ------------------------------------------------------------------------
def test_numpy_is_always_available_and_auto_prefers_compiled() -> None:
    assert "numpy" in kernels.available_kernels()
    expected = "compiled" if "compiled" in kernels.available_kernels() else "numpy"
    assert kernels.make_kernel("auto").name == expected
    assert kernels.DEFAULT.name == expected
    assert kernels.make_kernel("numpy") is numpy_.KERNEL


def test_compiled_is_built_where_a_compiler_is() -> None:
    # A silent build failure (the extension is optional) must not pass unnoticed.
    compiler = (sysconfig.get_config_var("CC") or "cc").split()[0]
    if shutil.which(compiler) is None:
        pytest.skip(f"no C compiler ({compiler}) on this machine")
    assert "compiled" in kernels.available_kernels(), kernels.compiled_import_error


def test_unknown_kernel_lists_the_valid_ones(robot: ps.Robot) -> None:
    message = "unknown kernel 'fortran'; valid kernels: auto, compiled, numpy"
    with pytest.raises(ps.UnknownNameError, match=message):
        kernels.make_kernel("fortran")
    with pytest.raises(ps.UnknownNameError, match=message):
        ps.SNAC(robot, ps.pretrained("quadratic", robot).critic, kernel="fortran")


def test_compiled_not_built_says_how_to_build_it(monkeypatch: pytest.MonkeyPatch, robot: ps.Robot) -> None:
    monkeypatch.setattr(kernels, "KERNELS", {"numpy": numpy_.KERNEL})
    monkeypatch.setattr(kernels, "compiled_import_error", "No module named '_snac'")
    built = r"'compiled' kernel is not built \(No module named"
    with pytest.raises(ps.KernelNotBuiltError, match=built) as info:
        kernels.make_kernel("compiled")
    assert "pip install" in str(info.value) and "C compiler" in str(info.value)
    assert "kernel='numpy'" in str(info.value)
    assert isinstance(info.value, ImportError) and info.value.name == "compiled"
    assert kernels.make_kernel("auto").name == "numpy"
    critic = ps.pretrained("quadratic", robot).critic
    with pytest.raises(ps.KernelNotBuiltError):
        ps.SNAC(robot, critic, kernel="compiled")
    assert ps.SNAC(robot, critic).kernel.name == "numpy"


# -- the SNAC law ----------------------------------------------------------------------
@compiled_only
@pytest.mark.parametrize("grid", [(2, 2, 2), (3, 3, 3), (5, 5, 5), (7, 7, 7), (4, 6, 3)])
@pytest.mark.parametrize("nq", [4, 7, 12])
def test_snac_law_agrees_with_numpy(grid: tuple[int, int, int], nq: int) -> None:
    compiled = kernels.make_kernel("compiled")
    critic = random_critic(grid, seed=sum(grid) + nq, feedback_gain=0.3)
    params, cells = critic.kernel_inputs()
    rng = np.random.default_rng(nq)
    n = 1000
    # The box widened by 30 % on each side: about half the points are clamped.
    span = critic.upper - critic.lower
    X = rng.uniform(critic.lower - 0.3 * span, critic.upper + 0.3 * span, size=(n, 3))
    X[:50] = critic.centres()[rng.integers(0, critic.zone_count, 50)]  # exactly on centres and edges
    X_d = X + rng.normal(scale=0.05, size=(n, 3))
    Js = rng.normal(size=(n, 3, nq))
    Rs = rng.uniform(1.0, 30.0, size=(n, nq))
    clamped_seen = 0
    for k, (x, x_d, J, R) in enumerate(zip(X, X_d, Js, Rs)):
        inverse = k % 2 == 0  # R^-1 given (constant R), or R (R(theta))
        dq, clamped = compiled.snac_law(params, cells, x, x_d, J, R, inverse)
        ref, ref_clamped = numpy_.snac_law(params, cells, x, x_d, J, R, inverse)
        assert clamped is ref_clamped
        assert_close(dq, ref)
        assert_close(dq, (J.T @ critic.costate(x, x_d - x)) * (R if inverse else 1.0 / R))
        lam, _ = compiled.snac_law(params, cells, x, x_d, None, None, False)
        assert_close(lam, critic.costate(x, x_d - x))
        clamped_seen += clamped
    assert 0.2 * n < clamped_seen < 0.8 * n


@compiled_only
def test_snac_law_reads_any_layout() -> None:
    compiled = kernels.make_kernel("compiled")
    critic = random_critic((5, 5, 5), seed=3)
    params, cells = critic.kernel_inputs()
    rng = np.random.default_rng(0)
    J = np.asfortranarray(rng.normal(size=(3, 7)))
    x, x_d, R = np.array([0.4, 0.0, 0.1]), np.array([0.45, 0.02, 0.1]), np.full(7, 2.0)
    for inverse in (False, True):
        ref, _ = numpy_.snac_law(params, cells, x, x_d, J, R, inverse)
        wide = np.zeros((6, 14))
        wide[:3, ::2] = J  # strided rows and columns
        assert_close(compiled.snac_law(params, cells, x, x_d, wide[:3, ::2], R, inverse)[0], ref)
        assert_close(compiled.snac_law(params, cells, x, x_d, np.ascontiguousarray(J), R, inverse)[0], ref)
        assert_close(compiled.snac_law(params, cells, x.tolist(), x_d, J, R.tolist(), inverse)[0], ref)
        assert_close(compiled.snac_law(params, cells, x, x_d, J, np.full(14, 2.0)[::2], inverse)[0], ref)


@compiled_only
def test_snac_law_refuses_bad_arguments() -> None:
    law = kernels.make_kernel("compiled").snac_law
    critic = random_critic((5, 5, 5), seed=3)
    params, cells = critic.kernel_inputs()
    x, J, R = np.array([0.4, 0.0, 0.1]), np.ones((3, 7)), np.ones(7)
    with pytest.raises(ValueError, match="x must have length 3"):
        law(params, cells, np.ones(2), x, J, R, False)
    with pytest.raises(ValueError, match="J must have 3 rows"):
        law(params, cells, x, x, np.ones((2, 7)), R, False)
    with pytest.raises(ValueError, match="R must have length 7"):
        law(params, cells, x, x, J, np.ones(6), False)
    with pytest.raises(ValueError, match=r"cells must be .* \(n, 8, 9\)"):
        law(params, cells[:, :4], x, x, J, R, False)
    with pytest.raises(ValueError, match="cells holds 27 cells, the grid has 64"):
        law(params, random_critic((4, 4, 4), seed=0).kernel_inputs()[1], x, x, J, R, False)
    with pytest.raises(ValueError, match="x must be finite"):
        law(params, cells, np.array([np.nan, 0.0, 0.1]), x, J, R, False)
    with pytest.raises(TypeError, match="takes 7 arguments"):
        law(params, cells, x, x, J, R)


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_updates_reach_the_hot_path(kernel: str, robot: ps.Robot) -> None:
    snac = ps.SNAC(robot, ps.pretrained("quadratic", robot).critic, kernel=kernel)
    critic = snac.critic
    q = ellipse_start(robot)
    x_d = np.array([0.5, 0.05, 0.15])
    before = snac.step(q, x_d)
    firing = critic.firing(robot.position(q)[None])
    critic.update(firing, np.ones((1, 3)), np.ones((1, 3)), np.array([10.0]))
    after = snac.step(q, x_d)
    x, J = robot.kinematics(q)
    assert not np.allclose(before, after)
    assert_close(after, J.T @ critic.costate(x, x_d - x))


# -- the joint-limit helpers and the whole step --------------------------------------------
@compiled_only
def test_joint_limit_helpers_agree_with_numpy(robot: ps.Robot) -> None:
    compiled = kernels.make_kernel("compiled")
    cost = paper_setup().cost(robot, "joint-limit")
    table = cost.kernel_table
    rng = np.random.default_rng(7)
    span = cost.upper - cost.lower
    Q = rng.uniform(cost.lower - 0.05 * span, cost.upper + 0.05 * span, size=(3000, robot.nq))
    Q[:10] = cost.lower  # exactly at the limits
    Q[10:20] = cost.upper
    previous = np.abs(numpy_.joint_limit_gradient(table, Q[::-1]))
    previous[:100] = np.nan
    for q, prev in zip(Q, previous):
        assert_close(compiled.joint_limit_gradient(table, q), numpy_.joint_limit_gradient(table, q))
        for p in (prev, None):
            R, m = compiled.joint_limit_weights(table, q, p)
            R_ref, m_ref = numpy_.joint_limit_weights(table, q, p)
            assert_close(R, R_ref)
            assert_close(m, m_ref)
            np.testing.assert_array_equal(R == 1.0, R_ref == 1.0)  # the same growth decisions


@compiled_only
def test_clip_step_agrees_with_numpy(robot: ps.Robot) -> None:
    compiled = kernels.make_kernel("compiled")
    guard = ps.LimitSafeguard(*ps.joint_limit_bounds(robot))
    rng = np.random.default_rng(8)
    clipped = 0
    for _ in range(3000):
        q = rng.uniform(guard.lower - 0.1, guard.upper + 0.1)
        dq = rng.normal(scale=0.3, size=robot.nq)
        out = compiled.clip_step(guard.bounds, guard.fraction, q, dq)
        ref = numpy_.clip_step(guard.bounds, guard.fraction, q, dq)
        assert (out is dq) == (ref is dq)
        clipped += out is not dq
        np.testing.assert_array_equal(out, ref)
    assert 100 < clipped < 2900
    nan = np.full(robot.nq, np.nan)
    assert np.isnan(compiled.clip_step(guard.bounds, 0.5, np.zeros(robot.nq), nan)).all()


@compiled_only
@pytest.mark.parametrize("name", ["quadratic", "joint-limit"])
def test_whole_steps_agree_along_closed_loops(name: str, robot: ps.Robot) -> None:
    """Along closed loops, the compiled and the numpy SNAC give the same steps, cost state, counters.

    Both step from the same configurations (the numpy run's): along a loop
    the error e = x_d - x shrinks to a difference of near-equal positions, so
    letting two runs drift apart by rounding would compare cancellations.
    """
    runs = {k: ps.SNAC(robot, ps.pretrained(name, robot).critic, kernel=k) for k in ("numpy", "compiled")}
    rng = np.random.default_rng(11)
    starts = robot.sample_configurations(20, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=5)
    for q in starts:
        # Targets inside and outside the critic's box (clamped tips on the way).
        x_d = rng.uniform(ps.paper.CUBE_LOWER - 0.1, ps.paper.CUBE_UPPER + 0.1)
        for snac in runs.values():
            snac.reset()
        for _ in range(30):
            steps = {k: snac.step(q, x_d) for k, snac in runs.items()}
            assert_close(steps["compiled"], steps["numpy"])
            if name == "joint-limit":
                np.testing.assert_array_equal(runs["compiled"].cost_state, runs["numpy"].cost_state)
            q = np.clip(q + steps["numpy"], robot.lower, robot.upper)
    numpy_run, compiled_run = runs["numpy"], runs["compiled"]
    assert compiled_run.critic.clamped_count == numpy_run.critic.clamped_count > 0
    if name == "joint-limit":
        assert compiled_run.safeguard is not None and numpy_run.safeguard is not None
        assert compiled_run.safeguard.activations == numpy_run.safeguard.activations
        assert compiled_run.safeguard.kernel.name == "compiled"


def test_pretrained_takes_a_kernel(robot: ps.Robot) -> None:
    assert ps.pretrained("joint-limit", robot, kernel="numpy").kernel.name == "numpy"
    assert ps.pretrained("joint-limit", robot, kernel="numpy").safeguard.kernel.name == "numpy"
    assert ps.pretrained("quadratic", robot).kernel is kernels.DEFAULT

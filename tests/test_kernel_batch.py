"""Training's batched critic kernels: both twins against FuzzyCritic's own firing, costate and update.

The numpy twins are the critic's expressions on plain arrays, the compiled
ones follow numpy's order of operations; both must give the critic's
firing decisions exactly (zones, clamping) and its numbers to rounding, for
position (3 x 3) and pose (6 x 6) critics, on grids of any shape, with tips
inside and outside the box.
"""

from __future__ import annotations

import numpy as np
import pytest

from powercube_snac import kernels
from powercube_snac.critic import FuzzyCritic
from test_kernel_laws import compiled_only

RTOL = 1e-12

#: (m, grid, K) of the critics tested.
CRITICS = [
    (3, (5, 5, 5), 0.5),
    (6, (5, 5, 5), 0.5),
    (6, (4, 6, 3), 0.1),
    (3, (2, 2, 2), 0.3),
    (6, (2, 3, 2), 1.0),
]


def assert_close(actual: np.ndarray, expected: np.ndarray) -> None:
    scale = np.linalg.norm(expected, axis=-1)
    assert np.all(np.linalg.norm(actual - expected, axis=-1) <= RTOL * np.maximum(scale, 1e-300))


def critic_and_batch(
    m: int, grid: tuple[int, int, int], K: float, seed: int, n: int = 400
) -> tuple[FuzzyCritic, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    task = "position" if m == 3 else "pose"
    critic = FuzzyCritic(rng.normal(size=(*grid, m, m)), feedback_gain=K, task=task)
    span = critic.upper - critic.lower
    tips = rng.uniform(critic.lower - 0.3 * span, critic.upper + 0.3 * span, size=(n, 3))
    tips[: n // 10] = critic.centres()[rng.integers(0, critic.zone_count, n // 10)]  # on centres and edges
    X = np.concatenate([tips, rng.normal(size=(n, m - 3))], axis=1)
    return critic, X, rng.normal(scale=0.1, size=(n, m))


def outputs(n: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return np.empty((n, 8), np.int64), np.empty((n, 8)), np.empty(n, bool), np.empty((n, m))


@pytest.mark.parametrize("kernel", kernels.available_kernels())
@pytest.mark.parametrize(("m", "grid", "K"), CRITICS)
def test_costate_batch_is_the_critics(kernel: str, m: int, grid: tuple[int, int, int], K: float) -> None:
    critic, X, E = critic_and_batch(m, grid, K, seed=sum(grid) + m)
    firing = critic.firing(X)
    zones, memberships, clamped, lam = outputs(len(X), m)
    params, _ = critic.kernel_inputs()
    result = kernels.make_kernel(kernel).costate_batch(
        params, critic.flat_weights, X, E, K, zones, memberships, clamped, lam
    )
    assert result is None
    np.testing.assert_array_equal(zones, firing.zones)
    np.testing.assert_array_equal(clamped, firing.clamped)
    assert 0.2 * len(X) < clamped.sum() < 0.8 * len(X)
    assert_close(memberships, firing.weights)
    assert_close(lam, critic.costate_from_firing(firing, E))
    single = np.array([critic.costate_point(x, e) for x, e in zip(X, E)])  # the step's one-exp firing
    assert_close(lam, single)


@pytest.mark.parametrize("kernel", kernels.available_kernels())
@pytest.mark.parametrize(("m", "grid", "K"), CRITICS)
def test_update_batch_is_the_critics(kernel: str, m: int, grid: tuple[int, int, int], K: float) -> None:
    critic, X, E = critic_and_batch(m, grid, K, seed=7 * m + grid[1])
    rng = np.random.default_rng(m)
    firing = critic.firing(X)
    residual, step = rng.normal(size=E.shape), rng.uniform(0.05, 2.0, len(X))
    expected = FuzzyCritic(critic.weights.copy(), feedback_gain=K, task=critic.task)
    expected.update(firing, E, residual, step)
    weights = critic.flat_weights.copy()
    kernels.make_kernel(kernel).update_batch(weights, firing.zones, firing.weights, E, residual, step, K)
    changed = np.any(weights != critic.flat_weights, axis=(1, 2))
    np.testing.assert_array_equal(changed, np.isin(np.arange(critic.zone_count), firing.zones))
    scale = float(np.abs(expected.flat_weights).max())
    assert float(np.abs(weights - expected.flat_weights).max()) <= RTOL * scale


@pytest.mark.parametrize("kernel", kernels.available_kernels())
def test_update_batch_refuses_weights_it_cannot_write(kernel: str) -> None:
    update = kernels.make_kernel(kernel).update_batch
    weights = np.zeros((8, 3, 3))
    zones, memberships = np.zeros((2, 8), np.int64), np.full((2, 8), 0.125)
    E, step = np.ones((2, 3)), np.ones(2)
    with pytest.raises(ValueError, match="C-contiguous"):
        update(np.zeros((8, 3, 6))[:, :, ::2], zones, memberships, E, E, step, 0.5)
    update(weights, zones, memberships, E, E, step, 0.5)
    np.testing.assert_allclose(weights[0], np.full((3, 3), 2 * 0.5 * 8 * 0.125))  # 2 samples, 8 rules
    assert not weights[1:].any()


@compiled_only
def test_compiled_batch_kernels_refuse_bad_arguments() -> None:
    compiled = kernels.make_kernel("compiled")
    critic, X, E = critic_and_batch(6, (3, 3, 3), 0.5, seed=1, n=10)
    params, _ = critic.kernel_inputs()
    W = critic.flat_weights
    zones, memberships, clamped, lam = outputs(10, 6)
    good = (params, W, X, E, 0.5, zones, memberships, clamped, lam)

    def costate(index: int, value: object) -> None:
        args = list(good)
        args[index] = value
        compiled.costate_batch(*args)

    bad_costate = [
        (1, W[:, :3], r"weights must be a C-contiguous float64 array of shape \(zones, m, m\)"),
        (1, W[:20], "weights holds 20 zones, the grid has 27"),
        (3, E[:, :3], r"E must have shape \(B, m\)"),
        (2, X[:, :2], "X must have the tip position in its first 3 columns"),
        (5, zones.astype(np.int32), "zones must be a writable, aligned 2-D int64 array"),
        (7, clamped[:5], r"clamped must have shape \(B,\)"),
        (8, lam[:, :3], r"lam must have shape \(B, m\)"),
        (2, np.where(np.arange(6) == 0, np.nan, X), "X must be finite"),
    ]
    for index, value, message in bad_costate:
        with pytest.raises(ValueError, match=message):
            costate(index, value)
    with pytest.raises(TypeError, match="takes 9 arguments"):
        compiled.costate_batch(*good[:8])
    read_only = W.copy()
    read_only.setflags(write=False)
    step, residual = np.ones(10), np.ones((10, 6))
    with pytest.raises(ValueError, match="writable"):
        compiled.update_batch(read_only, zones, memberships, E, residual, step, 0.5)
    with pytest.raises(ValueError, match=r"zones\[0, 0\] = 27 is not a zone of the 27"):
        compiled.update_batch(W.copy(), np.full((10, 8), 27), memberships, E, residual, step, 0.5)
    with pytest.raises(ValueError, match="step must have length 10"):
        compiled.update_batch(W.copy(), zones, memberships, E, residual, step[:3], 0.5)

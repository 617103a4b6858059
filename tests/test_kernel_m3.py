"""The compiled 3-D laws stay bit for bit those the paper's position figures were measured with.

``data/kernel_m3.npz`` holds the inputs (a pool of seeded numbers and PowerCube
Jacobians, stored so that no library's rounding can change them) and the
SHA-256 of every output of the 3-D kernel as it was before the laws took any
task dimension (``_snac.c`` of commit 0f5d01f, built with -ffp-contract=off).
The cases are built from the stored inputs by exact arithmetic only (slices,
sums and products of stored numbers), so the digests compare the kernel alone.
To record them again from a build of that source::

    python tests/test_kernel_m3.py path/to/_snac.cpython-311-x86_64-linux-gnu.so
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac import kernels
from powercube_snac.critic import FuzzyCritic
from powercube_snac.experiments import paper_setup

DATA = Path(__file__).parent / "data" / "kernel_m3.npz"


class Pool:
    """The stored numbers in (-1, 1), handed out in order."""

    def __init__(self, values: np.ndarray) -> None:
        self.values, self.at = values, 0

    def take(self, *shape: int) -> np.ndarray:
        n = int(np.prod(shape))
        out = np.resize(np.roll(self.values, -self.at), n).reshape(shape)
        self.at = (self.at + n) % len(self.values)
        return out


def cases(pool: Pool, jacobians: np.ndarray) -> Iterator[tuple[str, tuple[Any, ...]]]:
    """Every (function, arguments) pair of the record, in a fixed order."""
    for grid in [(2, 2, 2), (3, 3, 3), (5, 5, 5), (4, 6, 3)]:
        critic = FuzzyCritic(pool.take(*grid, 3, 3), feedback_gain=0.3)
        params, cells = critic.kernel_inputs()
        span = critic.upper - critic.lower
        for nq in (4, 7, 12):
            for k in range(60):
                x = critic.lower + span * (0.5 + 0.8 * pool.take(3))  # about half outside the box
                x_d = x + 0.05 * pool.take(3)
                J, R = pool.take(3, nq), 1.0 + 29.0 * np.abs(pool.take(nq))
                yield "snac_law", (params, cells, x, x_d, J, R, k % 2 == 0)
                yield "snac_law", (params, cells, x, x_d, None, None, False)
    robot_free = list(jacobians)
    for name in ("quadratic", "joint-limit"):
        params, cells = ps.pretrained(name, ps.powercube()).critic.kernel_inputs()
        for J in robot_free:
            x = ps.paper.CUBE_LOWER + (ps.paper.CUBE_UPPER - ps.paper.CUBE_LOWER) * (0.5 + 0.6 * pool.take(3))
            x_d, R = x + 0.02 * pool.take(3), 1.0 + np.abs(pool.take(7))
            yield "snac_law", (params, cells, x, x_d, J, R, False)
    cost = paper_setup().cost(ps.powercube(), "joint-limit")
    table, bounds = cost.kernel_table, np.stack([cost.lower + 1e-3, cost.upper - 1e-3])
    synthetic = [pool.take(3, nq) for nq in (1, 2, 3, 4, 12, 70) for _ in range(6)]
    for J in [*robot_free, *synthetic]:
        nq = J.shape[1]
        x, x_d = pool.take(3), pool.take(3)
        for W in (None, 1.0 + 29.0 * np.abs(pool.take(nq))):
            for damping_sq, cholesky in ((0.0, False), (0.0, True), (0.0025, True)):
                yield "task_step", (x, x_d, 0.5, J, W, damping_sq, 1e-10, cholesky)
        dq = pool.take(nq) * (1.0 + pool.take(1)[0])
        yield "overshoot_guard", (x, x + 3.0 * pool.take(3), J, dq)
        if nq == 7:
            q = cost.lower + (cost.upper - cost.lower) * (0.5 + 0.55 * pool.take(7))
            for k0, cholesky in ((0.01, False), (0.01, True), (1.0, False)):
                yield "nullspace_step", (x, x_d, 0.5, J, table, q, k0, 0.05, 1e-10, cholesky)
            yield "joint_limit_weights", (table, q, np.abs(pool.take(7)))
            yield "clip_step", (bounds, 0.5, q, 0.3 * pool.take(7))


def digests(module: ModuleType, pool: np.ndarray, jacobians: np.ndarray) -> dict[str, str]:
    """SHA-256 of every output of ``module``'s functions over :func:`cases`, per function."""
    hashes: dict[str, Any] = {}
    for name, args in cases(Pool(pool), jacobians):
        out = getattr(module, name)(*args)
        digest = hashes.setdefault(name, hashlib.sha256())
        for item in out if isinstance(out, tuple) else (out,):
            if isinstance(item, np.ndarray):
                same = any(item is a for a in args)  # returned as given (clip_step, the guard)
                digest.update(b"same" if same else item.tobytes())
            else:
                digest.update(repr(item).encode())
    return {name: h.hexdigest() for name, h in hashes.items()}


@pytest.mark.skipif(
    "compiled" not in kernels.available_kernels(),
    reason=f"compiled kernel not built: {kernels.compiled_import_error}",
)
def test_the_3d_laws_are_bit_for_bit_those_of_the_paper() -> None:
    with np.load(DATA, allow_pickle=False) as data:
        pool, jacobians, recorded = data["pool"], data["jacobians"], json.loads(str(data["digests"]))
    from powercube_snac.kernels import _snac  # type: ignore[attr-defined]

    assert digests(_snac, pool, jacobians) == recorded


def record(extension: str) -> None:
    """Write ``data/kernel_m3.npz`` from the built extension at ``extension`` (the old kernel)."""
    loader = importlib.machinery.ExtensionFileLoader("_snac", extension)
    spec = importlib.util.spec_from_loader("_snac", loader)
    assert spec is not None
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    rng = np.random.default_rng(20_250_323)
    robot = ps.powercube()
    Q = [rng.uniform(robot.lower, robot.upper) for _ in range(60)]
    Q += [scale * rng.normal(size=robot.nq) for scale in (1e-2, 1e-4, 1e-6, 0.0) for _ in range(10)]
    jacobians = np.array([robot.kinematics(q)[1] for q in Q])
    pool = rng.uniform(-1.0, 1.0, 4096)
    payload = json.dumps(digests(module, pool, jacobians), sort_keys=True)
    DATA.parent.mkdir(exist_ok=True)
    np.savez(DATA, pool=pool, jacobians=jacobians, digests=np.array(payload))


if __name__ == "__main__":
    record(sys.argv[1])

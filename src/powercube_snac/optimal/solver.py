"""Projected Gauss-Newton for the box-bounded problem of :mod:`.problem`.

Every residual touches one configuration (the errors e_k) or up to three
neighbours (the steps sqrt(R_k) dtheta_k), so the Gauss-Newton matrix is
banded with half-bandwidth 2 nq: one Newton-like step is a banded Cholesky solve
(``scipy.linalg.solveh_banded``), and the long tail of a 150-step horizon,
where the arm barely moves, costs no extra iterations. Bounds are handled as in
Bertsekas' projected Newton method: variables at a bound whose gradient pushes
outward are held, the others take the Gauss-Newton step, and the line search
runs along the projection onto the box. A Levenberg-Marquardt term keeps the
steps short where the Gauss-Newton model is poor.

Why not L-BFGS-B: in theta-space the self-motion directions of a long horizon
are coupled only through the step terms (a discrete Laplacian, condition number
~H^2), and L-BFGS-B took 300 to 1000 iterations (seconds) per run where this
takes 10 to 20 (hundredths of a second); the tests check with L-BFGS-B that
its answers cannot be improved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .problem import PESSIMISTIC, Evaluation, PositioningProblem, Switch, evaluate, value

#: Default stop: largest projected-gradient entry [cost units per rad].
GRADIENT_TOLERANCE = 1e-8


@dataclass(frozen=True)
class SolverResult:
    """Where the solver stopped.

    Attributes:
        z: The unknowns theta_1..theta_H, flattened.
        value: The model's J_c there.
        projected_gradient: Largest entry of the projected gradient (0 at a bound-constrained optimum).
        iterations: Gauss-Newton iterations.
        converged: Whether ``projected_gradient`` reached the tolerance (else: no more progress
            possible in floating point, or the iteration cap).
    """

    z: np.ndarray
    value: float
    projected_gradient: float
    iterations: int
    converged: bool


def projected_gradient(
    z: np.ndarray, gradient: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray:
    """The gradient with the entries that push a variable out of its box zeroed."""
    held = ((z <= lower) & (gradient > 0.0)) | ((z >= upper) & (gradient < 0.0))
    return np.where(held, 0.0, gradient)


def _banded_matrix(problem: PositioningProblem, ev: Evaluation, damping: float) -> np.ndarray:
    """Upper banded storage (half-bandwidth 2 nq) of J_r^T J_r + damping I.

    Entry (a, b), a <= b, sits at ``ab[2 nq + a - b, b]``.
    """
    H, n = problem.horizon, problem.robot.nq
    u = 2 * n
    ab = np.zeros((u + 1, H * n))
    blocks = np.zeros((H, n, n))
    blocks[:-1] += np.einsum("kri,krj->kij", ev.J, ev.J)
    # Variable block j is theta_{j+1}; step k touches blocks k (next), k-1 (this), k-2 (prev).
    diagonal = ev.d_next**2
    diagonal[:-1] += ev.d_this[1:] ** 2
    diagonal[:-2] += ev.d_prev[2:] ** 2
    idx = np.arange(n)
    blocks[:, idx, idx] += diagonal + damping
    for offset in range(n):
        ab[u - offset].reshape(H, n)[:, offset:] = blocks[:, idx[: n - offset], idx[offset:]]
    # Blocks j and j+1 couple on the diagonal: step j+1 (this, next) and step j+2 (prev, this).
    neighbour = np.zeros((H, n))
    neighbour[1:] = ev.d_this[1:] * ev.d_next[1:]
    neighbour[1:-1] += ev.d_prev[2:] * ev.d_this[2:]
    ab[n] = neighbour.ravel()
    # Blocks j and j+2 couple through step j+2 (prev, next).
    second = np.zeros((H, n))
    second[2:] = ev.d_prev[2:] * ev.d_next[2:]
    ab[0] = second.ravel()
    return ab


def solve(
    problem: PositioningProblem,
    z0: np.ndarray,
    switch: Switch = PESSIMISTIC,
    *,
    gradient_tolerance: float = GRADIENT_TOLERANCE,
    max_iterations: int = 200,
) -> SolverResult:
    """Minimise the model of J_c from ``z0`` (projected into the box).

    Args:
        problem: The problem.
        z0: Initial unknowns theta_1..theta_H, flattened.
        switch: Joint-limit cost: the model of R (see :func:`.problem.evaluate`); the
            quadratic cost ignores it.
        gradient_tolerance: Stop when no projected-gradient entry is larger.
        max_iterations: Cap on Gauss-Newton iterations.
    """
    H = problem.horizon
    lower, upper = np.tile(problem.lower, H), np.tile(problem.upper, H)
    z = np.clip(np.asarray(z0, dtype=float).ravel(), lower, upper)
    ev = evaluate(problem, z, switch)
    damping = 1e-9
    iterations = 0
    for iterations in range(1, max_iterations + 1):
        g = projected_gradient(z, ev.gradient, lower, upper)
        if np.max(np.abs(g)) <= gradient_tolerance:
            return SolverResult(z, ev.value, float(np.max(np.abs(g))), iterations - 1, True)
        # Bertsekas' epsilon-active set: near a bound and pushed outward.
        eps = min(1e-6, float(np.max(np.abs(z - np.clip(z - ev.gradient, lower, upper)))))
        held = ((z <= lower + eps) & (ev.gradient > 0.0)) | ((z >= upper - eps) & (ev.gradient < 0.0))
        ab = _banded_matrix(problem, ev, damping * (1.0 + ev.value))
        rhs = np.where(held, 0.0, -ev.gradient)
        if held.any():
            _hold(ab, held)
        direction = scipy.linalg.solveh_banded(ab, rhs, check_finite=False)
        # Held variables go onto their bound, where the projected gradient is exactly zero.
        direction[held] = np.where(ev.gradient[held] > 0.0, lower[held], upper[held]) - z[held]
        accepted = False
        step = 1.0
        for _ in range(40):
            candidate = np.clip(z + step * direction, lower, upper)
            trial = value(problem, candidate, switch)
            if trial <= ev.value + 1e-4 * float(ev.gradient @ (candidate - z)):
                accepted = True
                break
            step *= 0.5
        if not accepted or trial >= ev.value:
            # No decrease left in floating point: the model step is below round-off.
            break
        z = candidate
        ev = evaluate(problem, z, switch)
        damping = max(damping * 0.3, 1e-12) if step == 1.0 else min(damping * 10.0, 1e3)
    g = projected_gradient(z, ev.gradient, lower, upper)
    pg = float(np.max(np.abs(g)))
    return SolverResult(z, ev.value, pg, iterations, pg <= gradient_tolerance)


def _hold(ab: np.ndarray, held: np.ndarray) -> None:
    """Make the rows and columns of held variables those of the identity.

    Their Gauss-Newton step is then 0 and the free variables' step ignores them;
    :func:`solve` sends them onto their bound.
    """
    u = ab.shape[0] - 1
    columns = np.flatnonzero(held)
    size = ab.shape[1]
    for offset in range(1, u + 1):
        ab[u - offset, columns] = 0.0  # entries (c - offset, c): column c above the diagonal
        right = columns[columns + offset < size] + offset
        ab[u - offset, right] = 0.0  # entries (c, c + offset): row c right of the diagonal
    ab[u, columns] = 1.0

"""The pure-numpy backend: the reference the compiled kernel must match.

Single points use Python floats per axis (cheaper than numpy calls on
3-vectors); the joint-limit helpers are numpy expressions that also take
batches of configurations ``(..., nq)``. :func:`costate` and :func:`snac_law`
serve a task of any dimension m (the position's 3, the pose's 6), with the tip
position in the first three entries of the task value x. The pose task's inputs
are in :mod:`.numpy_pose`, training's batched critic work in :mod:`.numpy_batch`,
the baselines' solves in :mod:`.numpy_pinv`.
"""

from __future__ import annotations

import math

import numpy as np

from .kernel import Kernel
from .numpy_batch import costate_batch, update_batch
from .numpy_pinv import check_vector, task_solve, task_step
from .numpy_pose import check_pose, log3, pose_inputs, pose_inputs_batch, pose_inputs_from_data
from .numpy_rpc import rpc_law


def normalised_pair(a: float, u: float) -> tuple[float, float]:
    """The normalised memberships of the two firing centres of one axis, with one ``exp``.

    The centres at 0 and 1 (in units of the spacing) give
    ``near = exp(-a u^2)`` and ``far = exp(-a (1 - u)^2)`` at the position ``u``
    in [0, 1]. Their ratio is ``far / near = exp(-a ((1 - u)^2 - u^2)) = exp(-s)``
    with ``s = a (1 - 2u)``, so ``near / (near + far) = 1 / (1 + exp(-s))`` and
    ``far / (near + far) = exp(-s) / (1 + exp(-s))``. For ``s < 0`` the same is
    written with ``exp(s)``, so the exponential never exceeds 1 (no overflow,
    and the smaller membership keeps its relative accuracy). The 8 rule
    weights ``w = x_i * y_j * z_k`` are normalised because the sum over the 8
    rules factors per axis: ``sum w = (x0 + x1)(y0 + y1)(z0 + z1) = 1``.
    """
    s = a * (1.0 - 2.0 * u)
    if s >= 0.0:
        g = math.exp(-s)
        near = 1.0 / (1.0 + g)
        return near, g * near
    g = math.exp(s)
    far = 1.0 / (1.0 + g)
    return g * far, far


def costate(params: np.ndarray, cells: np.ndarray, x: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, bool]:
    """lambda_hat(k+1) of eq. (12) at one task value ``x`` for the error ``e`` of a task of dimension m.

    Args:
        params: ``[lower (3), 1 / spacing (3), cells per axis (3), exponent (3)]``
            of the critic (``FuzzyCritic.kernel_inputs``).
        cells: ``K W`` regrouped by cell, ``(cells, 8, m * m)``.
        x: Task value whose first three entries are the tip position [m]
            (clamped to the box).
        e: Error e(k), shape ``(m,)``.

    Returns:
        ``(lambda_hat, clamped)``, lambda_hat of shape ``(m,)``.
    """
    cell, w, clamped = firing_point(params, x)
    m = len(e)
    return (w @ cells[cell]).reshape(m, m) @ e, clamped


def firing_point(params: np.ndarray, x: np.ndarray) -> tuple[int, np.ndarray, bool]:
    """The cell and the 8 normalised rule weights firing at the tip position ``x[:3]`` [m].

    Args:
        params: The critic's per-axis numbers (see :func:`costate`).
        x: A task value whose first three entries are the tip position.

    Returns:
        ``(cell, weights, clamped)``: the flat cell index, the weights of its 8
        corners (``powercube_snac.critic.CORNERS`` order) and whether the tip
        was outside the box.
    """
    p = params.tolist()
    cell, clamped = 0, False
    pairs = []
    for j, value in enumerate(x[:3].tolist()):
        top = p[6 + j]
        t = (value - p[j]) * p[3 + j]
        if t < 0.0:
            t, clamped = 0.0, True
        elif t > top:
            t, clamped = top, True
        count = int(top)
        i = int(t)
        if i > count - 1:
            i = count - 1
        pairs.append(normalised_pair(p[9 + j], t - i))
        cell = cell * count + i
    (x0, x1), (y0, y1), (z0, z1) = pairs
    w = np.array(
        [
            x0 * y0 * z0,
            x0 * y0 * z1,
            x0 * y1 * z0,
            x0 * y1 * z1,
            x1 * y0 * z0,
            x1 * y0 * z1,
            x1 * y1 * z0,
            x1 * y1 * z1,
        ]
    )
    return cell, w, clamped


def snac_law(
    params: np.ndarray,
    cells: np.ndarray,
    x: np.ndarray,
    x_d: np.ndarray,
    J: np.ndarray | None,
    R: np.ndarray | None,
    inverse: bool,
) -> tuple[np.ndarray, bool]:
    """Dtheta = R^-1 J^T lambda_hat(x_c, K e), eq. (13) (see :class:`Kernel`), for a task of any dimension."""
    lam, clamped = costate(params, cells, x, x_d - x)
    if J is None and R is None:
        return lam, clamped
    return ((lam @ J) * R if inverse else (lam @ J) / R), clamped


def joint_limit_gradient(table: np.ndarray, q: np.ndarray) -> np.ndarray:
    """dH/dtheta of Zghal's criterion (eq. 14), joints at or past a limit taken just inside.

    ``table`` rows: lower, upper, (upper - lower)^2 / 4, upper + lower, and
    the inner lower and upper bounds (``JointLimitCost.kernel_table``).
    """
    q = np.clip(q, table[4], table[5])
    product = (table[1] - q) * (q - table[0])
    return table[2] * (2.0 * q - table[3]) / product**2


def joint_limit_weights(
    table: np.ndarray, q: np.ndarray, previous: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """R(theta) of eq. (16) and the |dH/dtheta| the next step compares against."""
    magnitude = np.abs(joint_limit_gradient(table, q))
    if previous is None:
        previous = np.full(np.shape(q), np.nan)
    # "not shrinking" is true for NaN, so the first step penalises every joint.
    growing = ~(magnitude < previous)
    return np.where(growing, 1.0 + magnitude, 1.0), magnitude


def joint_limit_direction_weights(table: np.ndarray, q: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """R(theta) of the direction rule: 1 + |dH/dtheta_i| where the step raises H, else 1.

    A joint is penalised when its step ``direction`` (the unweighted step
    J^T lambda_hat; R > 0 never flips its sign) moves it toward its nearer
    limit, i.e. when direction_i * dH/dtheta_i > 0.
    """
    gradient = joint_limit_gradient(table, q)
    return np.where(direction * gradient > 0.0, 1.0 + np.abs(gradient), 1.0)


def clip_step(bounds: np.ndarray, fraction: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """``dq`` itself if every joint stays within ``fraction`` of its way to a bound, else a clipped copy."""
    low = np.minimum(fraction * (bounds[0] - q), 0.0)
    high = np.maximum(fraction * (bounds[1] - q), 0.0)
    if np.all((dq >= low) & (dq <= high)):
        return dq
    return np.clip(dq, low, high)


def nullspace_step(
    x: np.ndarray,
    x_d: np.ndarray,
    gain: float,
    J: np.ndarray,
    table: np.ndarray,
    q: np.ndarray,
    k0: float,
    max_self_motion: float,
    rcond: float,
    cholesky: bool,
) -> np.ndarray:
    """Liegeois' projection: z = -k0 dH/dtheta (saturated), dtheta = z + J^+ (v - J z), v = gain (x_d - x).

    The self-motion is scaled down as a whole so that no joint moves more
    than ``max_self_motion``; ``table`` is ``JointLimitCost.kernel_table``.
    """
    z = -k0 * joint_limit_gradient(table, q)
    largest = float(np.max(np.abs(z)))
    if not largest <= max_self_motion:
        z = z * (max_self_motion / largest)
    return z + task_solve(J, gain * (x_d - x) - J @ z, None, 0.0, rcond, cholesky)


def overshoot_guard(x: np.ndarray, x_d: np.ndarray, J: np.ndarray, dq: np.ndarray) -> np.ndarray | None:
    """``dq``, ``dq`` scaled to the minimiser of the linearised error ``|x_d - x - J a dq|``, or ``None``.

    With m = J dq and e = x_d - x, the minimiser is a = e.m / m.m; the step is
    shortened (a copy returned) when 0 < a < 1 and returned as it is when
    a >= 1. ``None`` says the step does not reduce the linearised error at all
    (e.m <= 0): no length of it helps, the caller picks another direction.
    """
    moved = J @ dq
    along = float((x_d - x) @ moved)
    length_sq = float(moved @ moved)
    if not along > 0.0:
        return None
    if along < length_sq:
        return dq * (along / length_sq)
    return dq


KERNEL = Kernel(
    "numpy",
    snac_law,
    joint_limit_gradient,
    joint_limit_weights,
    clip_step,
    task_step,
    nullspace_step,
    check_vector,
    overshoot_guard,
    check_pose,
    log3,
    pose_inputs,
    pose_inputs_batch,
    pose_inputs_from_data,
    costate_batch,
    update_batch,
    rpc_law,
)

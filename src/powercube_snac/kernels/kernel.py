"""The interface of a hot-path backend: functions of plain arrays."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: ``snac_law(params, cells, x, x_d, J, R, inverse) -> (dtheta, clamped)``.
SnacLaw = Callable[
    [np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None, bool],
    tuple[np.ndarray, bool],
]


@dataclass(frozen=True)
class Kernel:
    """One backend of the per-step work: the SNAC law and the shared joint-limit helpers.

    Every backend computes the same numbers (to rounding) from the same
    arrays; the arrays come from the objects that own them
    (``FuzzyCritic.kernel_inputs``, ``JointLimitCost.kernel_table``,
    ``LimitSafeguard.bounds``), so a backend holds no state.

    Attributes:
        name: Registry name (``"numpy"``, ``"compiled"``).
        snac_law: ``(params, cells, x, x_d, J, R, inverse) -> (dtheta, clamped)``:
            lambda_hat of eq. (12) at the tip position ``x`` for the error
            ``x_d - x``, then dtheta = J^T lambda_hat / R (eq. 13), or
            ``J^T lambda_hat * R`` if ``inverse`` (``R`` then holds R^-1, for a
            constant R inverted once); with ``J`` and ``R`` both ``None`` it
            returns ``(lambda_hat, clamped)``. ``clamped`` says whether ``x``
            was outside the critic's box.
        joint_limit_gradient: ``(table, q) -> dH/dtheta`` of eq. (14).
        joint_limit_weights: ``(table, q, previous) -> (R, |dH/dtheta|)``, the
            growth rule of eq. (16); ``previous`` is ``None`` or NaN at the first step.
        clip_step: ``(bounds, fraction, q, dq) -> dq`` or a clipped copy
            (the :class:`powercube_snac.controller.LimitSafeguard`).
        task_step: ``(x, x_d, gain, J, weights, damping_sq, rcond, cholesky)
            -> dtheta``, ``D J^T (J D J^T + damping_sq I)^+ v`` for
            ``v = gain (x_d - x)`` and ``D = diag(1 / weights)`` (``None``:
            identity): the minimum-norm, damped least-squares and weighted
            least-norm laws. ``cholesky`` (always when
            damped) solves the normal equations by Cholesky, else the SVD rule
            (singular values ``<= rcond * sigma_max`` dropped) applies; a
            failed Cholesky falls back to it.
        nullspace_step: ``(x, x_d, gain, J, table, q, k0, max_self_motion,
            rcond, cholesky) -> dtheta``, Liegeois' ``z + J^+ (v - J z)`` for
            ``v = gain (x_d - x)``, with the self-motion
            ``z = -k0 dH/dtheta`` scaled to at most ``max_self_motion`` per joint.
        check_vector: ``(value, size) -> value`` if it is a float64 vector of
            that length with finite entries, else ``None`` (the fast path of
            ``Controller.step``'s input checks).
        overshoot_guard: ``(x, x_d, J, dq) -> dq``, a copy scaled to the
            minimiser of the linearised error (the SNAC's overshoot guard), or
            ``None`` where ``dq`` does not reduce the linearised error at all.
    """

    name: str
    snac_law: SnacLaw
    joint_limit_gradient: Callable[[np.ndarray, np.ndarray], np.ndarray]
    joint_limit_weights: Callable[[np.ndarray, np.ndarray, np.ndarray | None], tuple[np.ndarray, np.ndarray]]
    clip_step: Callable[[np.ndarray, float, np.ndarray, np.ndarray], np.ndarray]
    task_step: Callable[
        [np.ndarray, np.ndarray, float, np.ndarray, np.ndarray | None, float, float, bool], np.ndarray
    ]
    nullspace_step: Callable[
        [np.ndarray, np.ndarray, float, np.ndarray, np.ndarray, np.ndarray, float, float, float, bool],
        np.ndarray,
    ]
    check_vector: Callable[[object, int], np.ndarray | None]
    overshoot_guard: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray | None]

"""The interface of a hot-path backend: four functions of plain arrays."""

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
    """

    name: str
    snac_law: SnacLaw
    joint_limit_gradient: Callable[[np.ndarray, np.ndarray], np.ndarray]
    joint_limit_weights: Callable[[np.ndarray, np.ndarray, np.ndarray | None], tuple[np.ndarray, np.ndarray]]
    clip_step: Callable[[np.ndarray, float, np.ndarray, np.ndarray], np.ndarray]

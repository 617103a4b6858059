"""Training's batched critic work in numpy: the twins of ``_snac_batch.c``.

:func:`costate_batch` is ``FuzzyCritic.firing`` followed by
``FuzzyCritic.costate_from_firing``, :func:`update_batch` is
``FuzzyCritic.update``, written against plain arrays (the critic's
``kernel_inputs()[0]`` and ``flat_weights``) with the same numpy expressions,
so that training keeps its numbers on the numpy tier. The compiled twins
follow numpy's order of operations (``_snac_batch.c`` says how) and agree to
rounding (``tests/test_kernel_batch.py``).
"""

from __future__ import annotations

import numpy as np

#: Corner offsets of the 8 firing rules, in the order memberships are laid out
#: (``powercube_snac.critic.CORNERS``).
RULE_CORNERS = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])


def costate_batch(
    params: np.ndarray,
    weights: np.ndarray,
    X: np.ndarray,
    E: np.ndarray,
    gain: float,
    zones: np.ndarray,
    memberships: np.ndarray,
    clamped: np.ndarray,
    lam: np.ndarray,
) -> None:
    """The rules firing at the tip positions ``X[:, :3]`` and lambda_hat of eq. (12), into given arrays.

    Args:
        params: ``[lower, 1 / spacing, cells per axis, exponent]`` (``FuzzyCritic.kernel_inputs()[0]``).
        weights: The zone weights W_i, ``(zones, m, m)`` (``FuzzyCritic.flat_weights``).
        X: Task values, ``(B, >= 3)``, the tip position first [m].
        E: Errors e(k), ``(B, m)``.
        gain: K; the critic input is ``K e``.
        zones: Output, ``(B, 8)`` int64: the firing zones (``Firing.zones``).
        memberships: Output, ``(B, 8)``: their normalised memberships (``Firing.weights``).
        clamped: Output, ``(B,)`` bool: whether the tip was outside the box.
        lam: Output, ``(B, m)``: lambda_hat(k+1).
    """
    lower, inv_spacing, top, exponent = params[:3], params[3:6], params[6:9], params[9:12]
    grid = top.astype(np.int64) + 1
    scaled = (X[:, :3] - lower) * inv_spacing
    clamped[:] = np.any((scaled < 0.0) | (scaled > top), axis=-1)
    scaled = np.clip(scaled, 0.0, top)
    cell = np.minimum(scaled.astype(np.int64), grid - 2)
    offset = scaled - cell
    near = np.exp(-exponent * offset**2)
    far = np.exp(-exponent * (1.0 - offset) ** 2)
    both = near + far
    per_axis = np.stack([near / both, far / both], axis=-1)  # (B, 3, 2)
    memberships[:] = (
        per_axis[:, 0, :, None, None] * per_axis[:, 1, None, :, None] * per_axis[:, 2, None, None, :]
    ).reshape(-1, 8)
    strides = np.array([grid[1] * grid[2], grid[2], 1])
    zones[:] = (cell @ strides)[:, None] + RULE_CORNERS @ strides
    combined = np.einsum("...r,...rij->...ij", memberships, weights[zones])
    lam[:] = np.einsum("...ij,...j->...i", combined, gain * E)


def update_batch(
    weights: np.ndarray,
    zones: np.ndarray,
    memberships: np.ndarray,
    E: np.ndarray,
    residual: np.ndarray,
    step: np.ndarray,
    gain: float,
) -> None:
    """The critic's gradient step in place: ``W_z += sum w_br (step_b residual_b) (K e_b)^T`` per zone.

    Args:
        weights: The zone weights ``(zones, m, m)``, C-contiguous, updated in place.
        zones: The firing zones, ``(B, 8)``.
        memberships: Their memberships, ``(B, 8)``.
        E: Errors e(k), ``(B, m)``.
        residual: lambda_d(k+1) - lambda_hat(k+1), ``(B, m)``.
        step: Step size per sample, ``(B,)``.
        gain: K.

    Raises:
        ValueError: ``weights`` is not C-contiguous (an update would land in a copy).
    """
    if not weights.flags.c_contiguous:
        raise ValueError("weights must be C-contiguous: the update is written into them")
    size = weights.shape[-1] * weights.shape[-1]
    products = (step[:, None, None] * residual[:, :, None]) * (gain * E)[:, None, :]
    gradient = memberships[:, :, None] * products.reshape(-1, 1, size)  # (B, 8, m * m)
    flat = weights.reshape(-1, size)
    index = zones.ravel()
    touched = np.flatnonzero(np.bincount(index, minlength=len(flat)))
    for c in range(size):
        sums = np.bincount(index, weights=gradient[:, :, c].ravel(), minlength=len(flat))
        flat[touched, c] += sums[touched]

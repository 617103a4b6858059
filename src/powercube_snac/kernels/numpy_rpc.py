"""The rpc critic's step law in numpy (``RpcCritic``, issue 22): the reference of the compiled ``rpc_law``.

The law is a Chebyshev polynomial in M = J R^-1 J^T, its coefficients blended
over two Gaussian zones of the error's Rayleigh quotient (the module docstring
of :mod:`powercube_snac.critic_rpc` derives it); a joint at its hardware limit
whose step points past it is blocked (its R^-1 set to 0) and the law evaluated
again. ``params`` holds the critic's numbers the law reads
(:func:`rpc_params`), ``coefficients`` its ``(zones, degree + 1)`` array.
"""

from __future__ import annotations

import math

import numpy as np

#: Entries of ``params``: the first centre, the spacing, the last zone's index, the exponent, 4 / s.
P_START, P_SPACING, P_LAST, P_EXPONENT, P_FOUR_OVER_SCALE, P_SIZE = range(6)


def rpc_params(centres: np.ndarray, scale: float, exponent: float) -> np.ndarray:
    """The law's ``params``: ``[centres[0], spacing, zones - 1, exponent, 4 / scale]``."""
    return np.array(
        [float(centres[0]), float(centres[1] - centres[0]), float(len(centres) - 1), exponent, 4.0 / scale]
    )


def zone_blend(params: np.ndarray, coefficients: np.ndarray, rho: float) -> np.ndarray:
    """``sum_j psi_j(log10 rho) c_j`` over the two firing zones (outside the centres, the nearest pair)."""
    start, spacing, last, exponent = params[:4].tolist()
    t = (math.log10(rho) - start) / spacing if rho > 0.0 else 0.0
    t = min(max(t, 0.0), last)
    i = min(int(t), int(last) - 1)
    u = t - i
    near, far = math.exp(-exponent * u * u), math.exp(-exponent * (1.0 - u) ** 2)
    total = near + far
    blended: np.ndarray = (near * coefficients[i] + far * coefficients[i + 1]) / total
    return blended


def rpc_costate(params: np.ndarray, coefficients: np.ndarray, M: np.ndarray, e: np.ndarray) -> np.ndarray:
    """lambda_hat = p(M) e, p blended at the Rayleigh quotient of ``e`` (Clenshaw in 2 M / s - I)."""
    ee = float(e @ e)
    rho = float(e @ (M @ e)) / ee if ee > 0.0 else 1.0
    c = zone_blend(params, coefficients, rho)
    # Clenshaw in X = 2 M / s - I: b_k = c_k e + 2 X b_{k+1} - b_{k+2}; lambda = c_0 e + X b_1 - b_2.
    X2 = M * params[P_FOUR_OVER_SCALE]
    X2.flat[:: len(e) + 1] -= 2.0
    terms = np.multiply.outer(c, e)
    b1, b2 = terms[-1], np.zeros_like(e)
    for k in range(len(c) - 2, 0, -1):
        b1, b2 = X2 @ b1 - b2 + terms[k], b1
    lam: np.ndarray = terms[0] + 0.5 * (X2 @ b1) - b2
    return lam


def rpc_step(
    params: np.ndarray, coefficients: np.ndarray, J: np.ndarray, inverse_R: np.ndarray, e: np.ndarray
) -> np.ndarray:
    """Dtheta = R^-1 J^T lambda_hat (eq. 13) for the task Jacobian ``J``, R^-1 ``(nq,)`` and error ``e``."""
    JR = J * inverse_R
    dq: np.ndarray = rpc_costate(params, coefficients, JR @ J.T, e) @ JR
    return dq


def rpc_law(
    params: np.ndarray,
    coefficients: np.ndarray,
    bounds: np.ndarray,
    q: np.ndarray,
    x: np.ndarray,
    x_d: np.ndarray,
    J: np.ndarray,
    R: np.ndarray,
    inverse: bool,
) -> tuple[np.ndarray, bool]:
    """``(dtheta, False)``: the rpc SNAC step, :func:`rpc_step`, then again without the blocked joints.

    ``bounds`` is ``[lower + tolerance; upper - tolerance]`` ``(2, nq)``: a joint
    at or past one whose step points further out is blocked. ``R`` holds R(theta),
    or R^-1 when ``inverse``. The ``False`` is the step law's ``clamped`` (the
    critic has no box to leave), so that the law is a ``StepLaw`` as it is.
    """
    inverse_R = R if inverse else 1.0 / R
    e = x_d - x
    dq = rpc_step(params, coefficients, J, inverse_R, e)
    blocked = ((q >= bounds[1]) & (dq > 0.0)) | ((q <= bounds[0]) & (dq < 0.0))
    if blocked.any():
        dq = rpc_step(params, coefficients, J, np.where(blocked, 0.0, inverse_R), e)
    return dq, False

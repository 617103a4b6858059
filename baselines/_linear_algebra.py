"""Pseudoinverse solves shared by the pseudoinverse-based baselines."""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

_gesdd = lapack.dgesdd
_gesvd = lapack.dgesvd


def pinv_solve(J: np.ndarray, v: np.ndarray, rcond: float = 1e-10) -> np.ndarray:
    """J^+ v by the SVD (Moore-Penrose, the paper's reference [29]).

    LAPACK's divide-and-conquer SVD is called directly on J^T, which Pinocchio's
    row-major J hands over without a copy; singular values below
    ``rcond * sigma_max`` are dropped, as ``numpy.linalg.pinv`` does.

    Args:
        J: Matrix of shape ``(m, n)``, ``m <= n``.
        v: Vector of shape ``(m,)``.
        rcond: Relative cutoff of small singular values.

    Returns:
        J^+ v, shape ``(n,)``.
    """
    U, s, Vt, info = _gesdd(J.T, compute_uv=1, full_matrices=0)
    if info != 0:  # no convergence of divide and conquer: the slower QR-iteration driver
        U, s, Vt, info = _gesvd(J.T, compute_uv=1, full_matrices=0)
    if s[-1] > rcond * s[0]:
        return U @ ((Vt @ v) / s)
    inverse = np.where(s > rcond * s[0], 1.0 / np.where(s > 0.0, s, 1.0), 0.0)
    return U @ ((Vt @ v) * inverse)

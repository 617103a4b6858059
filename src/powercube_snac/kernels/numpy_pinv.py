"""The baselines' solves in the numpy tier: the twins of ``task_step`` and ``check_vector`` in ``_snac.c``.

Here the solves are LAPACK's, through scipy: the SVD pseudoinverse is
``dgesdd`` (the numpy tier's SVD), the normal equations ``dposv`` (Cholesky).
The compiled twins use their own m x m Cholesky and a one-sided Jacobi SVD of
the m x N Jacobian (m <= 6); both agree to rounding times the conditioning and
drop the same singular values (``tests/test_kernel_laws.py``,
``tests/test_kernel_laws_pose.py``). These numpy solves take a task Jacobian of
any row count m <= n (3 for the position task, 6 for the pose task).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

_gesdd = lapack.dgesdd
_gesvd = lapack.dgesvd
_posv = lapack.dposv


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


def _damped_svd_solve(J: np.ndarray, v: np.ndarray, damping_sq: float) -> np.ndarray:
    """J^T (J J^T + d^2 I)^-1 v by the SVD: each singular value sigma filtered to sigma / (sigma^2 + d^2)."""
    U, s, Vt, info = _gesdd(J.T, compute_uv=1, full_matrices=0)
    if info != 0:
        U, s, Vt, info = _gesvd(J.T, compute_uv=1, full_matrices=0)
    return U @ ((Vt @ v) * (s / (s * s + damping_sq)))


def task_step(
    x: np.ndarray,
    x_d: np.ndarray,
    gain: float,
    J: np.ndarray,
    weights: np.ndarray | None,
    damping_sq: float,
    rcond: float,
    cholesky: bool,
) -> np.ndarray:
    """Dtheta = D J^T (J D J^T + d^2 I)^+ v for v = gain (x_d - x), D = diag(1 / weights).

    ``weights=None`` means D = I. The minimum-norm (``damping_sq = 0``),
    damped least-squares and weighted least-norm laws. With ``cholesky``
    (always when damped) the normal equations are solved by Cholesky; where
    they are not numerically positive definite, the SVD answers instead.
    ``x``, ``x_d`` and the rows of ``J`` may have any length m <= n (the task's).
    """
    return task_solve(J, gain * (x_d - x), weights, damping_sq, rcond, cholesky)


def task_solve(
    J: np.ndarray, v: np.ndarray, weights: np.ndarray | None, damping_sq: float, rcond: float, cholesky: bool
) -> np.ndarray:
    """:func:`task_step` for a given task step ``v``."""
    if cholesky or damping_sq:
        JD = J if weights is None else J / weights
        A = JD @ J.T
        if damping_sq:  # d^2 on the diagonal of the fresh m x m product, in place
            A.flat[:: A.shape[0] + 1] += damping_sq
        _, y, info = _posv(A, v)
        if info == 0:
            return y @ J if weights is None else (y @ J) / weights
    if weights is None:
        return _damped_svd_solve(J, v, damping_sq) if damping_sq else pinv_solve(J, v, rcond)
    scale = 1.0 / np.sqrt(weights)
    Js = J * scale
    return scale * (_damped_svd_solve(Js, v, damping_sq) if damping_sq else pinv_solve(Js, v, rcond))


def check_vector(value: object, size: int) -> np.ndarray | None:
    """``value`` if it is a float64 array of shape ``(size,)`` with a finite dot product, else ``None``.

    The test of ``validation.as_vector``, without conversion: ``None`` sends
    the caller to the validator, which converts or says what is wrong.
    """
    if (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and value.shape == (size,)
        and math.isfinite(float(value @ value))
    ):
        return value
    return None

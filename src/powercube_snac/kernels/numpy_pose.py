"""The pose task's per-step work after Pinocchio's pass, in numpy: the twins of ``_snac_pose.c``.

These are the reference the compiled kernel matches, and they compute what
``PoseTask.check_target`` and ``PoseTask.kinematics`` compute today (the same
numpy expressions and Pinocchio's own ``log3``), so that the pose tables keep
their numbers on the numpy tier. The compiled twins implement Pinocchio's
``log3`` formulas and numpy's rounding of the 3 x 3 products; they agree to
rounding (``tests/test_kernel_pose.py``).

Arrays are float64; ``placement`` and ``target`` are 4 x 4 homogeneous
transforms (Pinocchio's ``SE3.homogeneous``, a plain array), ``J`` the 6 x nq
world-aligned Jacobian (linear rows, then angular) that the calls scale in
place, ``x`` and ``x_d`` preallocated buffers.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

#: Largest translation [m] per axis a pose target may have (its products must not overflow).
TRANSLATION_LIMIT = 1e150


def check_tolerance(tolerance: float) -> float:
    """``tolerance`` as a float, if it is finite and not negative (as the compiled twin requires)."""
    value = float(tolerance)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError("tolerance must be a finite number >= 0")
    return value


def check_pose(value: object, tolerance: float) -> np.ndarray | None:
    """``value`` if it is a float64 (4, 4) rigid transform within ``tolerance``, else ``None``.

    Accepted: an aligned, native-order ``numpy.ndarray`` (not a subclass) of
    dtype float64 and shape (4, 4), any strides, with finite entries, a
    translation of at most 1e150 m per axis, the last row exactly
    ``[0, 0, 0, 1]``, and a rotation block R with ``max |R^T R - I|`` and
    ``|det R - 1|`` at most ``tolerance``. Such an array is returned as it is
    (no copy); for it, the answer is ``PoseTask.check_target``'s (the same
    expressions). Anything else (an SE3, a list, complex or integer entries, a
    ragged sequence) gives ``None`` without being converted: the caller's
    validator then converts it or says what is wrong.
    """
    tolerance = check_tolerance(tolerance)
    if not (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and value.shape == (4, 4)
        and value.flags.aligned
    ):
        return None
    if not np.isfinite(value).all() or np.abs(value[:3, 3]).max() > TRANSLATION_LIMIT:
        return None
    if not np.array_equal(value[3], [0.0, 0.0, 0.0, 1.0]):
        return None
    rotation = value[:3, :3]
    drift = float(np.abs(rotation.T @ rotation - np.eye(3)).max())
    if drift > tolerance or abs(float(np.linalg.det(rotation)) - 1.0) > tolerance:
        return None
    return value


def log3(rotation: np.ndarray) -> np.ndarray:
    """The rotation vector of the 3 x 3 ``rotation``: Pinocchio's ``log3`` itself."""
    return np.asarray(pin.log3(rotation))


def pose_inputs(
    placement: np.ndarray, J: np.ndarray, target: np.ndarray, length: float, x: np.ndarray, x_d: np.ndarray
) -> None:
    """The pose task's ``(x, J, x_d)`` in place (``PoseTask.kinematics``'s arithmetic).

    Args:
        placement: The tool's 4 x 4 placement in the world.
        J: Its 6 x nq world-aligned Jacobian; the angular rows are scaled by
            ``length`` in place, giving ``[J_v; l J_w]``.
        target: The checked 4 x 4 target (:func:`check_pose`).
        length: The task's characteristic length l [m].
        x: Output ``[p, 0, 0, 0]``, shape ``(6,)``.
        x_d: Output ``[p_d, l log3(R_d R^T)]``, shape ``(6,)`` (another array than ``x``).
    """
    x[:3] = placement[:3, 3]
    x[3:] = 0.0
    x_d[:3] = target[:3, 3]
    x_d[3:] = length * pin.log3(target[:3, :3] @ placement[:3, :3].T)
    J[3:] *= length


def pose_inputs_batch(
    placements: np.ndarray, J: np.ndarray, goals: np.ndarray, length: float, X: np.ndarray, X_d: np.ndarray
) -> None:
    """:func:`pose_inputs` for n rows (the training space's arithmetic: one batched product, log3 per row).

    Args:
        placements: The tool placements, ``(n, 4, 4)``.
        J: Their Jacobians ``(n, 6, nq)``, angular rows scaled in place.
        goals: The targets, ``(n, 4, 4)``.
        length: The task's characteristic length l [m].
        X: Output ``(n, 6)``.
        X_d: Output ``(n, 6)``.
    """
    X[:, :3] = placements[:, :3, 3]
    X[:, 3:] = 0.0
    J[:, 3:] *= length
    X_d[:, :3] = goals[:, :3, 3]
    relative = goals[:, :3, :3] @ placements[:, :3, :3].transpose(0, 2, 1)
    rotation_vector = pin.log3
    for i, rotation in enumerate(relative):
        X_d[i, 3:] = rotation_vector(rotation)
    X_d[:, 3:] *= length


def pose_inputs_from_data(
    joint_jacobians: np.ndarray,
    rotation: np.ndarray,
    translation: np.ndarray,
    columns: np.ndarray,
    target: np.ndarray,
    length: float,
    J: np.ndarray,
    x: np.ndarray,
    x_d: np.ndarray,
    row: int | None,
) -> None:
    """:func:`pose_inputs` from Pinocchio's Data itself, without copying anything out of it first.

    Args:
        joint_jacobians: ``data.J`` after ``pin.computeJointJacobians``: the
            joints' world-frame Jacobians, ``(6, nv)``.
        rotation: The view ``data.oMf[frame].rotation`` after ``pin.updateFramePlacement``.
        translation: The view ``data.oMf[frame].translation``.
        columns: The velocity columns of the joints that move the frame (int64).
        target: The checked 4 x 4 target; ``(n, 4, 4)`` goals with ``row``.
        length: The task's characteristic length l [m].
        J: Output ``(6, nv)`` (``(n, 6, nv)`` with ``row``): Pinocchio's
            ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` formed as it forms it,
            ``J_v - p x J_w`` on ``columns`` and 0 elsewhere, its angular rows times l.
        x: Output ``(6,)`` (``(n, 6)`` with ``row``).
        x_d: Output, as ``x``.
        row: ``None``, or the row of the batch arrays to write (training).
    """
    if row is not None:
        target, J, x, x_d = target[row], J[row], x[row], x_d[row]
    angular = joint_jacobians[3:, columns]
    J[:] = 0.0
    J[:3, columns] = joint_jacobians[:3, columns] - np.cross(translation, angular, axisb=0, axisc=0)
    J[3:, columns] = angular * length
    x[:3] = translation
    x[3:] = 0.0
    x_d[:3] = target[:3, 3]
    x_d[3:] = length * pin.log3(target[:3, :3] @ rotation.T)

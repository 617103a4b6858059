"""The interface of a hot-path backend: functions of plain arrays.

Every function checks nothing it need not: the arrays come from the objects
that own them, already validated, and the compiled twins check only what
would otherwise read or write out of bounds (shapes, dtypes, writable outputs).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: ``snac_law(params, cells, x, x_d, J, R, inverse) -> (dtheta, clamped)``.
SnacLaw = Callable[
    [np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None, bool],
    tuple[np.ndarray, bool],
]
#: ``pose_inputs(placement, J, target, length, x, x_d) -> None`` (and the batch, with a leading n).
PoseInputs = Callable[[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray, np.ndarray], None]
#: ``pose_inputs_from_data(joint_jacobians, rotation, translation, columns, target, length, J, x, x_d, row)``.
PoseInputsFromData = Callable[
    [
        np.ndarray,
        np.ndarray,
        np.ndarray,
        np.ndarray,
        np.ndarray,
        float,
        np.ndarray,
        np.ndarray,
        np.ndarray,
        int | None,
    ],
    None,
]
#: ``costate_batch(params, weights, X, E, gain, zones, memberships, clamped, lam) -> None``.
CostateBatch = Callable[
    [np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    None,
]
#: ``rpc_law(params, coefficients, bounds, q, x, x_d, J, R, inverse) -> (dtheta, False)``.
RpcLaw = Callable[
    [np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool],
    tuple[np.ndarray, bool],
]
#: ``update_batch(weights, zones, memberships, E, residual, step, gain) -> None``.
UpdateBatch = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float], None]


@dataclass(frozen=True)
class Kernel:
    """One backend of the per-step work: the controllers' laws, the task inputs, training's batches.

    Every backend computes the same numbers (to rounding) from the same
    arrays and makes the same decisions; the arrays come from the objects that
    own them (``FuzzyCritic.kernel_inputs``, ``JointLimitCost.kernel_table``,
    ``LimitSafeguard.bounds``), so a backend holds no state. The laws take a
    task of dimension m (the length of ``x``; 3 for the tip position, 6 for
    the pose, at most 6 in the compiled kernel) and an m x nq Jacobian.
    Outputs named as arguments (``x``, ``x_d``, ``J``, ``zones``, ...) are
    float64 (int64, bool) arrays the call writes into: nothing is allocated
    for them, and they must be distinct, writable arrays.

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
        check_pose: ``(value, tolerance) -> value`` if it is a float64
            ``(4, 4)`` array (any strides) with finite entries, a translation of
            at most 1e150 m per axis, the last row exactly ``[0, 0, 0, 1]`` and
            a rotation block R with ``max |R^T R - I|`` and ``|det R - 1|`` at
            most ``tolerance`` (``tasks.ROTATION_TOLERANCE``); else ``None``, and
            the caller's validator converts it (an SE3, a list) or says what is
            wrong. Nothing is copied; the numpy twin decides as
            ``PoseTask.check_target`` does, the compiled one alike except within
            a few ulps of the tolerance (its det R is a cofactor expansion).
        log3: ``(rotation) -> w``, the rotation vector of a 3 x 3 rotation:
            Pinocchio's ``log3`` (the compiled twin implements its formulas,
            branches near 0 and pi included, and agrees to about an ulp).
        pose_inputs: ``(placement, J, target, length, x, x_d) -> None``, the
            pose task's inputs after one Pinocchio pass, in place: from the
            tool's 4 x 4 placement (``SE3.homogeneous``) and the checked 4 x 4
            target, ``x = [p, 0, 0, 0]`` and ``x_d = [p_d, l log3(R_d R^T)]``
            into the ``(6,)`` buffers, and the angular rows of the 6 x nq
            world-aligned ``J`` scaled by ``l`` (``J = [J_v; l J_w]``).
        pose_inputs_batch: ``(placements, J, goals, length, X, X_d) -> None``,
            :attr:`pose_inputs` for ``(n, 4, 4)`` placements and goals,
            ``(n, 6, nq)`` Jacobians and ``(n, 6)`` outputs (training).
        pose_inputs_from_data: ``(joint_jacobians, rotation, translation,
            columns, target, length, J, x, x_d, row) -> None``: :attr:`pose_inputs`
            read from views of Pinocchio's Data, nothing copied out of it:
            ``data.J`` after ``computeJointJacobians``, ``data.oMf[frame]``'s
            rotation and translation after ``updateFramePlacement``, and the
            velocity ``columns`` of the joints moving the frame. The 6 x nv
            world-aligned frame Jacobian is formed here as Pinocchio's
            ``getFrameJacobian`` forms it (bit for bit) into the buffer ``J``.
            ``row=None``: one step; an int: that row of training's batch arrays.
        costate_batch: ``(params, weights, X, E, gain, zones, memberships,
            clamped, lam) -> None``: ``FuzzyCritic.firing`` at the tip
            positions ``X[:, :3]`` (``zones`` and ``memberships`` ``(B, 8)``,
            ``clamped`` ``(B,)``) and lambda_hat of eq. (12) for the errors
            ``E`` ``(B, m)`` into ``lam`` ``(B, m)``; ``weights`` is the critic's
            ``flat_weights`` ``(zones, m, m)``, ``gain`` its K.
        update_batch: ``(weights, zones, memberships, E, residual, step, gain)
            -> None``: ``FuzzyCritic.update`` in place on the C-contiguous
            ``weights`` ``(zones, m, m)``.
        rpc_law: ``(params, coefficients, bounds, q, x, x_d, J, R, inverse)
            -> (dtheta, False)``: the rpc critic's SNAC step (``RpcCritic.snac_law``,
            :mod:`.numpy_rpc`): lambda_hat = p(M) e for M = J R^-1 J^T, the
            Chebyshev polynomial p (Clenshaw in 2 M / s - I) blended from the
            ``coefficients`` ``(zones, degree + 1)`` at the Rayleigh quotient of
            e = x_d - x, dtheta = R^-1 J^T lambda_hat; a joint at or past
            ``bounds`` ``(2, nq)`` (lower, upper) whose step points further out
            has its R^-1 set to 0 and the step is evaluated again. ``R`` holds
            R(theta), or R^-1 when ``inverse``; ``params`` is ``rpc_params``'s.
            The ``False`` (nothing clamped) makes it a step law as it is.
        overshoot_guard: ``(x, x_d, J, dq) -> dq``, a copy scaled to the
            minimiser of the linearised error (the SNAC's overshoot guard), or
            ``None`` where ``dq`` does not reduce the linearised error at all.
        max_task_dim: The largest task dimension m the laws solve (the compiled
            kernel's 6), ``None`` for any: a controller of a larger task runs in
            another kernel (``Controller``).
        reads_data: Whether ``pose_inputs_from_data`` is the cheap way to the
            pose inputs (the compiled kernel: one call reading Pinocchio's Data
            in place). ``False`` (numpy): callers copy the frame Jacobian and
            placement out of Pinocchio and call ``pose_inputs`` (or
            ``pose_inputs_batch`` for a batch), whose arithmetic is vectorised;
            the numbers are the same either way (``Robot.pose_pass``).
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
    check_pose: Callable[[object, float], np.ndarray | None]
    log3: Callable[[np.ndarray], np.ndarray]
    pose_inputs: PoseInputs
    pose_inputs_batch: PoseInputs
    pose_inputs_from_data: PoseInputsFromData
    costate_batch: CostateBatch
    update_batch: UpdateBatch
    rpc_law: RpcLaw
    max_task_dim: int | None = None
    reads_data: bool = False

    def solves(self, dim: int) -> bool:
        """Whether the laws take a task of dimension ``dim``."""
        return self.max_task_dim is None or dim <= self.max_task_dim

"""One thread's Pinocchio pass of the tool pose, written into buffers it owns (the pose step's hot path).

A :class:`PosePass` holds a Pinocchio ``Data`` of its own, the views of it that
``Kernel.pose_inputs_from_data`` reads (:mod:`powercube_snac.kernels.data_views`)
and the buffers the pose task's inputs ``(x, J, x_d)`` are written into:
one ``computeJointJacobians`` and one ``updateFramePlacement``, then one kernel
call, and nothing is copied out of Pinocchio or allocated (with a kernel
that ``reads_data``; the numpy kernel's vectorised arithmetic is cheaper on
copies: ``getFrameJacobian``, ``SE3.homogeneous``, then ``Kernel.pose_inputs``).
``Robot.pose_pass()`` gives each thread its own, made on the thread's first call, so a robot shared
by threads never mixes two configurations' numbers.

The numbers are those of ``Robot.pose_kinematics`` bit for bit (the kernel
forms the frame Jacobian as ``getFrameJacobian`` does; tested). Where the
Pinocchio bindings hand out copies instead of views (``data_views`` is
``None``), the calls go through those copies too.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..kernels import Kernel
from ..kernels.data_views import data_views

_WORLD = pin.LOCAL_WORLD_ALIGNED


class PosePass:
    """A thread's pose pass of one robot (module docstring).

    Attributes:
        model: The robot's Pinocchio model.
        frame: The tool frame's index in it.
        data: The pass's own Pinocchio Data.
        views: The views of ``data`` the kernel reads, or ``None`` (bindings that copy).
        J: The step's Jacobian buffer ``(6, nv)``: ``[J_v; l J_w]`` after :meth:`inputs`.
        x: The step's task value buffer ``(6,)``.
        x_d: The step's target value buffer ``(6,)``.
    """

    def __init__(self, model: pin.Model, frame: int) -> None:
        """A fresh Data of ``model``, its views for frame ``frame`` (checked once) and the buffers."""
        self.model, self.frame = model, frame
        self.views = data_views(model, frame)
        self.data = model.createData() if self.views is None else self.views.data
        self.J, self.x, self.x_d = np.zeros((6, model.nv)), np.zeros(6), np.zeros(6)

    def inputs(
        self, q: np.ndarray, target: np.ndarray, length: float, kernel: Kernel
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pose inputs ``(x, J, x_d)`` at the checked ``q`` for the checked 4 x 4 ``target``.

        The returned arrays are this pass's buffers: the next call in the thread
        overwrites them.

        Args:
            q: A checked configuration [rad], ``(nq,)``.
            target: A checked 4 x 4 homogeneous transform (``Kernel.check_pose``).
            length: The pose task's characteristic length l [m].
            kernel: The backend whose ``pose_inputs_from_data`` (or ``pose_inputs``) writes them.
        """
        model, data, frame, views = self.model, self.data, self.frame, self.views
        pin.computeJointJacobians(model, data, q)
        placement = pin.updateFramePlacement(model, data, frame)
        if views is None or not kernel.reads_data:  # Robot.pose_kinematics's calls
            J = pin.getFrameJacobian(model, data, frame, _WORLD)
            kernel.pose_inputs(placement.homogeneous, J, target, length, self.x, self.x_d)
            return self.x, J, self.x_d
        kernel.pose_inputs_from_data(
            views.joint_jacobians, views.rotation, views.translation, views.columns,
            target, length, self.J, self.x, self.x_d, None,
        )  # fmt: skip
        return self.x, self.J, self.x_d

    def runner(
        self, kernel: Kernel, length: float
    ) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """:meth:`inputs` with ``kernel`` and ``length`` bound: ``run(q, target) -> (x, J, x_d)``.

        The same calls and numbers, without the per-call lookups (the single
        step's hot path); the tuple returned is the same object at every call,
        holding this pass's buffers.
        """
        views = self.views
        if views is None or not kernel.reads_data:
            return lambda q, target: self.inputs(q, target, length, kernel)
        model, data, frame, from_data = self.model, self.data, self.frame, kernel.pose_inputs_from_data
        compute, update = pin.computeJointJacobians, pin.updateFramePlacement
        joint_jacobians, rotation, translation, columns = views[1:]
        J, x, x_d = self.J, self.x, self.x_d
        buffers = (x, J, x_d)

        def run(q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            compute(model, data, q)
            update(model, data, frame)
            from_data(joint_jacobians, rotation, translation, columns, target, length, J, x, x_d, None)
            return buffers

        return run

    def inputs_into(
        self,
        Q: np.ndarray,
        goals: np.ndarray,
        length: float,
        kernel: Kernel,
        X: np.ndarray,
        J: np.ndarray,
        X_d: np.ndarray,
    ) -> None:
        """:meth:`inputs` for a batch, row by row into the given arrays (training).

        Args:
            Q: Checked configurations [rad], ``(n, nq)``.
            goals: Checked 4 x 4 targets, ``(n, 4, 4)``.
            length: The characteristic length l [m].
            kernel: The backend writing the rows.
            X: Output ``(n, 6)``.
            J: Output ``(n, 6, nv)``.
            X_d: Output ``(n, 6)``.
        """
        model, data, frame, views = self.model, self.data, self.frame, self.views
        if views is None or not kernel.reads_data:
            placements = np.empty((len(Q), 4, 4))
            for i, q in enumerate(Q):
                pin.computeJointJacobians(model, data, q)
                placements[i] = pin.updateFramePlacement(model, data, frame).homogeneous
                J[i] = pin.getFrameJacobian(model, data, frame, _WORLD)
            kernel.pose_inputs_batch(placements, J, goals, length, X, X_d)
            return
        compute, update, from_data = (
            pin.computeJointJacobians,
            pin.updateFramePlacement,
            kernel.pose_inputs_from_data,
        )
        joint_jacobians, rotation, translation, columns = views[1:]
        for i, q in enumerate(Q):
            compute(model, data, q)
            update(model, data, frame)
            from_data(joint_jacobians, rotation, translation, columns, goals, length, J, X, X_d, i)

    def placement(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool's rotation ``(3, 3)`` and translation ``(3,)`` [m] at the checked ``q`` (no Jacobian).

        ``Robot.pose_kinematics(q)[0]``'s bit for bit, in the same memory layout;
        the arrays are this pass's views, overwritten by its next call.
        """
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, self.frame)
        if self.views is None:
            return placement.rotation.copy(order="K"), placement.translation.copy()
        return self.views.rotation, self.views.translation

    def positions_into(self, Q: np.ndarray, out: np.ndarray) -> None:
        """The tip positions [m] at the checked ``Q`` ``(n, nq)`` into ``out`` ``(n, 3)``.

        ``Robot.position``'s bit for bit; read through the translation view
        (no SE3 object per row) where there is one.
        """
        model, data, frame = self.model, self.data, self.frame
        forward, update = pin.forwardKinematics, pin.updateFramePlacement
        if self.views is None:
            for i, q in enumerate(Q):
                forward(model, data, q)
                out[i] = update(model, data, frame).translation
            return
        translation = self.views.translation
        for i, q in enumerate(Q):
            forward(model, data, q)
            update(model, data, frame)
            out[i] = translation

    def placements_into(self, Q: np.ndarray, H: np.ndarray) -> None:
        """The tool placements at the checked ``Q`` ``(n, nq)`` as 4 x 4 transforms into ``H`` ``(n, 4, 4)``.

        ``Robot.pose_kinematics(q)[0].homogeneous`` bit for bit, without the Jacobians.
        """
        H[:, 3] = (0.0, 0.0, 0.0, 1.0)
        placement = self.placement
        for i, q in enumerate(Q):
            H[i, :3, :3], H[i, :3, 3] = placement(q)

"""Views of a Pinocchio Data that ``Kernel.pose_inputs_from_data`` reads in place.

Pinocchio's Python bindings hand out ``data.J`` and the rotation and
translation of ``data.oMf[frame]`` as numpy views of the Data's own memory:
taken once, they show what every later ``computeJointJacobians`` and
``updateFramePlacement`` on that Data wrote, with no copy out of Pinocchio and
no new array per step (``updateFramePlacement(...).homogeneous`` and
``getFrameJacobian`` each make one). The views do not keep the Data alive:
keep the :class:`DataViews` (which holds it) as long as the arrays are used,
and use one per thread, as ``Robot.data`` is.

>>> import pinocchio as pin
>>> model = pin.buildSampleModelManipulator()
>>> views = data_views(model, model.nframes - 1)
>>> views is None or views.joint_jacobians.shape == (6, model.nv)
True
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin


class DataViews(NamedTuple):
    """A Data and the views of it the pose kernel reads.

    Attributes:
        data: The Pinocchio Data (the views' memory).
        joint_jacobians: ``data.J``, the joints' world-frame Jacobians ``(6, nv)``
            after ``pin.computeJointJacobians``.
        rotation: ``data.oMf[frame].rotation`` ``(3, 3)`` after ``pin.updateFramePlacement``.
        translation: ``data.oMf[frame].translation`` ``(3,)``.
        columns: The velocity columns of the joints that move the frame (int64).
    """

    data: pin.Data
    joint_jacobians: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray
    columns: np.ndarray


def frame_columns(model: pin.Model, frame_id: int) -> np.ndarray:
    """The velocity columns of the joints that move frame ``frame_id`` (its parent joint's support)."""
    joint = model.frames[frame_id].parentJoint
    columns = [
        column
        for j in model.supports[joint]
        if j > 0
        for column in range(model.joints[j].idx_v, model.joints[j].idx_v + model.joints[j].nv)
    ]
    return np.array(columns, dtype=np.int64)


def data_views(model: pin.Model, frame_id: int) -> DataViews | None:
    """A fresh Data and its views for frame ``frame_id``, or ``None`` if the views do not follow the Data.

    The views are checked once: after a second configuration the views taken
    at the first must show the new Jacobians and placement. A binding that
    hands out copies instead would fail the check, and ``None`` sends the
    caller to the copying path (``pose_inputs`` with ``getFrameJacobian`` and
    ``SE3.homogeneous``) rather than to stale numbers.
    """
    data = model.createData()
    first = pin.neutral(model)
    pin.computeJointJacobians(model, data, first)
    pin.updateFramePlacement(model, data, frame_id)
    placement = data.oMf[frame_id]
    views = DataViews(data, data.J, placement.rotation, placement.translation, frame_columns(model, frame_id))
    before = [np.array(view) for view in views[1:4]]
    pin.computeJointJacobians(model, data, pin.integrate(model, first, np.full(model.nv, 0.3)))
    fresh = pin.updateFramePlacement(model, data, frame_id)
    after = (np.array(data.J), fresh.rotation, fresh.translation)
    follows = all(np.array_equal(view, now) for view, now in zip(views[1:4], after))
    moved = any(not np.array_equal(then, now) for then, now in zip(before, after))
    return views if follows and moved else None

"""The chain of a tree-shaped Pinocchio model that moves one frame, and how to cut it out."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from ..exceptions import FrameNotFound, InvalidInputError, TipFrameError


def chain_reduction(
    model: pin.Model, tip: str, locked: Mapping[str, float] | None
) -> tuple[list[int], np.ndarray]:
    """The joints off the chain to ``tip`` and the full configuration they are locked at.

    Returns:
        ``(joint ids to lock, reference configuration)``, as ``pin.buildReducedModel`` takes them.

    Raises:
        FrameNotFound: ``tip`` is not a frame.
        InvalidInputError: A ``locked`` joint is not in the model.
    """
    frame = model.frames[tip_frame_id(model, tip)]
    chain = set(model.supports[frame.parentJoint])
    reference = pin.neutral(model)
    for joint_name, value in (locked or {}).items():
        if not model.existJointName(joint_name):
            raise InvalidInputError(f"locked joint {joint_name!r} is not in the model")
        joint = model.joints[model.getJointId(joint_name)]
        reference[joint.idx_q] = float(value)
    return [j for j in range(1, model.njoints) if j not in chain], reference


def tip_frame_id(model: pin.Model, tip: str) -> int:
    """Index of frame ``tip``; of its body frame if joint and body share the name (as in the Z1).

    Raises:
        FrameNotFound: No frame has that name (the message lists them).
        TipFrameError: No joint moves the frame (it is fixed to the world).
    """
    matches = [i for i, frame in enumerate(model.frames) if frame.name == tip]
    if not matches:
        raise FrameNotFound(tip, [frame.name for frame in model.frames])
    bodies = [i for i in matches if model.frames[i].type == pin.FrameType.BODY]
    index = (bodies or matches)[0]
    if model.frames[index].parentJoint == 0:
        raise TipFrameError(
            f"frame {tip!r} is fixed to the world: no joint moves it. "
            "Pick a frame on the arm (after its last joint)."
        )
    return index

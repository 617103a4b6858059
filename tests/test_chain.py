"""The chain to the tip: which joints are locked, and at what."""

from __future__ import annotations

import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac.robots.chain import chain_reduction, tip_frame_id
from powercube_snac.robots.examples import EXAMPLE_ROBOTS, example_robot_data_path


@pytest.fixture(scope="module")
def full_panda() -> pin.Model:
    return pin.buildModelFromUrdf(str(example_robot_data_path(EXAMPLE_ROBOTS["panda"][0])))


def test_the_fingers_are_locked_at_the_given_position(full_panda: pin.Model) -> None:
    to_lock, reference = chain_reduction(full_panda, "panda_hand_tcp", {"panda_finger_joint1": 0.03})
    assert [str(full_panda.names[j]) for j in to_lock] == ["panda_finger_joint1", "panda_finger_joint2"]
    finger = full_panda.joints[full_panda.getJointId("panda_finger_joint1")]
    assert reference[finger.idx_q] == 0.03


def test_an_unknown_locked_joint_and_tip_are_refused(full_panda: pin.Model) -> None:
    with pytest.raises(ps.InvalidInputError, match="locked joint 'gripper' is not in the model"):
        chain_reduction(full_panda, "panda_hand_tcp", {"gripper": 0.0})
    with pytest.raises(ps.FrameNotFound, match="panda_hand_tcp"):
        tip_frame_id(full_panda, "hand")
    with pytest.raises(ps.TipFrameError, match="fixed to the world"):
        tip_frame_id(full_panda, "panda_link0")

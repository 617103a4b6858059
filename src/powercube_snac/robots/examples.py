"""Arms from example-robot-data, loaded through :meth:`Robot.from_urdf`.

example-robot-data 6 ships its URDFs under ``cmeel.prefix/share`` in
site-packages but no Python loader; this finds them.
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

from ..exceptions import UnknownNameError, URDFError
from .robot import Robot

#: name -> (URDF path inside example-robot-data's robots folder, tip frame).
#: Joints off the chain to the tip (fingers, other limbs, head) are locked at
#: their neutral position; every chain joint has finite limits.
EXAMPLE_ROBOTS: dict[str, tuple[str, str]] = {
    # Franka Emika Panda, 7 joints, fingers locked.
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    # Universal Robots UR5 (joint-limited variant, +-pi), 6 joints: one redundant DOF.
    "ur5": ("ur_description/urdf/ur5_joint_limited_robot.urdf", "tool0"),
    # PAL TALOS humanoid: torso (2) and left arm (7), 9 joints to the gripper base.
    "talos": ("talos_data/robots/talos_reduced.urdf", "gripper_left_base_link"),
    # PAL TIAGo: prismatic torso lift [m] and 7-joint arm, 8 joints.
    "tiago": ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link"),
    # UFACTORY xArm 7, 7 joints (+-2 pi on the roll joints).
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef"),
    # Unitree Z1, 6 joints to the gripper's fixed jaw, gripper joint locked.
    "z1": ("z1_description/urdf/z1.urdf", "gripperStator"),
    # SO-ARM101 (LeRobot), 5 joints to the gripper frame, jaw locked: a 0.44 m arm.
    "so101": ("so_arm_description/urdf/so101.urdf", "gripper_frame_link"),
}

#: name -> SRDF path inside the robots folder, for the arms that ship one: its
#: ``disable_collisions`` leave self-collision pairs out (tiago and so101 have none).
EXAMPLE_SRDFS: dict[str, str] = {
    "panda": "panda_description/srdf/panda.srdf",
    "ur5": "ur_description/srdf/ur5_joint_limited_robot.srdf",
    "talos": "talos_data/srdf/talos.srdf",
    "xarm7": "xarm_description/srdf/xarm7.srdf",
    "z1": "z1_description/srdf/z1.srdf",
}


def example_robot_data_path(relative: str) -> Path:
    """Absolute path of a file in example-robot-data's ``robots`` folder."""
    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise URDFError(
            relative, "example-robot-data is not installed; `pip install example-robot-data`"
        ) from exc
    root = Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return root / relative


def example_robot(name: str) -> Robot:
    """One of :data:`EXAMPLE_ROBOTS`, e.g. ``example_robot("panda")`` (fingers locked), with its SRDF.

    Raises:
        UnknownNameError: ``name`` is not in :data:`EXAMPLE_ROBOTS`.
        URDFError: example-robot-data is not installed.
    """
    if name not in EXAMPLE_ROBOTS:
        raise UnknownNameError("example robot", name, EXAMPLE_ROBOTS)
    relative, tip = EXAMPLE_ROBOTS[name]
    srdf = example_robot_data_path(EXAMPLE_SRDFS[name]) if name in EXAMPLE_SRDFS else None
    return Robot.from_urdf(example_robot_data_path(relative), tip=tip, name=name, srdf=srdf)

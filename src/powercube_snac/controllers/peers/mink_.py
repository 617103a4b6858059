"""mink's ``solve_ik`` on the MuJoCo model of :func:`.mujoco_xml`, as a controller (the ``bench`` extra).

MuJoCo does its own kinematics on that model (tested against Pinocchio's).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ...robots.robot import Robot
from .mujoco_model import TOOL_SITE, mujoco_xml
from .peer import PeerController, optional


class MinkController(PeerController):
    """mink's ``solve_ik`` on the MuJoCo model of :func:`mujoco_xml` (module docstring).

    Limits: mink's configuration limit and a velocity limit at the robot's speed limits.
    """

    name = "mink"
    modules = ("mink", "mujoco")

    def __init__(self, robot: Robot, **kwargs: Any) -> None:
        """Create the controller; the keyword arguments are :class:`PeerController`'s.

        Raises:
            PeerDependencyError: mink or MuJoCo is not installed.
        """
        mujoco = optional("mujoco", "the mink controller")
        mink = optional("mink", "the mink controller")
        super().__init__(robot, **kwargs)
        self._mink = mink
        self.mj_model = mujoco.MjModel.from_xml_string(mujoco_xml(robot, lower=self.lower, upper=self.upper))
        self._configuration = mink.Configuration(self.mj_model)
        position_cost, orientation_cost = self.costs
        self._frame = mink.FrameTask(
            TOOL_SITE, "site", position_cost=position_cost, orientation_cost=orientation_cost, gain=self.gain
        )
        self._posture = mink.PostureTask(self.mj_model, cost=self.posture_cost)
        self._tasks = [self._frame, self._posture]
        speeds = dict(zip(robot.joint_names, robot.velocity_limit.tolist()))
        self._limits = [mink.ConfigurationLimit(self.mj_model), mink.VelocityLimit(self.mj_model, speeds)]

    def _placement(self, q: np.ndarray) -> pin.SE3:
        transform = self._configuration.get_transform_frame_to_world(TOOL_SITE, "site")
        return pin.SE3(np.asarray(transform.as_matrix()))

    def _solve(self, q: np.ndarray, target: object) -> np.ndarray:
        configuration = self._configuration
        configuration.update(q)
        goal = self._goal(q, target)
        self._frame.set_target(self._mink.SE3.from_matrix(goal.homogeneous))
        self._posture.set_target(q)
        return self._solve_problem(
            self._mink.build_ik(configuration, self._tasks, self.dt, limits=self._limits), q
        )

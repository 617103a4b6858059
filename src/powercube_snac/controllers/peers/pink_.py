"""Pink's ``solve_ik`` on the robot's Pinocchio model, as a controller (the ``bench`` extra)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ...robots.collision import new_geometry_data
from ...robots.robot import Robot, tip_frame_id
from .mujoco_model import TOOL_SITE
from .peer import PeerController, optional


class PinkController(PeerController):
    """Pink's ``solve_ik`` on the robot's Pinocchio model (module docstring).

    Pink's default limits: the configuration (``margin`` inside the bounds) and the speed limits
    of the model. In a scene, a ``SelfCollisionBarrier`` over every pair of the collision world's
    ``GeometryModel`` (obstacle pairs too), its distances in a ``GeometryData``
    with our tolerances: h = d - d_s per pair, gain (1 - xi) / dt (Pink's row is
    -J dtheta / dt <= gain h), no safe-displacement term (a pull toward standing
    still that the other controllers do not have).
    """

    name = "pink"
    modules = ("pink",)

    def __init__(self, robot: Robot, **kwargs: Any) -> None:
        """Create the controller; the keyword arguments are :class:`PeerController`'s.

        Raises:
            PeerDependencyError: Pink is not installed.
        """
        pink = optional("pink", "the Pink controller")
        tasks = optional("pink.tasks", "the Pink controller")
        super().__init__(robot, **kwargs)
        self._pink = pink
        model = pin.Model(robot.model)  # a copy: Pink reads its limits from it, and it gets the tool frame
        model.lowerPositionLimit, model.upperPositionLimit = (limit.copy() for limit in self.limits)
        tip = model.frames[tip_frame_id(model, robot.tip)]
        model.addFrame(
            pin.Frame(TOOL_SITE, tip.parentJoint, tip.parentFrame, tip.placement, pin.FrameType.OP_FRAME)
        )
        world = self.world
        self._configuration = pink.Configuration(
            model,
            model.createData(),
            pin.neutral(model),
            collision_model=None if world is None else world.model,
            collision_data=None if world is None else new_geometry_data(world.model),
        )
        self._barriers = []
        if world is not None and world.pairs:
            barriers = optional("pink.barriers", "the Pink controller's collision barrier")
            self._barriers = [
                barriers.SelfCollisionBarrier(
                    len(world.pairs),
                    gain=(1.0 - self.damper.xi) / self.dt,
                    safe_displacement_gain=0.0,
                    d_min=self.damper.safety_distance,
                )
            ]
        position_cost, orientation_cost = self.costs
        self._frame = tasks.FrameTask(
            TOOL_SITE, position_cost=position_cost, orientation_cost=orientation_cost, gain=self.gain
        )
        self._posture = tasks.PostureTask(cost=self.posture_cost)
        self._tasks = [self._frame, self._posture]

    def _placement(self, q: np.ndarray) -> pin.SE3:
        return self._configuration.get_transform_frame_to_world(TOOL_SITE)

    def _solve(self, q: np.ndarray, target: object) -> np.ndarray:
        configuration = self._configuration
        configuration.update(q)
        self._frame.set_target(self._goal(q, target))
        self._posture.set_target(q)
        problem = self._pink.build_ik(configuration, self._tasks, self.dt, barriers=self._barriers)
        return self._solve_problem(problem, q)

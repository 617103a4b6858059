"""mink's ``solve_ik`` on the MuJoCo model of :func:`.mujoco_xml`, as a controller (the ``bench`` extra).

MuJoCo does its own kinematics on that model (tested against Pinocchio's).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ...robots.robot import Robot
from ...scenes.mujoco_twin import CCD_ITERATIONS, CCD_TOLERANCE
from .mujoco_model import GEOM_PREFIX, TOOL_SITE, mujoco_xml
from .peer import PeerController, optional


class MinkController(PeerController):
    """mink's ``solve_ik`` on the MuJoCo model of :func:`mujoco_xml` (module docstring).

    Limits: mink's configuration limit (``margin`` inside the bounds) and a velocity limit at
    the robot's speed limits. In a scene, a ``CollisionAvoidanceLimit`` on our pairs of geoms
    of the MuJoCo model (our shapes, :func:`mujoco_xml` with the world), minimum distance d_s, detection
    distance d_d, gain (1 - xi) dt (mink's row is -J dtheta <= gain (d - d_s) / dt).
    mink leaves out the pairs of a body and its parent, which for it includes
    the first moving body and the world's obstacles (:attr:`unguarded_pairs`).

    Attributes:
        unguarded_pairs: Our pairs mink's limit does not guard (empty without a scene).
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
        self._mink, self._mujoco = mink, mujoco
        world = self.world
        xml = mujoco_xml(robot, lower=self.limits[0], upper=self.limits[1], world=world)
        self.mj_model = mujoco.MjModel.from_xml_string(xml)
        self.mj_model.opt.ccd_tolerance, self.mj_model.opt.ccd_iterations = CCD_TOLERANCE, CCD_ITERATIONS
        self._configuration = mink.Configuration(self.mj_model)
        position_cost, orientation_cost = self.costs
        self._frame = mink.FrameTask(
            TOOL_SITE, "site", position_cost=position_cost, orientation_cost=orientation_cost, gain=self.gain
        )
        self._posture = mink.PostureTask(self.mj_model, cost=self.posture_cost)
        self._tasks = [self._frame, self._posture]
        speeds = dict(zip(robot.joint_names, robot.velocity_limit.tolist()))
        self._limits = [mink.ConfigurationLimit(self.mj_model), mink.VelocityLimit(self.mj_model, speeds)]
        self.unguarded_pairs: tuple[str, ...] = ()
        if world is not None and world.pairs:
            pairs = [
                ([f"{GEOM_PREFIX}{p.first}"], [f"{GEOM_PREFIX}{p.second}"])
                for p in world.model.collisionPairs
            ]
            limit = mink.CollisionAvoidanceLimit(
                self.mj_model,
                pairs,
                gain=(1.0 - self.damper.xi) * self.dt,
                minimum_distance_from_collisions=self.damper.safety_distance,
                collision_detection_distance=self.damper.detection_distance,
            )
            guarded = {tuple(pair) for pair in limit.geom_id_pairs}
            self.unguarded_pairs = tuple(
                f"{pair.first}-{pair.second}"
                for pair, ids in zip(world.pairs, world.model.collisionPairs)
                if tuple(sorted((self._geom(ids.first), self._geom(ids.second)))) not in guarded
            )
            self._limits.append(limit)

    def _geom(self, shape: int) -> int:
        """The MuJoCo geom id of shape ``shape`` of the world."""
        return int(
            self._mujoco.mj_name2id(self.mj_model, self._mujoco.mjtObj.mjOBJ_GEOM, f"{GEOM_PREFIX}{shape}")
        )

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

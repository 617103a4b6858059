"""The peers a user would otherwise pick, Pink and mink, as controllers on the same tasks.

Each wraps one differential-IK step of the peer library as a
:class:`~powercube_snac.Controller`: ``step(q, target) -> dtheta`` over one
sampling period ``dt`` (the paper's 200 ms by default). Both peers solve the
same QP: a :class:`FrameTask` on the tool frame with gain K, a light
:class:`PostureTask` toward the current configuration (a Tikhonov term that
picks the smallest self-motion, as the minimum-norm baseline does), the
configuration and velocity limits, built by the peer's ``build_ik`` and
solved by DAQP through qpsolvers (the peers' ``solve_ik`` does the same after a
joint-limit check that only logs, here left out).

The weights match the task's error: position cost 1 and, for the pose task,
orientation cost l (the task's characteristic length), so that the peer's
weighted error ``[p_err, l * angle_err]`` is the task's. (The peers take the
error as the SE(3) logarithm in the tool frame, ours is the world-frame position
error beside ``log3(R_d R^T)``: the two agree to first order as the error goes
to 0, and the steps with them; ``tests/test_pose_baselines.py`` checks it.) For
the position task the orientation cost is 0 and the target keeps the current
orientation, so that the SE(3) logarithm's translation is the position error.

Pink plans on a copy of the robot's Pinocchio model with the tool frame added
under a name of its own (:data:`TOOL_SITE`). mink plans on a MuJoCo model
written from that same Pinocchio model (:func:`mujoco_xml`: one body per joint
with the joint's placement, axis and limits, the tool frame as a site), rather
than on MuJoCo's compile of the URDF: the robot may be a reduced model (joints
off the chain locked), and MuJoCo's URDF import needs ``<inertial>`` on every
link, fuses fixed links unless told not to and loads the meshes. MuJoCo then
does its own kinematics (tested against Pinocchio's).

Pink, mink, MuJoCo and DAQP are optional (the ``bench`` extra): a controller
whose library is missing raises :class:`~powercube_snac.PeerDependencyError`
naming ``pip install "powercube-snac[bench]"``.
"""

from __future__ import annotations

import abc
import importlib
from types import ModuleType
from typing import Any

import numpy as np
import pinocchio as pin
import qpsolvers

from .. import paper
from ..baselines.minimum_norm import check_gain
from ..controllers.controller import Controller
from ..exceptions import InvalidInputError, PeerDependencyError, SolverError, SolverNotFound
from ..robots.robot import Robot, tip_frame_id
from ..tasks import PoseTask, Task
from ..validation import as_vector

#: Name of the tool frame the peers track: a site of the MuJoCo model of :func:`mujoco_xml`, and
#: an operational frame added to Pink's copy of the Pinocchio model (the tip's own name may be
#: ambiguous there, as in the Z1, where a joint and a body share it).
TOOL_SITE = "powercube_snac_tool"

#: Cost of the posture task: light next to the frame task's 1 (the external benchmark's).
POSTURE_COST = 1e-3


def _optional(module: str, needed_for: str) -> ModuleType:
    """Import an optional dependency, or say how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise PeerDependencyError(module.split(".")[0], needed_for) from exc


def _vector(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in values)


def mujoco_xml(
    robot: Robot, *, site: str = TOOL_SITE, lower: np.ndarray | None = None, upper: np.ndarray | None = None
) -> str:
    """MJCF text of the robot's chain, from its Pinocchio model, with the tool frame as a site.

    One body per joint, placed as Pinocchio places the joint in its parent's
    frame, with a hinge (revolute) or slide (prismatic) joint on the joint's
    axis and the robot's limits (or ``lower``/``upper`` [rad]); the tool frame
    is the site ``site`` on the body of its joint. Each body has a small inertial (MuJoCo needs one on
    moving bodies; the kinematics never read it).

    Raises:
        InvalidInputError: A joint is neither revolute nor prismatic about one axis.
    """
    model = robot.model
    low = robot.lower if lower is None else lower
    high = robot.upper if upper is None else upper
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    frame = model.frames[tip_frame_id(model, robot.tip)]
    lines = [
        f'<mujoco model="{robot.name}">',
        '  <compiler angle="radian" autolimits="true"/>',
        "  <worldbody>",
    ]
    for j in range(1, model.njoints):
        joint = model.joints[j]
        # The joint's motion subspace in its own frame: [linear; angular].
        S = pin.getJointJacobian(model, data, j, pin.LOCAL)[:, joint.idx_v]
        linear, angular = S[:3], S[3:]
        if np.allclose(linear, 0.0, atol=1e-12) and abs(np.linalg.norm(angular) - 1.0) < 1e-12:
            kind, axis = "hinge", angular
        elif np.allclose(angular, 0.0, atol=1e-12) and abs(np.linalg.norm(linear) - 1.0) < 1e-12:
            kind, axis = "slide", linear
        else:
            raise InvalidInputError(
                f"joint {model.names[j]!r} is not revolute or prismatic about one axis; mink's "
                "MuJoCo model takes those only"
            )
        placement = model.jointPlacements[j]
        x, y, z, w = pin.Quaternion(placement.rotation).coeffs()
        indent = "  " * (j + 1)
        lines += [
            f'{indent}<body name="{model.names[j]}_body" pos="{_vector(placement.translation)}" '
            f'quat="{_vector(np.array([w, x, y, z]))}">',
            f'{indent}  <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>',
            f'{indent}  <joint name="{model.names[j]}" type="{kind}" axis="{_vector(axis)}" '
            f'range="{_vector(np.array([low[j - 1], high[j - 1]]))}" limited="true"/>',
        ]
        if j == frame.parentJoint:
            x, y, z, w = pin.Quaternion(frame.placement.rotation).coeffs()
            lines.append(
                f'{indent}  <site name="{site}" pos="{_vector(frame.placement.translation)}" '
                f'quat="{_vector(np.array([w, x, y, z]))}"/>'
            )
    for j in range(model.njoints - 1, 0, -1):
        lines.append(f"{'  ' * (j + 1)}</body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines) + "\n"


class PeerController(Controller):
    """One differential-IK step of a peer library, as a controller (module docstring).

    Attributes:
        gain: K, the frame task's gain.
        dt: The period of one step [s]; the peer's velocity times ``dt`` is the step.
        posture_cost: Weight of the posture task.
        solver: The qpsolvers backend.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        gain: float = paper.K_QUADRATIC,
        dt: float = paper.SAMPLING_PERIOD,
        posture_cost: float = POSTURE_COST,
        solver: str = "daqp",
        kernel: str = "auto",
        task: str | Task = "position",
        lower: object | None = None,
        upper: object | None = None,
    ) -> None:
        """Create the controller.

        Args:
            robot: Robot model.
            gain: K in (0, 1].
            dt: Period of one step [s], positive.
            posture_cost: Weight of the posture task, positive.
            solver: Any name in ``qpsolvers.available_solvers`` (DAQP by default).
            kernel: Backend of the input checks of ``step``.
            task: ``"position"``, ``"pose"`` or a :class:`~powercube_snac.tasks.Task`.
            lower: Joint bounds the peer's configuration limit keeps [rad] (the
                robot's limits by default; the joint-limit cost's bounds in a comparison,
                as the limit-aware baselines get them).
            upper: Upper joint bounds [rad].

        Raises:
            PeerDependencyError: The peer library is not installed.
            SolverNotFound: ``solver`` is not installed.
        """
        super().__init__(robot, kernel=kernel, task=task)
        self.lower = robot.lower.copy() if lower is None else as_vector(lower, robot.nq, "lower bounds")
        self.upper = robot.upper.copy() if upper is None else as_vector(upper, robot.nq, "upper bounds")
        if not np.all(self.lower < self.upper):
            raise InvalidInputError("every lower joint bound must be below its upper bound")
        self.gain = check_gain(gain)
        if not dt > 0.0 or not posture_cost > 0.0:
            raise InvalidInputError(f"dt and posture_cost must be positive, got {dt}, {posture_cost}")
        if solver not in qpsolvers.available_solvers:
            raise SolverNotFound(solver, qpsolvers.available_solvers)
        self.dt = float(dt)
        self.posture_cost = float(posture_cost)
        self.solver = solver
        self._pose = isinstance(self.task, PoseTask)
        #: (position cost, orientation cost) of the frame task: 1 and l (0 for the position task).
        self.costs = (1.0, self.task.length if isinstance(self.task, PoseTask) else 0.0)

    def _solve_problem(self, problem: qpsolvers.Problem, q: np.ndarray) -> np.ndarray:
        """The step ``dtheta``, the solution of the peer's QP (``solve_ik`` without its limit log).

        The peers' ``solve_ik`` also checks that ``q`` is inside the joint limits and,
        with ``safety_break=False``, only logs a warning when not; the QP is the same.

        Raises:
            SolverError: The solver found no solution.
        """
        solution = qpsolvers.solve_problem(problem, solver=self.solver)
        if not solution.found or solution.x is None:
            outside = [
                name
                for name, value, low, high in zip(self.robot.joint_names, q, self.lower, self.upper)
                if not low <= value <= high
            ]
            hint = (
                f"; joints {outside} are outside their limits, which the peer's limits cannot then hold: "
                "start inside them"
                if outside
                else ""
            )
            raise SolverError(
                f"{self.name}'s QP ({self.solver}) found no solution at q = {np.round(q, 4).tolist()}{hint}"
            )
        return np.asarray(solution.x)

    @abc.abstractmethod
    def _placement(self, q: np.ndarray) -> pin.SE3:
        """The tool placement at ``q``, as the peer computes it (after :meth:`_solve` set ``q``)."""

    @abc.abstractmethod
    def _solve(self, q: np.ndarray, goal: pin.SE3 | None, position: np.ndarray | None) -> np.ndarray:
        """The peer's step from ``q`` toward the pose ``goal``, or the position ``position``."""

    def step(self, q: object, x_d: object) -> np.ndarray:
        """The step dtheta over one period from ``q`` [rad] toward ``x_d``: a position [m] or a pose.

        The pose is a 4 x 4 homogeneous transform or a ``pinocchio.SE3``.
        """
        configuration = self._check(q, self._nq)
        if configuration is None:
            configuration = self.robot.check_configuration(q)
        if self._pose:
            return self._solve(configuration, self.task.check_target(x_d), None)
        return self._solve(configuration, None, self.task.check_target(x_d))  # type: ignore[arg-type]

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """The peer's step toward the target whose task value is ``x_d`` (the peer redoes the kinematics).

        For the pose task the target is rebuilt from ``x_d = [p_d, l log3(R_d R^T)]``
        and the rotation R at ``q``.
        """
        if not self._pose:
            return self._solve(q, None, x_d)
        placement, _ = self.robot.pose_kinematics(q, check=False)
        length = self.costs[1]
        rotation = pin.exp3(x_d[3:] / length) @ placement.rotation
        return self._solve(q, pin.SE3(rotation, x_d[:3].copy()), None)


class PinkController(PeerController):
    """Pink's ``solve_ik`` on the robot's Pinocchio model (module docstring).

    Pink's default limits: the configuration and the speed limits of the model.
    """

    name = "pink"

    def __init__(self, robot: Robot, **kwargs: Any) -> None:
        """Create the controller; the keyword arguments are :class:`PeerController`'s.

        Raises:
            PeerDependencyError: Pink is not installed.
        """
        pink = _optional("pink", "the Pink controller")
        tasks = _optional("pink.tasks", "the Pink controller")
        super().__init__(robot, **kwargs)
        self._pink = pink
        model = pin.Model(robot.model)  # a copy: Pink reads its limits from it, and it gets the tool frame
        model.lowerPositionLimit = self.lower.copy()
        model.upperPositionLimit = self.upper.copy()
        tip = model.frames[tip_frame_id(model, robot.tip)]
        model.addFrame(
            pin.Frame(TOOL_SITE, tip.parentJoint, tip.parentFrame, tip.placement, pin.FrameType.OP_FRAME)
        )
        self._configuration = pink.Configuration(model, model.createData(), pin.neutral(model))
        position_cost, orientation_cost = self.costs
        self._frame = tasks.FrameTask(
            TOOL_SITE, position_cost=position_cost, orientation_cost=orientation_cost, gain=self.gain
        )
        self._posture = tasks.PostureTask(cost=self.posture_cost)
        self._tasks = [self._frame, self._posture]

    def _placement(self, q: np.ndarray) -> pin.SE3:
        return self._configuration.get_transform_frame_to_world(TOOL_SITE)

    def _solve(self, q: np.ndarray, goal: pin.SE3 | None, position: np.ndarray | None) -> np.ndarray:
        configuration = self._configuration
        configuration.update(q)
        if goal is None:
            goal = pin.SE3(self._placement(q).rotation, position)
        self._frame.set_target(goal)
        self._posture.set_target(q)
        return self._solve_problem(self._pink.build_ik(configuration, self._tasks, self.dt), q)


class MinkController(PeerController):
    """mink's ``solve_ik`` on the MuJoCo model of :func:`mujoco_xml` (module docstring).

    Limits: mink's configuration limit and a velocity limit at the robot's speed limits.
    """

    name = "mink"

    def __init__(self, robot: Robot, **kwargs: Any) -> None:
        """Create the controller; the keyword arguments are :class:`PeerController`'s.

        Raises:
            PeerDependencyError: mink or MuJoCo is not installed.
        """
        mujoco = _optional("mujoco", "the mink controller")
        mink = _optional("mink", "the mink controller")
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

    def _solve(self, q: np.ndarray, goal: pin.SE3 | None, position: np.ndarray | None) -> np.ndarray:
        configuration = self._configuration
        configuration.update(q)
        if goal is None:
            goal = pin.SE3(self._placement(q).rotation, position)
        self._frame.set_target(self._mink.SE3.from_matrix(goal.homogeneous))
        self._posture.set_target(q)
        return self._solve_problem(
            self._mink.build_ik(configuration, self._tasks, self.dt, limits=self._limits), q
        )


#: The peers by name.
PEERS: dict[str, type[PeerController]] = {
    PinkController.name: PinkController,
    MinkController.name: MinkController,
}

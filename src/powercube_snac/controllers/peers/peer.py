"""The base of the peers: one differential-IK step of a peer library (Pink, mink) as a controller.

Each peer solves one QP per step: a :class:`FrameTask` on the tool frame with
gain K, a light :class:`PostureTask` toward the current configuration (a
Tikhonov term that picks the smallest self-motion, as the minimum-norm baseline
does), the configuration limits
:data:`MARGIN` inside the bounds (as the QP baseline and the limit safeguard
keep them) and the velocity limits, built by the peer's ``build_ik``
and solved by DAQP through qpsolvers (the peers' ``solve_ik`` does the same
after a joint-limit check that only logs, here left out). The task answers for
the frame task's weights and target (:meth:`Task.frame_costs
<powercube_snac.tasks.Task.frame_costs>`): position cost 1 and, for the pose
task, orientation cost l, so that the peer's weighted error is the task's.
(The peers take the error as the SE(3) logarithm in the tool frame, ours is the
world-frame position error beside ``log3(R_d R^T)``: the two agree to first
order as the error goes to 0, and the steps with them;
``tests/test_pose_baselines.py`` checks it.) Pink plans on a copy of the robot's
Pinocchio model with the tool frame added under a name of its own
(:data:`~.mujoco_model.TOOL_SITE`); mink on a MuJoCo model written from that same
Pinocchio model (:func:`~.mujoco_model.mujoco_xml`).

In a scene (``scene=``, or ``clearance=`` a cost with one, as the comparison
builds them), each peer keeps clear of it with its own tool, set to the
velocity damper of the other clearance-aware controllers
(:mod:`powercube_snac.scenes.damper`): Pink a ``SelfCollisionBarrier`` on the
collision world's own ``GeometryModel`` (robot shapes and obstacles, our
pairs), mink a ``CollisionAvoidanceLimit`` on our pairs of a MuJoCo model whose
geoms are our shapes. Both libraries divide by the period dt in their own way;
their gains are chosen so that each pair may close ``1 - xi`` of its way to
d_s per step, as our damper allows.

The peer libraries are optional (the ``bench`` extra): a controller whose
library is missing raises :class:`~powercube_snac.PeerDependencyError` naming
``pip install "powercube-snac[bench]"``; :meth:`PeerController.available` says
whether it is installed, without importing it.
"""

from __future__ import annotations

import abc
import importlib
import importlib.util
from collections.abc import Mapping
from types import ModuleType
from typing import ClassVar

import numpy as np
import pinocchio as pin
import qpsolvers

from ... import paper
from ...baselines.minimum_norm import TUNING_GAINS, check_gain
from ...controller import Controller
from ...costs import Cost
from ...exceptions import (
    ExperimentNotApplicable,
    InvalidInputError,
    PeerDependencyError,
    SolverError,
    SolverNotFound,
)
from ...robots.robot import Robot
from ...safeguard import BOUND_MARGIN
from ...scenes import CollisionWorld, Damper, Scene
from ...tasks import Task
from ...validation import as_vector

#: Cost of the posture task: light next to the frame task's 1 (the external benchmark's).
POSTURE_COST = 1e-3
#: Distance the configuration limits keep from the joint bounds [rad] (the QP baseline's).
MARGIN = BOUND_MARGIN


def optional(module: str, needed_for: str) -> ModuleType:
    """Import an optional dependency, or say how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise PeerDependencyError(module.split(".")[0], needed_for) from exc


class PeerController(Controller):
    """One differential-IK step of a peer library, as a controller (module docstring).

    Subclasses name the modules they need (:attr:`modules`) and implement
    :meth:`_placement` and :meth:`_solve`.

    Attributes:
        gain: K, the frame task's gain.
        dt: The period of one step [s]; the peer's velocity times ``dt`` is the step.
        posture_cost: Weight of the posture task.
        margin: Distance its configuration limits keep from ``lower`` and ``upper`` [rad].
        limits: Its configuration limits, ``(lower + margin, upper - margin)`` [rad].
        solver: The qpsolvers backend.
        world: The robot in the scene it keeps clear of (``None``: no scene).
        damper: d_s, d_d and xi of its barrier or limit.
    """

    paper_params: ClassVar[Mapping[str, float]] = {"gain": paper.K_QUADRATIC, "posture_cost": POSTURE_COST}
    #: Tuned on the pose task only (the position tables keep the peers at their paper setting).
    pose_tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {
        "gain": TUNING_GAINS,
        "posture_cost": (1e-4, POSTURE_COST, 1e-2),
    }
    keeps_joint_bounds = True
    keeps_clearance = True
    peer = True
    #: The optional modules the peer imports.
    modules: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def available(cls) -> bool:
        """Whether every module of :attr:`modules` is installed (found, not imported)."""
        return all(importlib.util.find_spec(module) is not None for module in cls.modules)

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
        margin: float = MARGIN,
        scene: Scene | None = None,
        clearance: Cost | None = None,
        damper: Damper | None = None,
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
            margin: Distance the configuration limits keep from the bounds [rad], non-negative.
            scene: Obstacles (and self-collision) to keep clear of.
            clearance: A cost with a scene to keep clear of instead (what
                ``make_controller`` passes); give ``scene`` or ``clearance``, not both.
            damper: d_s, d_d and xi of the peer's barrier or limit.

        Raises:
            PeerDependencyError: The peer library is not installed.
            SolverNotFound: ``solver`` is not installed.
        """
        super().__init__(robot, kernel=kernel, task=task)
        self.lower = robot.lower.copy() if lower is None else as_vector(lower, robot.nq, "lower bounds")
        self.upper = robot.upper.copy() if upper is None else as_vector(upper, robot.nq, "upper bounds")
        if not margin >= 0.0 or not np.all(self.upper - self.lower > 2.0 * margin):
            raise InvalidInputError(
                f"every lower joint bound must be below its upper bound by more than twice the margin "
                f"(and the margin non-negative), got margin {margin}"
            )
        self.margin = float(margin)
        self.limits = (self.lower + self.margin, self.upper - self.margin)
        self.gain = check_gain(gain)
        if not dt > 0.0 or not posture_cost > 0.0:
            raise InvalidInputError(f"dt and posture_cost must be positive, got {dt}, {posture_cost}")
        if solver not in qpsolvers.available_solvers:
            raise SolverNotFound(solver, qpsolvers.available_solvers)
        self.dt = float(dt)
        self.posture_cost = float(posture_cost)
        self.solver = solver
        costs = self.task.frame_costs()
        if costs is None:
            raise ExperimentNotApplicable(
                f"no tool-frame task of {self.name} is the {self.task.name!r} task; the peers solve "
                "tasks that are a tool-frame task (position, pose)"
            )
        #: (position cost, orientation cost) of the frame task: 1 and l (0 for the position task).
        self.costs = costs
        self._check_target = self.task.target_checker(self.kernel)
        if scene is not None and clearance is not None:
            raise InvalidInputError("pass scene= or clearance= (a cost with a scene), not both")
        kept = clearance.scene if clearance is not None else scene
        self.world: CollisionWorld | None = None if kept is None else kept.world(robot)
        self.damper = Damper() if damper is None else damper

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
    def _solve(self, q: np.ndarray, target: object) -> np.ndarray:
        """The peer's step from ``q`` toward the checked task ``target`` (its frame target: the task's)."""

    def step(self, q: object, x_d: object) -> np.ndarray:
        """The step dtheta over one period from ``q`` [rad] toward ``x_d``, a target of the task."""
        self.claim()
        configuration = self._check(q, self._nq)
        if configuration is None:
            configuration = self.robot.check_configuration(q)
        return self._solve(configuration, self._check_target(x_d))

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """The peer's step toward the target whose task value is ``x_d`` (the peer redoes the kinematics).

        The task rebuilds the target from ``x_d`` at ``q`` (the pose task: from
        ``x_d = [p_d, l log3(R_d R^T)]`` and the rotation R at ``q``).
        """
        return self._solve(q, self.task.target_from_values(self.robot, q, x_d))

    def _goal(self, q: np.ndarray, target: object) -> pin.SE3:
        """The frame target of the checked ``target`` (the tool placement read from the peer, if needed)."""
        return self.task.frame_target(target, lambda: self._placement(q))

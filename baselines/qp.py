"""Differential IK as a QP with joint and speed limits, solved through qpsolvers."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
import qpsolvers
import scipy.sparse

from powercube_snac import paper
from powercube_snac.controller import Controller
from powercube_snac.costs import Cost
from powercube_snac.exceptions import InvalidInputError, SolverError, SolverNotFound
from powercube_snac.robots.robot import Robot
from powercube_snac.safeguard import BOUND_MARGIN, ClearanceSafeguard
from powercube_snac.scenes import CollisionWorld, Damper, Scene
from powercube_snac.tasks import Task

from ._limits import clearance_cost
from .minimum_norm import check_gain

#: Tolerances for OSQP on the scaled problem (see ``QP.build_problem``).
OSQP_OPTIONS = {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": 20000, "raise_error": False}


#: Backends that take a sparse P (qpsolvers converts, and warns, otherwise).
_SPARSE_SOLVERS = frozenset(qpsolvers.sparse_solvers)


class QP(Controller):
    """min 1/2 ||J dtheta - K e||^2 + 1/2 dtheta^T R dtheta subject to joint and speed limits.

    Bounds: ``lower + margin <= q + dtheta <= upper - margin`` and
    ``|dtheta| <= v_max * dt``. In a scene (``scene=`` or ``clearance=``), one
    velocity damper per pair closer than d_d, ``-g dtheta <= (1 - xi)(d - d_s)``
    (:mod:`powercube_snac.scenes.damper`). The problem is solved on ``dtheta / ||K e||``:
    the cost is homogeneous of degree two, so the solution is the same, but the
    solver's absolute tolerances now mean the same thing at 30 cm and at 0.1 mm.

    Attributes:
        gain: K.
        regularization: R = regularization * I.
        lower: Lower joint bounds [rad].
        upper: Upper joint bounds [rad].
        dt: Sampling period multiplying the speed limits [s].
        margin: Distance kept from the bounds [rad].
        solver: qpsolvers backend name.
        solver_options: Keyword arguments passed to the backend.
        world: The robot in the scene whose pairs get dampers (``None``: no scene).
        damper: The dampers' d_s, d_d and xi.
        clearance_safeguard: Checks each step on the world in a scene (its
            ``activations``: steps solved again or halved), else ``None``.
    """

    name = "qp"
    paper_params: ClassVar[Mapping[str, float]] = {"gain": paper.K_QUADRATIC, "regularization": 1e-3}
    # The QP is the slow one (~0.5 ms a step): fewer gains, regularisation up to 1.
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {
        "gain": (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0),
        "regularization": (1e-3, 1e-2, 0.1, 0.3, 1.0),
    }
    pose_tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {
        "gain": (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0),
        "regularization": (1e-4, 1e-3, 1e-2, 0.1, 1.0),
    }
    keeps_joint_bounds = True
    keeps_clearance = True

    def __init__(
        self,
        robot: Robot,
        *,
        gain: float = paper.K_QUADRATIC,
        regularization: float = 1e-3,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
        dt: float = paper.SAMPLING_PERIOD,
        margin: float = BOUND_MARGIN,
        solver: str = "osqp",
        solver_options: dict[str, Any] | None = None,
        kernel: str = "auto",
        task: str | Task = "position",
        scene: Scene | None = None,
        clearance: Cost | None = None,
        damper: Damper | None = None,
    ) -> None:
        """Create the controller.

        Args:
            robot: Robot model.
            gain: K in (0, 1].
            regularization: Weight of the joint step, positive.
            lower: Lower joint bounds [rad], the robot's by default.
            upper: Upper joint bounds [rad].
            dt: Period of one step [s] (speed limit x dt bounds the step).
            margin: Clearance from the joint bounds [rad], non-negative.
            solver: Any name in ``qpsolvers.available_solvers``.
            solver_options: Backend options; tight tolerances for OSQP by default.
            kernel: Backend of the input checks of ``step`` (the QP itself is qpsolvers').
            task: ``"position"`` (the tip position, the default), ``"pose"`` (position and
                orientation, 6-D) or a :class:`~powercube_snac.tasks.Task`; the law runs on
                its error ``x_d - x`` and Jacobian, in either kernel.
            scene: Obstacles (and self-collision) to keep clear of with the dampers.
            clearance: A cost with a scene, whose scene is kept clear of (what
                ``make_controller`` passes); give ``scene`` or ``clearance``, not both.
            damper: d_s, d_d and xi of the dampers (:class:`~powercube_snac.scenes.Damper`).

        Raises:
            SolverNotFound: ``solver`` is not installed.
        """
        super().__init__(robot, kernel=kernel, task=task)
        self.gain = check_gain(gain)
        if solver not in qpsolvers.available_solvers:
            raise SolverNotFound(solver, qpsolvers.available_solvers)
        if not regularization > 0.0 or not dt > 0.0 or margin < 0.0:
            raise InvalidInputError("regularization and dt must be positive, margin non-negative")
        self.regularization = float(regularization)
        self.lower = np.array(robot.lower if lower is None else lower, dtype=float)
        self.upper = np.array(robot.upper if upper is None else upper, dtype=float)
        if (
            self.lower.shape != (robot.nq,)
            or self.upper.shape != (robot.nq,)
            or np.any(self.upper - self.lower <= 2 * margin)
        ):
            raise InvalidInputError(f"QP bounds need shape ({robot.nq},) and room inside the margin")
        self.dt = float(dt)
        self.margin = float(margin)
        self.solver = solver
        if solver_options is None:
            solver_options = dict(OSQP_OPTIONS) if solver == "osqp" else {}
        self.solver_options = solver_options
        self._step_limit = robot.velocity_limit * self.dt
        self._R = self.regularization * np.eye(robot.nq)
        kept = clearance_cost(robot, scene, clearance, self.lower, self.upper)
        self.world: CollisionWorld | None = (
            None if kept is None or kept.scene is None else kept.scene.world(robot)
        )
        self.damper = Damper() if damper is None else damper
        self.clearance_safeguard: ClearanceSafeguard | None = (
            None if self.world is None else ClearanceSafeguard(self.world, self.damper)
        )

    def build_problem(
        self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray, within: float | None = -1.0
    ) -> tuple[qpsolvers.Problem, float]:
        """The QP on the scaled step y = dtheta / s, and the scale s = ||K e||.

        In a scene, the dampers of the pairs closer than ``within`` (d_d by default;
        ``None``: every pair).

        Returns:
            ``(problem, s)``; the step is ``s * y`` for the solution ``y``.
        """
        target = self.gain * (x_d - x)
        scale = float(np.linalg.norm(target)) or 1.0
        # Clipping both ends to the speed bound also keeps the box non-empty when a
        # joint starts outside the bounds: it then moves back at full speed.
        step = self._step_limit
        lower = np.clip(self.lower + self.margin - q, -step, step)
        upper = np.clip(self.upper - self.margin - q, -step, step)
        P = J.T @ J + self._R
        G = h = None
        if self.world is not None:
            rows = self.damper.rows(self.world, q, within)
            if len(rows.h):
                G, h = rows.G, rows.h / scale
        if self.solver in _SPARSE_SOLVERS:
            P = scipy.sparse.csc_matrix(P)
            G = None if G is None else scipy.sparse.csc_matrix(G)
        problem = qpsolvers.Problem(P, -(J.T @ target) / scale, G, h, lb=lower / scale, ub=upper / scale)
        return problem, scale

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Solve the QP; a failed solve raises :class:`SolverError`, never returns None.

        In a scene the step is checked on the world: a step that a pair farther
        than d_d (so without a damper) closes too fast is solved again with every
        pair's damper, then :meth:`ClearanceSafeguard.verified
        <powercube_snac.safeguard.ClearanceSafeguard.verified>` halves what the
        linearised rows still let through.
        """
        problem, scale = self.build_problem(q, x, J, x_d)
        dq = self._solve(problem, q) * scale
        guard = self.clearance_safeguard
        if guard is None:
            return dq
        now, changed = min(guard.world.clearance(q), self.damper.detection_distance), False
        if guard.world.clearance(q + dq) < guard.floor(now):
            problem, scale = self.build_problem(q, x, J, x_d, within=None)
            dq, changed = self._solve(problem, q) * scale, True
        out = guard.verified(q, dq, now)
        guard.activations += int(changed or out is not dq)
        return out

    def _solve(self, problem: qpsolvers.Problem, q: np.ndarray) -> np.ndarray:
        try:
            solution = qpsolvers.solve_problem(problem, solver=self.solver, **self.solver_options)
        except Exception as exc:  # backend internals must not leak
            raise SolverError(f"QP solver {self.solver!r} failed: {exc}") from exc
        if not solution.found or solution.x is None:
            raise SolverError(
                f"QP solver {self.solver!r} found no solution at q = {np.round(q, 4).tolist()} "
                "(check the bounds, or try another solver)"
            )
        return np.asarray(solution.x)

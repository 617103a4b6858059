"""The base of every task: what a task answers for, so that generic code never tests its type.

A task turns a configuration and a target into the three things every
controller law reads, ``(x, J, x_d)``, such that ``x_d - x`` is the task error
``e`` and ``J`` its Jacobian (``e`` shrinks by ``J dtheta`` to first order).
The tip position is always the first three entries of ``x`` (a critic keeps its
zones over it), and the first of the task's error measures.

Besides the kinematics a task owns what is task-specific elsewhere: its
targets and their check, the targets of the experiments (a fixed one, random
reachable ones, those along a path), its named error measures and the metrics
and report columns made of them, the exact error Jacobian the optimum needs,
and its training space (:mod:`.space`).
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np
import pinocchio as pin

from .. import paper
from ..columns import Column, Figure
from ..exceptions import ExperimentNotApplicable

if TYPE_CHECKING:
    from ..kernels import Kernel
    from ..robots.robot import Robot
    from .space import TrainingSpace

#: ``(q, target) -> (x, J, x_d)`` at a checked configuration: the kinematics a controller's step binds once
#: (the arrays may be buffers of the calling thread that its next step overwrites).
Stepper = Callable[[np.ndarray, object], tuple[np.ndarray, np.ndarray, np.ndarray]]


class ErrorMeasure(NamedTuple):
    """One named error of a task, in SI units, and how the reports show it.

    Attributes:
        name: Key in the task's error mappings (``"position"``, ``"orientation"``).
        unit: Unit of the reports (``"mm"``, ``"mrad"``).
        scale: Factor from SI ([m], [rad]) to ``unit``.
        tolerance: "Reached" below this [SI] (0.1 mm, 0.1 mrad).
        tracking_tolerance: Per-instant iteration stops below this [SI] (the paper's
            epsilon_max for the position; the experiment may override it).
    """

    name: str
    unit: str
    scale: float
    tolerance: float
    tracking_tolerance: float


#: The tip position error ||p_d - p|| [m], the first measure of every task.
POSITION = ErrorMeasure("position", "mm", 1e3, paper.ACCURACY, paper.EPSILON_MAX)


class ErrorRecord(abc.ABC):
    """What a task's metrics read of one run: its errors per instant."""

    @property
    @abc.abstractmethod
    def errors(self) -> Mapping[str, np.ndarray]:
        """Per measure name, the error [SI] at every instant, ``(T + 1,)``."""


class Task(abc.ABC):
    """A task space: its dimension, its targets, ``(x, J, x_d)`` and its errors at a configuration."""

    #: Name in reports, files and commands: ``"position"``, ``"pose"``, ...
    name: ClassVar[str]
    #: Dimension m of the error e.
    dim: ClassVar[int]
    #: The task's error measures, the tip position first.
    measures: ClassVar[tuple[ErrorMeasure, ...]] = (POSITION,)
    #: Prefix of the experiment rows of this task (``"pose-"``: ``pose-fixed-target``); the
    #: paper's position task has none, as SPEC section 8 names its rows.
    experiment_prefix: ClassVar[str] = ""
    #: Whether a comparison of this task runs the peer libraries (Pink, mink) by default.
    peers_by_default: ClassVar[bool] = False
    #: The critic kind ``ps.train(..., critic=None)`` makes for this task (``powercube_snac.critics``):
    #: ``"zone"``, the paper's critic trained by eq. (9), or ``"rpc"``, the fitted Rayleigh-premise one.
    default_critic: ClassVar[str] = "zone"
    #: The controller class attribute holding the gains the tuning search tries on this task
    #: (:attr:`Controller.tuning_grid <powercube_snac.Controller.tuning_grid>` for the position task).
    tuning_grid_attribute: ClassVar[str] = "tuning_grid"

    # -- targets ------------------------------------------------------------------
    @abc.abstractmethod
    def check_target(self, target: object) -> object:
        """The target in the form :meth:`kinematics` reads, or :class:`InvalidInputError`."""

    def target_checker(self, kernel: Kernel) -> Callable[[object], object]:
        """:meth:`check_target` as a controller binds it (with ``kernel``'s fast check, if any)."""
        return self.check_target

    def step_target(self, target: object) -> object:
        """The checked ``target`` in the form a controller's ``step`` takes (the check's result)."""
        return target

    def target_position(self, target: object) -> np.ndarray:
        """The tip position [m] the checked ``target`` asks for, ``(3,)``."""
        return np.asarray(target, dtype=float)[:3]

    @abc.abstractmethod
    def fixed_target(
        self, robot: Robot, position: np.ndarray, bounds: tuple[np.ndarray, np.ndarray], box: tuple[Any, Any]
    ) -> object:
        """The fixed-target experiment's target at the tip position ``position`` [m].

        Args:
            robot: The robot.
            position: Tip position of the target [m].
            bounds: The cost's joint bounds [rad] the target must be reachable inside.
            box: The experiment's box of tips [m].
        """

    @abc.abstractmethod
    def random_targets(
        self,
        robot: Robot,
        n: int,
        rng: np.random.Generator,
        box: tuple[Any, Any],
        bounds: tuple[np.ndarray, np.ndarray],
    ) -> Sequence[Any] | np.ndarray:
        """``n`` random targets whose tip lies in ``box`` [m], reachable inside ``bounds`` [rad]."""

    def reachable_targets(
        self,
        robot: Robot,
        n: int,
        rng: np.random.Generator,
        box: tuple[Any, Any],
        bounds: tuple[np.ndarray, np.ndarray],
    ) -> Sequence[Any] | np.ndarray:
        """``n`` targets each reached at a seeded configuration inside ``bounds`` whose tip lies in ``box``.

        The benchmark's targets (a random configuration's tool placement, as IK
        benchmarks draw them). The default is :meth:`random_targets`, for tasks whose
        random targets are reachable by construction.
        """
        return self.random_targets(robot, n, rng, box, bounds)

    @abc.abstractmethod
    def path_targets(
        self, robot: Robot, points: np.ndarray, q0: np.ndarray, angles: np.ndarray
    ) -> Sequence[Any] | np.ndarray:
        """The targets along tip positions ``points`` ``(T + 1, 3)`` [m] of a path started at ``q0``.

        What the task asks besides the tip follows the start: the pose task holds
        the orientation at ``q0``, turned about the world's vertical by
        ``angles[k]`` [rad] at point k; the position task ignores ``angles``.
        """

    # -- kinematics ---------------------------------------------------------------
    @abc.abstractmethod
    def kinematics(
        self, robot: Robot, q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, J, x_d)`` at the checked configuration ``q`` for the checked ``target``."""

    def stepper(self, robot: Robot, kernel: Kernel) -> Stepper:
        """The kinematics a controller's ``step`` calls: the target checked, then ``(x, J, x_d)``.

        Bound once per controller (``kernel`` is the controller's backend); the
        default checks with :meth:`check_target` and calls :meth:`kinematics`.
        """
        check, kinematics = self.check_target, self.kinematics

        def step_inputs(q: np.ndarray, target: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return kinematics(robot, q, check(target))

        return step_inputs

    # -- what a frame-task peer (Pink, mink) asks --------------------------------------
    def frame_costs(self) -> tuple[float, float] | None:
        """The (position, orientation) costs of a tool-frame task equal to this task; ``None``: none is."""
        return None

    def frame_target(self, target: object, placement: Callable[[], pin.SE3]) -> pin.SE3:
        """The tool-frame target of the checked ``target``; ``placement()`` gives the tool's, if needed.

        Raises:
            ExperimentNotApplicable: No frame task is this task (:meth:`frame_costs` is ``None``).
        """
        raise ExperimentNotApplicable(f"no tool-frame task of Pink or mink is the {self.name!r} task")

    def target_from_values(self, robot: Robot, q: np.ndarray, x_d: np.ndarray) -> object:
        """The checked target whose task value at ``q`` is ``x_d`` (what :meth:`kinematics` inverts).

        Raises:
            ExperimentNotApplicable: The task cannot rebuild it.
        """
        raise ExperimentNotApplicable(f"the {self.name!r} task cannot rebuild a target from its values")

    # -- errors -------------------------------------------------------------------
    @abc.abstractmethod
    def errors(self, robot: Robot, q: object, target: object) -> dict[str, float]:
        """Every measure's error [SI] of ``q`` against ``target``, by measure name."""

    def error_table(self, robot: Robot, Q: np.ndarray, target: object) -> dict[str, np.ndarray]:
        """:meth:`errors` at every configuration of ``Q`` ``(n, nq)``: per measure, ``(n,)``."""
        rows = [self.errors(robot, q, target) for q in Q]
        return {m.name: np.array([row[m.name] for row in rows]) for m in self.measures}

    def error_batch(self, robot: Robot, Q: np.ndarray, target: object) -> np.ndarray:
        """The errors ``e = x_d - x`` at configurations ``Q`` ``(n, nq)``, ``(n, m)`` (the optimum's)."""
        out = np.empty((len(Q), self.dim))
        for i, q in enumerate(Q):
            x, _, x_d = self.kinematics(robot, q, target)
            out[i] = x_d - x
        return out

    def error_jacobian_batch(
        self, robot: Robot, Q: np.ndarray, target: object
    ) -> tuple[np.ndarray, np.ndarray]:
        """The errors at ``Q`` and their exact Jacobians, negated: ``(n, m)`` and ``(n, m, nq)``.

        ``G_k = -de/dtheta`` at theta_k, so that ``e`` shrinks by ``G dtheta`` to
        first order: the optimum's residual. The default is the task's ``J``,
        exact where ``J`` is the derivative of ``x - x_d``; tasks whose ``J`` is
        only first-order at zero error (the pose task) override it.
        """
        E, G = np.empty((len(Q), self.dim)), np.empty((len(Q), self.dim, robot.nq))
        for i, q in enumerate(Q):
            x, G[i], x_d = self.kinematics(robot, q, target)
            E[i] = x_d - x
        return E, G

    # -- metrics and columns --------------------------------------------------------
    @abc.abstractmethod
    def positioning_fields(self, runs: Sequence[ErrorRecord]) -> dict[str, Any]:
        """The task's own metrics of positioning runs (JSON names), beside the experiment's."""

    @abc.abstractmethod
    def positioning_columns(self) -> list[Column]:
        """The report columns of :meth:`positioning_fields`."""

    def tracking_fields(self, run: ErrorRecord) -> dict[str, Any]:
        """Max and rms over the instants of each measure but the tip position (in the report's unit)."""
        out: dict[str, Any] = {}
        for measure in self.measures[1:]:
            values = np.asarray(run.errors[measure.name])[1:] * measure.scale
            prefix = f"tracking_{measure.name}_error_{measure.unit}"
            out[f"{prefix}_max"] = float(values.max()) if values.size else None
            out[f"{prefix}_rms"] = float(np.sqrt(np.mean(values**2))) if values.size else None
        return out

    def tracking_columns(self) -> list[Column]:
        """The report columns of :meth:`tracking_fields`."""
        return [
            Figure(f"{stat} [{m.unit}]", f"tracking_{m.name}_error_{m.unit}_{stat}")
            for m in self.measures[1:]
            for stat in ("max", "rms")
        ]

    def tracking_tolerances(self, epsilon_max: float) -> dict[str, float]:
        """Per measure, the predicted error below which an instant's iteration stops [SI]."""
        return {
            self.measures[0].name: epsilon_max,
            **{m.name: m.tracking_tolerance for m in self.measures[1:]},
        }

    # -- training -----------------------------------------------------------------
    @abc.abstractmethod
    def training_space(self, robot: Robot) -> TrainingSpace:
        """How training draws this task's targets and computes ``(x, J, x_d)`` for batches."""

    # -- identity -----------------------------------------------------------------
    def params(self) -> dict[str, object]:
        """What rebuilds the task with :func:`~powercube_snac.tasks.make_task` (saved with critics)."""
        return {"name": self.name}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Task) and self.params() == other.params()

    def __hash__(self) -> int:
        return hash(tuple(sorted(self.params().items())))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params().items() if k != "name")
        return f"{type(self).__name__}({args})"


def steps_within(run: ErrorRecord, measures: Sequence[ErrorMeasure]) -> int | None:
    """Steps until every one of ``measures`` is below its tolerance (``None`` if never)."""
    inside = np.ones(len(run.errors[measures[0].name]), dtype=bool)
    for measure in measures:
        inside &= np.asarray(run.errors[measure.name]) < measure.tolerance
    below = np.flatnonzero(inside)
    return int(below[0]) if below.size else None


def steps_summary(runs: Sequence[ErrorRecord], measures: Sequence[ErrorMeasure]) -> np.ndarray:
    """Per run, the steps until ``measures`` are all within tolerance (``inf`` if never)."""
    reached = [steps_within(run, measures) for run in runs]
    return np.array([np.inf if r is None else r for r in reached], dtype=float)

"""Typed records of experiment runs: one closed-loop run, and all runs of one experiment row."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..tasks import ErrorRecord, Task, as_task
from .metrics import Metrics

if TYPE_CHECKING:
    from ..controller import Controller
    from ..costs import Cost


@dataclass(frozen=True)
class Trajectory(ErrorRecord):
    """One closed-loop run, step by step.

    Attributes:
        q: Configurations theta_0..theta_T [rad], ``(T+1, nq)``.
        x: Tip positions [m], ``(T+1, 3)``.
        x_d: Desired tip positions at those instants [m], ``(T+1, 3)``.
        dq: Realised joint increments theta_{k+1} - theta_k [rad], ``(T, nq)``: the step
            the arm made after the plant stopped it at its hardware limits.
        step_us: Wall time of every controller call [us].
        cost: Integral cost 1/2 sum(e^T Q e + dtheta^T R dtheta) of the run, charged for the
            realised steps ``dq`` (one accounting for every controller and the optimum).
        iterations: Controller iterations per instant (tracking), else ``None``.
        failure: Why the run stopped early (solver failure, non-finite step), else ``None``.
        dq_commanded: The steps the controller asked for, where they can differ from ``dq``
            (positioning runs), else ``None``.
        commanded_cost: The integral cost charged for ``dq_commanded`` instead (reported
            beside ``cost``, labelled), else ``None``.
        task_errors: The task's errors besides the tip position's, per measure name, at
            every instant [SI], ``(T+1,)`` each (the pose task's ``"orientation"`` [rad]);
            empty for the position task (``x``, ``x_d`` give the tip's in every task).
        target: The task target of a positioning run in the form a controller's ``step``
            takes (the tip position, the 4 x 4 transform of a pose), else ``None``.
    """

    q: np.ndarray
    x: np.ndarray
    x_d: np.ndarray
    dq: np.ndarray
    step_us: np.ndarray
    cost: float
    iterations: np.ndarray | None = None
    failure: str | None = None
    dq_commanded: np.ndarray | None = None
    commanded_cost: float | None = None
    task_errors: Mapping[str, np.ndarray] = field(default_factory=dict)
    target: Any = None

    @property
    def task_target(self) -> Any:
        """The target the run steered to: ``target``, or the tip target ``x_d[0]`` [m]."""
        return self.x_d[0] if self.target is None else self.target

    @property
    def e(self) -> np.ndarray:
        """Tip position errors x_d - x_c [m], ``(T+1, 3)``."""
        return self.x_d - self.x

    @property
    def error_norm(self) -> np.ndarray:
        """||x_d - x_c|| [m], ``(T+1,)``."""
        return np.linalg.norm(self.e, axis=1)

    @property
    def errors(self) -> dict[str, np.ndarray]:
        """Every measure of the task at every instant: the tip position's, then ``task_errors``."""
        return {"position": self.error_norm, **self.task_errors}

    def first_step_below(self, tolerance: float) -> int | None:
        """Steps taken until ||x_d - x_c|| < ``tolerance`` [m] (``None`` if never)."""
        below = np.flatnonzero(self.error_norm < tolerance)
        return int(below[0]) if below.size else None


@dataclass(frozen=True)
class ExperimentResult:
    """All runs of one experiment with one controller under one cost.

    Attributes:
        experiment: The row's experiment name (``"fixed-target"``, ``"pose-fixed-target"``,
            ...: the experiment's name with its task's prefix).
        cost: Cost name.
        controller: Controller name.
        trajectories: The runs.
        metrics: Their metrics (a record of the experiment's kind).
        settings: ``"paper"`` (the paper's gains), ``"tuned"`` (gains from the tuning
            search of :mod:`powercube_snac.comparison.tuning`), or ``None`` (the
            optimal reference, which has no gains).
        params: The gains the controller ran with.
        task: The task the controller solved (:mod:`powercube_snac.tasks`).
    """

    experiment: str
    cost: str
    controller: str
    trajectories: tuple[Trajectory, ...]
    metrics: Metrics
    settings: str | None = "paper"
    params: dict[str, Any] = field(default_factory=dict)
    task: Task = field(default_factory=as_task)

    @classmethod
    def of_runs(
        cls,
        name: str,
        controller: Controller,
        cost: Cost,
        trajectories: Sequence[Trajectory],
        metrics: Metrics,
    ) -> ExperimentResult:
        """The row of experiment ``name`` (the task prefix added): ``controller``'s runs under ``cost``."""
        task = controller.task
        return cls(
            task.experiment_prefix + name, cost.name, controller.name, tuple(trajectories), metrics, task=task
        )

    @property
    def label(self) -> str:
        """The row's name in tables: the controller, ``[tuned]`` appended for tuned gains."""
        return self.controller if self.settings != "tuned" else f"{self.controller} [tuned]"

    def to_json(self) -> dict[str, Any]:
        """One row of the ``results`` list of the compare JSON."""
        row: dict[str, Any] = {
            "experiment": self.experiment,
            "cost": self.cost,
            "controller": self.controller,
            "task": self.task.name,
            "metrics": self.metrics.to_json(),
        }
        task_params = {k: v for k, v in self.task.params().items() if k != "name"}
        if task_params:
            row["task_params"] = task_params
        if self.settings is not None:
            row["settings"] = self.settings
            row["params"] = dict(self.params)
        return row


def finite_or_none(value: float) -> float | None:
    """``value`` as a float, or ``None`` if it is infinite or NaN."""
    value = float(value)
    return value if math.isfinite(value) else None

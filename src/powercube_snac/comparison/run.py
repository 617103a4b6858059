"""Run every experiment x cost x controller on one robot (the engine of ``compare``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import numpy as np

from ..controller import CriticSource
from ..controllers import CONTROLLERS, controller_class, default_controllers, make_controller
from ..costs import Cost
from ..environment import describe_environment
from ..exceptions import ExperimentNotApplicable, PeerDependencyError, UnknownNameError
from ..experiments import EXPERIMENTS, Experiment, ExperimentResult, Settings, find_experiment
from ..experiments.clearance import measured
from ..experiments.setup import WatchedJoint
from ..optimal import add_optimal_reference
from ..robots.robot import Robot
from ..tasks import Task, as_task


@dataclass
class Comparison:
    """Results of a comparison run.

    Attributes:
        robot: Robot name.
        settings: The settings used.
        results: One result per experiment x cost x controller.
        meta: Machine, versions and the like.
        skipped: Experiment x cost x controller runs not made, each with the reason.
        task: Name of the task every controller solved (each row carries it too).
    """

    robot: str
    settings: Settings
    results: list[ExperimentResult] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)
    task: str = "position"

    def find(
        self, experiment: str, cost: str, controller: str, settings: str | None = "paper"
    ) -> ExperimentResult | None:
        """The result of one experiment row x cost x controller (``paper`` or ``tuned`` row), if run.

        The optimal reference row is found under any ``settings``.
        """
        for result in self.results:
            if (result.experiment, result.cost, result.controller) == (experiment, cost, controller) and (
                result.settings in (settings, None)
            ):
                return result
        return None

    def to_json(self) -> dict[str, Any]:
        """The SPEC section 8 JSON document."""
        return {
            "robot": self.robot,
            "results": [result.to_json() for result in self.results],
            "settings": {
                "seed": self.settings.seed,
                "runs": self.settings.runs,
                "steps": self.settings.steps,
                "cycles": self.settings.cycles,
                "box": [np.asarray(b).tolist() for b in self.settings.box],
                "stereo": self.settings.stereo.to_json(),
                "optimal": self.settings.optimal,
                "ellipse_starts": self.settings.ellipse_starts,
                "watched_joint": watched_json(self.settings.watched_joint),
                "tuned": [
                    {"experiment": e, "cost": c, "controller": n, "params": dict(p)}
                    for (e, c, n), p in (self.settings.tuned or {}).items()
                ],
            },
            "skipped": self.skipped,
            "paper": [
                {"experiment": e, "cost": c, "figures": dict(figures)}
                for (e, c), figures in self.settings.figures.items()
            ],
            "meta": self.meta,
        }


def watched_json(watched: WatchedJoint | None) -> dict[str, Any] | None:
    """The joint the tables watch, as the compare JSON holds it (``None``: none)."""
    if watched is None:
        return None
    return {"joint": watched.joint, "label": watched.label, "bound": watched.bound}


def check_names(kind: str, names: Sequence[str], valid: Sequence[str]) -> list[str]:
    """Return ``names`` if every one is valid, else raise :class:`UnknownNameError`."""
    for name in names:
        if name not in valid:
            raise UnknownNameError(kind, name, valid)
    return list(names)


def machine() -> dict[str, Any]:
    """Where the comparison ran (for the report)."""
    return dict(describe_environment())


def _skip_reason(
    experiment: Experiment, task: Task, name: str, cost: Cost, critics: CriticSource | None
) -> str | None:
    """Why ``name`` does not run in ``experiment`` under ``cost``, or ``None`` if it does.

    A controller that learns online runs only where the experiment feeds it
    measurements; one whose run would repeat another controller's is left out.
    """
    cls = controller_class(name)
    if cls.learns_online and not experiment.measures:
        measuring = [e.row_name(task) for e in EXPERIMENTS.values() if e.measures and e.runs_for(task)]
        return f"{name} runs only in {', '.join(measuring)}"
    try:
        return cls.duplicate_of(cost, critics)
    except ExperimentNotApplicable as exc:
        return str(exc)


def _run_rows(
    comparison: Comparison,
    experiment: Experiment,
    task: Task,
    robot: Robot,
    cost: Cost,
    name: str,
    critics: CriticSource | None,
) -> None:
    """The ``paper`` row of one controller and, where it has tuned gains, its ``tuned`` row."""
    settings, row = comparison.settings, experiment.row_name(task)
    label = f"{row} / {cost.name} / {name}"
    tuned = (settings.tuned or {}).get((row, cost.name, name))
    for kind, params in [("paper", None)] + ([("tuned", tuned)] if tuned is not None else []):
        try:
            controller = make_controller(name, robot, cost, task=task, critics=critics, params=params)
            # The row's controller for the cost in another scene (experiments with scenes of their own).
            build = partial(make_controller, name, robot, task=task, critics=critics, params=params)
            result = measured(
                experiment.run(controller, cost, replace(settings, controller_for=build)),
                robot,
                settings.scene,
            )
        except (ExperimentNotApplicable, PeerDependencyError) as exc:
            comparison.skipped.append(f"{label if kind == 'paper' else label + ' [tuned]'}: {exc}")
            continue
        used = controller_class(name).report_params(cost, params)
        comparison.results.append(replace(result, settings=kind, params=used))


def run_comparison(
    robot: Robot,
    costs: Sequence[Cost],
    *,
    critics: CriticSource | None,
    experiments: Sequence[str] | None = None,
    controllers: Sequence[str] | None = None,
    settings: Settings | None = None,
    progress: Callable[[str], None] | None = None,
    task: str | Task = "position",
) -> Comparison:
    """Run ``experiments`` x ``costs`` x ``controllers``.

    Args:
        robot: The robot.
        costs: The costs (each gives its own SNAC and the baselines' bounds).
        critics: Builds the SNAC for a cost (``None`` to run baselines only); for the pose
            task, SNACs of the pose task.
        experiments: Names of experiments that run for the task (registry or row names,
            :func:`~powercube_snac.experiments.available_experiments`); by default those
            of :func:`~powercube_snac.experiments.default_experiments`.
        controllers: Names in :data:`~powercube_snac.controllers.CONTROLLERS` (a peer
            that is not installed is skipped with the reason); by default the task's
            (:func:`~powercube_snac.controllers.default_controllers`).
        settings: Runs, seed, box, ellipse, and whether to add the optimal reference
            (:class:`~powercube_snac.experiments.Settings` defaults: the paper's setup).
        progress: Called with a label after each run.
        task: The task every controller is built for (:mod:`powercube_snac.tasks`). A
            controller that cannot be is skipped with the reason.

    Raises:
        UnknownNameError: An experiment that does not run for the task, or an unknown controller.
    """
    settings = Settings() if settings is None else settings
    checked_task = as_task(task)
    chosen = (
        [e for e in EXPERIMENTS.values() if e.runs_for(checked_task) and e.by_default]
        if experiments is None
        else [find_experiment(name, checked_task) for name in experiments]
    )
    controllers = default_controllers(checked_task) if controllers is None else controllers
    check_names("controller", controllers, tuple(CONTROLLERS))
    comparison = Comparison(robot.name, settings, meta=machine(), task=checked_task.name)
    for experiment in chosen:
        for cost in costs:
            for name in controllers:
                reason = _skip_reason(experiment, checked_task, name, cost, critics)
                if reason is not None:
                    comparison.skipped.append(
                        f"{experiment.row_name(checked_task)} / {cost.name} / {name}: {reason}"
                    )
                else:
                    _run_rows(comparison, experiment, checked_task, robot, cost, name, critics)
                if progress is not None:
                    progress(f"{experiment.row_name(checked_task)} / {cost.name} / {name}")
    if settings.optimal:
        add_optimal_reference(comparison, robot, costs, progress=progress)
    return comparison

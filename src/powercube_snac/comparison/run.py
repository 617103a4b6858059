"""Run every experiment x cost x controller on one robot (the engine of ``compare``)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import paper
from ..controller import Controller, CriticSource
from ..controllers import CONTROLLERS, controller_class, default_controllers, make_controller
from ..costs import Cost
from ..environment import describe_environment
from ..exceptions import ExperimentNotApplicable, PeerDependencyError, UnknownNameError
from ..experiments import EllipsePath, ExperimentResult, ellipse, fixed_target, random_targets
from ..experiments.ellipse_starts import STARTS as ELLIPSE_STARTS
from ..experiments.ellipse_starts import ellipse_from_starts
from ..experiments.pose import pose_ellipse, pose_fixed_target, pose_random_targets
from ..experiments.setup import Setup
from ..experiments.stereo import StereoSetup, stereo_ellipse
from ..experiments.tracking import tracking_family
from ..optimal import add_optimal_reference
from ..robots.robot import Robot
from ..tasks import Task, as_task


@dataclass(frozen=True)
class Settings:
    """What the experiments are run with.

    Attributes:
        seed: Seed of every random start and target.
        runs: Random starts (fixed target), start-target pairs (random targets) and
            paths (tracking).
        steps: Steps of a positioning run.
        cycles: Ellipse cycles.
        box: Box of starts and targets [m] (the critic's box).
        fixed_target: Target of the fixed-target experiment [m].
        ellipse: The ellipse.
        ellipse_start: Start configuration of the ellipse (``None``: IK, see ``ellipse_start``).
        stereo: Rig, real arm and prediction of the stereo-ellipse experiment.
        optimal: Add the ``optimal`` reference row (the optimum of the integral cost, run by
            run) and the controllers' cost ratios to it after the positioning experiments
            (:mod:`powercube_snac.optimal`).
        ellipse_starts: Seeded starts of the ``ellipse-starts`` experiment.
        tuned: Tuned gains by (experiment, cost, baseline) (:func:`.tuning.load_tuned`); each
            entry adds a ``tuned`` row beside the baseline's ``paper`` row. ``None``: none.
    """

    seed: int = 0
    runs: int = 50
    steps: int = 150
    cycles: int = 1
    box: tuple[np.ndarray, np.ndarray] = (paper.CUBE_LOWER, paper.CUBE_UPPER)
    fixed_target: np.ndarray = field(default_factory=lambda: paper.FIXED_TARGET.copy())
    ellipse: EllipsePath = field(default_factory=EllipsePath)
    ellipse_start: np.ndarray | None = None
    stereo: StereoSetup = field(default_factory=StereoSetup)
    optimal: bool = True
    ellipse_starts: int = ELLIPSE_STARTS
    tuned: Mapping[tuple[str, str, str], Mapping[str, float]] | None = None

    @classmethod
    def of(cls, setup: Setup, **run: Any) -> Settings:
        """Settings placing the experiments by ``setup`` (box, fixed target, ellipse); ``run``: the rest."""
        return cls(box=setup.box, fixed_target=setup.fixed_target, ellipse=setup.ellipse, **run)


#: An experiment: (controller, cost, settings) -> result.
Experiment = Callable[[Controller, Cost, Settings], ExperimentResult]


def _fixed(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return fixed_target(
        controller, cost, target=s.fixed_target, starts=s.runs, steps=s.steps, seed=s.seed, box=s.box
    )


def _random(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return random_targets(controller, cost, runs=s.runs, steps=s.steps, seed=s.seed, box=s.box)


def _ellipse(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return ellipse(controller, cost, path=s.ellipse, start=s.ellipse_start, cycles=s.cycles)


def _ellipse_starts(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return ellipse_from_starts(
        controller, cost, path=s.ellipse, starts=s.ellipse_starts, seed=s.seed, cycles=s.cycles
    )


def _stereo(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return stereo_ellipse(
        controller, cost, setup=s.stereo, seed=s.seed, path=s.ellipse, start=s.ellipse_start, cycles=s.cycles
    )


def _tracking(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return tracking_family(controller, cost, paths=s.runs, seed=s.seed, box=s.box)


#: Experiments by name, in report order. Other modules may register more.
EXPERIMENTS: dict[str, Experiment] = {
    "fixed-target": _fixed,
    "random-targets": _random,
    "ellipse": _ellipse,
    "ellipse-starts": _ellipse_starts,
    "stereo-ellipse": _stereo,
    "tracking": _tracking,
}

#: Turn of the turning pose ellipse about the vertical over one cycle [rad] (a quarter turn).
POSE_ELLIPSE_TURN = 0.5 * np.pi


def _pose_fixed(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return pose_fixed_target(
        controller, cost, position=s.fixed_target, starts=s.runs, steps=s.steps, seed=s.seed, box=s.box
    )


def _pose_random(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return pose_random_targets(controller, cost, runs=s.runs, steps=s.steps, seed=s.seed, box=s.box)


def _pose_ellipse(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return pose_ellipse(controller, cost, path=s.ellipse, start=s.ellipse_start, cycles=s.cycles)


def _pose_ellipse_turning(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return pose_ellipse(
        controller, cost, path=s.ellipse, start=s.ellipse_start, cycles=s.cycles, turn=POSE_ELLIPSE_TURN
    )


#: Experiments of the pose task by name, in report order (``compare --task pose``).
POSE_EXPERIMENTS: dict[str, Experiment] = {
    "pose-fixed-target": _pose_fixed,
    "pose-random-targets": _pose_random,
    "pose-ellipse": _pose_ellipse,
    "pose-ellipse-turning": _pose_ellipse_turning,
}

#: The experiments of each task.
TASK_EXPERIMENTS: dict[str, dict[str, Experiment]] = {"position": EXPERIMENTS, "pose": POSE_EXPERIMENTS}

#: Experiments that feed a controller measured transitions: the only ones a controller that
#: learns online (snac-online) runs in; elsewhere it would be the frozen snac under another name.
MEASURING_EXPERIMENTS: tuple[str, ...] = ("stereo-ellipse",)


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
        """The result of one experiment x cost x controller (``paper`` or ``tuned`` row), if run.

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
                "tuned": [
                    {"experiment": e, "cost": c, "controller": n, "params": dict(p)}
                    for (e, c, n), p in (self.settings.tuned or {}).items()
                ],
            },
            "skipped": self.skipped,
            "paper": [
                {"experiment": e, "cost": c, "figures": figures} for (e, c), figures in paper.FIGURES.items()
            ],
            "meta": self.meta,
        }


def check_names(kind: str, names: Sequence[str], valid: Sequence[str]) -> list[str]:
    """Return ``names`` if every one is valid, else raise :class:`UnknownNameError`."""
    for name in names:
        if name not in valid:
            raise UnknownNameError(kind, name, valid)
    return list(names)


def machine() -> dict[str, Any]:
    """Where the comparison ran (for the report)."""
    return dict(describe_environment())


def task_experiments(task: str | Task = "position") -> dict[str, Experiment]:
    """The experiments of a task (:data:`TASK_EXPERIMENTS`), by name in report order.

    Raises:
        UnknownNameError: A task without experiments.
    """
    name = as_task(task).name
    if name not in TASK_EXPERIMENTS:
        raise UnknownNameError("task", name, TASK_EXPERIMENTS)
    return TASK_EXPERIMENTS[name]


def run_comparison(
    robot: Robot,
    costs: Sequence[Cost],
    *,
    critics: CriticSource | None,
    experiments: Sequence[str] | None = None,
    controllers: Sequence[str] | None = None,
    settings: Settings = Settings(),
    progress: Callable[[str], None] | None = None,
    task: str | Task = "position",
) -> Comparison:
    """Run ``experiments`` x ``costs`` x ``controllers``.

    Args:
        robot: The robot.
        costs: The costs (each gives its own SNAC and the baselines' bounds).
        critics: Builds the SNAC for a cost (``None`` to run baselines only); for the pose
            task, SNACs of the pose task.
        experiments: Names in the task's experiments (:func:`task_experiments`); all of
            them by default.
        controllers: Names in :data:`~powercube_snac.controllers.CONTROLLERS` (a peer
            that is not installed is skipped with the reason); by default the task's
            (:func:`~powercube_snac.controllers.default_controllers`).
        settings: Runs, seed, box, ellipse, and whether to add the optimal reference.
        progress: Called with a label after each run.
        task: ``"position"`` (:data:`EXPERIMENTS`) or ``"pose"`` (:data:`POSE_EXPERIMENTS`):
            every controller is built for it. A controller that cannot be is skipped with
            the reason.
    """
    checked_task = as_task(task)
    registry = task_experiments(checked_task)
    experiments = list(registry) if experiments is None else experiments
    check_names("experiment", experiments, tuple(registry))
    controllers = default_controllers(checked_task) if controllers is None else controllers
    check_names("controller", controllers, tuple(CONTROLLERS))
    comparison = Comparison(robot.name, settings, meta=machine(), task=checked_task.name)
    for experiment in experiments:
        for cost in costs:
            for name in controllers:
                label = f"{experiment} / {cost.name} / {name}"
                cls = controller_class(name)
                try:
                    repeated = cls.duplicate_of(cost, critics)
                except ExperimentNotApplicable as exc:
                    comparison.skipped.append(f"{label}: {exc}")
                    if progress is not None:
                        progress(label)
                    continue
                if cls.learns_online and experiment not in MEASURING_EXPERIMENTS:
                    comparison.skipped.append(
                        f"{label}: {name} runs only in {', '.join(MEASURING_EXPERIMENTS)}"
                    )
                elif repeated is not None:
                    comparison.skipped.append(f"{label}: {repeated}")
                else:
                    tuned = (settings.tuned or {}).get((experiment, cost.name, name))
                    rows = [("paper", None)] + ([("tuned", tuned)] if tuned is not None else [])
                    for kind, params in rows:
                        try:
                            controller = make_controller(
                                name, robot, cost, task=checked_task, critics=critics, params=params
                            )
                            result = registry[experiment](controller, cost, settings)
                        except (ExperimentNotApplicable, PeerDependencyError) as exc:
                            where = label if kind == "paper" else f"{label} [tuned]"
                            comparison.skipped.append(f"{where}: {exc}")
                            continue
                        used = cls.report_params(cost, params)
                        comparison.results.append(replace(result, settings=kind, params=used))
                if progress is not None:
                    progress(label)
    if settings.optimal:
        add_optimal_reference(comparison, robot, costs, progress=progress)
    return comparison

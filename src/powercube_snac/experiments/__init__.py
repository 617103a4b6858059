"""Experiments of Section VI and beyond, one module per kind, written once for any controller and task.

Kinds: positioning (:mod:`.positioning`: a fixed target, random targets),
tracking (:mod:`.tracking`: the ellipse; :mod:`.families`: from many starts, a
family of paths) and the stereo loop of Section VII (:mod:`.stereo`). Each
experiment is one :class:`Experiment` record, defined with its kind; the
registry :data:`EXPERIMENTS` names them. Adding an experiment is its record (in
its kind's module, or a new module for a new kind) and one line here
(``tests/test_experiment_extension.py`` adds one from the test file).
"""

from __future__ import annotations

from ..exceptions import UnknownNameError
from ..tasks import Task, as_task
from .clearance import SceneCase
from .experiment import Experiment, Runner, row_name
from .families import ELLIPSE_STARTS, TRACKING, ellipse_from_starts, tracking_family
from .metrics import (
    FamilyMetrics,
    Metrics,
    PositioningMetrics,
    SceneFamilyMetrics,
    StartsMetrics,
    StereoMetrics,
    TrackingMetrics,
)
from .obstacles import ELLIPSE_OBSTACLE, SCENE_FAMILY, SELF_COLLISION, SHELF
from .paths import EllipsePath, ellipse_start
from .positioning import FIXED_TARGET, RANDOM_TARGETS, fixed_target, random_targets, run_positioning
from .records import ExperimentResult, Trajectory
from .settings import Settings
from .setup import Setup, WatchedJoint, paper_setup
from .stereo import STEREO_ELLIPSE, stereo_ellipse
from .tracking import ELLIPSE, ELLIPSE_TURNING, ellipse, iterate_instant, run_ellipse

#: Every experiment by name, in report order.
EXPERIMENTS: dict[str, Experiment] = {
    experiment.name: experiment
    for experiment in (
        FIXED_TARGET,
        RANDOM_TARGETS,
        ELLIPSE,
        ELLIPSE_TURNING,
        ELLIPSE_STARTS,
        STEREO_ELLIPSE,
        TRACKING,
        ELLIPSE_OBSTACLE,
        SHELF,
        SCENE_FAMILY,
        SELF_COLLISION,
    )
}


def available_experiments(task: str | Task = "position") -> list[str]:
    """The row names of the experiments that run for ``task``, in report order."""
    checked = as_task(task)
    return [e.row_name(checked) for e in EXPERIMENTS.values() if e.runs_for(checked)]


def default_experiments(task: str | Task = "position") -> list[str]:
    """The row names of the experiments a comparison of ``task`` runs when it names none."""
    checked = as_task(task)
    return [e.row_name(checked) for e in EXPERIMENTS.values() if e.runs_for(checked) and e.by_default]


def find_experiment(name: str, task: str | Task = "position") -> Experiment:
    """The experiment ``name`` runs for ``task``: its registry name, or its row name for the task.

    Raises:
        UnknownNameError: No experiment of that name runs for the task (the message lists them).
    """
    checked = as_task(task)
    for experiment in EXPERIMENTS.values():
        if experiment.runs_for(checked) and name in (experiment.name, experiment.row_name(checked)):
            return experiment
    raise UnknownNameError(f"experiment of the {checked.name} task", name, available_experiments(checked))


__all__ = [
    "EXPERIMENTS",
    "EllipsePath",
    "Experiment",
    "ExperimentResult",
    "FamilyMetrics",
    "Metrics",
    "PositioningMetrics",
    "Runner",
    "SceneCase",
    "SceneFamilyMetrics",
    "Settings",
    "Setup",
    "StartsMetrics",
    "StereoMetrics",
    "TrackingMetrics",
    "Trajectory",
    "WatchedJoint",
    "available_experiments",
    "default_experiments",
    "ellipse",
    "ellipse_from_starts",
    "ellipse_start",
    "find_experiment",
    "fixed_target",
    "iterate_instant",
    "paper_setup",
    "random_targets",
    "row_name",
    "run_ellipse",
    "run_positioning",
    "stereo_ellipse",
    "tracking_family",
]

"""The record of one experiment: what it runs, for which tasks, and how its table looks.

An :class:`Experiment` names its runner (``(controller, cost, settings) ->
result``), the tasks it runs for, its report columns (the kind's and the task's),
its caption and figures, and what the comparison does around it (the optimal
reference, the experiment its tuned gains come from, whether it feeds
measurements to a controller that learns online). One record per experiment,
defined in the module of its kind; the registry is
:data:`powercube_snac.experiments.EXPERIMENTS`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..columns import Column
from ..tasks import Task

if TYPE_CHECKING:
    from ..controller import Controller
    from ..costs import Cost
    from ..robots.robot import Robot
    from ..scenes import Scene
    from .records import ExperimentResult
    from .settings import Settings

#: ``(controller, cost, settings) -> result``: an experiment's run of one controller.
Runner = Callable[["Controller", "Cost", "Settings"], "ExperimentResult"]
#: ``(robot, settings) -> scenes``: the scene of each run of an experiment with scenes of its own.
SceneSource = Callable[["Robot", "Settings"], Sequence["Scene"]]


def row_name(task: Task, name: str) -> str:
    """The name of an experiment's rows for ``task``: its name with the task's prefix."""
    return task.experiment_prefix + name


@dataclass(frozen=True)
class Experiment:
    """One experiment of the comparison.

    Attributes:
        name: Registry name; rows of a task are named with its prefix (:func:`row_name`).
        run: The runner.
        columns: The table's columns for a task (the kind's and the task's); required.
        tasks: Names of the tasks it runs for; ``None``: every task.
        captions: What the table is, printed under its title, by task name.
        plots: Names of the figures of :mod:`powercube_snac.comparison.plots` it gets.
        optimal: Whether it gets the ``optimal`` reference row (positioning experiments).
        tuned_on: The experiment whose tuning set gives its tuned gains; ``None``: untuned.
        measures: Whether it feeds measured transitions back to the controller (only such
            experiments run a controller that learns online).
        by_default: Whether a comparison that names no experiments runs it (the experiments
            with scenes of their own run only when named).
        scenes: The scene each of its runs is in, in run order, for a robot and settings
            (experiments with scenes of their own; the viewer draws them); ``None``: every
            run is in the settings' scene.
    """

    name: str
    run: Runner
    columns: Callable[[Task], Sequence[Column]]
    tasks: tuple[str, ...] | None = None
    captions: Mapping[str, str] = field(default_factory=dict)
    plots: tuple[str, ...] = ()
    optimal: bool = False
    tuned_on: str | None = None
    measures: bool = False
    by_default: bool = True
    scenes: SceneSource | None = None

    def runs_for(self, task: Task) -> bool:
        """Whether the experiment runs for ``task``."""
        return self.tasks is None or task.name in self.tasks

    def row_name(self, task: Task) -> str:
        """The name of its rows for ``task``."""
        return row_name(task, self.name)

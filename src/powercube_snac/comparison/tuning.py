"""Tuned baselines: ``python -m powercube_snac tune``.

The paper runs every baseline at the quadratic SNAC's K = 0.5. A baseline at an
untuned gain is a weak opponent, so the comparison also reports each baseline at
its best setting, found by this documented search:

* **Grid.** Every combination of the baseline's grid (:func:`grids`): the feedback gain
  K (all of them), DLS damping, nullspace-gradient k0, QP regularisation; on the pose
  task (``task="pose"``, the rows ``pose-fixed-target`` and ``pose-random-targets``) the
  pose grids, the peers' gain K and posture cost included.
* **Edges.** With ``extend=True`` (the default; ``python -m powercube_snac tune`` searches
  so) a choice on a grid's edge extends the grid past that edge (geometrically, by the
  ratio of the two outermost values) and the search goes on, until the choice sits
  inside, the parameter's domain ends (K <= 1) or :data:`MAX_EXTENSIONS` values were
  added on that side; the choice records the grid searched and the parameters still on
  an edge.
* **Tuning set.** Seed :data:`TUNING_SEED` (the reported comparison uses seed 0;
  the starts, targets and ellipse starts of the two seeds are different draws):
  :data:`TUNING_RUNS` runs of :data:`TUNING_STEPS` steps per positioning experiment,
  :data:`TUNING_ELLIPSE_STARTS` seeded ellipse starts under the same per-instant
  tracking rule as SNAC (iterate to epsilon_max = 1 cm).
* **Objective.** The scored integral cost (realised steps, the one accounting of
  the comparison): fewest runs with an infinite cost (a joint-limit run that reaches
  a bound) first, then the lowest mean cost of the others. Ties keep the first
  candidate in grid order.
* **Per experiment and cost.** The positioning experiments and the ellipse each get
  their own choice (the SNAC has one setting per cost; its trade-off against R_gain
  is in :mod:`.fronts`).

The choice is written to ``powercube_snac/data/tuned.json`` (committed; the PowerCube's)
or ``data/ARM-tuned.json`` (an example arm's), which ``compare`` reads by the robot's
identity; ``tests/test_tuning.py`` re-runs a part of the search and must
find the same choice.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..controllers import CONTROLLERS, controller_class, make_controller
from ..costs import Cost
from ..exceptions import InvalidInputError, UnknownNameError
from ..experiments import EXPERIMENTS, ExperimentResult, Settings, Setup, find_experiment, paper_setup
from ..experiments.experiment import row_name
from ..robots.robot import Robot
from ..tasks import TASKS, Task, as_task

#: Seed of the tuning set (the reported runs use seed 0).
TUNING_SEED = 1000
#: Runs per positioning experiment in the tuning set.
TUNING_RUNS = 10
#: Steps per tuning run (as the reported runs).
TUNING_STEPS = 150
#: Seeded ellipse starts in the tuning set.
TUNING_ELLIPSE_STARTS = 4
#: Values an edge extension may add on each side of one parameter's grid.
MAX_EXTENSIONS = 4
#: Where a parameter's domain ends above (the feedback gain: K in (0, 1]); a grid is not extended past it.
DOMAIN_MAX = {"gain": 1.0}


def grids(task: str | Task = "position") -> dict[str, dict[str, tuple[float, ...]]]:
    """The grid of each controller tuned on ``task`` (parameter -> values tried), as its class declares it.

    (:attr:`Controller.tuning_grid <powercube_snac.Controller.tuning_grid>` for the position task,
    ``Controller.pose_tuning_grid`` for the pose task; read from the registry at each call, so a
    controller registered later is tuned too.)
    """
    attr = as_task(task).tuning_grid_attribute
    declared = {name: dict(getattr(cls, attr, {})) for name, cls in CONTROLLERS.items()}
    return {name: grid for name, grid in declared.items() if grid}


#: Experiment each reported experiment is tuned on, as its record declares it (the ellipse:
#: seeded starts, not the paper-like start).
TUNED_ON = {name: e.tuned_on for name, e in EXPERIMENTS.items() if e.tuned_on is not None}
#: The committed choice.
TUNED_FILE = "tuned.json"

#: (experiment, cost, controller) -> the tuned params.
TunedTable = Mapping[tuple[str, str, str], dict[str, float]]


@dataclass(frozen=True)
class Score:
    """How one setting did on the tuning set (lower is better, compared as a tuple).

    Attributes:
        infinite_runs: Runs with an infinite integral cost (a joint bound reached).
        mean_cost: Mean integral cost of the other runs (``inf`` if none).
    """

    infinite_runs: int
    mean_cost: float

    @classmethod
    def of(cls, result: ExperimentResult) -> Score:
        """The score of an experiment's runs."""
        return cls.of_costs([t.cost for t in result.trajectories])

    @classmethod
    def of_costs(cls, costs: Sequence[float]) -> Score:
        """The score of runs' integral costs (``inf``: a run that reached a joint bound)."""
        values = np.array(costs, dtype=float)
        finite = values[np.isfinite(values)]
        return cls(int(values.size - finite.size), float(finite.mean()) if finite.size else math.inf)

    def key(self) -> tuple[int, float]:
        """The tuple that orders scores."""
        return (self.infinite_runs, self.mean_cost)

    def to_json(self) -> dict[str, Any]:
        """Plain JSON (``null`` for an infinite mean)."""
        return {
            "infinite_runs": self.infinite_runs,
            "mean_cost": self.mean_cost if math.isfinite(self.mean_cost) else None,
        }


@dataclass(frozen=True)
class Choice:
    """The tuned setting of one baseline on one experiment x cost.

    Attributes:
        experiment: The tuning experiment.
        cost: Cost name.
        controller: Baseline name.
        params: The chosen gains.
        score: Its score on the tuning set.
        paper_score: The score of the paper's setting on the same set.
        candidates: Settings tried.
        task: The task's name.
        searched: The grid searched (the declared one, and the values edge extensions added).
        edges: The parameters whose choice still sits on an edge of ``searched``.
    """

    experiment: str
    cost: str
    controller: str
    params: dict[str, float]
    score: Score
    paper_score: Score
    candidates: int
    task: str = field(default_factory=lambda: as_task().name)
    searched: dict[str, tuple[float, ...]] | None = None
    edges: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """One entry of the tuned file."""
        entry = {
            "experiment": self.experiment,
            "cost": self.cost,
            "controller": self.controller,
            "params": self.params,
            "score": self.score.to_json(),
            "paper_score": self.paper_score.to_json(),
            "candidates": self.candidates,
        }
        if as_task(self.task) != as_task():
            entry["task"] = self.task
        if self.searched is not None:
            entry["grid"] = {name: list(values) for name, values in self.searched.items()}
            entry["edges"] = list(self.edges)
        return entry


def _settings_of(values: Mapping[str, Sequence[float]]) -> list[dict[str, float]]:
    names = list(values)
    return [dict(zip(names, point)) for point in itertools.product(*values.values())]


def _declared(controller: str, task: str | Task) -> dict[str, tuple[float, ...]]:
    tuned = grids(task)
    if controller not in tuned:
        raise UnknownNameError(f"tuned baseline of the {as_task(task).name} task", controller, tuple(tuned))
    return tuned[controller]


def grid(controller: str, task: str | Task = "position") -> list[dict[str, float]]:
    """Every setting of ``controller``'s grid on ``task``, in grid order.

    Raises:
        UnknownNameError: ``controller`` is not tuned on the task.
    """
    return _settings_of(_declared(controller, task))


def _extended(values: dict[str, list[float]], best: Mapping[str, float], added: dict[str, int]) -> bool:
    """Extend ``values`` past each edge ``best`` sits on (in place); whether any grew."""
    grew = False
    for name, axis in values.items():
        if len(axis) < 2:
            continue
        value = best[name]
        for side, edge, inner in (("up", axis[-1], axis[-2]), ("down", axis[0], axis[1])):
            if value != edge or added.get(f"{name} {side}", 0) >= MAX_EXTENSIONS:
                continue
            beyond = float(f"{edge * edge / inner:.3g}")
            if side == "up" and not edge < DOMAIN_MAX.get(name, math.inf):
                continue
            beyond = min(beyond, DOMAIN_MAX.get(name, math.inf))
            if side == "up":
                axis.append(beyond)
            else:
                axis.insert(0, beyond)
            added[f"{name} {side}"] = added.get(f"{name} {side}", 0) + 1
            grew = True
    return grew


def best_setting(scores: Sequence[Score]) -> int:
    """The index of the best score (lowest :meth:`Score.key`); ties keep the first in grid order."""
    return min(range(len(scores)), key=lambda i: scores[i].key())


def tuning_settings(setup: Setup | None = None) -> Settings:
    """The experiments' settings on the tuning set, placed by ``setup`` (the paper's by default)."""
    return Settings.of(
        setup or paper_setup(),
        seed=TUNING_SEED,
        runs=TUNING_RUNS,
        steps=TUNING_STEPS,
        ellipse_starts=TUNING_ELLIPSE_STARTS,
        optimal=False,
    )


def tune(
    robot: Robot,
    cost: Cost,
    controller: str,
    experiment: str,
    *,
    settings: Settings | None = None,
    task: str | Task = "position",
    extend: bool = True,
) -> Choice:
    """Search ``controller``'s grid on ``experiment`` x ``cost`` over the tuning set.

    Args:
        robot: The robot.
        cost: The cost (scored, and its bounds for the limit-aware baselines).
        controller: A name in :func:`grids` of the task.
        experiment: A name in :data:`~powercube_snac.experiments.EXPERIMENTS` that runs for the task.
        settings: The tuning set (:func:`tuning_settings` of the paper's setup by default).
        task: ``"position"`` or ``"pose"``; the choice is recorded under the task's row name.
        extend: Extend the grid past an edge its choice sits on (the module's "Edges"); ``False``:
            the declared grid only.

    Raises:
        UnknownNameError: The controller is not tuned on the task, or the experiment does not run for it.
    """
    checked = as_task(task)
    settings = settings or tuning_settings()
    found = find_experiment(experiment, checked)
    values = {name: list(axis) for name, axis in _declared(controller, checked).items()}
    scores: dict[tuple[tuple[str, float], ...], Score] = {}

    def score(params: Mapping[str, float]) -> Score:
        key = tuple(sorted(params.items()))
        if key not in scores:
            built = make_controller(controller, robot, cost, task=checked, params=params)
            scores[key] = Score.of(found.run(built, cost, settings))
        return scores[key]

    added: dict[str, int] = {}
    while True:
        tried = _settings_of(values)
        best = tried[best_setting([score(params) for params in tried])]
        if not (extend and _extended(values, best, added)):
            break
    edges = tuple(n for n, axis in values.items() if len(axis) > 1 and best[n] in (axis[0], axis[-1]))
    return Choice(
        found.row_name(checked),
        cost.name,
        controller,
        best,
        score(best),
        score(controller_class(controller).paper_params),
        len(scores),
        task=checked.name,
        searched={name: tuple(axis) for name, axis in values.items()},
        edges=edges,
    )


def tune_all(
    robot: Robot,
    costs: Sequence[Cost],
    controllers: Sequence[str] | None = None,
    experiments: Sequence[str] = ("fixed-target", "random-targets", "ellipse-starts"),
    progress: Callable[[str], None] | None = None,
    setup: Setup | None = None,
    task: str | Task = "position",
    extend: bool = True,
) -> list[Choice]:
    """:func:`tune` for every experiment x cost x controller tuned on ``task`` (all by default).

    The experiments are placed by ``setup``. By default the controllers whose dependencies are
    missing (a peer without its library) are left out; one named in ``controllers`` raises
    :class:`~powercube_snac.exceptions.PeerDependencyError` instead.
    """
    settings = tuning_settings(setup)
    if controllers is None:
        names = [name for name in grids(task) if controller_class(name).available()]
    else:
        names = list(controllers)
    choices = []
    for experiment in experiments:
        for cost in costs:
            for name in names:
                choices.append(
                    tune(robot, cost, name, experiment, settings=settings, task=task, extend=extend)
                )
                if progress is not None:
                    progress(f"{experiment} / {cost.name} / {name}: {choices[-1].params}")
    return choices


def document(
    robot: Robot, choices: Sequence[Choice], kept: Sequence[Mapping[str, Any]] = ()
) -> dict[str, Any]:
    """The tuned file: the search's settings and every choice (``kept``: another task's entries, kept)."""
    tasks = sorted({choice.task for choice in choices} | {entry_task(entry) for entry in kept})
    return {
        "robot": robot.name,
        "identity": robot.identity,
        "commands": {task: tune_command(robot, task) for task in tasks},
        "seed": TUNING_SEED,
        "runs": TUNING_RUNS,
        "steps": TUNING_STEPS,
        "ellipse_starts": TUNING_ELLIPSE_STARTS,
        "grids": {name: {k: list(v) for k, v in g.items()} for name, g in grids().items()},
        "pose_grids": {name: {k: list(v) for k, v in g.items()} for name, g in grids("pose").items()},
        "tasks": tasks,
        "objective": "fewest runs with an infinite integral cost, then lowest mean integral cost "
        "(realised steps)",
        "choices": [dict(entry) for entry in kept] + [choice.to_json() for choice in choices],
    }


def tune_command(robot: Robot, task: str) -> str:
    """The command that writes ``robot``'s packaged choices for ``task``."""
    arm = f" --robot {robot.name}" if robot.name != "powercube" else ""
    checked = as_task(task)
    option = "" if checked == as_task() else f" --task {checked.name}"
    return f"python -m powercube_snac tune --write{arm}{option}"


def entry_task(entry: Mapping[str, Any]) -> str:
    """The task of one entry of a tuned file (entries without a ``task`` field are position's)."""
    return str(entry.get("task", as_task().name))


def packaged_file(robot: Robot | None = None) -> Path:
    """Where the committed tuned file of ``robot`` lives (the PowerCube's ``tuned.json`` by default).

    An example arm's is ``ARM-tuned.json``, by its name (whether it exists or not).
    """
    name = TUNED_FILE if robot is None or robot.name == "powercube" else f"{robot.name}-{TUNED_FILE}"
    return Path(str(resources.files("powercube_snac") / "data" / name))


def read_tuned_file(path: Path) -> dict[str, Any]:
    """The contents of a tuned file, checked for its ``choices`` and ``identity``.

    Raises:
        InvalidInputError: The file is missing or is not a tuned file (says how to write one).
    """
    try:
        data = json.loads(path.read_text())
        if not isinstance(data["choices"], list) or not isinstance(data["identity"], str):
            raise TypeError("choices must be a list and identity a string")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidInputError(
            f"{path} is not a tuned-parameters file ({exc}); write one with "
            "python -m powercube_snac tune --out FILE"
        ) from exc
    return data


def load_tuned(robot: Robot, path: str | Path | None = None) -> TunedTable:
    """The tuned params for ``robot``, keyed by (reported experiment row, cost, controller).

    The rows of every task: ``random-targets`` and ``pose-random-targets`` are separate rows
    with separate choices. Without ``path``, the packaged file for the robot (by its name,
    then checked by its identity).

    Returns an empty table when the file was tuned for another robot, or none is packaged
    for it (no tuned rows: tune for it with ``python -m powercube_snac tune --urdf ... --out FILE``).

    Raises:
        InvalidInputError: The file is not a tuned file.
    """
    if path is None:
        path = packaged_file(robot)
        if not path.exists():
            return {}
    data = read_tuned_file(Path(path))
    if data["identity"] != robot.identity:
        return {}
    by_tuning = {(c["experiment"], c["cost"], c["controller"]): dict(c["params"]) for c in data["choices"]}
    return {
        (row_name(task, reported), cost, name): params
        for task in (as_task(task_name) for task_name in TASKS)
        for reported, tuned_on in TUNED_ON.items()
        for (experiment, cost, name), params in by_tuning.items()
        if experiment == row_name(task, tuned_on)
    }

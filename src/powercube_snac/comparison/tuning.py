"""Tuned baselines: ``python -m powercube_snac tune``.

The paper runs every baseline at the quadratic SNAC's K = 0.5. A baseline at an
untuned gain is a weak opponent, so the comparison also reports each baseline at
its best setting, found by this documented search:

* **Grid.** Every combination of the baseline's grid (:func:`grids`): the feedback gain
  K (all of them), DLS damping, nullspace-gradient k0, QP regularisation.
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

The choice is written to ``powercube_snac/data/tuned.json`` (committed), which
``compare`` reads; ``tests/test_tuning.py`` re-runs a part of the search and must
find the same choice.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..controllers import CONTROLLERS, controller_class, make_controller
from ..costs import Cost
from ..exceptions import InvalidInputError, UnknownNameError
from ..experiments import EXPERIMENTS, ExperimentResult, Settings, Setup, find_experiment, paper_setup
from ..robots.robot import Robot

#: Seed of the tuning set (the reported runs use seed 0).
TUNING_SEED = 1000
#: Runs per positioning experiment in the tuning set.
TUNING_RUNS = 10
#: Steps per tuning run (as the reported runs).
TUNING_STEPS = 150
#: Seeded ellipse starts in the tuning set.
TUNING_ELLIPSE_STARTS = 4


def grids() -> dict[str, dict[str, tuple[float, ...]]]:
    """The grid of each tuned controller (parameter -> values tried), as its class declares it.

    (:attr:`Controller.tuning_grid <powercube_snac.Controller.tuning_grid>`; read from the
    registry at each call, so a controller registered later is tuned too.)
    """
    return {name: dict(cls.tuning_grid) for name, cls in CONTROLLERS.items() if cls.tuning_grid}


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
    """

    experiment: str
    cost: str
    controller: str
    params: dict[str, float]
    score: Score
    paper_score: Score
    candidates: int

    def to_json(self) -> dict[str, Any]:
        """One entry of the tuned file."""
        return {
            "experiment": self.experiment,
            "cost": self.cost,
            "controller": self.controller,
            "params": self.params,
            "score": self.score.to_json(),
            "paper_score": self.paper_score.to_json(),
            "candidates": self.candidates,
        }


def grid(controller: str) -> list[dict[str, float]]:
    """Every setting of ``controller``'s grid, in grid order.

    Raises:
        UnknownNameError: ``controller`` is not a tuned baseline.
    """
    tuned = grids()
    if controller not in tuned:
        raise UnknownNameError("tuned baseline", controller, tuple(tuned))
    names = list(tuned[controller])
    return [dict(zip(names, values)) for values in itertools.product(*tuned[controller].values())]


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
    robot: Robot, cost: Cost, controller: str, experiment: str, *, settings: Settings | None = None
) -> Choice:
    """Search ``controller``'s grid on ``experiment`` x ``cost`` over the tuning set.

    Args:
        robot: The robot.
        cost: The cost (scored, and its bounds for the limit-aware baselines).
        controller: A name in :func:`grids`.
        experiment: A name in :data:`~powercube_snac.experiments.EXPERIMENTS`.
        settings: The tuning set (:func:`tuning_settings` of the paper's setup by default).
    """
    settings = settings or tuning_settings()
    run = find_experiment(experiment).run

    def score(params: Mapping[str, float]) -> Score:
        return Score.of(run(make_controller(controller, robot, cost, params=params), cost, settings))

    settings_tried = grid(controller)
    scores = [score(params) for params in settings_tried]
    best = best_setting(scores)
    return Choice(
        experiment,
        cost.name,
        controller,
        settings_tried[best],
        scores[best],
        score(controller_class(controller).paper_params),
        len(settings_tried),
    )


def tune_all(
    robot: Robot,
    costs: Sequence[Cost],
    controllers: Sequence[str] | None = None,
    experiments: Sequence[str] = ("fixed-target", "random-targets", "ellipse-starts"),
    progress: Callable[[str], None] | None = None,
    setup: Setup | None = None,
) -> list[Choice]:
    """:func:`tune` for every experiment x cost x baseline (every tuned one by default), placed by setup."""
    settings = tuning_settings(setup)
    names = list(grids()) if controllers is None else list(controllers)
    choices = []
    for experiment in experiments:
        for cost in costs:
            for name in names:
                choices.append(tune(robot, cost, name, experiment, settings=settings))
                if progress is not None:
                    progress(f"{experiment} / {cost.name} / {name}: {choices[-1].params}")
    return choices


def document(robot: Robot, choices: Sequence[Choice]) -> dict[str, Any]:
    """The tuned file: the search's settings and every choice."""
    return {
        "robot": robot.name,
        "identity": robot.identity,
        "command": "python -m powercube_snac tune --write",
        "seed": TUNING_SEED,
        "runs": TUNING_RUNS,
        "steps": TUNING_STEPS,
        "ellipse_starts": TUNING_ELLIPSE_STARTS,
        "grids": {name: {k: list(v) for k, v in g.items()} for name, g in grids().items()},
        "objective": "fewest runs with an infinite integral cost, then lowest mean integral cost "
        "(realised steps)",
        "choices": [choice.to_json() for choice in choices],
    }


def packaged_file() -> Path:
    """Where the committed tuned file lives."""
    return Path(str(resources.files("powercube_snac") / "data" / TUNED_FILE))


def load_tuned(robot: Robot, path: str | Path | None = None) -> TunedTable:
    """The tuned params for ``robot``, keyed by (reported experiment, cost, controller).

    Returns an empty table when the file was tuned for another robot (no tuned rows:
    tune for it with ``python -m powercube_snac tune --urdf ... --out FILE``).

    Raises:
        InvalidInputError: The file is not a tuned file.
    """
    path = Path(path) if path is not None else packaged_file()
    try:
        data = json.loads(path.read_text())
        choices = data["choices"]
        identity = data["identity"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidInputError(
            f"{path} is not a tuned-parameters file ({exc}); write one with "
            "python -m powercube_snac tune --out FILE"
        ) from exc
    if identity != robot.identity:
        return {}
    by_tuning = {(c["experiment"], c["cost"], c["controller"]): dict(c["params"]) for c in choices}
    return {
        (reported, cost, name): params
        for reported, tuned_on in TUNED_ON.items()
        for (experiment, cost, name), params in by_tuning.items()
        if experiment == tuned_on
    }

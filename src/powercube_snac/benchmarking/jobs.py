"""The benchmark's jobs: train a critic, tune a baseline, run a block of targets, find an optimum.

Each is a top-level function of keyable inputs (:class:`~powercube_snac.engine.Job`),
so it runs the same in this process or on any worker, and its result is stored
under a key of those inputs. A job whose work fails for a reason of the package (a
box the joint bounds cannot reach, a controller that cannot be built) returns a
:class:`Failure` saying why instead of stopping the sweep: the cell is reported as
not run, with the reason.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..comparison.tuning import Score, best_setting, grid
from ..controller import Controller, CriticSource
from ..controllers import SNAC, make_controller, pretrained
from ..costs import Cost
from ..critics import Critic
from ..engine import Keyed
from ..exceptions import PowercubeSnacError
from ..optimal import optimal_run
from ..robots.robot import Robot
from ..tasks import Task
from ..training.loop import train
from .runs import Block, RunRecord, block_draws, run_block


@dataclass(frozen=True)
class Failure:
    """Why a job's work could not be done (the package's error, in one line).

    Attributes:
        reason: The error's type and message.
    """

    reason: str

    @classmethod
    def of(cls, error: BaseException) -> Failure:
        """The failure of ``error``."""
        return cls(f"{type(error).__name__}: {' '.join(str(error).split())}")


@dataclass(frozen=True)
class ControllerSpec:
    """A controller as a job builds it: a registry name, its gains and, for the SNAC family, its critic.

    Attributes:
        name: A name of :data:`~powercube_snac.controllers.CONTROLLERS`.
        params: Gains changed from its paper setting (``None``: the paper's).
        shipped: The shipped critic's name (:data:`~powercube_snac.controllers.SHIPPED`).
        trained: A critic trained by a job: ``Keyed(TrainedCritic, training job's key)``.
    """

    name: str
    params: Mapping[str, float] | None = None
    shipped: str | None = None
    trained: Keyed | None = None

    def critics(self, robot: Robot, task: Task) -> CriticSource | None:
        """What the SNAC family builds from: the shipped or trained SNAC (``None``: no critic)."""
        if self.shipped is not None:
            snac = pretrained(self.shipped, robot, task=task)
        elif self.trained is not None:
            snac = self.trained.value.snac(robot)
        else:
            return None

        def source(cost: Cost) -> SNAC:
            return snac

        return source

    def build(self, robot: Robot, task: Task, cost: Cost) -> Controller:
        """The controller (:func:`~powercube_snac.controllers.make_controller`)."""
        critics = self.critics(robot, task)
        return make_controller(self.name, robot, cost, task=task, critics=critics, params=self.params)


@dataclass(frozen=True)
class TrainedCritic:
    """A critic trained by a job, the cost it was trained for, and what training warned.

    (The critic, not its controller, is the result: a controller holds its kinematics
    bound to the robot, which a store does not pickle.)

    Attributes:
        critic: The trained critic (its task is the SNAC's).
        cost: The cost it was trained for (its R weighs the SNAC's step).
        warnings: The training's warnings, one line each.
    """

    critic: Critic
    cost: Cost
    warnings: tuple[str, ...] = ()

    def snac(self, robot: Robot) -> SNAC:
        """The SNAC of the critic on ``robot`` (as training returns it)."""
        return SNAC(robot, self.critic, self.cost)


@dataclass(frozen=True)
class Tuned:
    """The tuned setting of one baseline.

    Attributes:
        params: The chosen gains (the first best in grid order).
        score: Its score on the tuning set.
        paper_score: The score of the paper's setting there.
        candidates: Settings tried.
    """

    params: dict[str, float]
    score: Score
    paper_score: Score
    candidates: int


@dataclass(frozen=True)
class Optimum:
    """The best optimum found of one run's integral cost (:func:`~powercube_snac.optimal.optimal_run`).

    Attributes:
        cost: Its cost with the controllers' exact rule.
        converged: Whether the solve that produced it met its tolerance.
    """

    cost: float
    converged: bool


def _guarded(work: Callable[[], object]) -> object:
    """``work()``, or the :class:`Failure` of the package's error it raised."""
    try:
        return work()
    except PowercubeSnacError as exc:
        return Failure.of(exc)


def train_critic(
    robot: Robot, task: Task, cost: Cost, box: tuple[np.ndarray, np.ndarray], targets: int, seed: int
) -> TrainedCritic | Failure:
    """A SNAC critic trained for ``robot`` on ``task`` under ``cost`` in ``box`` (Section V-C)."""

    def work() -> TrainedCritic:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            snac = train(robot, cost, task=task, cube=box, targets=targets, seed=seed, progress=False)
        return TrainedCritic(snac.critic, snac.cost, tuple(" ".join(str(w.message).split()) for w in caught))

    return _guarded(work)  # type: ignore[return-value]


def positioning_block(
    robot: Robot,
    task: Task,
    cost: Cost,
    box: tuple[np.ndarray, np.ndarray],
    controller: ControllerSpec,
    block: Block,
) -> list[RunRecord] | Failure:
    """The runs of one block of targets by one controller (:func:`~.runs.run_block`)."""
    return _guarded(lambda: run_block(controller.build(robot, task, cost), cost, box, block))  # type: ignore[return-value]


def tune_baseline(
    robot: Robot,
    task: Task,
    cost: Cost,
    box: tuple[np.ndarray, np.ndarray],
    controller: str,
    block: Block,
) -> Tuned | Failure:
    """Every setting of ``controller``'s grid scored on the tuning set ``block`` (whole-horizon runs).

    The score is ``compare``'s (:class:`~powercube_snac.comparison.tuning.Score`): fewest
    runs with an infinite integral cost, then the lowest mean of the others.
    """

    def work() -> Tuned:
        draws = block_draws(robot, task, cost, box, block.seed, block.index, block.size)

        def score(params: Mapping[str, float] | None) -> Score:
            built = ControllerSpec(controller, params).build(robot, task, cost)
            runs = run_block(built, cost, box, block, draws)
            return Score.of_costs([np.inf if run.cost is None else run.cost for run in runs])

        settings = grid(controller)
        scores = [score(params) for params in settings]
        chosen = best_setting(scores)
        return Tuned(settings[chosen], scores[chosen], score(None), len(settings))

    return _guarded(work)  # type: ignore[return-value]


def optimum(
    robot: Robot,
    task: Task,
    cost: Cost,
    start: np.ndarray,
    target: np.ndarray,
    horizon: int,
    guess: np.ndarray | None,
) -> Optimum | Failure:
    """The optimum of one run's integral cost, warm-started from ``guess`` (the best controller's path)."""

    def work() -> Optimum:
        guesses = {"best controller": guess} if guess is not None else None
        found = optimal_run(robot, cost, start, target, horizon=horizon, guesses=guesses, task=task)
        return Optimum(float(found.cost), bool(found.converged))

    return _guarded(work)  # type: ignore[return-value]

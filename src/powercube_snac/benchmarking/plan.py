"""What the benchmark runs: groups (arm x task x cost), their cells (controller x setting), their jobs.

A cell is one controller at one setting in one group: ``paper`` (the controller's
paper setting; the SNAC family's critic, shipped or trained) or ``tuned`` (the
choice of its tuning job). Its runs are one block job per :data:`~.grid.BLOCK`
targets. Whatever cannot run is a :class:`Skip` with the reason, asked of the
controller class (not installed, learns online, not applicable, a duplicate of
another row) or of the arm (not redundant for the task).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..controllers import controller_class, shipped_for
from ..costs import Cost
from ..engine import Job
from ..exceptions import ExperimentNotApplicable, PowercubeSnacError
from ..tasks import Task
from .grid import BLOCK, TUNING_SEED, Arm, Settings
from .jobs import ControllerSpec, positioning_block, train_critic, tune_baseline
from .runs import Block

#: Why a controller that learns online does not run here.
ONLINE = "learns online from measured transitions, which the benchmark's runs do not feed it"


@dataclass(frozen=True)
class Group:
    """One arm x task x cost: its cells share their starts, targets and optimum.

    Attributes:
        arm: The arm.
        task: The task.
        cost: The cost (the setup's: the paper's theta_4 bound for the PowerCube).
    """

    arm: Arm
    task: Task
    cost: Cost

    @property
    def label(self) -> str:
        """``arm / task / cost``."""
        return f"{self.arm.name} / {self.task.name} / {self.cost.name}"

    def inputs(self) -> dict[str, Any]:
        """The inputs every job of the group takes: robot, task, cost, box."""
        return {"robot": self.arm.robot, "task": self.task, "cost": self.cost, "box": self.arm.setup.box}

    def shipped(self) -> str | None:
        """The name of the group's shipped critic, if any (:data:`~powercube_snac.controllers.SHIPPED`)."""
        return self.cost.name if self.cost.name in shipped_for(self.arm.robot, self.task) else None


@dataclass(frozen=True)
class Skip:
    """A cell (or a group, ``controller`` ``None``) that does not run, and why.

    Attributes:
        robot: Arm name (``None``: every arm).
        task: Task name (``None``: every task).
        cost: Cost name (``None``: every cost).
        controller: Controller name (``None``: every controller).
        setting: ``paper`` or ``tuned`` (``None``: both).
        reason: Why.
    """

    robot: str | None
    task: str | None
    cost: str | None
    controller: str | None
    setting: str | None
    reason: str

    def to_json(self) -> dict[str, Any]:
        """The fields."""
        return dict(self.__dict__)


@dataclass
class Cell:
    """One controller at one setting in one group, and its block jobs.

    Attributes:
        group: The group.
        controller: Controller name.
        setting: ``paper`` or ``tuned``.
        spec: How a job builds it.
        critic: Where its critic came from (``None``: no critic).
        jobs: Its block jobs, in target order.
    """

    group: Group
    controller: str
    setting: str
    spec: ControllerSpec
    critic: dict[str, Any] | None = None
    jobs: list[Job] = field(default_factory=list)

    def params(self) -> dict[str, Any]:
        """The gains it runs with (as ``compare`` reports them)."""
        return controller_class(self.controller).report_params(self.group.cost, self.spec.params)


def blocks(settings: Settings) -> list[Block]:
    """The blocks of ``settings.targets`` targets; the first ``optimal_runs`` take the whole horizon."""
    count = math.ceil(settings.targets / BLOCK)
    return [
        Block(
            seed=settings.seed,
            index=b,
            size=BLOCK,
            count=min(BLOCK, settings.targets - b * BLOCK),
            full=max(0, min(settings.optimal_runs - b * BLOCK, BLOCK)),
            steps=settings.steps,
        )
        for b in range(count)
    ]


def tuning_block(settings: Settings) -> Block:
    """The tuning set: ``tuning_runs`` whole-horizon runs of seed :data:`~.grid.TUNING_SEED`."""
    runs = settings.tuning_runs
    return Block(seed=TUNING_SEED, index=0, size=runs, count=runs, full=runs, steps=settings.steps)


def make_cell(
    group: Group,
    controller: str,
    setting: str,
    spec: ControllerSpec,
    settings: Settings,
    critic: dict[str, Any] | None = None,
) -> Cell:
    """The cell and its block jobs; ``critic``: where its critic came from, if it has one."""
    cell = Cell(group, controller, setting, spec, critic)
    cell.jobs = [
        Job.of(positioning_block, **group.inputs(), controller=spec, block=b) for b in blocks(settings)
    ]
    return cell


def static_skip(controller: str) -> str | None:
    """Why the controller does not run in the benchmark anywhere, from its class (``None``: it may)."""
    cls = controller_class(controller)
    if not cls.available():
        return 'its library is not installed here (pip install "powercube-snac[bench]")'
    if cls.learns_online:
        return ONLINE
    return None


def build_skip(group: Group, spec: ControllerSpec) -> str | None:
    """Why the controller cannot be built for the group (``None``: it can), trying it once here."""
    try:
        spec.build(group.arm.robot, group.task, group.cost)
    except ExperimentNotApplicable as exc:
        return str(exc)
    except PowercubeSnacError as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


def duplicate_skip(group: Group, spec: ControllerSpec) -> str | None:
    """Why a SNAC-family controller's run would repeat another's with this critic (``None``: it does not)."""
    cls = controller_class(spec.name)
    return cls.duplicate_of(group.cost, spec.critics(group.arm.robot, group.task))


def train_job(group: Group, settings: Settings) -> Job:
    """The job training the group's critic (:func:`~.jobs.train_critic`)."""
    return Job.of(train_critic, **group.inputs(), targets=settings.train_targets, seed=settings.train_seed)


def tune_job(group: Group, controller: str, settings: Settings) -> Job:
    """The job tuning ``controller`` in the group (:func:`~.jobs.tune_baseline`)."""
    return Job.of(tune_baseline, **group.inputs(), controller=controller, block=tuning_block(settings))


def groups_of(
    arms: Sequence[Arm], tasks: Sequence[Task], costs: Sequence[str]
) -> tuple[list[Group], list[Skip]]:
    """Every arm x task x cost that runs, and the arm x task pairs that do not (not redundant)."""
    groups, skipped = [], []
    for arm in arms:
        for task in tasks:
            reason = arm.not_redundant(task)
            if reason is not None:
                skipped.append(Skip(arm.name, task.name, None, None, None, reason))
                continue
            groups += [Group(arm, task, arm.setup.cost(arm.robot, name)) for name in costs]
    return groups, skipped

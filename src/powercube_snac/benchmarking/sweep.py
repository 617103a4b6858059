"""The benchmark's sweep: three rounds of jobs on one executor, every result kept in one store.

1. the critics trained where none is shipped, the tuning of every tuned baseline, and
   every cell that needs neither (the paper settings; the shipped SNACs);
2. the cells of the trained critics and of the tuned settings;
3. the optimum of each run of the subsample, warm-started from the best controller's run.

Each round is one :func:`~powercube_snac.engine.run_jobs` call, so a killed sweep
restarts where it stopped and a rerun with more targets computes only the new blocks.
The executor is used only if a job is left to compute.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..controllers import CONTROLLERS, controller_class, pretrained
from ..engine import Executor, Job, Keyed, ResultStore, run_jobs
from ..exceptions import RobotMismatchError
from ..tasks import Task
from .grid import Arm, Settings
from .jobs import ControllerSpec, Failure, Tuned, optimum
from .metrics import cell_metrics
from .plan import (
    Cell,
    Group,
    Skip,
    build_skip,
    duplicate_skip,
    groups_of,
    make_cell,
    static_skip,
    train_job,
    tune_job,
)
from .runs import RunRecord

#: Called with (jobs done, jobs planned, cells done, cells planned) as results come in.
Progress = Callable[[int, int, int, int], None]


@dataclass
class Benchmark:
    """A finished benchmark: every cell's metrics, what did not run, and how it was computed.

    Attributes:
        settings: The settings.
        arms: The arms.
        cells: Per cell, its identification and metrics (``report`` turns them into JSON).
        skipped: What did not run, and why.
        critics: Per group with a SNAC, where its critic came from.
        tuned: Per tuned baseline, its choice.
        jobs: Jobs by round: ``{"computed": n, "reused": n}``.
        seconds: Wall time of the sweep.
    """

    settings: Settings
    arms: list[Arm]
    cells: list[dict[str, Any]] = field(default_factory=list)
    skipped: list[Skip] = field(default_factory=list)
    critics: list[dict[str, Any]] = field(default_factory=list)
    tuned: list[dict[str, Any]] = field(default_factory=list)
    jobs: dict[str, int] = field(default_factory=lambda: {"computed": 0, "reused": 0})
    seconds: float = 0.0


class _Sweep:
    """The state of one sweep: results by key, the cells, and what they wait for."""

    def __init__(
        self,
        settings: Settings,
        executor: Executor | None,
        store: ResultStore | None,
        progress: Progress | None,
    ) -> None:
        self.settings, self.executor, self.store, self.progress = settings, executor, store, progress
        self.results: dict[str, Any] = {}
        self.known: set[str] = set()  # keys whose result is in (set as each arrives)
        self.cells: list[Cell] = []
        self.waiting: dict[str, set[int]] = {}  # job key -> cells that wait for it
        self.left: dict[int, int] = {}  # cell -> jobs it waits for
        self.planned = 0
        self.counts = {"computed": 0, "reused": 0}

    def add(self, cell: Cell) -> None:
        """Plan a cell (its jobs run in the next round)."""
        index = len(self.cells)
        self.cells.append(cell)
        keys = {job.key for job in cell.jobs} - self.known
        self.left[index] = len(keys)
        for key in keys:
            self.waiting.setdefault(key, set()).add(index)

    def run(self, jobs: Sequence[Job], later: int = 0) -> None:
        """Compute (or reuse) ``jobs``; ``later``: jobs expected in later rounds (for the time left)."""
        new = list({job.key: job for job in jobs if job.key not in self.known}.values())
        self.planned = len(self.known) + len(new) + later
        self._report()
        if new:
            values = run_jobs(
                new, executor=self.executor, store=self.store, progress=False, on_result=self._done
            )
            self.results.update(zip((job.key for job in new), values))

    def _done(self, key: str, reused: bool) -> None:
        self.counts["reused" if reused else "computed"] += 1
        self.known.add(key)
        for index in self.waiting.pop(key, ()):
            self.left[index] -= 1
        self._report()

    def _report(self) -> None:
        if self.progress is not None:
            done = sum(left == 0 for left in self.left.values())
            self.progress(len(self.known), max(self.planned, len(self.known)), done, len(self.cells))


def _shipped(group: Group) -> str | None:
    """The group's shipped critic, if one is shipped and loads for its arm (same chain)."""
    name = group.shipped()
    if name is None:
        return None
    try:
        pretrained(name, group.arm.robot, task=group.task)
    except RobotMismatchError:  # an arm of that name with another chain: train one
        return None
    return name


def _add_cell(
    bench: Benchmark,
    sweep: _Sweep,
    group: Group,
    name: str,
    setting: str,
    spec: ControllerSpec,
    critic: dict[str, Any] | None = None,
) -> bool:
    """Plan the cell if the controller builds (and is no duplicate); else record why not."""
    reason = build_skip(group, spec)
    if reason is None and controller_class(name).needs_critic:
        reason = duplicate_skip(group, spec)
    if reason is not None:
        arm, task, cost = group.arm.name, group.task.name, group.cost.name
        bench.skipped.append(Skip(arm, task, cost, name, setting, reason))
        return False
    sweep.add(make_cell(group, name, setting, spec, sweep.settings, critic))
    return True


def _first_round(
    bench: Benchmark, sweep: _Sweep, groups: Sequence[Group], usable: Sequence[str]
) -> tuple[dict[str, tuple[Group, Job]], dict[tuple[str, str], tuple[Group, Job]]]:
    """Plan and run round 1; return the training jobs by group and the tuning jobs by group and controller."""
    settings = sweep.settings
    family = [name for name in usable if controller_class(name).needs_critic]
    trainings: dict[str, tuple[Group, Job]] = {}
    tunings: dict[tuple[str, str], tuple[Group, Job]] = {}
    for group in groups:
        shipped = _shipped(group) if family else None
        if family and shipped is None:
            trainings[group.label] = (group, train_job(group, settings))
        for name in usable:
            if controller_class(name).needs_critic:
                if shipped is not None:
                    where = {"source": "shipped", "name": shipped}
                    _add_cell(
                        bench, sweep, group, name, "paper", ControllerSpec(name, shipped=shipped), where
                    )
            elif _add_cell(bench, sweep, group, name, "paper", ControllerSpec(name)) and (
                controller_class(name).tuning_grid
            ):
                tunings[group.label, name] = (group, tune_job(group, name, settings))
        if shipped is not None:
            bench.critics.append({"group": group.label, "source": "shipped", "name": shipped})
    per_cell = len(sweep.cells[0].jobs) if sweep.cells else 0
    later = per_cell * (len(trainings) * len(family) + len(tunings)) + len(groups) * settings.optimal_runs
    jobs = [job for _, job in trainings.values()] + [job for _, job in tunings.values()]
    sweep.run(jobs + [job for cell in sweep.cells for job in cell.jobs], later=later)
    return trainings, tunings


def _second_round(
    bench: Benchmark,
    sweep: _Sweep,
    usable: Sequence[str],
    trainings: dict[str, tuple[Group, Job]],
    tunings: dict[tuple[str, str], tuple[Group, Job]],
    later: int,
) -> None:
    """Plan and run round 2: the cells of the trained critics and of the tuned settings."""
    settings, first = sweep.settings, len(sweep.cells)
    family = [name for name in usable if controller_class(name).needs_critic]
    for group, job in trainings.values():
        trained = sweep.results[job.key]
        where = {"source": "trained", "targets": settings.train_targets, "seed": settings.train_seed}
        if isinstance(trained, Failure):
            reason = f"its critic could not be trained: {trained.reason}"
            bench.skipped += [
                Skip(group.arm.name, group.task.name, group.cost.name, name, "paper", reason)
                for name in family
            ]
            continue
        bench.critics.append({"group": group.label, **where, "warnings": list(trained.warnings)})
        for name in family:
            spec = ControllerSpec(name, trained=Keyed(trained, job.key))
            _add_cell(bench, sweep, group, name, "paper", spec, where)
    for (_, name), (group, job) in tunings.items():
        tuned = sweep.results[job.key]
        if isinstance(tuned, Failure):
            bench.skipped.append(
                Skip(group.arm.name, group.task.name, group.cost.name, name, "tuned", tuned.reason)
            )
            continue
        bench.tuned.append({"group": group.label, "controller": name, **_tuned_json(tuned)})
        _add_cell(bench, sweep, group, name, "tuned", ControllerSpec(name, params=tuned.params))
    cells = sweep.cells[first:]
    sweep.run([job for cell in cells for job in cell.jobs], later=later)


def _tuned_json(tuned: Tuned) -> dict[str, Any]:
    return {
        "params": dict(tuned.params),
        "score": tuned.score.to_json(),
        "paper_score": tuned.paper_score.to_json(),
        "candidates": tuned.candidates,
    }


def _records(sweep: _Sweep, cell: Cell) -> list[RunRecord] | Failure:
    """The cell's runs in target order, or the failure of one of its blocks."""
    runs: list[RunRecord] = []
    for job in cell.jobs:
        result = sweep.results[job.key]
        if isinstance(result, Failure):
            return result
        runs += result
    return runs


def _third_round(sweep: _Sweep, groups: Sequence[Group]) -> dict[tuple[str, int], Job]:
    """Plan and run round 3: the optimum of each run of the subsample; the jobs by (group, target)."""
    jobs: dict[tuple[str, int], Job] = {}
    for group in groups:
        runs = [_records(sweep, cell) for cell in sweep.cells if cell.group is group]
        valid = [r for r in runs if not isinstance(r, Failure)]
        for i in range(sweep.settings.optimal_runs if valid else 0):
            full = [r[i] for r in valid if r[i].path is not None]
            costed = [r for r in full if r.cost is not None and np.isfinite(r.cost)]
            guess = min(costed, key=lambda r: r.cost).path if costed else None  # type: ignore[arg-type,return-value]
            first = full[0]
            jobs[group.label, i] = Job.of(
                optimum,
                robot=group.arm.robot,
                task=group.task,
                cost=group.cost,
                start=first.path[0],  # type: ignore[index]
                target=first.target,
                horizon=sweep.settings.steps,
                guess=guess,
            )
    sweep.run(list(jobs.values()))
    return jobs


def _cell_json(bench: Benchmark, sweep: _Sweep, cell: Cell, optima: dict[tuple[str, int], Job]) -> None:
    """Add the cell's row to ``bench`` (or its skip, if a block failed)."""
    group = cell.group
    runs = _records(sweep, cell)
    if isinstance(runs, Failure):
        skip = Skip(
            group.arm.name, group.task.name, group.cost.name, cell.controller, cell.setting, runs.reason
        )
        bench.skipped.append(skip)
        return
    found = [
        sweep.results[optima[group.label, i].key] if (group.label, i) in optima else None
        for i in range(sweep.settings.optimal_runs)
    ]
    bench.cells.append(
        {
            "robot": group.arm.name,
            "task": group.task.name,
            "cost": group.cost.name,
            "controller": cell.controller,
            "settings": cell.setting,
            "params": cell.params(),
            "critic": cell.critic,
            "metrics": cell_metrics(group.task, runs, found),
        }
    )


def run_benchmark(
    arms: Sequence[Arm],
    *,
    tasks: Sequence[Task],
    costs: Sequence[str],
    controllers: Sequence[str] | None = None,
    settings: Settings | None = None,
    executor: Executor | None = None,
    store: ResultStore | None = None,
    progress: Progress | None = None,
) -> Benchmark:
    """Run every arm x task x cost x controller (x paper and tuned settings) of the grid.

    Args:
        arms: The arms (:func:`~.grid.load_arms`).
        tasks: The tasks.
        costs: Cost names (each arm's setup builds them).
        controllers: Names of :data:`~powercube_snac.controllers.CONTROLLERS` (default: all;
            those not installed, or that learn online, are skipped with the reason).
        settings: Sizes and seeds (:class:`~.grid.Settings`).
        executor: Where the jobs run (default: :func:`~powercube_snac.engine.make_executor`,
            per round, only if a job is left to compute).
        store: Where every result is kept (``None``: nowhere; a rerun computes all again).
        progress: Called with (jobs done, jobs planned, cells done, cells planned).
    """
    settings = settings if settings is not None else Settings()
    names = list(CONTROLLERS) if controllers is None else [controller_class(n).name for n in controllers]
    started = time.perf_counter()
    bench = Benchmark(settings, list(arms))
    groups, bench.skipped = groups_of(arms, tasks, costs)
    usable = []
    for name in names:
        reason = static_skip(name)
        if reason is None:
            usable.append(name)
        else:
            bench.skipped.append(Skip(None, None, None, name, None, reason))
    sweep = _Sweep(settings, executor, store, progress)
    trainings, tunings = _first_round(bench, sweep, groups, usable)
    _second_round(bench, sweep, usable, trainings, tunings, later=len(groups) * settings.optimal_runs)
    optima = _third_round(sweep, groups)
    for cell in sweep.cells:
        _cell_json(bench, sweep, cell, optima)
    bench.jobs = dict(sweep.counts)
    bench.seconds = time.perf_counter() - started
    return bench

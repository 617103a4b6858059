"""The benchmark of every arm: which method reaches the target, how often, how fast, at what cost.

The grid (:mod:`.grid`) is every arm the package ships (or any URDF chain) x the tasks
x the costs x every controller: the baselines at their paper and tuned settings, the
SNAC with its critic (shipped where :data:`~powercube_snac.controllers.SHIPPED` has
one, else trained by a job), Pink and mink where installed. Each arm, task and cost
gets the same seeded random reachable targets, each from its own seeded start
(:mod:`.runs`); a run ends within the task's tolerances or at the horizon. The metrics
(:mod:`.metrics`): success rate, median and p95 steps, p90 errors, % runs touching a
joint limit, cost / optimum on a stated subsample, step time. The outputs
(:mod:`.report`): a JSON document, Markdown tables, a figure.

The work is jobs on the engine (:mod:`.jobs`, :mod:`.plan`, :mod:`.sweep`): training
a critic, tuning a baseline, a block of targets of one cell, the optimum of one run;
each result is stored under a key of its inputs, so a killed sweep resumes and its
results do not depend on the executor or its workers.

    python -m powercube_snac.benchmark --robots panda,ur5 --tasks position,pose --targets 50 --json b.json
"""

from __future__ import annotations

from .grid import ARMS, BLOCK, POWERCUBE, TUNING_SEED, Arm, Settings, load_arms, make_arm
from .jobs import ControllerSpec, Failure, Optimum, TrainedCritic, Tuned
from .metrics import TIMING, cell_metrics
from .plan import Cell, Group, Skip
from .report import FORMAT, FORMAT_VERSION, load_json, markdown, plot, to_json, without_timing
from .runs import Block, RunRecord, block_draws, run_to_tolerance
from .sweep import Benchmark, run_benchmark

__all__ = [
    "ARMS",
    "BLOCK",
    "FORMAT",
    "FORMAT_VERSION",
    "POWERCUBE",
    "TIMING",
    "TUNING_SEED",
    "Arm",
    "Benchmark",
    "Block",
    "Cell",
    "ControllerSpec",
    "Failure",
    "Group",
    "Optimum",
    "RunRecord",
    "Settings",
    "Skip",
    "TrainedCritic",
    "Tuned",
    "block_draws",
    "cell_metrics",
    "load_arms",
    "load_json",
    "make_arm",
    "markdown",
    "plot",
    "run_benchmark",
    "run_to_tolerance",
    "to_json",
    "without_timing",
]

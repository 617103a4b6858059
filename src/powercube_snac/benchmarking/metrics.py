"""The metrics of one cell, from its runs' records and the optima of its subsample.

Per cell (JSON names; ``null`` where nothing is measured):

* ``success_rate``: share of the runs within every tolerance of the task (0.1 mm,
  0.1 mrad) within the horizon;
* ``steps_median``, ``steps_p95``: steps to the tolerance over the runs that got there;
* ``<measure>_error_<unit>_p90``: the 90th percentile over all runs of the error at the
  run's end (its tolerance step, else the horizon): ``position_error_mm_p90``, and
  ``orientation_error_mrad_p90`` for the pose task;
* ``joint_limit_runs_percent``: runs with a configuration at or past the cost's joint
  bounds up to their end (the simulated arm stops at the hardware limits);
* ``failed_runs``: runs in which the controller raised (they end there);
* ``cost_ratio_to_optimal_median`` / ``_mean`` / ``_max``: over the optimum's subsample,
  each run's integral cost over the best optimum found for its start and target, over the
  runs with a finite cost (``infinite_cost_runs`` reached a bound of the joint-limit cost);
* ``step_us_median``: the median over the runs of each run's median controller call [us]
  (timing: the only field that differs between two runs of the benchmark).

Percentiles are NumPy's default (linear interpolation between order statistics).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..tasks import Task
from .jobs import Failure, Optimum
from .runs import RunRecord

#: The timing fields (what two runs of the same benchmark may differ in).
TIMING = ("step_us_median",)


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _percentile(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(np.asarray(values, dtype=float), q)) if len(values) else None


def cost_ratios(runs: Sequence[RunRecord], optima: Sequence[Optimum | Failure | None]) -> dict[str, Any]:
    """The cost / optimum fields over the subsample (the runs with a whole-horizon cost and an optimum)."""
    pairs = [
        (run.cost, found.cost)
        for run, found in zip(runs, optima)
        if run.cost is not None and isinstance(found, Optimum) and found.cost > 0.0
    ]
    ratios = np.array([cost / best for cost, best in pairs], dtype=float)
    finite = ratios[np.isfinite(ratios)]
    return {
        "optimal_runs": len(pairs),
        "infinite_cost_runs": int(ratios.size - finite.size),
        "cost_ratio_to_optimal_median": float(np.median(finite)) if finite.size else None,
        "cost_ratio_to_optimal_mean": float(finite.mean()) if finite.size else None,
        "cost_ratio_to_optimal_max": float(finite.max()) if finite.size else None,
    }


def cell_metrics(
    task: Task, runs: Sequence[RunRecord], optima: Sequence[Optimum | Failure | None]
) -> dict[str, Any]:
    """Every metric of one cell (module docstring)."""
    steps = [run.reached for run in runs if run.reached is not None]
    metrics: dict[str, Any] = {
        "runs": len(runs),
        "success_rate": len(steps) / len(runs),
        "steps_median": _percentile(steps, 50),
        "steps_p95": _percentile(steps, 95),
    }
    for measure in task.measures:
        values = [run.errors[measure.name] * measure.scale for run in runs]
        metrics[f"{measure.name}_error_{measure.unit}_p90"] = _percentile(values, 90)
    metrics["joint_limit_runs_percent"] = 100.0 * float(np.mean([run.touched_limit for run in runs]))
    metrics["failed_runs"] = sum(run.failure is not None for run in runs)
    metrics.update(cost_ratios(runs, optima))
    times = [run.step_us for run in runs if run.step_us is not None]
    metrics["step_us_median"] = _percentile(times, 50)
    return metrics

"""A real, cheap workload for the engine's tests, and a sweep command built on it.

The jobs are seeded random-target blocks of the minimum-norm baseline on the
PowerCube: each pickles a robot and a cost to the worker and an ``ExperimentResult``
(trajectories of numpy arrays) back. :func:`main` is a small sweep command, run in a
subprocess by the tests as a user runs one (so that it can be killed and restarted,
or run without the engine)::

    PYTHONPATH=tests python -c "import engine_workload as w, sys; sys.exit(w.main())" \\
        --jobs 8 --store DIR --json FILE [--cluster ADDRESS | --workers N | --in-process]

Workers import this module by name: on a local cluster they inherit this process's
``sys.path``; a ``dask worker`` process needs ``PYTHONPATH=tests`` too.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

import powercube_snac as ps
from powercube_snac.cli import CommandParser, output_file, positive_int, report_error, warnings_as_lines
from powercube_snac.engine import Job, add_engine_options, executor_from_args, run_jobs
from powercube_snac.experiments.positioning import random_targets
from powercube_snac.experiments.records import ExperimentResult
from powercube_snac.files import write_text_atomically

#: Feedback gains the jobs cycle through (so that jobs differ by more than their seed).
GAINS = (0.3, 0.5, 0.8)


def minimum_norm_block(
    robot: ps.Robot, cost: ps.Cost, *, gain: float, runs: int, steps: int, seed: int
) -> ExperimentResult:
    """``runs`` seeded random-target runs of the minimum-norm baseline at feedback gain ``gain``."""
    return random_targets(ps.baselines.MinimumNorm(robot, gain=gain), cost, runs=runs, steps=steps, seed=seed)


def jobs(count: int, *, runs: int = 2, steps: int = 40) -> list[Job]:
    """``count`` blocks on the PowerCube under the quadratic cost, seeds 0..count-1."""
    robot = ps.powercube()
    cost = ps.QuadraticCost(robot.nq)
    return [
        Job.of(
            minimum_norm_block,
            robot=robot,
            cost=cost,
            gain=GAINS[i % len(GAINS)],
            runs=runs,
            steps=steps,
            seed=i,
        )
        for i in range(count)
    ]


def comparable(result: ExperimentResult) -> dict[str, Any]:
    """Every non-timing field of a result as plain JSON: its row (without step times) and its runs."""
    row = result.to_json()
    row["metrics"] = {k: v for k, v in row["metrics"].items() if "_us" not in k}
    row["trajectories"] = [
        {
            f.name: np.asarray(value).tolist() if isinstance(value, np.ndarray) else value
            for f in dataclasses.fields(t)
            if f.name != "step_us" and (value := getattr(t, f.name)) is not None
        }
        for t in result.trajectories
    ]
    return row


@warnings_as_lines()
def main(argv: Sequence[str] | None = None) -> int:
    """Run ``--jobs`` blocks through the engine; write their comparable results as JSON."""
    parser = CommandParser(prog="engine_workload", description="minimum-norm blocks on the engine")
    parser.add_argument("--jobs", type=positive_int, default=8)
    parser.add_argument("--runs", type=positive_int, default=2)
    parser.add_argument("--steps", type=positive_int, default=40)
    parser.add_argument("--json", type=output_file, required=True)
    parser.add_argument("--progress", action="store_true")
    add_engine_options(parser)
    args = parser.parse_args(argv)
    try:
        with executor_from_args(args) as executor:
            results = run_jobs(
                jobs(args.jobs, runs=args.runs, steps=args.steps),
                executor=executor,
                store=args.store,
                progress=args.progress,
            )
    except ps.PowercubeSnacError as exc:
        return report_error(exc)
    write_text_atomically(args.json, json.dumps([comparable(r) for r in results], indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

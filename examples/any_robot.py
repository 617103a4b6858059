"""Train a SNAC critic for one of the example robots and measure it.

    python examples/any_robot.py panda --targets 40000
    python examples/any_robot.py panda ur5 talos tiago so101 \
        --targets 80000 40000 20000 40000 40000 --runs 200 --json docs/results/any-robot.json

Prints the box the trainer chose, the budget, the training time, and, over
random targets in the box from random starts (the paper's random-targets
experiment), the median error after 30 steps and the share of runs below 1 mm,
beside the same figures of the Moore-Penrose minimum-norm baseline. With
several robots, ``--targets`` takes one budget for all or one per robot;
``--json`` also writes the figures as a table file (``powercube_snac.tables``),
the one the "Your own arm" page shows.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import powercube_snac as ps
from powercube_snac.experiments import random_targets
from powercube_snac.tables import Column, Table, write_tables

#: The columns of the table file: header, format.
COLUMNS = (
    Column("robot (joints)"),
    Column("budget"),
    Column("training [s]", ".0f"),
    Column("median error after STEPS steps [mm]", ".2f"),
    Column("runs < 1 mm", ".0%"),
    Column("runs < 1 mm, minimum norm", ".0%"),
)


def measure(name: str, cost: str, targets: int, seed: int, runs: int, steps: int) -> dict[str, object]:
    """Train and evaluate; returns the figures."""
    robot = ps.robots.example_robot(name)
    started = time.perf_counter()
    snac = ps.train(robot, cost, targets=targets, seed=seed)
    elapsed = time.perf_counter() - started
    box = (snac.critic.lower, snac.critic.upper)
    result = random_targets(snac, snac.cost, runs=runs, steps=steps, seed=seed, box=box)
    errors = np.array([t.error_norm[steps] for t in result.trajectories]) * 1e3
    baseline = random_targets(
        ps.baselines.MinimumNorm(robot, gain=ps.paper.K_QUADRATIC),
        snac.cost,
        runs=runs,
        steps=steps,
        seed=seed,
        box=box,
    )
    baseline_errors = np.array([t.error_norm[steps] for t in baseline.trajectories]) * 1e3
    report = snac.critic.info["training"]
    return {
        "robot": name,
        "joints": robot.nq,
        "cost": cost,
        "box": [np.round(b, 3).tolist() for b in box],
        "targets": targets,
        "seconds": round(elapsed, 1),
        "residual": (round(report["residual_before"], 3), round(report["residual_after"], 3)),
        f"median_error_after_{steps}_mm": round(float(np.median(errors)), 4),
        "share_below_1mm": float(np.mean(errors < 1.0)),
        "success_rate_0.1mm": result.metrics.success_rate,
        f"minimum_norm_median_error_after_{steps}_mm": round(float(np.median(baseline_errors)), 4),
        "minimum_norm_share_below_1mm": float(np.mean(baseline_errors < 1.0)),
    }


def row(figures: dict[str, object], steps: int) -> tuple[object, ...]:
    """One robot's row of the table file."""
    return (
        f"{figures['robot']} ({figures['joints']})",
        figures["targets"],
        figures["seconds"],
        figures[f"median_error_after_{steps}_mm"],
        figures["share_below_1mm"],
        figures["minimum_norm_share_below_1mm"],
    )


def main() -> None:
    """Command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", nargs="+", choices=sorted(ps.robots.EXAMPLE_ROBOTS))
    parser.add_argument("--cost", default="quadratic", choices=("quadratic", "joint-limit"))
    parser.add_argument("--targets", type=int, nargs="+", default=[40_000], help="one, or one per robot")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--json", type=Path, help="also write the figures here, as a table file")
    args = parser.parse_args()
    if len(args.targets) not in (1, len(args.robot)):
        parser.error(f"--targets takes one budget or one per robot ({len(args.robot)})")
    budgets = args.targets * len(args.robot) if len(args.targets) == 1 else args.targets
    rows = []
    for name, targets in zip(args.robot, budgets):
        figures = measure(name, args.cost, targets, args.seed, args.runs, args.steps)
        print(figures)
        rows.append(row(figures, args.steps))
    if args.json:
        columns = tuple(Column(c.header.replace("STEPS", str(args.steps)), c.format) for c in COLUMNS)
        command = " ".join(["python examples/any_robot.py", *sys.argv[1:]])
        write_tables(args.json, command, {"robots": Table(columns, tuple(rows))})


if __name__ == "__main__":
    main()

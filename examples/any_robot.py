"""Train a SNAC critic for one of the example robots and measure it.

    python examples/any_robot.py panda --targets 40000

Prints the box the trainer chose, the budget, the training time, and, over
random targets in the box from random starts (the paper's random-targets
experiment), the median error after 30 steps and the share of runs below 1 mm,
beside the same figures of the Moore-Penrose minimum-norm baseline.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import powercube_snac as ps
from powercube_snac.experiments import random_targets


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


def main() -> None:
    """Command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", choices=sorted(ps.robots.EXAMPLE_ROBOTS))
    parser.add_argument("--cost", default="quadratic", choices=("quadratic", "joint-limit"))
    parser.add_argument("--targets", type=int, default=40_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--steps", type=int, default=30)
    args = parser.parse_args()
    print(measure(args.robot, args.cost, args.targets, args.seed, args.runs, args.steps))


if __name__ == "__main__":
    main()

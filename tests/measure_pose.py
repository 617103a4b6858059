"""Train a pose SNAC and measure it: ``python tests/measure_pose.py --robot powercube --targets 3000``.

From seeded random starts to random reachable pose targets (tool placements
of seeded configurations in the critic's box, inside the cost's joint bounds),
the closed loop q <- clip(q + snac.step(q, T_d)) runs ``--steps`` steps; the
command prints the training budget and time, the median position [mm] and
orientation [mrad] errors after 30 and 60 steps, and the median steps to
0.1 mm and 0.1 mrad together (over the runs that get there; their count beside).
tests/test_snac_pose.py uses :func:`pose_errors` with a small budget.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import powercube_snac as ps
from powercube_snac.robots.examples import example_robot
from powercube_snac.tasks import pose_targets


def pose_errors(
    snac: ps.SNAC, runs: int, steps: int, *, seed: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position [m] and orientation [rad] errors ``(runs, steps + 1)`` and the 0.1 mm / 0.1 mrad step.

    The third array holds, per run, the first step at which both errors are
    below 0.1 mm and 0.1 mrad (``-1`` if never within ``steps``).
    """
    robot, task = snac.robot, snac.task
    box = snac.critic.info["box"]
    q_lo, q_hi = snac.cost.joint_bounds(robot)
    bounds = {"joint_lower": q_lo, "joint_upper": q_hi}
    starts = robot.sample_configurations(runs, box["lower"], box["upper"], seed=seed, **bounds)
    goals = pose_targets(robot, runs, box["lower"], box["upper"], seed=seed + 1, **bounds)
    position = np.empty((runs, steps + 1))
    orientation = np.empty((runs, steps + 1))
    for i, (q0, goal) in enumerate(zip(starts, goals)):
        q = q0.copy()
        snac.reset()
        position[i, 0], orientation[i, 0] = task.errors(robot, q, goal)
        for k in range(1, steps + 1):
            q = np.clip(q + snac.step(q, goal), robot.lower, robot.upper)
            position[i, k], orientation[i, k] = task.errors(robot, q, goal)
    reached = (position < 1e-4) & (orientation < 1e-4)
    first = np.where(reached.any(axis=1), reached.argmax(axis=1), -1)
    return position, orientation, first


def main() -> None:
    """Train, measure, print one JSON line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="powercube")
    parser.add_argument("--cost", default="quadratic")
    parser.add_argument("--targets", type=int, default=3000)
    parser.add_argument("--held-out", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    if args.robot == "powercube":
        robot = ps.powercube()
        setup = ps.paper_setup()
        cost: str | ps.Cost = setup.cost(robot, args.cost)
        cube = setup.box
    else:
        robot, cost, cube = example_robot(args.robot), args.cost, None
    started = time.perf_counter()
    snac = ps.train(
        robot, cost, task="pose", cube=cube, targets=args.targets, seed=args.seed,
        held_out=args.held_out, progress=False,
    )  # fmt: skip
    seconds = time.perf_counter() - started
    position, orientation, first = pose_errors(snac, args.runs, args.steps)
    report = snac.critic.info["training"]
    out = {
        "robot": robot.name,
        "cost": snac.cost.name,
        "targets": args.targets,
        "held_out": args.held_out,
        "train_seconds": round(seconds, 1),
        "residual": [round(report["residual_before"], 3), round(report["residual_after"], 3)],
        "start_median_mm_mrad": [1e3 * np.median(position[:, 0]), 1e3 * np.median(orientation[:, 0])],
    }
    for k in (30, 60, args.steps):
        out[f"median_mm_mrad_after_{k}"] = [
            1e3 * np.median(position[:, k]),
            1e3 * np.median(orientation[:, k]),
        ]
    got = first[first >= 0]
    out["steps_to_0.1mm_0.1mrad_median"] = float(np.median(got)) if got.size else None
    out["runs_reaching_it"] = f"{got.size} of {args.runs} within {args.steps} steps"
    out["safeguard_activations"] = int(snac.safeguard.activations) if snac.safeguard else 0
    print(json.dumps(out, default=lambda v: round(float(v), 2)))


if __name__ == "__main__":
    main()

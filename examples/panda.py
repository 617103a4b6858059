"""SNAC on the Franka Panda: train, save, reload, drive the tip, compare with the classic methods.

    python examples/panda.py                  # about a minute on 2 cores
    python examples/panda.py --targets 5000   # a quick look

The same comparison from the command line, with the critics this writes:

    python -m powercube_snac.compare --urdf PANDA_URDF --tip panda_hand_tcp \
        --critic panda-quadratic.npz --critic panda-joint-limit.npz
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import powercube_snac as ps
from powercube_snac.comparison import Settings, run_comparison
from powercube_snac.comparison.report import render
from powercube_snac.experiments import Setup


def main(targets: int = 80_000, runs: int = 20, out: Path = Path(".")) -> None:
    """Train both costs, reload the critics, drive the tip, compare."""
    robot = ps.robots.example_robot("panda")  # 7 joints, fingers locked
    paths = {}
    for cost in ("quadratic", "joint-limit"):
        snac = ps.train(robot, cost, targets=targets, seed=0)  # the box is sampled in the workspace
        report = snac.critic.info["training"]
        print(
            f"{cost}: {targets} targets in {report['seconds']:.0f} s, costate residual "
            f"{report['residual_before']:.3f} -> {report['residual_after']:.3f}"
        )
        paths[cost] = snac.save(out / f"panda-{cost}.npz")

    snac = ps.SNAC.load(paths["quadratic"], robot)  # refuses a critic of another robot or cost
    lower, upper = snac.critic.lower, snac.critic.upper
    print(f"box [m]: {lower.tolist()} .. {upper.tolist()}")

    # Thirty steps of eq. (13) from a random start to the box centre.
    q = robot.sample_configurations(1, lower, upper, seed=1)[0]
    x_d = (lower + upper) / 2.0
    for _ in range(30):
        q = np.clip(q + snac.step(q, x_d), robot.lower, robot.upper)
    print(f"error after 30 steps: {1e3 * np.linalg.norm(x_d - robot.position(q)):.4f} mm")

    # Every controller, both costs, the paper's experiments fitted to the critics' box
    # (fixed target and ellipse at the paper's relative places; joint-limit cost: the URDF limits).
    setup = Setup.fitted(lower, upper)
    settings = Settings.of(setup, runs=runs, steps=60)
    costs = [setup.cost(robot, name) for name in paths]
    comparison = run_comparison(
        robot,
        costs,
        critics=lambda cost: ps.SNAC.load(paths[cost.name], robot, cost=cost),
        settings=settings,
    )
    print(render(comparison))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="SNAC on the Franka Panda.")
    parser.add_argument("--targets", type=int, default=80_000, help="training budget per cost [80000]")
    parser.add_argument("--runs", type=int, default=20, help="runs per positioning experiment [20]")
    parser.add_argument("--out", type=Path, default=Path("."), help="folder for the critics [.]")
    args = parser.parse_args()
    main(args.targets, args.runs, args.out)

"""Why the joint-limit SNAC failed off the paper's ellipse (issue 13).

Run as ``python -m powercube_snac tracking-study``.

Prints, for the shipped joint-limit critic (or ``--critic`` files):

* on the tracking family (joint-limit cost), with and without the overshoot
  guard: the instants whose predicted error grows while iterating, how much,
  the instants that hit the iteration cap, and the steps the guard shortened
  or turned along R^-1 J^T e (the critic's step not a descent);
* what the critic file says of its training: episodes that reached epsilon_e,
  passes per target ball, the Riccati linearisation point and its R;
* the representation limit: at the same tip position x, the one-iteration
  gain J R^-1 J^T A(x) of the critic's lambda_hat = A(x) e over several
  configurations theta, and how often the iteration map expands.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..controllers.shipped import pretrained_path
from ..controllers.snac import SNAC
from ..costs import Cost
from ..critic import FuzzyCritic
from ..exceptions import PowercubeSnacError, WorkspaceError
from ..experiments.families import track_path
from ..experiments.paths import family_starts
from ..experiments.setup import paper_setup
from ..robots.powercube import powercube
from ..robots.robot import Robot


def growth_report(snac: SNAC, cost: Cost, paths: int, seed: int) -> str:
    """Instants whose predicted error grows, their largest growth, and capped instants."""
    runs = [
        track_path(snac, cost, path, q0)
        for path, q0 in family_starts(snac.robot, cost.joint_bounds(snac.robot), paths=paths, seed=seed)
    ]
    grew = np.concatenate([r.grew for r in runs])
    increase = np.concatenate([r.largest_increase for r in runs]) * 1e3
    iterations = np.concatenate([np.asarray(r.trajectory.iterations) for r in runs])
    within = np.mean([r.tracking_error_mm.max() <= 12.0 for r in runs])
    paths_grown = sum(bool(r.grew.any()) for r in runs)
    capped = int((iterations >= 50).sum())
    guard = (
        f"; the guard shortened {snac.guard_activations} steps and turned {snac.descent_fallbacks} "
        "(no descent) along R^-1 J^T e"
        if snac.overshoot_guard
        else ""
    )
    return (
        f"{len(grew)} instants: {int(grew.sum())} grew while iterating (on {paths_grown} paths), largest "
        f"growth {increase.max():.2f} mm; {capped} hit the 50-iteration cap; {within:.0%} of paths within "
        f"12 mm; {iterations.mean():.2f} iterations per instant{guard}"
    )


def training_report(snac: SNAC) -> str:
    """What the critic file records of its training."""
    info = snac.critic.info
    report = info.get("training", {})
    balls = Counter(p["zone"] for p in report.get("passes", []))
    theta = np.asarray(info.get("theta_f0", []))
    lines = [
        f"episodes reaching epsilon_e: {100 * report.get('reached', float('nan')):.1f} %; "
        f"passes per ball: {dict(sorted(balls.items()))}",
    ]
    if theta.size:
        cost = snac.cost
        R = cost.input_weights(theta, cost.initial_state()).R
        lower, upper = cost.joint_bounds(snac.robot)
        way = np.abs(2.0 * theta - (lower + upper)) / (upper - lower)  # 0 mid-range, 1 at a limit
        lines.append(
            f"Riccati linearisation theta_f0 = {np.round(theta, 3).tolist()}, "
            f"R there = {np.round(R, 1).tolist()}, share of the way from mid-range to a limit "
            f"{np.round(way, 2).tolist()}"
        )
    return "\n  ".join(lines)


def representation_report(snac: SNAC, critic: FuzzyCritic, points: int = 60, seed: int = 7) -> str:
    """Spread of the zone ``critic``'s one-iteration gain (``snac``'s) at configurations sharing a tip."""
    robot, cost = snac.robot, snac.cost
    lower, upper = cost.joint_bounds(robot)
    rng = np.random.default_rng(seed)
    pool = robot.sample_configurations(
        2048, critic.lower, critic.upper, seed=seed, joint_lower=lower, joint_upper=upper
    )
    tips = robot.positions(pool)
    spreads, expanding_penalised, expanding_free, pairs = [], 0, 0, 0
    for x in rng.uniform(critic.lower + 0.05, critic.upper - 0.05, size=(points, 3)):
        A = np.stack([critic.costate_point(x, e) for e in np.eye(3)], axis=1)  # lambda_hat = A e
        gains = []
        for index in np.argsort(np.linalg.norm(tips - x, axis=1))[:24]:
            try:
                q = robot.solve_position(x, pool[index])
            except WorkspaceError:
                continue
            if not np.all((q > lower) & (q < upper)):
                continue
            _, J = robot.kinematics(q)
            penalised = cost.input_weights(q, cost.initial_state()).R  # the first step: all penalised
            for R, is_free in ((penalised, False), (np.ones(robot.nq), True)):
                M = (J / R) @ J.T @ A
                expands = max(abs(np.linalg.eigvals(np.eye(3) - M))) > 1.0
                expanding_free += int(expands and is_free)
                expanding_penalised += int(expands and not is_free)
                if not is_free:
                    gains.append(max(abs(np.linalg.eigvals(M))))
            pairs += 1
        if len(gains) >= 2:
            spreads.append(max(gains) / min(gains))
    spread = np.array(spreads)
    return (
        f"{pairs} (x, theta) pairs at {len(spread)} tip positions. The iteration map I - J R^-1 J^T A(x) "
        f"expands for {expanding_penalised / pairs:.1%} of them with every joint penalised "
        f"(R = 1 + |dH/dtheta|) and {expanding_free / pairs:.1%} with none (R = 1, the step after a joint "
        f"turns back). Same x, other theta: the largest gain varies by a factor {np.median(spread):.1f} "
        f"(median), {np.quantile(spread, 0.9):.1f} (90th percentile), {spread.max():.1f} (max)"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the study; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m powercube_snac tracking-study")
    parser.add_argument("--critic", type=Path, action="append", default=[], help="joint-limit critic files")
    parser.add_argument("--paths", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        robot: Robot = powercube()
        cost = paper_setup().cost(robot, "joint-limit")
        for path in args.critic or [pretrained_path("joint-limit")]:
            print(f"== {path} ==")
            # The study is of the zone critic (its tip zones): a file of another kind is refused.
            critic = FuzzyCritic.load(path, robot_identity=robot.identity)
            for guard in (False, True):
                snac = SNAC.load(path, robot, overshoot_guard=guard)
                found = growth_report(snac, cost, args.paths, args.seed)
                print(f"  {'with' if guard else 'without'} the overshoot guard: {found}")
            print("  " + training_report(snac))
            print("  " + representation_report(snac, critic))
    except PowercubeSnacError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0

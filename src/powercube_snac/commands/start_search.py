"""How the PowerCube's ellipse start was chosen: ``python -m powercube_snac start-search``.

The paper does not give its start configuration, only that on the ellipse the
quadratic-cost critic moves theta_4 through (1.04, 1.53) rad (Fig. 19), on a
real arm (which stops at its hardware limits). This search IKs seeded random
configurations onto the ellipse's first point, keeps those inside the
joint-limit bounds (theta_4 in (-1.25, 1.25), 0.05 rad clearance), runs the
shipped quadratic SNAC over one cycle from each, drops the runs that touch a
hardware limit of Table II, and picks the start whose theta_4 range is closest
to the paper's. Nothing else (tracking error, iterations) enters the choice.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from .. import paper
from ..controllers import pretrained
from ..exceptions import WorkspaceError
from ..experiments.paths import EllipsePath
from ..experiments.setup import THETA4, paper_setup
from ..experiments.tracking import run_ellipse
from ..robots.powercube import joint_limit_bounds, powercube

#: theta_4 range of the quadratic run in the paper (Fig. 19) [rad].
PAPER_THETA4_RANGE = (1.04, 1.53)


def search_start(
    candidates: int = 600, seed: int = 11, clearance: float = 0.05
) -> tuple[np.ndarray, tuple[float, float]]:
    """The start whose quadratic-SNAC theta_4 range is nearest the paper's.

    Returns:
        The start configuration and its theta_4 range [rad].
    """
    robot = powercube()
    cost = paper_setup().cost(robot, "quadratic")
    snac = pretrained("quadratic", robot)
    lower, upper = joint_limit_bounds(robot)
    path = EllipsePath()
    seeds = robot.sample_configurations(
        candidates, paper.CUBE_LOWER, paper.CUBE_UPPER, seed=seed, joint_lower=lower, joint_upper=upper
    )
    best: tuple[float, np.ndarray, tuple[float, float]] | None = None
    for q_seed in seeds:
        try:
            q0 = robot.solve_position(path.point(0), q_seed)
        except WorkspaceError:
            continue
        if not np.all((q0 > lower + clearance) & (q0 < upper - clearance)):
            continue
        trajectory, _ = run_ellipse(snac, cost, q0, path=path)
        if np.any((trajectory.q <= robot.lower) | (trajectory.q >= robot.upper)):
            continue
        joint = THETA4.joint
        theta4 = (float(trajectory.q[:, joint].min()), float(trajectory.q[:, joint].max()))
        score = abs(theta4[0] - PAPER_THETA4_RANGE[0]) + abs(theta4[1] - PAPER_THETA4_RANGE[1])
        if best is None or score < best[0]:
            best = (score, q0, theta4)
    if best is None:
        raise WorkspaceError("no candidate start reached the ellipse inside the bounds")
    return best[1], best[2]


def main(argv: Sequence[str] | None = None) -> int:
    """Print the chosen start (no options)."""
    argparse.ArgumentParser(prog="python -m powercube_snac start-search", description=__doc__).parse_args(
        argv
    )
    q0, (low, high) = search_start()
    print(f"start = {np.round(q0, 6).tolist()}  (quadratic SNAC theta_4 range {low:.3f} .. {high:.3f} rad)")
    return 0

"""Rejection sampling of configurations whose tip lies in a box (``Robot.sample_configurations``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import WorkspaceError
from ..validation import as_box, as_count, as_joint_range, as_seed

if TYPE_CHECKING:
    from .robot import Robot

#: Configurations drawn per batch of tip positions.
CHUNK = 4096


def sample_configurations(
    robot: Robot,
    n: int,
    box_lower: object,
    box_upper: object,
    seed: int | np.random.Generator,
    joint_lower: object | None,
    joint_upper: object | None,
    max_draws: int | None,
) -> np.ndarray:
    """``n`` configurations uniform in the joint bounds whose tip is in the box (see ``Robot``'s method).

    Raises:
        InvalidInputError: ``n`` is not a positive integer, or a bad box, bound or seed.
        WorkspaceError: Too few draws land in the box.
    """
    n = as_count(n, "n")
    lo, hi = as_box(box_lower, box_upper)
    q_lo, q_hi = as_joint_range(joint_lower, joint_upper, (robot.lower, robot.upper))
    seed = as_seed(seed)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    budget = max_draws if max_draws is not None else 20000 * n + 10**6
    accepted: list[np.ndarray] = []
    found = draws = 0
    while found < n:
        if draws >= budget:
            raise WorkspaceError(
                f"only {found} of {draws} random configurations of {robot.name} put the tip "
                f"in the box {lo.tolist()} .. {hi.tolist()} [m]; the box is outside or at the "
                "edge of the reachable workspace. Move or enlarge it (see Robot.workspace_box)."
            )
        chunk = min(CHUNK, budget - draws)
        Q = rng.uniform(q_lo, q_hi, size=(chunk, robot.nq))
        X = robot.positions(Q)
        keep = Q[np.all((lo <= X) & (hi >= X), axis=1)]
        accepted.append(keep)
        found += len(keep)
        draws += chunk
    return np.concatenate(accepted)[:n]

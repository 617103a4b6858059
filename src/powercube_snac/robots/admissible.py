"""Seeded configurations whose tip lies in a box and that a test admits (collision-free starts, ...)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..exceptions import WorkspaceError
from ..validation import as_seed
from .robot import Robot

#: Which rows of ``(n, nq)`` configurations are admitted, ``(n,)`` bool.
Admission = Callable[[np.ndarray], np.ndarray]
#: Rounds of ``n`` draws before giving up.
ROUNDS = 50


def sample_admissible(
    robot: Robot,
    n: int,
    box_lower: object,
    box_upper: object,
    *,
    seed: int | np.random.Generator = 0,
    joint_lower: object | None = None,
    joint_upper: object | None = None,
    admissible: Admission | None = None,
) -> np.ndarray:
    """:meth:`Robot.sample_configurations`, keeping only the draws ``admissible`` admits.

    Draws come in rounds of ``n`` from one generator; where the first round is
    admitted whole (or there is no test) it is returned as it is, so a test that
    admits everything (the joint-limit cost's, inside its bounds) gives the same
    configurations, bit for bit, as the plain sampler.

    Raises:
        WorkspaceError: Fewer than ``n`` of :data:`ROUNDS` rounds' draws were admitted
            (the test refuses most of the box: move the box or the obstacles).
    """
    checked = as_seed(seed)
    rng = checked if isinstance(checked, np.random.Generator) else np.random.default_rng(checked)
    options = {"seed": rng, "joint_lower": joint_lower, "joint_upper": joint_upper}
    draws = robot.sample_configurations(n, box_lower, box_upper, **options)  # type: ignore[arg-type]
    if admissible is None:
        return draws
    keep = np.asarray(admissible(draws), dtype=bool)
    if keep.all():
        return draws
    kept, found = [draws[keep]], int(keep.sum())
    for _ in range(ROUNDS - 1):
        if found >= n:
            break
        draws = robot.sample_configurations(n, box_lower, box_upper, **options)  # type: ignore[arg-type]
        keep = np.asarray(admissible(draws), dtype=bool)
        kept.append(draws[keep])
        found += int(keep.sum())
    if found < n:
        raise WorkspaceError(
            f"only {found} of {ROUNDS * int(n)} configurations of {robot.name} with the tip in the box "
            f"were admitted (collision-free, inside the bounds); {n} were asked for: move the box or the "
            "obstacles, or ask for fewer"
        )
    return np.concatenate(kept)[: int(n)]

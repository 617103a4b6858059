"""Runs measured in a scene: the clearance along them, runs in collision, and the cases of a scene experiment.

Every row of an experiment run in a scene (``compare --scene FILE``, or an
experiment with scenes of its own, :mod:`.obstacles`) gains

* ``collision_runs``: runs with a configuration whose clearance is negative
  (some pair of shapes overlaps), the start included;
* ``collision_starts``: of them, the runs that start in collision (no
  controller can help those);
* ``min_clearance_mm``: the smallest clearance of any configuration of any run [mm];

measured on the configurations a run visits (the steps of a positioning run,
the instants of a tracking run), for every controller alike, whether it knows
of the scene or not. Rows run without a scene leave them ``null``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..columns import Column, Figure
from ..controller import Controller
from ..robots.robot import Robot
from ..scenes import Scene
from .records import ExperimentResult, Trajectory


@dataclass(frozen=True)
class SceneCase:
    """One scene of an experiment and what runs in it.

    Attributes:
        scene: The obstacles (and whether self-collision counts).
        start: The start configuration [rad].
        points: The tip targets [m], ``(T + 1, 3)``: a tracked path's points instant by
            instant, or one positioning target (``(1, 3)``).
        label: What the case is, for reports.
    """

    scene: Scene
    start: np.ndarray
    points: np.ndarray
    label: str = ""


def clearances(robot: Robot, scene: Scene, Q: np.ndarray) -> np.ndarray:
    """The clearance [m] of every configuration ``Q`` ``(T, nq)`` in ``scene``, ``(T,)``."""
    world = scene.world(robot)
    return np.array([world.clearance(q) for q in np.asarray(Q, dtype=float)])


def clearance_fields(
    robot: Robot, scenes: Sequence[Scene], trajectories: Sequence[Trajectory]
) -> dict[str, Any]:
    """``collision_runs``, ``collision_starts`` and ``min_clearance_mm`` of runs, each in its scene."""
    lowest, collided, started = np.inf, 0, 0
    for scene, trajectory in zip(scenes, trajectories):
        along = clearances(robot, scene, trajectory.q)
        if not along.size:
            continue
        lowest = min(lowest, float(along.min()))
        collided += bool(np.any(along < 0.0))
        started += bool(along[0] < 0.0)
    return {
        "collision_runs": collided,
        "collision_starts": started,
        "min_clearance_mm": 1e3 * lowest if np.isfinite(lowest) else None,
    }


def measured(result: ExperimentResult, robot: Robot, scene: Scene | None) -> ExperimentResult:
    """``result`` with its collision metrics in ``scene`` (itself if ``scene`` is ``None``)."""
    if scene is None:
        return result
    fields = clearance_fields(robot, [scene] * len(result.trajectories), result.trajectories)
    return dataclasses.replace(result, metrics=dataclasses.replace(result.metrics, **fields))


def counters(controllers: Sequence[Controller]) -> dict[str, int]:
    """The safeguards' and the critic's counters summed over the controllers of a row's scenes."""
    return {
        "safeguard_activations": sum(
            int(getattr(getattr(c, "safeguard", None), "activations", 0)) for c in controllers
        ),
        "clearance_safeguard_activations": sum(
            int(getattr(getattr(c, "clearance_safeguard", None), "activations", 0)) for c in controllers
        ),
        "critic_clamped_steps": sum(
            int(getattr(getattr(c, "critic", None), "clamped_count", 0)) for c in controllers
        ),
    }


def clearance_columns() -> list[Column]:
    """The collision columns every row in a scene adds to its table."""
    return [
        Figure("runs in collision", "collision_runs"),
        Figure("min clearance [mm]", "min_clearance_mm", 1),
    ]

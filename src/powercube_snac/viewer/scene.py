"""What the page replays: one arm per controller, the target, the paths, the joints."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..experiments.records import ExperimentResult
from ..robots.robot import Robot
from .geometry import ArmGeometry

#: Arm colours, one per controller in the order given (matplotlib's tab10).
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")


def _rounded(values: np.ndarray, digits: int = 5) -> list[Any]:
    """Nested lists of ``values`` rounded to ``digits`` decimals (keeps the page small)."""
    rounded: list[Any] = np.round(np.asarray(values, dtype=float), digits).tolist()
    return rounded


def build_scene(
    robot: Robot,
    geometry: ArmGeometry,
    results: Sequence[ExperimentResult],
    *,
    run: int,
    band: tuple[np.ndarray, np.ndarray],
    title: str,
) -> dict[str, Any]:
    """The JSON document the page replays.

    Args:
        robot: The robot the runs were made with.
        geometry: Its shapes.
        results: One result per controller, all of one experiment and cost.
        run: Which trajectory of each result to replay.
        band: Joint bounds drawn over the joint bars [rad] (the joint-limit cost's); a
            joint whose band is narrower than its limits is highlighted.
        title: Heading of the page.
    """
    first = results[0].trajectories[run]
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    band_lower, band_upper = (np.asarray(b, dtype=float) for b in band)
    arms = []
    for index, result in enumerate(results):
        trajectory = result.trajectories[run]
        arms.append(
            {
                "name": result.controller,
                "colour": COLOURS[index % len(COLOURS)],
                "poses": _rounded(geometry.poses(trajectory.q)),
                "tip": _rounded(trajectory.x),
                "q": _rounded(trajectory.q),
                "error_mm": _rounded(trajectory.error_norm * 1e3, 3),
                "failure": trajectory.failure,
            }
        )
    return {
        "title": title,
        "robot": robot.name,
        "experiment": results[0].experiment,
        "cost": results[0].cost,
        "shapes": geometry.drawn,
        "joints": {
            "names": robot.joint_names,
            "lower": _rounded(lower),
            "upper": _rounded(upper),
            "band_lower": _rounded(np.maximum(band_lower, lower)),
            "band_upper": _rounded(np.minimum(band_upper, upper)),
            "banded": [bool(b) for b in (band_lower > lower) | (band_upper < upper)],
        },
        "target": _rounded(first.x_d),
        "steps": max(len(result.trajectories[run].q) for result in results),
        "arms": arms,
    }

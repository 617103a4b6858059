"""What the page replays: one arm per controller, the target, the paths, the joints, the obstacles.

In a scene, every moving shape of every arm carries its clearance at every step:
the smallest signed distance [mm] over the checked pairs whose robot shape rides
on the same joint (:attr:`~powercube_snac.scenes.CollisionWorld.pair_joints`);
the page colours the shape by it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from ..experiments.records import ExperimentResult
from ..robots.collision import z_axis_to
from ..robots.robot import Robot
from ..scenes import Box, Capsule, CollisionWorld, Obstacle, Plane, Scene, Sphere
from .geometry import ArmGeometry

#: Arm colours, one per controller in the order given (matplotlib's tab10).
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")


def _rounded(values: np.ndarray, digits: int = 5) -> list[Any]:
    """Nested lists of ``values`` rounded to ``digits`` decimals (keeps the page small)."""
    rounded: list[Any] = np.round(np.asarray(values, dtype=float), digits).tolist()
    return rounded


#: Where the page starts to warn: a shape closer than this to anything [m] turns yellow, then
#: amber as it closes in (the clearance cost's default influence distance); red in collision.
NEAR = 0.05
#: Edge of the square that draws a plane [m].
PLANE_SIZE = 2.0


def obstacle_json(obstacle: Obstacle) -> dict[str, Any]:
    """The page's description of one obstacle: its kind, sizes and pose (x, y, z, qx, qy, qz, qw)."""
    _, placement = obstacle.shape()
    if isinstance(obstacle, Sphere):
        sizes: dict[str, Any] = {"radius": obstacle.radius}
    elif isinstance(obstacle, Box):
        sizes = {"size": list(obstacle.size)}
    elif isinstance(obstacle, Capsule):
        length = float(np.linalg.norm(np.subtract(obstacle.end, obstacle.start)))
        sizes = {"radius": obstacle.radius, "length": length}
    elif isinstance(obstacle, Plane):
        placement = pin.SE3(z_axis_to(obstacle.unit_normal), np.array(obstacle.point))
        sizes = {"size": PLANE_SIZE}
    else:
        raise TypeError(f"the viewer cannot draw a {type(obstacle).__name__}")
    pose = _rounded(pin.SE3ToXYZQUAT(placement))
    return {"type": obstacle.kind, "name": obstacle.name, "pose": pose, **sizes}


def shape_clearances(
    robot: Robot, geometry: ArmGeometry, world: CollisionWorld, Q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Clearance [m] of every drawn shape, ``(steps, drawn)``, and of the arm, ``(steps,)``, along ``Q``.

    A shape's clearance is the smallest signed distance of the checked pairs with a
    robot shape on its joint (``inf`` on the fixed base and on a joint in no pair);
    the arm's is the smallest of every pair (``inf`` without pairs). One distance
    query per configuration gives both.
    """
    names = [str(geometry.model.names[obj.parentJoint]) for obj in geometry.geometry.geometryObjects]
    joints = [
        robot.model.getJointId(name) if name in robot.joint_names else 0
        for name, shape in zip(names, geometry.shapes)
        if shape
    ]
    out, lowest = np.full((len(Q), len(joints)), np.inf), np.full(len(Q), np.inf)
    if not world.pairs:
        return out, lowest
    for k, q in enumerate(np.asarray(Q, dtype=float)):
        found = world.distances(q)
        lowest[k] = found.minimum
        carried = world.pair_joints[found.index]
        for s, joint in enumerate(joints):
            on = (carried[:, 0] == joint) | (carried[:, 1] == joint)
            if joint and on.any():
                out[k, s] = found.distance[on].min()
    return out, lowest


def _clearance_mm(values: np.ndarray) -> list[Any]:
    """Clearances [m] as rounded millimetres, ``None`` where infinite (no pair)."""
    rounded = np.round(np.asarray(values) * 1e3, 1)
    return [[None if np.isinf(v) else float(v) for v in row] for row in rounded]


def build_scene(
    robot: Robot,
    geometry: ArmGeometry,
    results: Sequence[ExperimentResult],
    *,
    run: int,
    band: tuple[np.ndarray, np.ndarray],
    title: str,
    scene: Scene | None = None,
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
        scene: The scene the runs were made in (drawn, and every shape's clearance in it);
            ``None``: no scene.
    """
    first = results[0].trajectories[run]
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    band_lower, band_upper = (np.asarray(b, dtype=float) for b in band)
    world = None if scene is None else scene.world(robot)
    arms = []
    for index, result in enumerate(results):
        trajectory = result.trajectories[run]
        clearance = {}
        if world is not None:
            per_shape, lowest = shape_clearances(robot, geometry, world, trajectory.q)
            clearance = {
                "clearance_mm": _clearance_mm(per_shape),
                "min_clearance_mm": _clearance_mm(lowest[None])[0],
            }
        arms.append(
            {
                "name": result.controller,
                "colour": COLOURS[index % len(COLOURS)],
                "poses": _rounded(geometry.poses(trajectory.q)),
                "tip": _rounded(trajectory.x),
                "q": _rounded(trajectory.q),
                "error_mm": _rounded(trajectory.error_norm * 1e3, 3),
                "failure": trajectory.failure,
                **clearance,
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
        "obstacles": [] if scene is None else [obstacle_json(o) for o in scene.obstacles],
        "self_collision": scene is not None and scene.self_collision,
        "near_mm": NEAR * 1e3,
    }

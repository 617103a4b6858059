"""Scenes: obstacles in the world and self-collision, and the robot's clearance among them.

>>> from powercube_snac.scenes import Scene, Sphere
>>> scene = Scene([Sphere(center=(0.45, 0.1, 0.35), radius=0.06)], self_collision=True)
>>> # scene.clearance(robot, q): the smallest signed distance over every pair [m]

``Scene`` holds the obstacles (:mod:`.obstacles`) and reads and writes its
JSON file (:mod:`.scene`); ``CollisionWorld`` (:mod:`.world`) is a robot in a
scene: the pairs it checks, their distances, witness points and gradients;
``Damper`` (:mod:`.damper`) the velocity damper of each close pair.
The robot's own shapes come from :mod:`powercube_snac.robots.collision`.
"""

from __future__ import annotations

from .damper import Damper, DamperRows
from .obstacles import OBSTACLES, Box, Capsule, Obstacle, Plane, Sphere, obstacle_from_dict
from .scene import Scene
from .world import CollisionWorld, Distances, Pair, collision_world

__all__ = [
    "OBSTACLES",
    "Box",
    "Capsule",
    "CollisionWorld",
    "Damper",
    "DamperRows",
    "Distances",
    "Obstacle",
    "Pair",
    "Plane",
    "Scene",
    "Sphere",
    "collision_world",
    "obstacle_from_dict",
]

"""Experiments of Section VI, written once for any controller."""

from __future__ import annotations

from .ellipse import EllipsePath, ellipse, ellipse_start, iterate_instant, run_ellipse
from .pose import pose_ellipse, pose_fixed_target, pose_random_targets, run_pose_positioning
from .positioning import fixed_target, random_targets, run_positioning
from .records import ExperimentResult, Metrics, Trajectory
from .setup import Setup, paper_setup

__all__ = [
    "EllipsePath",
    "ExperimentResult",
    "Metrics",
    "Setup",
    "Trajectory",
    "ellipse",
    "ellipse_start",
    "fixed_target",
    "iterate_instant",
    "paper_setup",
    "pose_ellipse",
    "pose_fixed_target",
    "pose_random_targets",
    "random_targets",
    "run_ellipse",
    "run_pose_positioning",
    "run_positioning",
]

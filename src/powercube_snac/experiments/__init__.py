"""Experiments of Section VI, written once for any controller."""

from __future__ import annotations

from .ellipse import EllipsePath, ellipse, ellipse_start, iterate_instant, run_ellipse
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
    "random_targets",
    "run_ellipse",
    "run_positioning",
]

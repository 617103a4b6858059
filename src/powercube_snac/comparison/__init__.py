"""The comparison: every experiment x cost x controller on one robot, its tables and figures."""

from __future__ import annotations

from .controllers import CONTROLLER_NAMES, build_controller
from .run import EXPERIMENTS, Comparison, Settings, run_comparison

__all__ = ["CONTROLLER_NAMES", "EXPERIMENTS", "Comparison", "Settings", "build_controller", "run_comparison"]

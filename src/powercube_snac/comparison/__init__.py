"""The comparison: every experiment x cost x controller on one robot, its tables and figures."""

from __future__ import annotations

from ..experiments import Settings
from .run import Comparison, run_comparison

__all__ = ["Comparison", "Settings", "run_comparison"]

"""The comparison: every experiment x cost x controller on one robot, its tables and figures."""

from __future__ import annotations

from .run import EXPERIMENTS, Comparison, Settings, run_comparison

__all__ = ["EXPERIMENTS", "Comparison", "Settings", "run_comparison"]

"""Training of the SNAC critic (Section V-C); ``python -m powercube_snac.training`` is its command."""

from __future__ import annotations

from .loop import TrainingConfig, TrainingReport, train

__all__ = ["TrainingConfig", "TrainingReport", "train"]

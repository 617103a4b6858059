"""Pseudoinverse solves shared by the pseudoinverse-based baselines (the numpy tier's, in the kernels)."""

from __future__ import annotations

from powercube_snac.kernels.numpy_pinv import pinv_solve

__all__ = ["pinv_solve"]

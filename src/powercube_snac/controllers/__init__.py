"""Controllers: the interface ``step(q, x_d) -> dtheta``, the SNAC and its online variant.

The classic baselines implement the same interface in :mod:`powercube_snac.baselines`.
"""

from __future__ import annotations

from .controller import Controller, LimitSafeguard
from .online import OnlineSNAC
from .snac import PRETRAINED, SNAC, pretrained

__all__ = ["PRETRAINED", "SNAC", "Controller", "LimitSafeguard", "OnlineSNAC", "pretrained"]

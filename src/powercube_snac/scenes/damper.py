"""The velocity damper of every close pair: d(k+1) >= d_s + xi (d(k) - d_s), linearised.

Faverjon and Tournassoud's damper, the form mink's ``CollisionAvoidanceLimit``
and the Robotics Toolbox's NEO controller use: a pair closer than the
detection distance d_d may close at most the share ``1 - xi`` of its way to the
safety distance d_s per step, so it approaches d_s geometrically and never
passes it (to first order); a pair already inside d_s may only move apart.
With the gradient g = dd/dtheta (:class:`~powercube_snac.scenes.CollisionWorld`)
and d(k+1) ~ d(k) + g dtheta, each close pair gives one row of

    G dtheta <= h,    G = -g,    h = (1 - xi) (d - d_s).

The QP baseline adds these rows to its problem; the clearance safeguard of the
SNAC and of the gradient methods (:class:`~powercube_snac.safeguard.ClearanceSafeguard`)
shortens a step until it meets them; the peers get the same d_s, xi and d_d in
their own barrier and limit (:mod:`powercube_snac.controllers.peers`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..exceptions import InvalidInputError
from ..validation import is_real_number
from .world import CollisionWorld

#: d_s [m]: the distance every clearance-aware controller keeps, and a start's least clearance.
SAFETY_DISTANCE = 0.01
#: d_d [m]: pairs closer than this get a damper row.
DETECTION_DISTANCE = 0.1
#: xi: the share of a pair's way to d_s that one step must leave.
XI = 0.5


class DamperRows(NamedTuple):
    """The damper inequality ``G dtheta <= h`` of the close pairs at one configuration.

    Attributes:
        G: ``-dd/dtheta`` of each close pair [m/rad], ``(P, nq)``.
        h: ``(1 - xi) (d - d_s)`` [m], ``(P,)``.
        distance: The pairs' signed distances d [m], ``(P,)``.
        pair_index: Their indices in :attr:`CollisionWorld.pairs`, ``(P,)``.
    """

    G: np.ndarray
    h: np.ndarray
    distance: np.ndarray
    pair_index: np.ndarray


@dataclass(frozen=True)
class Damper:
    """The damper's settings: safety distance d_s, detection distance d_d, retained share xi.

    Attributes:
        safety_distance: d_s [m] >= 0.
        detection_distance: d_d [m] > d_s: pairs farther apart get no row.
        xi: In [0, 1): 0 lets a pair reach d_s in one step, values near 1 slow it most.
    """

    safety_distance: float = SAFETY_DISTANCE
    detection_distance: float = DETECTION_DISTANCE
    xi: float = XI

    def __post_init__(self) -> None:
        """Validate the settings.

        Raises:
            InvalidInputError: Not numbers, a negative d_s, d_d <= d_s, or xi outside [0, 1).
        """
        values = (self.safety_distance, self.detection_distance, self.xi)
        if not all(is_real_number(v) and math.isfinite(float(v)) for v in values):
            raise InvalidInputError(f"the damper's settings must be finite numbers, got {values}")
        if not 0.0 <= self.safety_distance < self.detection_distance or not 0.0 <= self.xi < 1.0:
            raise InvalidInputError(
                "the damper needs 0 <= safety_distance < detection_distance [m] and 0 <= xi < 1, got "
                f"{self.safety_distance}, {self.detection_distance}, {self.xi}"
            )
        for name, value in zip(("safety_distance", "detection_distance", "xi"), values):
            object.__setattr__(self, name, float(value))

    def rows(self, world: CollisionWorld, q: np.ndarray, within: float | None = -1.0) -> DamperRows:
        """The rows of the pairs of ``world`` closer than ``within`` (d_d by default; ``None``: every pair).

        ``q`` is a checked configuration.
        """
        reach = self.detection_distance if within is not None and within < 0.0 else within
        found = world.distances(q, gradient=True, within=reach, check=False)
        assert found.gradient is not None  # asked for
        h = (1.0 - self.xi) * (found.distance - self.safety_distance)
        return DamperRows(-found.gradient, h, found.distance, found.index)

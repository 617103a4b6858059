"""The safeguards: a step may cover only part of its way to a joint bound, or to an obstacle."""

from __future__ import annotations

import numpy as np

from .exceptions import InvalidInputError
from .kernels import make_kernel
from .scenes import CollisionWorld
from .scenes.damper import Damper

#: Distance every bound-keeping controller keeps from the joint bounds [rad]: the limit
#: safeguard, the QP baseline and the peers' configuration limits (a joint pressing toward a
#: bound closes a share of its way each step, and without it reaches the bound in floating
#: point, where the joint-limit cost is infinite).
BOUND_MARGIN = 1e-3


class LimitSafeguard:
    """Clip each joint's step to ``fraction`` of its remaining way to a bound.

    A joint can then approach a bound but never reach it, while the other
    joints keep the step the law gave them. Joint-limit methods whose
    weighting can let one step through (the first step after a joint turns
    back toward a limit, or a large gradient step) use it.

    Attributes:
        lower: Lower joint bounds plus the margin [rad].
        upper: Upper joint bounds minus the margin [rad].
        bounds: ``lower`` and ``upper`` stacked, ``(2, nq)`` (what the kernels read).
        fraction: Share of the remaining distance a step may cover, in (0, 1).
        kernel: The hot-path backend that clips (``powercube_snac.kernels``).
        activations: Steps it had to clip so far.
    """

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        fraction: float = 0.5,
        margin: float = BOUND_MARGIN,
        *,
        kernel: str = "auto",
    ) -> None:
        """Create the safeguard for the bounds ``lower + margin < q < upper - margin``.

        Args:
            lower: Lower joint bounds [rad].
            upper: Upper joint bounds [rad].
            fraction: Share of the remaining way a step may cover, in (0, 1).
            margin: Clearance kept from the bounds [rad], so that a joint that
                keeps pressing never touches a bound in floating point.
            kernel: Backend name (``"auto"``: the compiled one if built).
        """
        if not 0.0 < fraction < 1.0 or margin < 0.0:
            raise InvalidInputError(f"need 0 < fraction < 1 and margin >= 0, got {fraction}, {margin}")
        self.lower = np.asarray(lower, dtype=float) + margin
        self.upper = np.asarray(upper, dtype=float) - margin
        if not np.all(self.lower < self.upper):
            raise InvalidInputError("the safeguard's margin leaves no room between the bounds")
        self.bounds = np.stack([self.lower, self.upper])
        self.bounds.setflags(write=False)
        self.fraction = float(fraction)
        self.kernel = make_kernel(kernel)
        self._clip = self.kernel.clip_step
        self.activations = 0

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Return ``dq``, or a clipped copy that keeps ``q + dq`` strictly inside the bounds.

        A joint already outside may only move back inside.
        """
        out = self._clip(self.bounds, self.fraction, q, dq)
        if out is not dq:
            self.activations += 1
        return out


class ClearanceSafeguard:
    """Keep every close pair's velocity damper: project the step off the pairs it closes too fast.

    The damper (:mod:`powercube_snac.scenes.damper`) allows each pair closer
    than d_d to close ``1 - xi`` of its way to d_s per step; a pair inside d_s
    may not come closer. A step that breaks a linearised row ``G_p dtheta <= h_p``
    loses its component along ``G_p`` beyond the row (the nearest step in joint
    space that meets it, as :class:`LimitSafeguard` clips a joint to its bound),
    row after row for ``sweeps`` passes, so the arm slides along an obstacle
    instead of stopping at it; what the passes leave is met by scaling the step.
    With ``limits``, each joint's share of its way to a bound
    (:class:`LimitSafeguard`'s rule) is a row too, so that the projection never
    pushes a joint past it. The distances are not linear in theta, so the step
    is then checked on the world itself (:meth:`verified`).

    Attributes:
        world: The robot in its scene.
        damper: d_s, d_d and xi.
        limits: The joint bounds' safeguard whose rule the rows keep, or ``None``.
        sweeps: Passes of projections over the broken rows.
        halvings: Halvings tried on the true distances before the step is refused.
        activations: Steps it had to change so far.
    """

    def __init__(
        self,
        world: CollisionWorld,
        damper: Damper | None = None,
        *,
        limits: LimitSafeguard | None = None,
        sweeps: int = 3,
        halvings: int = 6,
    ) -> None:
        """Create the safeguard for ``world`` with ``damper``'s settings (the defaults if ``None``).

        Raises:
            InvalidInputError: ``sweeps`` or ``halvings`` is not a non-negative integer.
        """
        for name, value in (("sweeps", sweeps), ("halvings", halvings)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise InvalidInputError(f"{name} must be a non-negative integer, got {value!r}")
        self.world = world
        self.damper = Damper() if damper is None else damper
        self.limits = limits
        self.sweeps, self.halvings = sweeps, halvings
        self.activations = 0

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Return ``dq``, or a changed copy that meets the dampers (and bounds) and keeps the world clear."""
        rows = self.damper.rows(self.world, q)
        G, h = rows.G, rows.h
        if self.limits is not None:
            eye, share = np.eye(len(q)), self.limits.fraction
            G = np.vstack([G, eye, -eye])
            h = np.concatenate([h, share * (self.limits.upper - q), share * (q - self.limits.lower)])
        out = _meet_rows(G, np.maximum(h, 0.0), dq, self.sweeps) if len(h) else dq
        now = float(rows.distance.min()) if len(rows.h) else self.damper.detection_distance
        out = self.verified(q, out, now)
        if out is not dq:
            self.activations += 1
        return out

    def floor(self, now: float) -> float:
        """The least clearance a step from clearance c = ``now`` may end at: xi min(c, d_s); c if c < 0."""
        return min(self.damper.xi * min(now, self.damper.safety_distance), now)

    def verified(self, q: np.ndarray, dq: np.ndarray, now: float) -> np.ndarray:
        """``dq`` halved while the world's clearance at ``q + dq`` is under ``xi min(c, d_s)``.

        ``now`` is c, the clearance at ``q`` (or d_d if no pair is closer); a pair
        already in contact (c < 0) may not come closer. At most ``halvings``
        halvings, then the step is refused (zero). ``dq`` itself if it passes.
        """
        floor = self.floor(now)
        out = dq
        for _ in range(self.halvings + 1):
            if not out.any() or self.world.clearance(q + out) >= floor:
                return out
            out = 0.5 * out
        return np.zeros_like(dq)


def _meet_rows(G: np.ndarray, h: np.ndarray, dq: np.ndarray, sweeps: int) -> np.ndarray:
    """``dq`` projected onto each broken row of ``G x <= h`` in turn, then scaled to meet all (h >= 0)."""
    if not np.any(G @ dq > h):
        return dq
    out = dq.copy()
    norms = np.einsum("ij,ij->i", G, G)
    for _ in range(sweeps):
        broken = False
        for row, bound, norm in zip(G, h, norms):
            excess = float(row @ out) - bound
            if excess > 0.0 and norm > 0.0:
                out -= (excess / norm) * row
                broken = True
        if not broken:
            break
    approach = G @ out
    over = approach > h
    if over.any():
        out = out * float(min(1.0, np.min(h[over] / approach[over])))
    return out

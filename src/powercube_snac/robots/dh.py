"""Standard Denavit-Hartenberg rows (paper Table I)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class DHLink:
    """One row of a standard Denavit-Hartenberg table.

    Link ``i`` transforms as ``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``
    (paper Table I).

    Attributes:
        alpha: Twist alpha_i [rad].
        a: Link length a_i [m].
        d: Link offset d_i [m].
        lower: Lower position limit [rad].
        upper: Upper position limit [rad].
        velocity: Speed limit |dtheta_i/dt| [rad/s].
    """

    alpha: float
    a: float
    d: float
    lower: float
    upper: float
    velocity: float

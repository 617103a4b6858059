"""One rule decides whether a paper figure is "reached", for every figure.

A figure where lower is better (steps to 0.1 mm, error after 10 steps, tracking
error, iterations per instant, time ratios) is *reached* when ours is at most the
paper's value plus :data:`TOLERANCE` of it; a range (theta_4 on the ellipse) when
each end is within :data:`TOLERANCE` of the paper's end. A stated bound (theta_4
inside (-1.25, 1.25)) has no tolerance: it holds or it does not.
"""

from __future__ import annotations

from typing import Any

#: Relative tolerance of "reached" [-].
TOLERANCE = 0.10


def reached(ours: Any, figure: Any) -> bool:
    """Whether ``ours`` reaches the paper's ``figure`` under :data:`TOLERANCE`.

    Args:
        ours: Our value (a number, or a ``(low, high)`` range); ``None`` never reaches.
        figure: The paper's value (a number, lower is better) or range.
    """
    if ours is None:
        return False
    if isinstance(figure, tuple):
        return all(abs(o - f) <= TOLERANCE * abs(f) for o, f in zip(ours, figure))
    return float(ours) <= float(figure) * (1.0 + TOLERANCE)


def verdict(ours: Any, figure: Any) -> str:
    """``"reached"`` or ``"missed"``."""
    return "reached" if reached(ours, figure) else "missed"

"""Columns of the report's tables, as data: which metric a column shows and how.

Tasks and experiment kinds declare their columns with these records; the
report (:mod:`powercube_snac.comparison.report`) renders them for every row. A
column reads metrics by their JSON names (SPEC section 8), so a new task or
experiment adds columns without touching the report.

>>> Figure("success", "success_rate").render(lambda name: 0.5, Row())
'0.50'
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

#: Looks a metric up by its JSON name (``None`` where the row has no such metric).
Lookup = Callable[[str], Any]


@dataclass(frozen=True)
class Row:
    """What a column may need of its row besides the metrics.

    Attributes:
        paper: The paper's figures for this row (empty unless the row is the paper's method).
        watched_joint: Index of the joint whose range the tables show (the paper's theta_4),
            from the experiment's setup; ``None``: no joint is watched.
    """

    paper: Mapping[str, Any] = field(default_factory=dict)
    watched_joint: int | None = None


def number(value: Any, digits: int = 2) -> str:
    """``value`` with ``digits`` decimals; an integer as it is; ``-`` for none."""
    if value is None:
        return "-"
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return f"{value:.{digits}f}"


@dataclass(frozen=True)
class Column:
    """A table column: a header and how a row's cell is made."""

    header: str

    def render(self, get: Lookup, row: Row) -> str:
        """The cell of a row whose metrics ``get`` looks up."""
        raise NotImplementedError


@dataclass(frozen=True)
class Figure(Column):
    """One metric, or several joined with ``" / "`` (e.g. median / max)."""

    fields: str | tuple[str, ...] = ()
    digits: int = 2

    def render(self, get: Lookup, row: Row) -> str:
        """The metric(s), formatted."""
        names = (self.fields,) if isinstance(self.fields, str) else self.fields
        return " / ".join(number(get(name), self.digits) for name in names)


@dataclass(frozen=True)
class Paper(Column):
    """The paper's figure of the row (``-`` for rows that do not reproduce the paper)."""

    key: str = ""
    digits: int = 2
    #: Shown instead of the number when the paper gives only a bound (``"< 1"``).
    text: str | None = None

    def render(self, get: Lookup, row: Row) -> str:
        """The paper's value, its ``text``, or ``-``."""
        value = row.paper.get(self.key)
        if value is None:
            return "-"
        if self.text is not None:
            return self.text
        if isinstance(value, tuple):
            return f"({value[0]:.2f}, {value[1]:.2f})"
        return number(value, self.digits)


@dataclass(frozen=True)
class Ratio(Column):
    """Cost over the optimal reference's, run by run: ``mean (worst)``."""

    def render(self, get: Lookup, row: Row) -> str:
        """``mean (max)`` of the cost ratios, or ``-``."""
        return ratio_text(get)


def ratio_text(get: Lookup) -> str:
    """A row's cost / the optimum's, run by run, as ``mean (max)``; ``-`` without a ratio."""
    mean = get("cost_ratio_to_optimal_mean")
    if mean is None:
        return "-"
    return f"{mean:.3f} ({number(get('cost_ratio_to_optimal_max'), 2)})"


@dataclass(frozen=True)
class JointRange(Column):
    """The range the watched joint (the setup's, e.g. theta_4) spanned over the row's runs."""

    def render(self, get: Lookup, row: Row) -> str:
        """``(min, max)`` [rad] of the watched joint, or ``-``."""
        lows, highs = get("joint_min_rad") or [], get("joint_max_rad") or []
        joint = row.watched_joint
        if joint is None or len(lows) <= joint:
            return "-"
        return f"({lows[joint]:.2f}, {highs[joint]:.2f})"


@dataclass(frozen=True)
class Quantile(Column):
    """One quantile of a distribution metric (a mapping such as ``{"median": ...}``)."""

    field: str = ""
    key: str = "median"
    digits: int = 1

    def render(self, get: Lookup, row: Row) -> str:
        """The quantile, or ``-``."""
        values = get(self.field)
        return number(None if values is None else values.get(self.key), self.digits)


__all__ = [
    "Column",
    "Figure",
    "JointRange",
    "Lookup",
    "Paper",
    "Quantile",
    "Ratio",
    "Row",
    "number",
    "ratio_text",
]

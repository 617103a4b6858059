"""Tables of a run kept as data: written by the run, read back checked, rendered as Markdown.

The documentation's tables that no ``compare`` or benchmark file holds (the
training variants, the geometry checks, the examples' figures) come from a
*table file*: JSON with the command that wrote it and, per table, its columns
and rows of plain values. The run writes it (:func:`write_tables`), the pages
render it (:meth:`Table.markdown`), and the tests that quote a figure read the
same value (:func:`load_tables`), so a page cannot drift from its run.

>>> table = Table((Column("robot"), Column("error [mm]", ".2f")), (("panda", 0.6912),))
>>> print(table.markdown(), end="")
| robot | error [mm] |
|---|---|
| panda | 0.69 |
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .exceptions import InvalidInputError, TableFileError
from .files import write_text_atomically

#: The ``format`` field of a table file.
FORMAT = "powercube-snac tables"
#: The version of the table file format this package writes and reads.
VERSION = 1
#: What a cell may hold.
Cell = str | int | float | bool | None


@dataclass(frozen=True)
class Column:
    """A column: its header and how its numbers are shown.

    Attributes:
        header: The header (Markdown).
        format: A Python format spec for its floats (``".2f"``); integers and text are shown as
            they are, ``None`` as ``-``.
    """

    header: str
    format: str = "g"

    def __post_init__(self) -> None:
        """Check the format spec.

        Raises:
            InvalidInputError: ``format`` is not a format spec for floats.
        """
        try:
            format(0.5, self.format)
        except (ValueError, TypeError) as exc:
            raise InvalidInputError(f"column {self.header!r}: {self.format!r} is not a float format") from exc

    def cell(self, value: Cell) -> str:
        """One cell of this column, as Markdown."""
        if value is None:
            return "-"
        if isinstance(value, float):
            return format(value, self.format)
        return str(value).replace("|", "\\|")


@dataclass(frozen=True)
class Table:
    """A table: columns and rows of plain values (one value per column).

    Attributes:
        columns: The columns.
        rows: The rows, each a value per column.
    """

    columns: tuple[Column, ...]
    rows: tuple[tuple[Cell, ...], ...]

    def __post_init__(self) -> None:
        """Check every row against the columns.

        Raises:
            InvalidInputError: A row of another length, or a value that is not a finite number,
                text, a boolean or ``None``.
        """
        object.__setattr__(self, "columns", tuple(self.columns))
        object.__setattr__(self, "rows", tuple(tuple(row) for row in self.rows))
        if not self.columns:
            raise InvalidInputError("a table needs at least one column")
        for number, row in enumerate(self.rows):
            if len(row) != len(self.columns):
                raise InvalidInputError(f"row {number} has {len(row)} values for {len(self.columns)} columns")
            for value in row:
                if not isinstance(value, (str, int, float, bool, type(None))):
                    raise InvalidInputError(f"row {number} holds {type(value).__name__}: use plain values")
                if isinstance(value, float) and not math.isfinite(value):
                    raise InvalidInputError(f"row {number} holds {value}: write None for a missing figure")

    def markdown(self) -> str:
        """The table as Markdown."""
        lines = ["| " + " | ".join(c.header for c in self.columns) + " |", "|" + "---|" * len(self.columns)]
        for row in self.rows:
            lines.append("| " + " | ".join(c.cell(v) for c, v in zip(self.columns, row)) + " |")
        return "\n".join(lines) + "\n"

    def column(self, header: str) -> list[Cell]:
        """The values of the column ``header``.

        Raises:
            InvalidInputError: No column has that header (the message lists them).
        """
        headers = [c.header for c in self.columns]
        if header not in headers:
            raise InvalidInputError(f"no column {header!r}; the columns are {headers}")
        return [row[headers.index(header)] for row in self.rows]


@dataclass(frozen=True)
class TableFile:
    """What a table file holds.

    Attributes:
        command: The command that wrote it (rerun it to check the tables).
        tables: The tables by name.
        figures: Single figures the pages quote in their text, by name.
    """

    command: str
    tables: Mapping[str, Table]
    figures: Mapping[str, Cell]

    def table(self, name: str) -> Table:
        """The table ``name``.

        Raises:
            InvalidInputError: The file has no such table (the message lists them).
        """
        if name not in self.tables:
            raise InvalidInputError(f"no table {name!r}; the file has {sorted(self.tables)}")
        return self.tables[name]


def write_tables(
    path: str | Path,
    command: str,
    tables: Mapping[str, Table],
    figures: Mapping[str, Cell] | None = None,
) -> Path:
    """Write a table file atomically (a temporary file beside it, renamed over it).

    Args:
        path: The file.
        command: The command line that produces it, as a user would type it.
        tables: The tables by name.
        figures: Single figures by name (plain values).

    Returns:
        The path written.
    """
    check_figures(figures or {})
    document = {
        "format": FORMAT,
        "version": VERSION,
        "command": command,
        "tables": {
            name: {
                "columns": [{"header": c.header, "format": c.format} for c in table.columns],
                "rows": [list(row) for row in table.rows],
            }
            for name, table in tables.items()
        },
        "figures": dict(figures or {}),
    }
    return write_text_atomically(path, json.dumps(document, indent=1, allow_nan=False) + "\n")


def check_figures(figures: Mapping[str, Any]) -> None:
    """Check that every figure is a plain value, as a table's cells are.

    Raises:
        InvalidInputError: A figure that is not a finite number, text, a boolean or ``None``.
    """
    if figures:
        Table(tuple(Column(str(name)) for name in figures), (tuple(figures.values()),))


def _fail(path: Path, reason: str) -> TableFileError:
    return TableFileError(str(path), f"{reason}; rerun the command that writes it")


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not a figure")


def load_tables(path: str | Path) -> TableFile:
    """Read and check a table file.

    Raises:
        TableFileError: The file is missing, is not JSON, is not a table file of this version,
            or holds a malformed table (the message names it).
    """
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"), parse_constant=_no_constant)
    except OSError as exc:
        raise _fail(path, f"cannot be read ({exc.strerror})") from exc
    except ValueError as exc:
        raise _fail(path, f"is not JSON ({exc})") from exc
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise _fail(path, f"is not a table file (its 'format' is not {FORMAT!r})")
    if document.get("version") != VERSION:
        raise _fail(path, f"has version {document.get('version')!r}; this package reads {VERSION}")
    if not isinstance(document.get("command"), str) or not isinstance(document.get("tables"), dict):
        raise _fail(path, "lacks its 'command' or its 'tables'")
    tables = {name: _table(path, name, entry) for name, entry in document["tables"].items()}
    figures = document.get("figures", {})
    if not isinstance(figures, dict):
        raise _fail(path, "has 'figures' that are not an object")
    try:
        check_figures(figures)
    except InvalidInputError as exc:
        raise _fail(path, f"figures: {exc}") from exc
    return TableFile(document["command"], tables, figures)


def _table(path: Path, name: str, entry: Any) -> Table:
    try:
        columns = tuple(Column(str(c["header"]), str(c["format"])) for c in entry["columns"])
        rows: Sequence[Any] = entry["rows"]
        if not isinstance(rows, list) or not all(isinstance(row, list) for row in rows):
            raise TypeError("rows are not lists")
        return Table(columns, tuple(tuple(row) for row in rows))
    except (KeyError, TypeError, InvalidInputError) as exc:
        raise _fail(path, f"table {name!r} is malformed ({exc})") from exc

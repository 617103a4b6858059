"""Table files: written atomically, read back equal, a malformed one refused with TableFileError."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import powercube_snac as ps
from powercube_snac.tables import Column, Table, load_tables, write_tables

TABLE = Table(
    (Column("variant"), Column("residual", ".3f"), Column("targets")), (("a", 0.2214, 500), ("b", None, 7))
)


def test_a_table_file_reads_back_what_was_written(tmp_path: Path) -> None:
    path = write_tables(tmp_path / "t.json", "python run.py", {"main": TABLE}, {"seconds": 77.5})
    document = load_tables(path)
    assert document.command == "python run.py"
    assert document.table("main") == TABLE
    assert document.figures == {"seconds": 77.5}
    assert document.table("main").column("residual") == [0.2214, None]
    assert document.table("main").markdown().splitlines()[2:] == ["| a | 0.221 | 500 |", "| b | - | 7 |"]


@pytest.mark.parametrize(
    "rows",
    [(("a", 1.0),), (("a", float("nan"), 1),), (("a", [1], 1),)],
    ids=["short-row", "nan", "list-cell"],
)
def test_a_malformed_table_is_refused(rows: tuple[tuple[object, ...], ...]) -> None:
    with pytest.raises(ps.InvalidInputError):
        Table(TABLE.columns, rows)  # type: ignore[arg-type]


def test_a_bad_format_spec_is_refused() -> None:
    with pytest.raises(ps.InvalidInputError, match="not a float format"):
        Column("x", "zz")


def test_unknown_tables_and_columns_name_what_there_is(tmp_path: Path) -> None:
    document = load_tables(write_tables(tmp_path / "t.json", "c", {"main": TABLE}))
    with pytest.raises(ps.InvalidInputError, match="main"):
        document.table("other")
    with pytest.raises(ps.InvalidInputError, match="variant"):
        TABLE.column("nope")


@pytest.mark.parametrize(
    "text",
    [
        "not json",
        '{"format": "other"}',
        '{"format": "powercube-snac tables", "version": 2, "command": "c", "tables": {}}',
        '{"format": "powercube-snac tables", "version": 1, "tables": {}}',
        '{"format": "powercube-snac tables", "version": 1, "command": "c", "tables": {"t": {"rows": []}}}',
        '{"format": "powercube-snac tables", "version": 1, "command": "c", "tables": {},'
        ' "figures": {"x": NaN}}',
    ],
    ids=["not-json", "format", "version", "no-command", "no-columns", "nan-figure"],
)
def test_a_malformed_file_is_a_table_file_error(tmp_path: Path, text: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ps.TableFileError, match="rerun the command"):
        load_tables(path)


def test_a_missing_file_is_a_table_file_error(tmp_path: Path) -> None:
    with pytest.raises(ps.TableFileError, match="cannot be read"):
        load_tables(tmp_path / "missing.json")


def test_the_file_is_plain_json(tmp_path: Path) -> None:
    path = write_tables(tmp_path / "t.json", "c", {"main": TABLE})
    assert json.loads(path.read_text())["tables"]["main"]["rows"] == [["a", 0.2214, 500], ["b", None, 7]]

"""The docs' cut tables (``results-table``) and the optimum table, from the committed run."""

from __future__ import annotations

from pathlib import Path

import pytest

from powercube_snac.comparison.markdown import (
    load_compare_json,
    markdown_tables,
    optimum_table,
    selected_table,
)
from powercube_snac.exceptions import InvalidInputError

RUN = load_compare_json(Path(__file__).resolve().parents[1] / "docs" / "results" / "compare-position.json")


def _cells(markdown: str) -> list[list[str]]:
    rows = [line for line in markdown.splitlines() if line.startswith("| ")]
    return [[cell.strip() for cell in row.strip("|").split(" | ")] for row in rows]


def test_a_cut_keeps_the_named_rows_and_columns_with_the_full_tables_cells() -> None:
    columns = ["cost", "controller", "paths", "max <= 12 mm", "worst", "violations"]
    cut = _cells(
        selected_table(RUN, "tracking", costs="joint-limit", controllers="snac; qp", columns=columns)
    )
    full = _cells(markdown_tables(RUN)["tracking"])
    header = full[0]
    expected = [
        [row[header.index(name)] for name in columns]
        for row in full[1:]
        if row[0] == "joint-limit" and row[1] in ("snac", "qp")
    ]
    assert cut[0] == columns
    assert cut[1:] == expected and len(expected) == 2


def test_repeated_headers_name_their_occurrences_in_order() -> None:
    """The ellipse table has three ``paper`` columns: each mention takes the next one."""
    columns = ["controller", "tracking max [mm]", "paper", "iterations/instant", "paper"]
    table = selected_table(RUN, "ellipse", costs="joint-limit", controllers="snac", columns=columns)
    (header, row) = _cells(table)
    full = _cells(markdown_tables(RUN)["ellipse"])
    paper_columns = [i for i, name in enumerate(full[0]) if name == "paper"]
    (snac,) = [r for r in full[1:] if r[:2] == ["joint-limit", "snac"]]
    assert header == columns
    assert row[2] == snac[paper_columns[0]] and row[4] == snac[paper_columns[1]]
    assert row[2] != row[4]  # 7.4 mm and 1.508 iterations


def test_verdicts_and_notes_follow_the_rows_kept() -> None:
    tuned_only = selected_table(RUN, "fixed-target", costs="quadratic", controllers="qp [tuned]")
    assert "Paper figures" not in tuned_only  # the paper's figures are the paper row's
    snac = selected_table(RUN, "fixed-target", costs="quadratic", controllers="snac")
    assert "quadratic/snac steps to 0.1 mm (median)" in snac
    tracking = selected_table(RUN, "tracking", costs="joint-limit", controllers="minimum-norm")
    assert "joint-limit/minimum-norm: integral_cost is null" in tracking
    assert "damped-least-squares" not in tracking


@pytest.mark.parametrize(
    ("options", "named"),
    [
        ({"experiment": "no-such"}, "no experiment 'no-such'"),
        ({"experiment": "tracking", "costs": "quadratic; cubic"}, "no cost 'cubic'"),
        ({"experiment": "tracking", "controllers": "pink"}, "no controller 'pink'"),
        ({"experiment": "tracking", "columns": "cost; speed"}, "no column 'speed'"),
    ],
)
def test_a_name_the_table_lacks_is_refused_with_the_names_it_has(options: dict, named: str) -> None:
    experiment = options.pop("experiment")
    with pytest.raises(InvalidInputError, match=named) as error:
        selected_table(RUN, experiment, **options)
    assert "are:" in str(error.value)


def test_the_optimum_table_pivots_every_ratio_and_says_over_how_many_runs() -> None:
    cells = _cells(optimum_table(RUN))
    header, rows = cells[0], {(r[0], r[1]): r for r in cells[1:]}
    ratio_rows = [r for r in RUN["results"] if r["metrics"].get("cost_ratio_to_optimal_mean") is not None]
    assert set(rows) == {(r["experiment"], r["cost"]) for r in ratio_rows}
    key = ("fixed-target", "quadratic", "snac")
    snac = next(r for r in ratio_rows if (r["experiment"], r["cost"], r["controller"]) == key)
    shown = rows["fixed-target", "quadratic"][header.index("snac")]
    assert shown.startswith(f"{snac['metrics']['cost_ratio_to_optimal_mean']:.3f} (")
    at_bound = next(
        r
        for r in ratio_rows
        if r["controller"] == "minimum-norm" and r["cost"] == "joint-limit" and r.get("settings") == "paper"
    )
    finite = at_bound["metrics"]["integral_cost_finite_runs"]
    cell = rows[at_bound["experiment"], "joint-limit"][header.index("minimum-norm")]
    assert f"(finite {finite}/{at_bound['metrics']['runs']})" in cell and finite < at_bound["metrics"]["runs"]

"""comparison.markdown: the compare tables as Markdown from a compare JSON file, and its checks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import powercube_snac as ps
from powercube_snac.comparison.markdown import (
    COSTS,
    OPTIMUM,
    PAPER,
    RATIOS,
    load_compare_json,
    markdown_tables,
    ratio_table,
)

ROW = {
    "experiment": "fixed-target",
    "cost": "quadratic",
    "controller": "snac",
    "task": "position",
    "settings": "paper",
    "params": {"gain": 0.5},
    "metrics": {"steps_to_0.1mm_median": 25.0, "joint_min_rad": [0.0] * 7, "joint_max_rad": [1.0] * 7},
}


def _document(*rows: dict) -> dict:
    return {
        "robot": "powercube",
        "results": list(rows),
        "settings": {"watched_joint": {"joint": 3, "label": "theta4", "bound": 1.25}},
        "paper": [
            {"experiment": "fixed-target", "cost": "quadratic", "figures": {"steps_to_0.1mm_median": 20}}
        ],
    }


def test_a_row_of_the_json_gets_its_cells_and_the_papers_verdict() -> None:
    tables = markdown_tables(_document(ROW, {**ROW, "controller": "minimum-norm"}))
    assert list(tables) == ["fixed-target", PAPER, COSTS, RATIOS, OPTIMUM]
    rows = [line for line in tables["fixed-target"].splitlines() if line.startswith("| quadratic")]
    assert rows[0].startswith("| quadratic | snac | K=0.5 | 25.0 | 20 |")
    assert rows[1].startswith("| quadratic | minimum-norm | K=0.5 | 25.0 | - |")  # not the paper's method
    assert "(0.00, 1.00)" in rows[0]  # theta4, the watched joint of the settings
    assert "snac steps to 0.1 mm (median): paper 20, ours 25.00: missed" in tables["fixed-target"]
    line = "| fixed-target | quadratic | snac | steps to 0.1 mm (median) | 20 | 25.00 | missed |"
    assert line in tables[PAPER]


def test_the_cost_table_puts_paper_and_tuned_side_by_side_and_says_why_a_cost_is_infinite() -> None:
    metrics = {"integral_cost": 0.146, "runs": 50, "integral_cost_finite_runs": 50}
    tuned = {**metrics, "integral_cost": 0.1}
    infinite = {"integral_cost": None, "runs": 50, "integral_cost_finite_runs": 10}
    rows = [
        {**ROW, "controller": "minimum-norm", "metrics": metrics},
        {**ROW, "controller": "minimum-norm", "settings": "tuned", "metrics": tuned},
        {**ROW, "cost": "joint-limit", "controller": "minimum-norm", "metrics": infinite},
    ]
    table = markdown_tables(_document(*rows))[COSTS].splitlines()
    assert table[0] == "| experiment | cost | minimum-norm |"
    assert table[2] == "| fixed-target | quadratic | 0.146 / 0.1 |"
    assert table[3] == "| fixed-target | joint-limit | ∞ (40/50) |"


def test_the_ratio_table_counts_finite_runs_and_uses_the_pose_tolerance_where_there_is_one() -> None:
    pose = {
        "cost_ratio_to_optimal_median": 1.0941,
        "runs": 20,
        "integral_cost_finite_runs": 14,
        "success_rate": 0.75,
        "steps_to_0.1mm_median": 12.0,
        "steps_to_0.1mm_0.1mrad_median": 53.0,
    }
    table = ratio_table(
        _document(
            ROW,  # no optimum: left out
            {**ROW, "experiment": "pose-random-targets", "metrics": pose},
            {
                **ROW,
                "experiment": "pose-random-targets",
                "settings": "tuned",
                "metrics": {**pose, "runs": 14},
            },
        )
    )
    lines = table.splitlines()
    assert len(lines) == 4
    assert lines[2] == "| pose-random-targets | quadratic | snac | 1.094 (finite 14/20) | 15 | 53 |"
    assert lines[3] == "| pose-random-targets | quadratic | snac (tuned) | 1.094 | 10 | 53 |"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("not json", "is not JSON"),
        ('{"benchmarks": []}', "has no 'results' list"),
        ('{"results": [{"experiment": "fixed-target"}]}', "result 0 lacks cost, controller, task, metrics"),
    ],
)
def test_a_file_that_is_not_a_compare_document_is_refused(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "compare.json"
    path.write_text(text)
    with pytest.raises(ps.ComparisonFileError, match=message) as raised:
        load_compare_json(path)
    assert "python -m powercube_snac.compare --json FILE" in str(raised.value)
    assert isinstance(raised.value, ValueError) and raised.value.path == str(path)


def test_a_missing_file_says_so(tmp_path: Path) -> None:
    with pytest.raises(ps.ComparisonFileError, match="cannot be read"):
        load_compare_json(tmp_path / "none.json")


def test_the_committed_run_loads() -> None:
    path = Path(__file__).parents[1] / "docs" / "results" / "compare-position.json"
    document = load_compare_json(path)
    assert document == json.loads(path.read_text())
    assert document["settings"]["runs"] == 50 and document["settings"]["steps"] == 150

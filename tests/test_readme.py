"""The README: at most 250 lines, the quick start in the first 40; its headline table is the run's."""

from __future__ import annotations

from pathlib import Path

from powercube_snac.comparison.markdown import PAPER, load_compare_json, markdown_tables

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()


def test_the_readme_is_at_most_250_lines() -> None:
    assert len(README) <= 250


def test_the_quick_start_is_in_the_first_40_lines_and_is_what_ci_runs() -> None:
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()[-1]
    first = README[:40]
    assert ci in first  # the test command: the README's second quick-start line
    install = "python3 -m venv .venv && . .venv/bin/activate && pip install ."
    assert f"{install} && python -m powercube_snac.compare" in first


def test_the_headline_table_is_the_committed_runs() -> None:
    """The table of the paper's figures, as the docs generate it from docs/results/compare-position.json."""
    document = load_compare_json(ROOT / "docs" / "results" / "compare-position.json")
    table = markdown_tables(document)[PAPER].strip()
    assert table in "\n".join(README)

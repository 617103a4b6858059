"""The documentation site builds with warnings as errors, documents every public name and command, renders.

One build per session (the ``built_docs`` fixture), with the README's command
``python -m sphinx -W -b html docs OUT``: a broken internal link, a public name
without an API entry, a command without its page, a docstring that does not
parse or an example that fails is a warning, so the build fails.
"""

from __future__ import annotations

import contextlib
import html
import io
import itertools
import posixpath
import re
import subprocess
import sys
from pathlib import Path

import pytest

from browsing import browser_or_skip
from powercube_snac.commands import COMMANDS
from powercube_snac.comparison.markdown import load_compare_json, selected_table
from powercube_snac.tables import load_tables
from powercube_snac.viewer.browser import open_page

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import powercube_docs  # noqa: E402 (the docs' own extension, beside conf.py)

pytestmark = pytest.mark.slow  # one build of the site: about 1 min of CPU (the examples run in it)


@pytest.fixture(scope="session")
def built_docs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site, built once per session as the README says."""
    out = tmp_path_factory.mktemp("docs") / "html"
    command = [sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", str(ROOT / "docs"), str(out)]
    done = subprocess.run(command, capture_output=True, text=True, check=False, timeout=1200)
    assert done.returncode == 0, f"the docs build failed:\n{done.stderr}"
    return out


def _documented(html: Path) -> set[str]:
    """Every Python object of the site's inventory (``objects.inv``)."""
    from sphinx.util.inventory import InventoryFile

    content = (html / "objects.inv").read_bytes()
    if hasattr(InventoryFile, "loads"):  # Sphinx >= 8.2
        data = getattr(InventoryFile.loads(content, uri=""), "data", None)
    else:
        data = InventoryFile.load(io.BytesIO(content), "", posixpath.join)
    assert data, "objects.inv holds no objects"
    return {name for kind, entries in data.items() if kind.startswith("py:") for name in entries}


def test_the_build_passes_with_warnings_as_errors(built_docs: Path) -> None:
    pages = {p.relative_to(built_docs).as_posix() for p in built_docs.rglob("*.html")}
    assert {"index.html", "cli.html", "tables.html", "api/package.html", "tutorials/pose.html"} <= pages


def test_every_public_name_has_an_api_entry(built_docs: Path) -> None:
    documented = _documented(built_docs)
    names = powercube_docs.public_names()
    assert len(names) > 200 and "powercube_snac.pretrained" in names
    homes = {name: powercube_docs.home_of(*name.rsplit(".", 1)) for name in names}
    missing = [name for name in names if not {name, homes[name]} & documented]
    assert missing == []


def test_every_command_has_its_options_on_the_cli_page(built_docs: Path) -> None:
    page = (built_docs / "cli.html").read_text(encoding="utf-8")
    for name in COMMANDS:
        assert f'id="{name}"' in page, name
    for prog in ("python -m powercube_snac.compare", "python -m powercube_snac tune", "--from-json"):
        assert prog in page


def test_the_tutorials_show_their_output(built_docs: Path) -> None:
    page = (built_docs / "tutorials" / "quickstart.html").read_text(encoding="utf-8")
    assert "SNAC error [mm] after 10, 20, 40, 60 steps:" in page  # printed by the run, not in the source


def test_the_tables_come_from_the_committed_run(built_docs: Path) -> None:
    page = (built_docs / "tables.html").read_text(encoding="utf-8")
    assert "weighted-least-norm [tuned]" in page and "steps to 0.1 mm (median)" in page


def test_the_cut_tables_and_command_outputs_are_built_in(built_docs: Path) -> None:
    """``results-table`` cells come from the committed JSON; ``command-output`` from running the command."""
    run = load_compare_json(ROOT / "docs" / "results" / "compare-position.json")
    options = {"costs": "joint-limit", "controllers": "snac-paper", "columns": "paths; worst"}
    cut = selected_table(run, "tracking", **options)
    (row,) = [line for line in cut.splitlines() if line.startswith("| ")][1:]
    cells = [html.escape(cell.strip()) for cell in row.strip("|").split(" | ")]
    page = (built_docs / "tracking.html").read_text(encoding="utf-8")
    assert all(f"<td><p>{cell}</p></td>" in page for cell in cells)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert COMMANDS["curriculum"]([]) == 0
    training = (built_docs / "training.html").read_text(encoding="utf-8")
    assert html.escape(printed.getvalue().splitlines()[0]) in training


@pytest.mark.parametrize(
    ("builder", "report", "bad", "refused"),
    [
        (
            "soak_table",
            "soak.json",
            '{"per_controller": {"snac": {"episodes": 1}}}',
            r"lacks snac\.non_finite",
        ),
        ("fuzz_table", "fuzz.json", '{"snac.step": 0}', r"bad counts for snac\.step"),
    ],
)
def test_the_report_tables_are_the_committed_reports(
    built_docs: Path, tmp_path: Path, builder: str, report: str, bad: str, refused: str
) -> None:
    """The soak and fuzz tables of the reliability page: every row's last cell, a bad report refused."""
    build = getattr(powercube_docs, builder)
    table = build(ROOT / "docs" / "results" / report)
    page = (built_docs / "reliability.html").read_text(encoding="utf-8")
    rows = table.splitlines()[2:]
    assert len(rows) >= 7
    assert all(f"<td><p>{html.escape(row.split(' | ')[-1].rstrip(' |'))}</p></td>" in page for row in rows)
    (tmp_path / report).write_text(bad)
    with pytest.raises(ValueError, match=refused):
        build(tmp_path / report)


#: The tables typed into the pages: reference tables (fields, errors, layers), no measured figure.
REFERENCE_TABLES = {
    "| key | what |",
    "| layer | modules | what |",
    "| to add | write | register in | the test that adds one |",
    "| error | raised for |",
}


def test_no_results_table_is_typed_into_a_page() -> None:
    """Every table of measured figures is generated from a committed run, none copied by hand."""
    typed = []
    for page in sorted((ROOT / "docs").rglob("*.md")):
        if "_generated" in page.parts or "_build" in page.parts:
            continue
        lines = page.read_text(encoding="utf-8").splitlines()
        for header, rule in itertools.pairwise(lines):
            if header.lstrip().startswith("|") and re.fullmatch(r"\s*\|(\s*:?-+:?\s*\|)+\s*", rule):
                typed += [] if header.strip() in REFERENCE_TABLES else [f"{page.name}: {header.strip()}"]
    assert typed == []


def test_the_table_files_are_built_in(built_docs: Path) -> None:
    """A ``table-file`` table's cells and the command that wrote it are on its page."""
    variants = load_tables(ROOT / "docs" / "results" / "tracking-variants.json")
    tracking = (built_docs / "tracking.html").read_text(encoding="utf-8")
    assert "docs/runs/tracking_variants.py" in variants.command
    assert '<span class="pre">docs/runs/tracking_variants.py</span>' in tracking
    table = variants.table("tracking-variants")
    for row in table.rows:
        cells = [column.cell(value) for column, value in zip(table.columns, row)]
        assert all(f"<td><p>{html.escape(cell)}</p></td>" in tracking for cell in cells[2:]), row


@pytest.mark.parametrize(
    ("page", "heading", "entries"),
    [
        ("index.html", "powercube-snac", "article .toctree-wrapper li"),  # the table of contents
        ("api/package.html", "powercube_snac", "dl.py dt.sig"),  # one per public name
    ],
)
def test_the_pages_render_in_chromium(built_docs: Path, page: str, heading: str, entries: str) -> None:
    browser_or_skip()
    with open_page(built_docs / page, ready="document.readyState === 'complete'") as opened:
        assert opened.page.locator("h1").first.inner_text().startswith(heading)
        assert opened.page.locator(entries).count() >= 10
        assert opened.errors == []

"""The package's boundary: every error is exported and derives from PowercubeSnacError; no cycles."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import pytest

import powercube_snac as ps
from powercube_snac import exceptions

ROOT = Path(__file__).parents[1]
PACKAGE = [
    *sorted((ROOT / "src" / "powercube_snac").rglob("*.py")),
    *sorted((ROOT / "baselines").glob("*.py")),
]

CLASSES = [
    cls
    for name, cls in vars(exceptions).items()
    if inspect.isclass(cls) and issubclass(cls, Exception) and not name.startswith("_")
]
ERRORS = [cls for cls in CLASSES if not issubclass(cls, Warning)]
WARNINGS = [cls for cls in CLASSES if issubclass(cls, Warning)]


@pytest.mark.parametrize("error", ERRORS, ids=lambda cls: cls.__name__)
def test_every_error_is_exported_and_in_the_hierarchy(error: type[Exception]) -> None:
    assert issubclass(error, ps.PowercubeSnacError)
    assert getattr(ps, error.__name__) is error and error.__name__ in ps.__all__


@pytest.mark.parametrize("warning", WARNINGS, ids=lambda cls: cls.__name__)
def test_every_warning_is_exported_and_a_user_warning(warning: type[Warning]) -> None:
    assert issubclass(warning, UserWarning) and not issubclass(warning, ps.PowercubeSnacError)
    assert getattr(ps, warning.__name__) is warning and warning.__name__ in ps.__all__


def test_every_error_the_readme_names_is_importable() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`([A-Z][A-Za-z]+(?:Error|NotFound|NotApplicable|Failure))`", readme))
    assert named and all(issubclass(getattr(ps, name), ps.PowercubeSnacError) for name in named)


def test_all_lists_what_the_package_exports() -> None:
    public = {
        name
        for name, value in vars(ps).items()
        if not name.startswith("_") and not inspect.ismodule(value) and name != "annotations"
    }
    assert public <= set(ps.__all__) and all(hasattr(ps, name) for name in ps.__all__)


def _first_party(node: ast.AST) -> bool:
    if isinstance(node, ast.ImportFrom):
        return node.level > 0 or (node.module or "").startswith("powercube_snac")
    return isinstance(node, ast.Import) and any(a.name.startswith("powercube_snac") for a in node.names)


def _imports_inside_functions(path: Path) -> list[str]:
    """First-party imports inside functions (optional third-party dependencies may be imported late)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            found += [f"{path.name}:{sub.lineno}" for sub in ast.walk(node) if _first_party(sub)]
    return found


def test_no_first_party_imports_inside_functions() -> None:
    assert [hit for path in PACKAGE for hit in _imports_inside_functions(path)] == []


FORBIDDEN = r"isinstance\([^)]*(QuadraticCost|JointLimitCost)|is_powercube\(|__class__\s*="


def test_generic_code_asks_costs_and_robots_instead_of_testing_them() -> None:
    costs_folder = ROOT / "src" / "powercube_snac" / "costs"
    offenders = [
        path.name
        for path in PACKAGE
        if costs_folder not in path.parents
        and re.search(
            r"isinstance\([^)]*(QuadraticCost|JointLimitCost)|is_powercube\(|__class__\s*=", path.read_text()
        )
    ]
    assert offenders == []

"""The package's boundary: every error is exported and derives from PowercubeSnacError; no cycles."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import pytest
import tomllib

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


def test_every_error_the_readme_and_the_docs_name_is_importable() -> None:
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    text = "\n".join(page.read_text(encoding="utf-8") for page in pages)
    named = set(re.findall(r"`([A-Z][A-Za-z]+(?:Error|NotFound|NotApplicable|Failure))`", text))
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


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"))


def _package(path: Path) -> str:
    """The folder (package) of a module: ``tasks``, ``experiments``, ``.`` (the top level), ``baselines``."""
    if path.parent.name == "baselines":
        return "baselines"
    return str(path.parent.relative_to(ROOT / "src" / "powercube_snac"))


def _classes_of(folder: str) -> set[str]:
    """Names of the classes defined in a package folder."""
    return {
        node.name
        for path in (ROOT / "src" / "powercube_snac" / folder).glob("*.py")
        for node in ast.walk(_tree(path))
        if isinstance(node, ast.ClassDef)
    }


def _isinstance_of(path: Path, names: set[str]) -> list[str]:
    """``isinstance(x, C)`` calls in ``path`` whose classes include one of ``names``."""
    hits = []
    for node in ast.walk(_tree(path)):
        if (
            isinstance(node, ast.Call)
            and getattr(node.func, "id", None) == "isinstance"
            and len(node.args) == 2
        ):
            classes = {getattr(n, "id", getattr(n, "attr", None)) for n in ast.walk(node.args[1])}
            if classes & names:
                hits.append(f"{path.name}:{node.lineno} {ast.unparse(node)}")
    return hits


def test_generic_code_asks_tasks_and_costs_instead_of_testing_their_type() -> None:
    """No ``isinstance`` on a task class outside ``tasks/``, nor on a concrete cost outside ``costs/``."""
    task_classes = _classes_of("tasks")
    concrete_costs = _classes_of("costs") - {"Cost", "InputWeights", "SmoothWeights"}
    offenders = [
        hit
        for path in PACKAGE
        for family, names in (("tasks", task_classes), ("costs", concrete_costs))
        if _package(path) != family
        for hit in _isinstance_of(path, names)
    ]
    offenders += [
        path.name for path in PACKAGE if re.search(r"is_powercube\(|__class__\s*=", path.read_text())
    ]
    assert offenders == []


#: Names generic code must not compare with: the registries' (controllers, tasks), the reference row's.
REGISTERED = {*ps.CONTROLLERS, *ps.TASKS, "optimal"}


def test_no_generic_code_compares_a_controller_or_task_with_its_name() -> None:
    """A registry entry carries what such a comparison would decide (``name == "snac"`` and the like)."""
    offenders = []
    for path in PACKAGE:
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.Compare):
                names = [n.value for n in (node.left, *node.comparators) if isinstance(n, ast.Constant)]
                if set(names) & REGISTERED:
                    offenders.append(f"{path.name}:{node.lineno} {ast.unparse(node)}")
    assert offenders == []


#: Where the paper's arm is data (its theta_4 index, its DH table): the robots and the setup.
ROBOT_DATA = {ROOT / "src" / "powercube_snac" / "experiments" / "setup.py"}
#: Arrays indexed by joint, and configurations whose second index is a joint.
JOINT_ARRAYS = {"joint_min_rad", "joint_max_rad", "lower", "upper", "velocity_limit"}
CONFIGURATIONS = {"q", "Q", "theta", "q0", "q_arr"}


def _joint_index_literals(path: Path) -> list[str]:
    hits = []
    for node in ast.walk(_tree(path)):
        if not isinstance(node, ast.Subscript):
            continue
        name = getattr(node.value, "id", getattr(node.value, "attr", None))
        index = node.slice
        literal = isinstance(index, ast.Constant) and type(index.value) is int
        column = isinstance(index, ast.Tuple) and any(
            isinstance(e, ast.Constant) and type(e.value) is int for e in index.elts[1:]
        )
        if (name in JOINT_ARRAYS and literal) or (name in CONFIGURATIONS and column):
            hits.append(f"{path.name}:{node.lineno} {ast.unparse(node)}")
    return hits


def test_no_joint_index_literal_outside_the_robot_and_setup_data() -> None:
    offenders = [
        hit
        for path in PACKAGE
        if _package(path) != "robots" and path not in ROBOT_DATA
        for hit in _joint_index_literals(path)
    ]
    assert offenders == []


def _private_uses(path: Path) -> list[str]:
    """Private names of another package imported, or private attributes of others read."""
    tree = _tree(path)
    own = {
        name
        for node in ast.walk(tree)
        for name in [getattr(node, "name", None), getattr(node, "id", None), getattr(node, "attr", None)]
        if isinstance(name, str)
        and name.startswith("_")
        and isinstance(getattr(node, "ctx", ast.Store()), ast.Store)
    }
    hits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (
            node.level >= 2 or (node.module or "").startswith("powercube")
        ):
            hits += [
                f"{path.name}:{node.lineno} import {a.name}" for a in node.names if a.name.startswith("_")
            ]
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            base = getattr(node.value, "id", None)
            if base not in ("self", "cls") and node.attr not in own:
                hits.append(f"{path.name}:{node.lineno} {ast.unparse(node)}")
    return hits


def test_no_private_name_crosses_a_package() -> None:
    assert [hit for path in PACKAGE for hit in _private_uses(path)] == []


#: The C kernel is the one module exempt from the size limits.
EXEMPT = {"_snac.c"}


def test_functions_and_modules_stay_short() -> None:
    """Every function at most 80 lines, every module at most 450 (the C kernel aside)."""
    long_functions = [
        f"{path.name}:{node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for path in PACKAGE
        for node in ast.walk(_tree(path))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.end_lineno - node.lineno + 1 > 80
    ]
    long_modules = [
        f"{path.name} ({path.read_text().count(chr(10))} lines)"
        for path in PACKAGE
        if path.name not in EXEMPT and path.read_text().count("\n") > 450
    ]
    assert long_functions == [] and long_modules == []


def test_every_package_folder_is_shipped() -> None:
    """pyproject's package list names every folder with an ``__init__.py`` (a new family is not forgotten)."""
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folders = {
        ".".join(("powercube_snac", *init.parent.relative_to(ROOT / "src" / "powercube_snac").parts))
        for init in (ROOT / "src" / "powercube_snac").rglob("__init__.py")
    }
    assert listed == folders | {"powercube_snac.baselines"}


def _layers() -> dict[str, int]:
    """Module or folder -> its layer, read from the architecture page's table (docs/architecture.md)."""
    section = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    layers: dict[str, int] = {}
    for line in section.splitlines():
        match = re.match(r"\| (\d+) [^|]+\| ([^|]+) \|", line)
        if match:
            for name in re.findall(r"`([^`]+)`", match.group(2)):
                layers[name.split(" ")[0]] = int(match.group(1))
    return layers


def _unit(path: Path) -> str:
    """The architecture table's name of a module's unit: its folder (``tasks/``) or file (``critic.py``)."""
    if path.parent.name == "baselines":
        return "baselines/"
    relative = path.relative_to(ROOT / "src" / "powercube_snac")
    if relative.name == "__main__.py" and len(relative.parts) > 1:
        return "/".join(relative.parts)  # an entry point of a folder (training/__main__.py)
    return f"{relative.parts[0]}/" if len(relative.parts) > 1 else relative.name


def _runtime_imports(path: Path) -> set[str]:
    """The package units a module imports at run time (``TYPE_CHECKING`` blocks left out)."""
    tree = _tree(path)
    typing_only = {
        id(sub)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for sub in ast.walk(node)
    }
    folder = (
        ["baselines"]
        if path.parent.name == "baselines"
        else list(path.relative_to(ROOT / "src" / "powercube_snac").parts[:-1])
    )
    units = set()
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom) or id(node) in typing_only:
            continue
        if node.level:
            base = folder[: len(folder) - (node.level - 1)]
            parts = base + (node.module.split(".") if node.module else [a.name for a in node.names])
        elif (node.module or "").startswith("powercube_snac."):
            parts = node.module.split(".")[1:]
        else:
            continue
        if parts and parts != folder[:1]:
            head = parts[0]
            units.add(
                f"{head}/"
                if (ROOT / "src" / "powercube_snac" / head).is_dir() or head == "baselines"
                else f"{head}.py"
            )
    return units


def test_the_architecture_table_is_the_import_graph() -> None:
    """Every module imports only from its own layer of the architecture table or the layers below it."""
    layers = _layers()
    units = {_unit(path) for path in PACKAGE}
    assert units <= set(layers), f"not in docs/architecture.md's table: {sorted(units - set(layers))}"
    upward = [
        f"{_unit(path)} (layer {layers[_unit(path)]}) imports {unit} (layer {layers[unit]})"
        for path in PACKAGE
        for unit in _runtime_imports(path)
        if layers[unit] > layers[_unit(path)]
    ]
    assert upward == []

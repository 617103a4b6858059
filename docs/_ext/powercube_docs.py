"""The documentation's own directives and checks (a local Sphinx extension).

* ``example``: shows a script of ``examples/`` and the output of running it now
  (``{example} pose.py --targets 2000``); a script that fails fails the build.
* ``command-help``: a command's options, printed by its own argparse parser
  (``{command-help} compare``); ``command-output``: what a cheap command prints,
  run at build time (``{command-output} curriculum``); a failing one fails the build.
* At start, the results tables are written as Markdown from the committed
  compare JSON of ``results/`` (``python -m powercube_snac.compare --from-json
  F --markdown DIR``, the same code), the committed benchmark runs' (``python -m
  powercube_snac.benchmark --json F``), the committed step benchmarks'
  (``bench-report``) and the committed soak report's, so the pages that include
  them cannot go stale.
* ``results-table``: one experiment's table of a committed run, cut to some
  rows and columns (``{results-table} results/compare-position.json`` with
  ``:experiment:``, ``:costs:``, ``:controllers:``, ``:columns:``, each
  ``;``-separated), rendered by :func:`powercube_snac.comparison.markdown.selected_table`.
* ``table-file``: a table of a committed table file (``{table-file} results/training-variants.json``
  with ``:name:``), written by the run it names (:mod:`powercube_snac.tables`);
  the ``result`` role shows one of its figures in the text
  (``{result}`results/obstacle-checks.json capsule_median_mm```).
* At the end of reading, every name of ``powercube_snac.__all__`` (and of the
  public subpackages' ``__all__``) must have an API entry and every command a
  ``command-help``: a missing one is a warning, so ``-W`` fails the build.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import io
import json
import re
import shlex
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.application import Sphinx
from sphinx.environment import BuildEnvironment
from sphinx.errors import PycodeError
from sphinx.pycode import ModuleAnalyzer
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

import powercube_snac as ps
from powercube_snac import benchmarking
from powercube_snac.commands import COMMANDS, bench_report
from powercube_snac.comparison.markdown import load_compare_json, selected_table, write_markdown
from powercube_snac.exceptions import PowercubeSnacError
from powercube_snac.experiments.status import RunStatus
from powercube_snac.files import write_text_atomically
from powercube_snac.tables import load_tables

LOGGER = logging.getLogger(__name__)
DOCS = Path(__file__).resolve().parents[1]
EXAMPLES = DOCS.parent / "examples"
#: The committed runs whose tables the pages include: JSON file -> folder of its Markdown.
RESULTS = {
    f"results/compare-{run}.json": f"_generated/compare-{run}"
    for run in (
        "position",
        "pose-powercube",
        "pose-panda",
        "pose-xarm7",
        "pose-tiago",
        "pose-powercube-seed2",
        "pose-panda-seed2",
        "pose-xarm7-seed2",
    )
}
#: Subpackages whose ``__all__`` the API reference documents, beside the package's own.
PUBLIC_PACKAGES = (
    "baselines",
    "benchmarking",
    "commands",
    "comparison",
    "controllers",
    "costs",
    "engine",
    "experiments",
    "kernels",
    "optimal",
    "robots",
    "scenes",
    "tasks",
    "training",
    "viewer",
)
#: Seconds an example may run before the build gives up on it.
EXAMPLE_TIMEOUT_S = 300


class CommandLineDirective(SphinxDirective):
    """A directive whose one argument is a command line (``NAME ARGS...``), with no content."""

    required_arguments = 1
    final_argument_whitespace = True
    has_content = False

    def words(self) -> list[str]:
        """The argument, split as a shell would."""
        return shlex.split(self.arguments[0])


class ExampleDirective(CommandLineDirective):
    """The source of an example and its output, run at build time."""

    def run(self) -> list[nodes.Node]:
        """Run the script with its arguments; show its source and what it printed."""
        script, *args = self.words()
        path = EXAMPLES / script
        if not path.is_file():
            raise self.error(f"no example {script!r} in {EXAMPLES}")
        self.env.note_dependency(str(path))
        source = path.read_text(encoding="utf-8")
        started = time.perf_counter()
        with tempfile.TemporaryDirectory() as work:
            done = subprocess.run(
                [sys.executable, str(path), *args],
                capture_output=True,
                text=True,
                cwd=work,
                timeout=EXAMPLE_TIMEOUT_S,
                check=False,
            )
        seconds = time.perf_counter() - started
        self.env.powercube_example_seconds[" ".join([script, *args])] = seconds  # type: ignore[attr-defined]
        if done.returncode != 0:
            raise self.error(f"example {script} {' '.join(args)} failed:\n{done.stderr}")
        LOGGER.info("example %s %s ran in %.1f s", script, " ".join(args), seconds)
        command = " ".join(["python", f"examples/{script}", *args])
        code = nodes.literal_block(source, source, language="python")
        output = nodes.literal_block(done.stdout, done.stdout, language="text")
        caption = nodes.paragraph(text=f"Its output, from {command} when these pages were built:")
        return [code, caption, output]


class CommandHelpDirective(SphinxDirective):
    """A command's ``--help``, from its argparse parser."""

    required_arguments = 1
    has_content = False

    def run(self) -> list[nodes.Node]:
        """The parser's help text of the command named by the argument."""
        name = self.arguments[0]
        text, _ = printed_by(self, name, ["--help"])
        self.env.powercube_commands.setdefault(self.env.docname, set()).add(name)  # type: ignore[attr-defined]
        return [nodes.literal_block(text, text, language="text")]


def printed_by(directive: SphinxDirective, name: str, argv: list[str]) -> tuple[str, int]:
    """What ``python -m powercube_snac NAME ARGV`` prints to stdout, run in this process, and its status."""
    if name not in COMMANDS:
        raise directive.error(f"no command {name!r}; the commands are {', '.join(COMMANDS)}")
    buffer, status = io.StringIO(), 0
    with contextlib.redirect_stdout(buffer):
        try:
            status = COMMANDS[name](argv) or 0
        except SystemExit as exc:
            status = exc.code if isinstance(exc.code, int) else 1
    return buffer.getvalue(), status


class CommandOutputDirective(CommandLineDirective):
    """What a (cheap) command prints, run when the pages are built: ``{command-output} curriculum``."""

    def run(self) -> list[nodes.Node]:
        """Run the command with its arguments; its output, or a failed build if it fails."""
        name, *argv = self.words()
        text, status = printed_by(self, name, argv)
        if status != 0:
            raise self.error(f"python -m powercube_snac {self.arguments[0]} exited with {status}")
        command = f"python -m powercube_snac {self.arguments[0]}"
        caption = nodes.paragraph(text=f"The output of {command}, run when these pages were built:")
        return [caption, nodes.literal_block(text, text, language="text")]


class ResultsTableDirective(SphinxDirective):
    """One experiment's table of a committed compare run, cut to the rows and columns named."""

    required_arguments = 1
    has_content = False
    option_spec: ClassVar[dict[str, Callable[[str], Any]]] = {
        "experiment": directives.unchanged_required,
        "costs": directives.unchanged,
        "controllers": directives.unchanged,
        "columns": directives.unchanged,
    }

    def run(self) -> list[nodes.Node]:
        """The table, from the JSON named by the argument (relative to ``docs/``)."""
        source = DOCS / self.arguments[0]
        if "experiment" not in self.options:
            raise self.error("results-table needs :experiment:")
        self.env.note_dependency(str(source))
        try:
            text = selected_table(
                load_compare_json(source),
                self.options["experiment"],
                costs=self.options.get("costs"),
                controllers=self.options.get("controllers"),
                columns=self.options.get("columns"),
            )
        except PowercubeSnacError as exc:
            raise self.error(str(exc)) from exc
        return self.parse_text_to_nodes(text)


class _CommittedRunDirective(SphinxDirective):
    """A table of the committed run named by the argument (relative to ``docs/``), under a caption."""

    required_arguments = 1
    has_content = False

    def run(self) -> list[nodes.Node]:
        """The caption and the table; a bad file or option is an error of the page."""
        source = DOCS / self.arguments[0]
        self.env.note_dependency(str(source))
        try:
            caption, table = self.render(source)
        except PowercubeSnacError as exc:
            raise self.error(str(exc)) from exc
        return self.parse_text_to_nodes(f"Generated from `{self.arguments[0]}`{caption}:\n\n{table}")

    def render(self, source: Path) -> tuple[str, str]:
        """The rest of the caption and the table's Markdown."""
        raise NotImplementedError


class TableDirective(_CommittedRunDirective):
    """A table of a committed table file, with the command that wrote it."""

    option_spec: ClassVar[dict[str, Callable[[str], Any]]] = {"name": directives.unchanged_required}

    def render(self, source: Path) -> tuple[str, str]:
        """The table ``:name:`` of the file."""
        document = load_tables(source)
        table = document.table(self.options.get("name", ""))
        return f", written by `{document.command}`", table.markdown()


class BenchTableDirective(_CommittedRunDirective):
    """One section of the ``bench-report`` of a committed benchmark run, with the machine it ran on."""

    option_spec: ClassVar[dict[str, Callable[[str], Any]]] = {"section": directives.unchanged_required}

    def render(self, source: Path) -> tuple[str, str]:
        """The section ``:section:`` of the run."""
        table, meta = bench_report.section(source, self.options.get("section", ""))
        return f". {bench_report.machine_line(meta)}", "\n".join(table)


def result_role(
    name: str, rawtext: str, text: str, lineno: int, inliner: Any, options: Any = None, content: Any = None
) -> tuple[list[nodes.Node], list[nodes.system_message]]:
    """One figure of a committed table file, in the text: ``{result}`FILE NAME```."""
    source, _, figure = text.partition(" ")
    try:
        figures = load_tables(DOCS / source).figures
        if figure not in figures:
            raise KeyError(f"{source} has no figure {figure!r}; it has {sorted(figures)}")
    except (PowercubeSnacError, KeyError) as exc:
        message = inliner.reporter.error(str(exc), line=lineno)
        return [inliner.problematic(rawtext, rawtext, message)], [message]
    inliner.document.settings.env.note_dependency(str(DOCS / source))
    return [nodes.Text(str(figures[figure]))], []


def home_modules() -> tuple[str, ...]:
    """The modules whose ``__all__`` the API documents, the package first: a name's entry is in the first."""
    return ("powercube_snac", *(f"powercube_snac.{package}" for package in PUBLIC_PACKAGES))


def exported(module_name: str) -> list[str]:
    """The ``__all__`` of a module."""
    return list(getattr(importlib.import_module(module_name), "__all__", ()))


def home_of(module_name: str, name: str) -> str:
    """Where the API entry of ``module_name.name`` is: the first home module exporting the same object."""
    target = getattr(importlib.import_module(module_name), name)
    for home in home_modules():
        module = importlib.import_module(home)
        if name in getattr(module, "__all__", ()) and getattr(module, name) is target:
            return f"{home}.{name}"
    return f"{module_name}.{name}"


def _auto(qualified: str) -> str:
    """The autodoc directive of one object (a module is documented on its own page)."""
    module_name, name = qualified.rsplit(".", 1)
    target = getattr(importlib.import_module(module_name), name)
    if inspect.isclass(target):
        return f".. autoclass:: {qualified}"
    if callable(target):
        return f".. autofunction:: {qualified}"
    lines = data_docs(name, target)
    return "\n".join(
        [f".. py:data:: {name}", f"   :module: {module_name}", "", *(f"   {line}" for line in lines)]
    )


def data_docs(name: str, target: object) -> list[str]:
    """The ``#:`` comment of a module constant, read where it is assigned (re-exports have none)."""
    for module_name, module in sorted(sys.modules.items()):
        if not module_name.startswith("powercube_snac") or vars(module).get(name) is not target:
            continue
        try:
            docs = ModuleAnalyzer.for_module(module_name).find_attr_docs()
        except PycodeError:
            continue
        if ("", name) in docs:
            return [escape_bars(line) for line in docs["", name]]
    return []


#: ``|x|`` outside inline literals: an absolute value in these docstrings, never a substitution.
ABSOLUTE = re.compile(r"(?<![\\`|])\|([^|\s`][^|`]*?[^|\s`\\]|[^|\s`\\])\|(?![`|])")


def escape_absolute_values(
    app: Sphinx, what: str, name: str, obj: object, options: object, lines: list[str]
) -> None:
    """Escape the bars of ``|dH/dtheta_i|`` in docstrings so reStructuredText shows them as written."""
    lines[:] = [escape_bars(line) for line in lines]


def escape_bars(line: str) -> str:
    """``line`` with the bars of its absolute values escaped, inline literals left as they are."""
    parts = line.split("``")
    parts[::2] = [ABSOLUTE.sub(r"\\|\1\\|", part) for part in parts[::2]]
    return "``".join(parts)


class ApiMembersDirective(SphinxDirective):
    """The entries of a module's ``__all__``: each documented once, at its home, linked from the others."""

    required_arguments = 1
    has_content = False

    def run(self) -> list[nodes.Node]:
        """Autodoc the names this module is the home of; a list of links to the others."""
        module_name = self.arguments[0]
        lines, elsewhere = [f".. automodule:: {module_name}", "   :no-members:", ""], []
        for name in exported(module_name):
            target = getattr(importlib.import_module(module_name), name)
            if inspect.ismodule(target):
                elsewhere.append(f"* :mod:`{name} <{target.__name__}>`")
                continue
            home = home_of(module_name, name)
            if home == f"{module_name}.{name}":
                lines += [_auto(home), ""]
            else:
                elsewhere.append(f"* ``{name}``: :py:obj:`{home}`")
        if elsewhere:
            lines += ["Also exported here, documented where they live:", "", *elsewhere, ""]
        # The pages are Markdown: the generated reStructuredText goes in an eval-rst block.
        return self.parse_text_to_nodes("\n".join(["```{eval-rst}", *lines, "```"]))


def write_result_tables(app: Sphinx) -> None:
    """The Markdown tables of every committed run, written before the pages are read."""
    for source, folder in RESULTS.items():
        write_markdown(load_compare_json(DOCS / source), DOCS / folder)
    source, target = SOAK
    write_text_atomically(DOCS / target, soak_table(DOCS / source))
    source, target = FUZZ
    write_text_atomically(DOCS / target, fuzz_table(DOCS / source))
    for source, target in BENCHMARKS.items():
        write_text_atomically(DOCS / target, benchmarking.markdown(benchmarking.load_json(DOCS / source)))
    for source, target in STEP_BENCHMARKS.items():
        write_text_atomically(DOCS / target, bench_report.render(*bench_report.load(DOCS / source)))


#: The committed runs of ``python -m powercube_snac.benchmark --json F`` -> their tables.
BENCHMARKS = {"results/benchmark-every-arm.json": "_generated/benchmark-every-arm.md"}
#: The committed pytest-benchmark runs (``bench-report FILE --compact OUT``) -> their ``bench-report``.
STEP_BENCHMARKS = {"results/benchmark-steps.json": "_generated/benchmark-steps.md"}


#: The committed soak report (``PCSNAC_SOAK_REPORT=F pytest tests/test_soak.py``) -> its table.
SOAK = ("results/soak.json", "_generated/soak.md")
#: The fields of a controller's totals in the soak report.
SOAK_FIELDS = (
    "episodes",
    "non_finite",
    "violations",
    "limit_aware_episodes",
    "over_step_limit",
    "max_step_rad",
)


def soak_table(path: Path) -> str:
    """The soak report's totals per controller as a Markdown table (a malformed report fails the build)."""
    try:
        totals = json.loads(path.read_text(encoding="utf-8"))["per_controller"]
        missing = [f"{name}.{key}" for name, t in totals.items() for key in SOAK_FIELDS if key not in t]
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"{path} is not a soak report ({exc!r}); write it with PCSNAC_SOAK_REPORT") from exc
    if missing or not totals:
        raise ValueError(f"{path} is not a soak report: it lacks {', '.join(missing) or 'every controller'}")
    statuses = [status.value for status in RunStatus]
    header = ["controller", "episodes", "NaN/inf steps", "bound violations", "over step limit"]
    header += ["largest \\|Δθ_i\\| [rad]", " / ".join(statuses)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, t in totals.items():
        aware = t["limit_aware_episodes"]
        violations = "not limit-aware" if aware == 0 else str(t["violations"])
        if 0 < aware < t["episodes"]:
            violations += f" (of {aware} with the joint-limit cost)"
        counts = " / ".join(str(t.get("statuses", {}).get(status, 0)) for status in statuses)
        cells = [name, t["episodes"], t["non_finite"], violations, t["over_step_limit"]]
        lines.append("| " + " | ".join(map(str, [*cells, f"{t['max_step_rad']:.2f}", counts])) + " |")
    return "\n".join(lines) + "\n"


#: The committed fuzz counts (``PCSNAC_FUZZ_REPORT=F pytest tests/test_fuzz_*.py``) -> their table.
FUZZ = ("results/fuzz.json", "_generated/fuzz.md")


def fuzz_table(path: Path) -> str:
    """The inputs tried per entry point as a Markdown table (a malformed report fails the build)."""
    try:
        counts = json.loads(path.read_text(encoding="utf-8"))
        bad = [key for key, n in counts.items() if not isinstance(n, int) or isinstance(n, bool) or n < 1]
    except (OSError, ValueError, AttributeError) as exc:
        raise ValueError(f"{path} is not a fuzz report ({exc!r}); write it with PCSNAC_FUZZ_REPORT") from exc
    if bad or not counts:
        which = ", ".join(bad) or "every entry point"
        raise ValueError(f"{path} is not a fuzz report: bad counts for {which}")
    lines = ["| entry point | inputs |", "|---|---|"]
    lines += [f"| `{entry}` | {n} |" for entry, n in counts.items()]
    return "\n".join(lines) + "\n"


def start_environment(app: Sphinx, env: BuildEnvironment, docnames: list[str]) -> None:
    """The records of the commands shown (by page) and of the examples run in this build."""
    if not hasattr(env, "powercube_commands"):
        env.powercube_commands = {}  # type: ignore[attr-defined]
    env.powercube_example_seconds = {}  # type: ignore[attr-defined]


def forget_page(app: Sphinx, env: BuildEnvironment, docname: str) -> None:
    """A page about to be reread shows its commands again."""
    getattr(env, "powercube_commands", {}).pop(docname, None)


def public_names() -> list[str]:
    """Every public name that must have an API entry: ``powercube_snac.X`` and ``powercube_snac.pkg.Y``."""
    names = [f"powercube_snac.{name}" for name in ps.__all__]
    for package in PUBLIC_PACKAGES:
        module: Any = importlib.import_module(f"powercube_snac.{package}")
        names += [f"powercube_snac.{package}.{name}" for name in getattr(module, "__all__", ())]
    return names


def check_everything_documented(app: Sphinx, env: BuildEnvironment) -> None:
    """A warning for each public name without an API entry and each command without its options."""
    documented = set(env.get_domain("py").objects)  # type: ignore[attr-defined]
    for name in public_names():
        if name not in documented and home_of(*name.rsplit(".", 1)) not in documented:
            LOGGER.warning("public name %s has no API entry (add it to docs/api/)", name)
    shown = set().union(*env.powercube_commands.values())  # type: ignore[attr-defined]
    for name in COMMANDS:
        if name not in shown:
            LOGGER.warning("command %s has no page (add a command-help directive to docs/cli.md)", name)
    for example, seconds in sorted(env.powercube_example_seconds.items()):  # type: ignore[attr-defined]
        LOGGER.info("example timing: %s %.1f s", example, seconds)


def setup(app: Sphinx) -> dict[str, Any]:
    """Register the directives and the hooks."""
    app.add_directive("example", ExampleDirective)
    app.add_directive("command-help", CommandHelpDirective)
    app.add_directive("command-output", CommandOutputDirective)
    app.add_directive("api-members", ApiMembersDirective)
    app.add_directive("results-table", ResultsTableDirective)
    app.add_directive("table-file", TableDirective)
    app.add_directive("bench-table", BenchTableDirective)
    app.add_role("result", result_role)
    app.connect("builder-inited", write_result_tables)
    app.connect("autodoc-process-docstring", escape_absolute_values)
    app.connect("env-before-read-docs", start_environment)
    app.connect("env-purge-doc", forget_page)
    app.connect("env-check-consistency", check_everything_documented)
    return {"version": "1", "parallel_read_safe": False, "env_version": 1}

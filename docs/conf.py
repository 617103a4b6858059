"""Sphinx configuration of the powercube-snac documentation.

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (a warning fails it).
The local extension ``_ext/powercube_docs.py`` runs the examples, renders every
command's options from its parser, writes the results tables from the committed
JSON in ``results/`` and fails the build when a public name or a command has no page.
"""

from __future__ import annotations

import sys
from importlib.metadata import version as _version
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "powercube-snac"
author = "powercube-snac developers"
copyright = "2026, powercube-snac developers"
release = _version("powercube-snac")
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "sphinx.ext.mathjax",
    "myst_parser",
    "powercube_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_generated"]
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_use_ivar = True

html_theme = "furo"
html_title = f"powercube-snac {release}"
templates_path: list[str] = []
html_static_path: list[str] = []

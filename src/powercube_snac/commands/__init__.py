"""Every command of the package, in one place: ``python -m powercube_snac COMMAND [options]``.

One module per command, each with its ``build_parser`` and ``main(argv) ->
status``; :data:`COMMANDS` names them. The three documented entry points keep
their own module names: ``python -m powercube_snac.compare``, ``.benchmark``,
``.training`` and ``.view`` (thin modules that call :mod:`.compare`,
:mod:`.benchmark`, :mod:`.train` and :mod:`.view`).

>>> from powercube_snac.commands import COMMANDS
>>> "compare" in COMMANDS and "train" in COMMANDS
True
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence

from . import (
    bench_report,
    benchmark,
    compare,
    curriculum,
    fronts,
    powercube_urdf,
    screenshot,
    start_search,
    stereo_study,
    tracking_study,
    train,
    tune,
    view,
)

#: Every command by name: its ``main(argv) -> exit status``.
COMMANDS: dict[str, Callable[[Sequence[str] | None], int]] = {
    "compare": compare.main,
    "benchmark": benchmark.main,
    "train": train.main,
    "view": view.main,
    "tune": tune.main,
    "fronts": fronts.main,
    "bench-report": bench_report.main,
    "curriculum": curriculum.main,
    "start-search": start_search.main,
    "tracking-study": tracking_study.main,
    "stereo-study": stereo_study.main,
    "powercube-urdf": powercube_urdf.main,
    "screenshot": screenshot.main,
}


def available_commands() -> list[str]:
    """The names of the commands."""
    return list(COMMANDS)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m powercube_snac COMMAND [options]``: run one command; ``--help`` lists them."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print("usage: python -m powercube_snac COMMAND [options]  (COMMAND --help for its options)\n")
        print("commands: " + ", ".join(COMMANDS))
        return 0 if args else 2
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"error: unknown command {name!r}; the commands are {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    return COMMANDS[name](rest)


__all__ = ["COMMANDS", "available_commands", "main"]

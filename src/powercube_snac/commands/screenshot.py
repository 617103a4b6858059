"""Screenshot a viewer page at one step: ``python -m powercube_snac screenshot PAGE.html OUT.png``."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from ..cli import CommandParser, output_file
from ..exceptions import ViewerDependencyError
from ..viewer.browser import open_page


def main(argv: Sequence[str] | None = None) -> int:
    """Save a screenshot of a viewer page at one step."""
    parser = CommandParser(
        prog="python -m powercube_snac screenshot", description="Screenshot a viewer page."
    )
    parser.add_argument("html", type=Path)
    parser.add_argument("png", type=output_file)
    parser.add_argument("--step", type=int, default=0, help="timeline step to show [0]")
    args = parser.parse_args(argv)
    try:
        with open_page(args.html) as opened:
            opened.show_step(args.step)
            opened.page.screenshot(path=str(args.png))
    except ViewerDependencyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.png}")
    return 0

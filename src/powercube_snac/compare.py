"""``python -m powercube_snac.compare``: the comparison (:mod:`powercube_snac.commands.compare`)."""

from __future__ import annotations

from .cli import run_command
from .commands.compare import main

if __name__ == "__main__":
    run_command(main)

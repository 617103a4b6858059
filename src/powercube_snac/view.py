"""``python -m powercube_snac.view``: the 3-D viewer (the command is :mod:`powercube_snac.commands.view`)."""

from __future__ import annotations

from .cli import run_command
from .commands.view import main

if __name__ == "__main__":
    run_command(main)

"""``python -m powercube_snac COMMAND [options]`` (see :mod:`powercube_snac.commands`)."""

from __future__ import annotations

from .cli import run_command
from .commands import main

if __name__ == "__main__":
    run_command(main)

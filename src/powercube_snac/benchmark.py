"""``python -m powercube_snac.benchmark``: the benchmark of every arm (:mod:`.commands.benchmark`)."""

from __future__ import annotations

from .cli import run_command
from .commands.benchmark import main

if __name__ == "__main__":
    run_command(main)

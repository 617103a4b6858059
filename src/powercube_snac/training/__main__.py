"""``python -m powercube_snac.training``: train a critic (:mod:`powercube_snac.commands.train`)."""

from __future__ import annotations

from ..cli import run_command
from ..commands.train import main

if __name__ == "__main__":
    run_command(main)

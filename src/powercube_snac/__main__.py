"""``python -m powercube_snac COMMAND [options]`` (see :mod:`powercube_snac.commands`)."""

from __future__ import annotations

import sys

from .commands import main

if __name__ == "__main__":
    sys.exit(main())

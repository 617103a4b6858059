"""``python -m powercube_snac.training``: train a SNAC critic (see :mod:`.command`)."""

from __future__ import annotations

import sys

from .command import main

sys.exit(main())

"""Write the PowerCube's URDF (paper Tables I and II): ``python -m powercube_snac powercube-urdf [OUT]``.

``urdf/powercube.urdf`` in the repository is this text (a test compares).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from ..files import write_text_atomically
from ..robots.powercube import powercube_urdf


def main(argv: Sequence[str] | None = None) -> int:
    """Write the PowerCube URDF (paper Tables I and II) to a file."""
    parser = argparse.ArgumentParser(
        prog="python -m powercube_snac powercube-urdf", description="Write the PowerCube URDF."
    )
    parser.add_argument(
        "out", nargs="?", default="urdf/powercube.urdf", help="output file [urdf/powercube.urdf]"
    )
    args = parser.parse_args(argv)
    out = Path(args.out)
    write_text_atomically(out, powercube_urdf())
    print(f"wrote {out}")
    return 0

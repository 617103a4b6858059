"""The peers a user would otherwise pick, Pink and mink, as controllers on the same tasks.

One module per peer (``pink_.py``, ``mink_.py``), as qpsolvers keeps its
backends; their libraries are imported only when a controller is built.
"""

from __future__ import annotations

from .mink_ import MinkController
from .mujoco_model import TOOL_SITE, mujoco_xml
from .peer import POSTURE_COST, PeerController
from .pink_ import PinkController

#: The peers by name.
PEERS: dict[str, type[PeerController]] = {
    PinkController.name: PinkController,
    MinkController.name: MinkController,
}

__all__ = [
    "PEERS",
    "POSTURE_COST",
    "TOOL_SITE",
    "MinkController",
    "PeerController",
    "PinkController",
    "mujoco_xml",
]

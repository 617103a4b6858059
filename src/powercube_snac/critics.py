"""The critic kinds and the one loader that asks the file which kind it holds.

>>> from powercube_snac.critics import CRITIC_KINDS
>>> sorted(CRITIC_KINDS)
['rpc', 'zone']
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .critic import FuzzyCritic
from .critic_file import ZONE_KIND, file_kind, read_fields
from .critic_rpc import KIND, RpcCritic
from .exceptions import CriticFileError
from .tasks import Task

#: A critic of either kind: what a SNAC holds.
Critic = FuzzyCritic | RpcCritic

#: The critic kinds by name (a file's ``kind`` field; ``"zone"`` for files without one).
CRITIC_KINDS: dict[str, type[FuzzyCritic] | type[RpcCritic]] = {ZONE_KIND: FuzzyCritic, KIND: RpcCritic}


def load_critic(
    path: str | Path,
    *,
    robot_identity: str | None = None,
    task: str | Task | dict[str, Any] | None = None,
    key: bytes | str | None = None,
) -> Critic:
    """The critic saved at ``path``, of the kind the file names, validated (its class's ``load``).

    Args:
        path: The ``.npz`` file.
        robot_identity: If given, the ``Robot.identity`` the critic must belong to.
        task: If given, the task the critic must be for.
        key: If given, accept only a file signed with this key.

    Raises:
        CriticFileError: Missing, corrupt, foreign, of an unknown kind, or (with a ``key``) unsigned.
        RobotMismatchError: Trained or fitted for another kinematic chain.
        TaskMismatchError: For another task than ``task``.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise CriticFileError(repr(path), "a critic file is named by a path (str or pathlib.Path)")
    kind = file_kind(Path(path), read_fields(Path(path), key=key, kind=None))
    return CRITIC_KINDS[kind].load(path, robot_identity=robot_identity, task=task, key=key)

"""The compiled backend: ``_snac*.c``, built by ``pip install`` when a C compiler is present.

Importing this module raises ``ImportError`` when the extension was not built,
or was built from an older ``_snac.c`` that lacks one of the kernel's functions
(rebuild it with ``pip install -e .``); the numpy kernel then serves.
"""

from __future__ import annotations

from typing import Any

from . import _snac  # type: ignore[attr-defined]
from .kernel import Kernel

_FUNCTIONS = (
    "snac_law",
    "joint_limit_gradient",
    "joint_limit_weights",
    "clip_step",
    "task_step",
    "nullspace_step",
    "check_vector",
    "overshoot_guard",
    "check_pose",
    "log3",
    "pose_inputs",
    "pose_inputs_batch",
    "pose_inputs_from_data",
    "costate_batch",
    "update_batch",
    "rpc_law",
)

_missing = [name for name in (*_FUNCTIONS, "MAX_TASK") if not hasattr(_snac, name)]
if _missing:
    raise ImportError(
        f"the built extension {_snac.__name__} is older than its source (it lacks {', '.join(_missing)}); "
        "rebuild it with `pip install -e .`"
    )

_functions: dict[str, Any] = {name: getattr(_snac, name) for name in _FUNCTIONS}
KERNEL: Kernel = Kernel(name="compiled", max_task_dim=int(_snac.MAX_TASK), reads_data=True, **_functions)

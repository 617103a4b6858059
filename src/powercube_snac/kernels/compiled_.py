"""The compiled backend: ``_snac.c``, built by ``pip install`` when a C compiler is present.

Importing this module raises ``ImportError`` when the extension was not built.
"""

from __future__ import annotations

from . import _snac  # type: ignore[attr-defined]
from .kernel import Kernel

KERNEL: Kernel = Kernel(
    "compiled",
    _snac.snac_law,
    _snac.joint_limit_gradient,
    _snac.joint_limit_weights,
    _snac.clip_step,
    _snac.task_step,
    _snac.nullspace_step,
    _snac.check_vector,
)

"""Build script for the optional compiled hot path (everything else is in pyproject.toml).

The extension is ``optional``: without a C compiler the build warns, skips it,
and the package runs on its pure-numpy kernel (``powercube_snac.kernels``).
"""

from __future__ import annotations

import sys

import numpy
from setuptools import Extension, setup

_KERNEL = "src/powercube_snac/kernels"

# No fused multiply-add: the compiled kernel must round exactly like numpy.
_FLAGS = [] if sys.platform == "win32" else ["-ffp-contract=off"]

setup(
    ext_modules=[
        Extension(
            "powercube_snac.kernels._snac",
            [f"{_KERNEL}/{name}.c" for name in ("_snac", "_snac_solve", "_snac_pose", "_snac_batch")],
            include_dirs=[numpy.get_include()],
            depends=[f"{_KERNEL}/_snac.h"],
            extra_compile_args=_FLAGS,
            optional=True,
        )
    ]
)

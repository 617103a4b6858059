"""The machine and numeric libraries a run depends on (recorded in reports and critics)."""

from __future__ import annotations

import os
import platform

import numpy as np
import pinocchio
import scipy


def describe_environment() -> dict[str, str]:
    """CPU model and vector extensions, core count, Python, numpy, scipy and Pinocchio versions.

    Bit-for-bit reproduction of training depends on these: LAPACK kernels and
    numpy's SIMD loops are chosen by CPU at run time.
    """
    cpu, extensions = platform.processor() or platform.machine(), ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as stream:
            lines = stream.read().splitlines()
        cpu = next(line.split(":", 1)[1].strip() for line in lines if line.startswith("model name"))
        flags = next(line.split(":", 1)[1].split() for line in lines if line.startswith("flags"))
        extensions = " ".join(sorted(f for f in flags if f.startswith(("avx", "fma", "sse4"))))
    except (OSError, StopIteration):
        pass
    return {
        "cpu": cpu,
        "cpu_extensions": extensions,
        "cores": str(os.cpu_count()),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": str(pinocchio.__version__),
    }

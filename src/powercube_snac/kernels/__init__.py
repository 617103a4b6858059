"""Backends of the per-step hot path, picked by name like qpsolvers' solvers.

``"numpy"`` is always there; ``"compiled"`` (a small C extension) when the
package was built with a C compiler. ``"auto"`` picks the compiled one if it
is built. Both give the same numbers to rounding and make the same decisions
(tests/test_kernels.py, tests/test_kernel_laws.py, tests/test_kernel_pose.py,
tests/test_kernel_laws_pose.py, tests/test_kernel_batch.py). Each kernel is one
implementation tier of:

* every law, for a task of dimension m (the position's 3, the pose's 6): the
  SNAC's (its costate with the 8-rule firing), and the baselines'
  pseudoinverse, damped and weighted solves (``task_step``,
  ``nullspace_step``), which the numpy kernel hands to LAPACK and the compiled
  one solves itself, m x m at a time (Cholesky, one-sided Jacobi SVD);
* the input checks (``check_vector``; ``check_pose`` for 4 x 4 pose targets)
  and the pose task's inputs after one Pinocchio pass (``pose_inputs``,
  ``log3``; ``pose_inputs_from_data`` reads the Data in place through
  :func:`.data_views.data_views`): written into the caller's buffers, nothing
  allocated;
* training's batched work (``pose_inputs_batch``, ``costate_batch``,
  ``update_batch``), which the numpy kernel does with the critic's own numpy
  expressions and the compiled one row by row in the same order of operations.

>>> from powercube_snac.kernels import available_kernels, make_kernel
>>> "numpy" in available_kernels()
True
>>> make_kernel("auto").name in available_kernels()
True
"""

from __future__ import annotations

import importlib.util

from ..exceptions import InvalidInputError, KernelNotBuiltError, UnknownNameError
from . import numpy_
from .kernel import Kernel

#: Every backend name, built or not, and ``"auto"``.
KERNEL_NAMES: tuple[str, ...] = ("auto", "numpy", "compiled")

#: Built backends by name.
KERNELS: dict[str, Kernel] = {"numpy": numpy_.KERNEL}

#: Why the compiled backend is missing (``None`` when it is built).
compiled_import_error: str | None = None

try:
    from . import compiled_
except ImportError as exc:  # built without a C compiler: the numpy path serves
    if importlib.util.find_spec(f"{__name__}._snac") is None:
        compiled_import_error = f"the extension module {__name__}._snac is not installed"
    else:
        compiled_import_error = f"{__name__}._snac does not import: {exc}"
else:
    KERNELS["compiled"] = compiled_.KERNEL


def available_kernels() -> list[str]:
    """Names of the backends that can be used here, the preferred one first."""
    return sorted(KERNELS, key=lambda name: name != "compiled")


def make_kernel(name: str = "auto", *, dim: int | None = None) -> Kernel:
    """The backend ``name``: ``"auto"`` (compiled if built, else numpy), ``"numpy"`` or ``"compiled"``.

    With ``dim``, the backend must solve tasks of that dimension
    (:meth:`Kernel.solves`): ``"auto"`` then picks the preferred one that does.

    Raises:
        UnknownNameError: ``name`` is none of :data:`KERNEL_NAMES`.
        KernelNotBuiltError: ``"compiled"`` was asked for but not built.
        InvalidInputError: The backend asked for does not solve tasks of dimension ``dim``.
    """
    if name == "auto":
        solving = [k for k in available_kernels() if dim is None or KERNELS[k].solves(dim)]
        return KERNELS[solving[0]]
    if name not in KERNEL_NAMES:
        raise UnknownNameError("kernel", name, KERNEL_NAMES)
    if name not in KERNELS:
        raise KernelNotBuiltError(name, compiled_import_error or "unknown reason")
    kernel = KERNELS[name]
    if dim is not None and not kernel.solves(dim):
        raise InvalidInputError(
            f"the {name} kernel solves tasks of up to {kernel.max_task_dim} dimensions, not {dim}; "
            "use kernel='numpy' (or 'auto')"
        )
    return kernel


#: The backend the shared helpers (joint-limit cost, safeguard) use for single points.
DEFAULT: Kernel = make_kernel("auto")

__all__ = [
    "DEFAULT",
    "KERNELS",
    "KERNEL_NAMES",
    "Kernel",
    "available_kernels",
    "compiled_import_error",
    "make_kernel",
]

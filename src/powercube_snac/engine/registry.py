"""The executors by name, built from guarded imports, and the default choice.

As qpsolvers lists its solvers: :data:`EXECUTORS` holds what imports on this
machine (``"in-process"`` always, ``"dask"`` where Dask distributed is installed,
the ``distributed`` extra), :func:`available_executors` names them, and
:func:`make_executor` builds one. The default is Dask's local cluster of every core;
without the engine, in-process, with one :class:`~powercube_snac.EngineWarning` line
saying how to get it. A running cluster is joined by its scheduler's address:
``address=``, or the environment variable :data:`CLUSTER_VARIABLE`.
"""

from __future__ import annotations

import os
import warnings
from functools import partial

from ..exceptions import EngineNotInstalledError, EngineWarning, InvalidInputError, UnknownNameError
from .checks import check_cluster_options
from .executor import Executor
from .in_process_ import InProcess
from .lazy import LazyExecutor

#: Environment variable holding a running cluster's scheduler address (``tcp://host:8786``).
CLUSTER_VARIABLE = "POWERCUBE_SNAC_CLUSTER"
#: What installs the parallel engine.
INSTALL_ENGINE = 'pip install "powercube-snac[distributed]"'

#: Executor classes by name, those that import here.
EXECUTORS: dict[str, type[Executor]] = {InProcess.name: InProcess}
#: Why the parallel engine did not import (``None``: it did).
ENGINE_MISSING: str | None = None

try:
    from .dask_ import DaskExecutor

    EXECUTORS[DaskExecutor.name] = DaskExecutor
except ImportError as exc:
    ENGINE_MISSING = f"{type(exc).__name__}: {exc}"


def available_executors() -> list[str]:
    """Names of the executors that can run on this machine, in :data:`EXECUTORS` order."""
    return list(EXECUTORS)


def make_executor(
    name: str | None = None, *, address: str | None = None, workers: int | None = None, lazy: bool = False
) -> Executor:
    """The executor ``name``; by default Dask's (a local cluster, or the cluster at ``address``).

    Args:
        name: ``"dask"`` or ``"in-process"``; ``None``: ``"dask"`` where it is installed,
            else ``"in-process"`` with a warning saying how to install it.
        address: A running Dask scheduler to join (default: :data:`CLUSTER_VARIABLE` if
            set, else a local cluster is started).
        workers: Worker processes of a local cluster (default: every core).
        lazy: Check the choice now but start the executor when a job is left to compute
            (a :class:`~powercube_snac.engine.lazy.LazyExecutor`; the warning comes then).

    Raises:
        UnknownNameError: ``name`` is not an executor.
        EngineNotInstalledError: ``"dask"`` or an address without the engine.
        InvalidInputError: ``workers`` or an address for the in-process executor.
        ClusterError: The cluster at ``address`` cannot be used (when it starts, if ``lazy``).
    """
    known = (InProcess.name, "dask")
    if name is not None and name not in known:
        raise UnknownNameError("executor", name, known)
    if address is None and name != InProcess.name:
        address = os.environ.get(CLUSTER_VARIABLE) or None
    if name == InProcess.name:
        if address is not None or workers not in (None, 1):
            raise InvalidInputError(
                "the in-process executor runs one call at a time here: no address or workers"
            )
        return InProcess()
    if "dask" not in EXECUTORS:
        if name is None and address is None and workers in (None, 1):
            return (
                LazyExecutor(_without_engine, planned="in-process: 1 worker") if lazy else _without_engine()
            )
        needed = (
            f"joining the cluster at {address}"
            if address
            else ("the 'dask' executor" if name else f"a local cluster of {workers} workers")
        )
        raise EngineNotInstalledError(needed, str(ENGINE_MISSING))
    dask = EXECUTORS["dask"]
    if not lazy:
        return dask(address, workers=workers)  # type: ignore[call-arg]
    workers = check_cluster_options(address, workers)
    where = f"cluster at {address}" if address else f"local cluster of {workers or 'every core'} worker(s)"
    make = partial(dask, address, workers=workers)  # type: ignore[call-arg]
    return LazyExecutor(make, planned=f"dask: {where}")


def _without_engine() -> InProcess:
    """The in-process executor where the engine is not installed, with the warning saying how to get it."""
    note = f"the parallel engine is not installed: `{INSTALL_ENGINE}` runs on every core"
    warnings.warn(EngineWarning(f"running in-process on 1 core; {note}"), stacklevel=3)
    return InProcess(note=note)

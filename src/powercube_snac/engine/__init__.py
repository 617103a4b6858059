"""Work as jobs on an executor, results kept in a store: the engine of the sweeps.

A :class:`Job` is a top-level function and its keyword inputs, named by a key that
hashes them (:mod:`.keys`); :func:`run_jobs` computes jobs on an :class:`Executor` and
keeps each result in a :class:`ResultStore` (:mod:`.store`), so that a killed sweep
restarts where it stopped. Executors, as qpsolvers' solvers, by name in
:data:`EXECUTORS` (:func:`available_executors`, :func:`make_executor`):

* ``"dask"``: Dask distributed (the ``distributed`` extra), a local cluster of every
  core by default, or a running cluster joined by its address (``--cluster``, or the
  ``POWERCUBE_SNAC_CLUSTER`` variable);
* ``"in-process"``: this process, one job at a time; the default where the engine is not
  installed (same results, one warning line saying how to install it).

Why Dask distributed and not Ray: it is pure Python (a few MB of wheels against Ray's
80 MB one, with no raylet or GCS daemons); on the 2-core machine it was chosen on, its
local cluster of two workers started in less than half of Ray's time and held less
than a third of Ray's memory; and a cluster of machines is one ``dask scheduler`` and
a ``dask worker ADDRESS`` on each machine: a head and workers joined by an address.

Four critics trained on every core, kept in ``critics/`` (a rerun trains none)::

    jobs = [Job.of(ps.train, robot=robot, cost="quadratic", targets=2000, seed=s, progress=False)
            for s in range(4)]
    critics = run_jobs(jobs, store="critics", progress=True)
"""

from __future__ import annotations

from .executor import Executor
from .in_process_ import InProcess
from .keys import Job, Keyed, canonical, canonical_json, package_digest
from .lazy import LazyExecutor
from .ledger import Ledger, LedgerEntry
from .options import add_engine_options, executor_from_args
from .registry import (
    CLUSTER_VARIABLE,
    ENGINE_MISSING,
    EXECUTORS,
    INSTALL_ENGINE,
    available_executors,
    make_executor,
)
from .runner import run_jobs
from .store import ResultStore, Status, Stored

__all__ = [
    "CLUSTER_VARIABLE",
    "ENGINE_MISSING",
    "EXECUTORS",
    "INSTALL_ENGINE",
    "Executor",
    "InProcess",
    "Job",
    "Keyed",
    "LazyExecutor",
    "Ledger",
    "LedgerEntry",
    "ResultStore",
    "Status",
    "Stored",
    "add_engine_options",
    "available_executors",
    "canonical",
    "canonical_json",
    "executor_from_args",
    "make_executor",
    "package_digest",
    "run_jobs",
]

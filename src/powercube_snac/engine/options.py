"""The engine's command-line options, shared by every command that runs jobs.

``--cluster ADDRESS`` joins a running Dask cluster (also read from the environment
variable ``POWERCUBE_SNAC_CLUSTER``); without it a local cluster of every core runs
the jobs, or this process where the engine is not installed. ``--workers N`` sizes the
local cluster, ``--in-process`` runs without the engine, ``--store DIR`` keeps every
result so that a rerun (after a crash, a kill, a change of the grid) reuses them.
"""

from __future__ import annotations

import argparse

from ..cli import output_directory, positive_int
from ..exceptions import InvalidInputError
from .executor import Executor
from .registry import CLUSTER_VARIABLE, make_executor


def add_engine_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--cluster``, ``--workers``, ``--in-process``, ``--store`` (see :func:`executor_from_args`)."""
    group = parser.add_argument_group("engine", "where the jobs run and where their results are kept")
    group.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help=f"join the running Dask cluster whose scheduler is at ADDRESS (tcp://host:8786; default: "
        f"${CLUSTER_VARIABLE} if set, else a local cluster of every core of this machine)",
    )
    group.add_argument(
        "--workers", type=positive_int, metavar="N", help="worker processes of the local cluster [every core]"
    )
    group.add_argument(
        "--in-process", action="store_true", help="run the jobs in this process, one at a time (no engine)"
    )
    group.add_argument(
        "--store",
        type=output_directory,
        metavar="DIR",
        help="keep every job's result in DIR: a rerun reuses the finished ones (a killed run resumes)",
    )


def executor_from_args(args: argparse.Namespace, *, lazy: bool = True) -> Executor:
    """The executor the options of :func:`add_engine_options` ask for, checked now.

    By default it starts when a job is left to compute (``lazy``): a rerun whose every
    result is in the ``--store`` starts no cluster.

    Raises:
        InvalidInputError: ``--in-process`` with ``--cluster`` or ``--workers``.
        EngineNotInstalledError: ``--cluster`` or ``--workers`` without the engine.
        ClusterError: The cluster cannot be used.
    """
    if args.in_process:
        if args.cluster is not None or args.workers is not None:
            raise InvalidInputError(
                "--in-process runs here, one job at a time; leave --cluster and --workers out"
            )
        return make_executor("in-process")
    return make_executor(address=args.cluster, workers=args.workers, lazy=lazy)

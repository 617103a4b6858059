"""The parallel executor on Dask distributed: a local cluster of every core, or a running cluster.

A local cluster has one single-threaded worker process per core (the package's work
is CPU-bound Python: threads would share one core), each with one BLAS thread
(distributed's default for the processes it starts). A running cluster is joined by
the address of its scheduler; start one on any machines that have this package
installed (the same version: checked when joining)::

    dask scheduler                                    # prints its address, tcp://HOST:8786
    dask worker tcp://HOST:8786 --nworkers 2 --nthreads 1   # on each machine

Importing this module imports ``distributed``: the registry
(:mod:`powercube_snac.engine`) offers this executor only where that works.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import distributed

from ..exceptions import ClusterError
from .checks import check_cluster_options
from .executor import Executor
from .keys import package_digest, package_version

#: Seconds to wait for a scheduler to answer, and for a joined cluster's first worker.
CONNECT_TIMEOUT_S = 30.0


def fingerprint() -> tuple[str, str]:
    """The package version and source digest of the process (asked of every worker)."""
    return package_version(), package_digest()


class DaskExecutor(Executor):
    """Runs the calls on Dask distributed workers: a local cluster, or the cluster at ``address``.

    Attributes:
        address: The scheduler's address.
        local: Whether this executor started the cluster (and closes it).
    """

    name = "dask"

    def __init__(
        self, address: str | None = None, *, workers: int | None = None, timeout: float = CONNECT_TIMEOUT_S
    ) -> None:
        """Start a local cluster of ``workers`` processes, or join the cluster at ``address``.

        Args:
            address: A running scheduler (``tcp://host:8786``); ``None``: start a local cluster.
            workers: Worker processes of the local cluster (default: every core of this
                machine); a joined cluster has the workers it has.
            timeout: Seconds to wait for the scheduler to answer and for its first worker.

        Raises:
            InvalidInputError: ``workers`` with ``address``, or ``workers < 1``.
            ClusterError: No scheduler answers at ``address``, it has no worker, or a worker
                runs another version of the package.
        """
        workers = check_cluster_options(address, workers)
        self._cluster: distributed.LocalCluster | None = None
        self._timeout = float(timeout)
        if address is None:
            self._cluster = _local_cluster(int(workers or _cores()))
            address = str(self._cluster.scheduler_address)
        self.address, self.local = address, self._cluster is not None
        try:
            self.client = distributed.Client(address, timeout=self._timeout)
        except OSError as exc:
            self.close()
            raise ClusterError(
                f"no Dask scheduler answers at {address} ({exc}); start one with `dask scheduler` "
                "and workers with `dask worker ADDRESS`, or leave the cluster address out to run on "
                "a local cluster"
            ) from exc
        try:
            self.workers = self._join()
        except BaseException:
            self.close()
            raise

    def _join(self) -> int:
        """Wait for a worker, check every worker's package; return the threads of the cluster."""
        try:
            self.client.wait_for_workers(1, timeout=self._timeout)
        except (TimeoutError, distributed.TimeoutError) as exc:
            raise ClusterError(
                f"the Dask scheduler at {self.address} has no worker after {self._timeout:g} s; "
                f"start one with `dask worker {self.address} --nthreads 1`"
            ) from exc
        mine = fingerprint()
        try:
            theirs = self.client.run(fingerprint)
        except Exception as exc:  # whatever a worker raised, it cannot run the jobs
            raise ClusterError(
                f"a worker of the cluster at {self.address} cannot run powercube-snac "
                f"({type(exc).__name__}: {exc}); install this package (the same version) on every worker"
            ) from exc
        other = {worker: tuple(found) for worker, found in theirs.items() if tuple(found) != mine}
        if other:
            raise ClusterError(
                f"workers {sorted(other)} run powercube-snac {sorted(set(other.values()))} (version, "
                f"source digest), this process {mine}; install the same package on every worker"
            )
        info = self.client.scheduler_info()["workers"]
        return int(sum(worker["nthreads"] for worker in info.values()))

    def as_completed(self, function: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Submit every call at once; yield ``(index, result)`` as the workers finish them.

        The futures are watched on this executor's own client's event loop: Distributed's
        ``as_completed`` otherwise takes the newest client's, and with two executors open
        in one process the older one's results arrived only on a poll, seconds late.
        """
        futures = [self.client.submit(function, item, pure=False) for item in items]
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in distributed.as_completed(futures, loop=self.client.loop):
                try:
                    result = future.result()
                except distributed.KilledWorker as exc:
                    raise ClusterError(
                        f"call {index[future.key]} killed every worker that ran it ({exc}); it may need "
                        "more memory than a worker has"
                    ) from exc
                future.release()
                yield index[future.key], result
        finally:
            self.client.cancel([future for future in futures if not future.done()])

    def describe(self) -> str:
        """One line: the cluster, its address and its workers."""
        where = "local cluster (this machine)" if self.local else "cluster"
        return f"dask: {where} at {self.address}, {self.workers} worker(s)"

    def close(self) -> None:
        """Disconnect; stop the local cluster if this executor started it."""
        client = getattr(self, "client", None)
        if client is not None:
            client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def _local_cluster(workers: int) -> distributed.LocalCluster:
    """A cluster of ``workers`` single-threaded worker processes on this machine."""
    try:
        return distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    except RuntimeError as exc:
        raise ClusterError(
            f"the local cluster's workers did not start ({exc}); a script that starts one must run "
            'it under `if __name__ == "__main__":` (workers import the script), and not from stdin'
        ) from exc


def _cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1

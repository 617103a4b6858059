"""Checks of a cluster's options, made before any cluster is started or joined."""

from __future__ import annotations

from ..exceptions import InvalidInputError
from ..validation import as_count


def check_cluster_options(address: str | None, workers: object) -> int | None:
    """``workers`` as a count; refused if not a positive integer, or given with an address.

    Raises:
        InvalidInputError: ``workers`` with ``address``, or not a positive integer (a bool, a
            string, ``2.5`` or ``0``).
    """
    count = None if workers is None else as_count(workers, "workers")
    if count is not None and address is not None:
        raise InvalidInputError(
            f"workers sizes a local cluster; the cluster at {address} has the workers it has "
            "(start more with `dask worker ADDRESS`)"
        )
    return count

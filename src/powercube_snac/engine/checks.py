"""Checks of a cluster's options, made before any cluster is started or joined."""

from __future__ import annotations

from ..exceptions import InvalidInputError


def check_cluster_options(address: str | None, workers: int | None) -> None:
    """Refuse workers that are not a positive integer, or workers with an address.

    Raises:
        InvalidInputError: ``workers`` with ``address``, or ``workers < 1``.
    """
    if workers is not None and (int(workers) != workers or workers < 1):
        raise InvalidInputError(f"workers must be a positive integer, got {workers}")
    if workers is not None and address is not None:
        raise InvalidInputError(
            f"workers sizes a local cluster; the cluster at {address} has the workers it has "
            "(start more with `dask worker ADDRESS`)"
        )

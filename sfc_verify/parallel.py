"""Parallel and distributed execution with ``dask.distributed``, shared by the certified bounds and
the simulation studies.

:func:`dask_client` gives a ``distributed.Client``: connected to an existing cluster
(``scheduler="tcp://host:8786"``, a scheduler started with ``dask scheduler`` and workers with
``dask worker tcp://host:8786``), or to a local cluster of ``workers`` processes with one thread
each (started and shut down with the ``with`` block). ``workers=1`` without a scheduler means
serial, in-process work: the helper then yields None and the caller runs its serial path, so that a
run never depends on a cluster it does not need. Results must not depend on the number of workers:
callers split work deterministically and combine it in a fixed order.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from sfc_verify.errors import InputError

if TYPE_CHECKING:
    from distributed import Client

#: Seconds to wait for an existing scheduler before giving up.
CONNECT_TIMEOUT_S = 10.0


def default_workers() -> int:
    """The machine's cores (what ``--workers`` means when it is not given)."""
    return max(1, os.cpu_count() or 1)


def check_workers(workers: int | None, option: str = "--workers") -> int:
    """``workers`` (default: the machine's cores) if it is a positive integer, else InputError."""
    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(
            option, "", f"expected a positive number of worker processes, got {workers!r}"
        )
    return workers


@contextmanager
def dask_client(
    workers: int | None = None, scheduler: str | None = None
) -> Iterator[Client | None]:
    """A client of an existing cluster (``scheduler``) or of a local one (``workers`` processes, one
    thread each; default the machine's cores); None for ``workers == 1`` without a scheduler.

    Raises:
        InputError: a bad worker count, or a scheduler that cannot be reached within
            :data:`CONNECT_TIMEOUT_S` seconds.
    """
    if scheduler is not None:
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise InputError("--scheduler", "", "expected the address of a Dask scheduler")
        from distributed import Client

        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise InputError(
                "--scheduler", scheduler, f"cannot connect to the Dask scheduler ({exc})"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    n = check_workers(workers)
    if n == 1:
        yield None
        return
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    client = Client(cluster, set_as_default=False)
    try:
        yield client
    finally:
        client.close()
        cluster.close()

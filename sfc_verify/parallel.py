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
import uuid
from collections.abc import Callable, Iterator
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
            check_cluster(client, scheduler)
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
        dashboard_address=":0",  # its HTTP server on a free port (None still tries 8787)
        silence_logs=logging.ERROR,
    )
    client = Client(cluster, set_as_default=False)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def check_cluster(client: Client, address: str, module: str = "sfc_verify") -> None:
    """An existing cluster must have workers, and each must import ``module`` at this process's
    version (tasks refer to its functions; another version could give other results).

    Raises:
        InputError: no workers, a worker without the module, or another version of it.
    """
    from sfc_verify import __version__

    def probe(name=module):  # (a closure: pickled by value, runs without the module)
        import importlib

        try:
            return getattr(importlib.import_module(name), "__version__", "unknown")
        except ImportError as exc:
            return f"missing: {exc}"

    found = client.run(probe)
    if not found:
        raise InputError("--scheduler", address, "the Dask scheduler has no workers")
    bad = {w: v for w, v in found.items() if v != __version__}
    if bad:
        worker, got = sorted(bad.items())[0]
        raise InputError(
            "--scheduler",
            address,
            f"{len(bad)} of {len(found)} Dask workers cannot run sfc-verify {__version__} "
            f"(worker {worker}: {module} {got}); install the same sfc-verify on every worker",
        )


class TopicProgress:
    """A picklable progress callable for code that runs in a Dask task: each line is published
    as an event on ``topic`` of the task's cluster; the client that submitted the task prints it
    (:func:`forwarded_progress`), also when the workers are on other machines."""

    def __init__(self, topic: str) -> None:
        self.topic = topic

    def __call__(self, line: str) -> None:
        from distributed import get_worker

        get_worker().log_event(self.topic, line)


@contextmanager
def forwarded_progress(client: Client, say: Callable[[str], None]) -> Iterator[str]:
    """A fresh topic name whose events (lines from :class:`TopicProgress` in tasks) are passed to
    ``say`` while the ``with`` block runs (lines still in flight when it ends are dropped)."""
    topic = f"sfc-verify-progress-{uuid.uuid4().hex}"
    client.subscribe_topic(topic, lambda event: say(str(event[1])))
    try:
        yield topic
    finally:
        client.unsubscribe_topic(topic)

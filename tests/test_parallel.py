"""sfc_verify.parallel: a local Dask cluster, an existing scheduler, serial work for one worker."""

from __future__ import annotations

import pytest

from sfc_verify.errors import InputError
from sfc_verify.parallel import check_workers, dask_client, default_workers


def _square(x: int) -> int:
    return x * x


def test_one_worker_is_serial_in_process():
    with dask_client(workers=1) as client:
        assert client is None


def test_local_cluster_runs_work_on_separate_processes():
    import os

    with dask_client(workers=2) as client:
        assert client is not None
        assert len(client.scheduler_info()["workers"]) == 2
        assert client.gather(client.map(_square, range(6))) == [0, 1, 4, 9, 16, 25]
        pids = set(client.run(os.getpid).values())
        assert len(pids) == 2 and os.getpid() not in pids


def test_an_existing_scheduler_is_used_by_address():
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as cluster:
        with dask_client(scheduler=cluster.scheduler_address) as client:
            assert client is not None
            assert client.submit(_square, 7).result() == 49


def test_workers_that_cannot_import_the_package_are_an_input_error():
    from distributed import Client, LocalCluster

    from sfc_verify.errors import InputError
    from sfc_verify.parallel import check_cluster

    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as cluster:
        with Client(cluster, set_as_default=False) as client:
            check_cluster(client, cluster.scheduler_address)  # this package: accepted
            with pytest.raises(InputError, match="1 of 1 Dask workers cannot run sfc-verify"):
                check_cluster(client, cluster.scheduler_address, module="no_such_module_x")
    with LocalCluster(n_workers=0, dashboard_address=":0") as cluster:
        with Client(cluster, set_as_default=False) as client:
            with pytest.raises(InputError, match="has no workers"):
                check_cluster(client, cluster.scheduler_address)


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "2"])
def test_bad_worker_counts_are_input_errors(bad):
    with pytest.raises(InputError, match="positive number of worker processes"):
        check_workers(bad)


def test_default_is_the_machine_cores():
    assert check_workers(None) == default_workers() >= 1


def test_unreachable_scheduler_is_an_input_error(monkeypatch):
    import sfc_verify.parallel as par

    monkeypatch.setattr(par, "CONNECT_TIMEOUT_S", 1.0)
    with pytest.raises(InputError, match="cannot connect"):
        with dask_client(scheduler="tcp://127.0.0.1:9"):
            pass

"""app/benchkit/executor.py: the one executor interface. The local pool and a real Dask `LocalCluster` on
loopback give the metrics of running every episode in this process, for the same seeds."""

from __future__ import annotations

import os

import distributed  # the dask extra (part of .[all], which the tests install)
import pytest

from app.benchkit.executor import BatchError, DaskExecutor, LocalPool, make_executor
from app.paths import MAPS_DIR
from planners.dwa.evaluate import EvalRequest, evaluate_batches, evaluate_seeds
from planners.io import load_map

pytestmark = pytest.mark.integration  # forks worker processes and starts a Dask cluster


def _square(x: int) -> int:
    return x * x


def _boom(x: int) -> int:
    if x == 2:
        raise ValueError("two is not allowed")
    return x


def _pid(_: int) -> int:
    return os.getpid()


def test_local_pool_keeps_order_reuses_workers_and_raises_task_errors():
    with LocalPool(2) as pool:
        assert pool.map(_square, range(7)) == [x * x for x in range(7)]
        pids = set(pool.map(_pid, range(6)))
        assert os.getpid() not in pids and 1 <= len(pids) <= 2
        assert (
            set(pool.map(_pid, range(6))) <= pids
        )  # no new worker: the forked ones serve the next batch (which of them take the tiny jobs is up to the scheduler)
        with pytest.raises(BatchError, match="ValueError: two is not allowed"):
            pool.map(_boom, range(5))
        assert pool.map(_square, [3]) == [9]  # still usable after a failed batch
    assert LocalPool(1).map(_pid, range(3)) == [os.getpid()] * 3  # jobs=1: in this process


@pytest.fixture(scope="module")
def reference():
    """Two maps' episodes run one by one in this process: the oracle for every executor."""
    maps = [load_map(MAPS_DIR / "map1.yaml"), load_map(MAPS_DIR / "map2.yaml")]
    reqs = [
        EvalRequest(maps[0], (0, 1), ("dwa", "improved-dwa")),
        EvalRequest(maps[1], (2,), ("improved-dwa",)),
    ]
    return reqs, evaluate_batches(reqs)


def test_local_pool_equals_in_process(reference):
    reqs, want = reference
    with LocalPool(2) as pool:
        assert evaluate_batches(reqs, executor=pool) == want
        assert evaluate_seeds(reqs[0].gm, [0, 1], executor=pool) == want[0]


def test_dask_local_cluster_equals_local_pool(reference):
    reqs, want = reference
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        with make_executor(dask=cluster.scheduler_address) as ex:
            assert isinstance(ex, DaskExecutor) and ex.workers == 2
            got = evaluate_batches(reqs, executor=ex)
            with pytest.raises(BatchError, match="two is not allowed"):
                ex.map(_boom, range(4))
    assert got == want
    for a, b in zip(got, want, strict=True):  # SeedMetrics compare every outcome field but the wall time
        for v in a:
            assert [m.length for m in a[v]] == [m.length for m in b[v]]


def test_dask_unreachable_is_one_line_error():
    with pytest.raises(BatchError, match=r"cannot reach a Dask scheduler at tcp://127\.0\.0\.1:9"):
        DaskExecutor("tcp://127.0.0.1:9")

"""The cohort example: 8 designs on a 2-worker Dask LocalCluster give the
same shapes as the serial run (and as threads)."""

import os
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def cohort():
    # Worker processes import the example by name, as a user's own module.
    sys.path.insert(0, str(EXAMPLES))
    os.environ["PYTHONPATH"] = os.pathsep.join([str(EXAMPLES), os.environ.get("PYTHONPATH", "")])
    import cohort_design

    return cohort_design


def test_eight_designs_on_a_two_worker_local_cluster_equal_the_serial_run(cohort):
    # dask is a test dependency (.ci/run installs it): a missing one fails here.
    import dask.distributed as distributed

    rows = cohort.COHORT
    assert len(rows) == 8
    serial = [cohort.design_row(r) for r in rows]
    assert all(ok for _, _, _, ok in serial)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            on_dask = cohort.with_dask(rows, client)
    assert [name for name, *_ in on_dask] == [name for name, *_ in serial]
    assert [knots for _, knots, _, _ in on_dask] == [knots for _, knots, _, _ in serial]
    # The people differ, so the wheels do.
    assert serial[0][1] != serial[4][1]


def test_threads_give_the_serial_shapes(cohort):
    rows = cohort.COHORT[:4]
    serial = [cohort.design_row(r) for r in rows]
    assert [k for _, k, _, _ in cohort.with_threads(rows)] == [k for _, k, _, _ in serial]

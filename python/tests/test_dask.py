"""ballast.sweep(..., client=...) over a dask.distributed LocalCluster with two worker processes
gives the table of the local sweep (every column but wall_s), rows in grid order."""
import pytest

import ballast
from conftest import ROOT

distributed = pytest.importorskip("dask.distributed")


def test_dask_sweep_equals_local_sweep():
    scen = ROOT / "scenarios" / "paper-arm.toml"
    params = {"controller.kind": ["sdre", "lqr", "pd-gravity"], "controller.R": [0.1, 1.0]}
    ov = {"sim.duration": 0.3}
    local = ballast.sweep(scen, params, ov, jobs=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = ballast.sweep(scen, params, ov, client=client, shards=4)
            # more shards than points is fine too
            tiny = ballast.sweep(scen, {"controller.R": [0.5]}, ov, client=client, shards=3)
    cols = [c for c in local.columns if c != "wall_s"]
    assert len(remote) == len(local) == 6
    assert remote[cols].astype(str).equals(local[cols].astype(str))
    assert len(tiny) == 1 and tiny["failure"].isnull().all()

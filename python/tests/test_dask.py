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
            # Monte Carlo runs are sliced like grid runs
            mc = {"sample": {"controller.R": "loguniform(0.05, 2)"}, "samples": 3, "seed": 5}
            sampled = ballast.sweep(scen, {"controller.kind": ["sdre", "lqr"]}, ov, client=client, shards=4, **mc)
    local_sampled = ballast.sweep(scen, {"controller.kind": ["sdre", "lqr"]}, ov, jobs=1, **mc)
    scols = [c for c in local_sampled.columns if c != "wall_s"]
    assert len(sampled) == 6 and sampled[scols].astype(str).equals(local_sampled[scols].astype(str))
    cols = [c for c in local.columns if c != "wall_s"]
    assert len(remote) == len(local) == 6
    assert remote[cols].astype(str).equals(local[cols].astype(str))
    assert len(tiny) == 1 and tiny["failure"].isnull().all()


def test_shards_use_the_cli_slicing_and_the_merge_refuses_missing_or_repeated_shards():
    from ballast import _ballast
    from ballast._sim import shard_bounds

    # the slicing of `ballast sweep --shard I/N`: 10 runs over 3 shards are 4, 3, 3
    assert [shard_bounds(10, i, 3) for i in range(3)] == [(0, 4), (4, 7), (7, 10)]
    with pytest.raises(ballast.InvalidInput, match="shard index"):
        shard_bounds(10, 3, 3)
    scen = str(ROOT / "scenarios" / "paper-arm.toml")
    points = [["sim.duration=0.05", f"controller.R={r}"] for r in (0.1, 1.0, 10.0)]
    parts = [_ballast._sweep_shard(scen, False, points, i, 2, 1) for i in range(2)]
    rows = _ballast._sweep_merge(parts[::-1])
    assert len(rows) == 3 and all(s is not None and e is None for s, e in rows)
    with pytest.raises(ballast.SimError, match="missing 1 of 2 shards: 1"):
        _ballast._sweep_merge(parts[:1])
    with pytest.raises(ballast.SimError, match="given twice"):
        _ballast._sweep_merge([parts[0], parts[0], parts[1]])
    other = _ballast._sweep_shard(scen, False, points[:2] + [["sim.duration=0.05", "controller.R=2.0"]], 1, 2, 1)
    with pytest.raises(ballast.SimError, match="different sweep"):
        _ballast._sweep_merge([parts[0], other])

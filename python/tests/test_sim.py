"""run / compare / sweep from Python on the shipped scenarios."""
import math

import numpy as np
import pytest

import ballast
from conftest import ROOT

SCEN = ROOT / "scenarios"
SHORT = {"sim.duration": 0.5}


def test_run_file_and_dict_agree():
    r = ballast.run(SCEN / "paper-arm.toml", SHORT)
    assert r.summary["scenario"] == "paper-arm" and r.summary["failure"] is None
    assert r.x.shape == (len(r.t), 6) and r.u.shape == (len(r.t), 3)
    assert r.columns[:1] == ["t"] and r.t[0] == 0 and abs(r.t[-1] - 0.5) < 1e-9
    assert r.summary["final_time_s"] == pytest.approx(0.5)
    # final state in the summary is the last row
    assert np.allclose(r.x[-1, :3] - np.array([0.6747, -0.9529, 0.4510]), r.summary["final_joint_error_rad"], atol=1e-12)
    d = {
        "name": "paper-arm-dict",
        "plant": {"urdf": str(ROOT / "models" / "paper_arm.urdf"), "tip": "tip"},
        "controller": {
            "kind": "sddre",
            "gravity_compensation": True,
            "Q": [1, 1, 1, 0.5, 0.5, 0.5],
            "R": np.array([0.1, 0.1, 0.1]),
            "F": [2, 2, 2, 1, 1, 1],
            "horizon": 10.0,
            "input_limits": "none",
        },
        "initial": {"q": [-1.5708, 0.2419, 2.1235]},
        "target": {"q": [0.6747, -0.9529, 0.4510]},
        "sim": {"duration": 0.5, "integrator": "rk4", "step": 0.001, "control_period": 0.005},
    }
    r2 = ballast.run(d)
    assert r2.summary["scenario"] == "paper-arm-dict"
    assert np.array_equal(r.data, r2.data, equal_nan=True)
    df = r.to_pandas()
    assert list(df.columns) == r.columns and len(df) == len(r.t)


def test_scenario_errors():
    with pytest.raises(ballast.ScenarioError) as e:
        ballast.run(SCEN / "paper-arm.toml", {"controller.kind": "nope"})
    assert isinstance(e.value, ballast.SimError) and e.value.variant == "Scenario"
    assert str(e.value).startswith("Scenario: ")
    with pytest.raises(ballast.SimError):
        ballast.run(SCEN / "missing.toml")
    with pytest.raises(ballast.ScenarioError):
        ballast.run({"plant": {"urdf": "x.urdf"}})
    with pytest.raises(ballast.InvalidInput):
        ballast.run(42)


def test_compare_labels_and_gc_effect():
    res = ballast.compare(SCEN / "paper-arm.toml", ["sdre", "pd-gravity"], {"sim.duration": 1.0})
    assert list(res) == ["sdre+gc", "sdre no-gc", "pd-gravity+gc", "pd-gravity no-gc"]
    for label, r in res.items():
        assert r.summary["failure"] is None, label
    # gravity compensation removes the steady-state sag
    assert res["sdre+gc"].summary["max_abs_joint_error_rad"] < res["sdre no-gc"].summary["max_abs_joint_error_rad"]


def test_sweep_grid_order_and_rows_match_single_runs():
    params = {"controller.kind": ["sdre", "lqr"], "controller.R": [0.1, 1.0]}
    t = ballast.sweep(SCEN / "paper-arm.toml", params, SHORT, jobs=2)
    assert list(t.columns[:2]) == ["controller.kind", "controller.R"]
    assert list(t.columns[2:]) == ballast._sim.SWEEP_COLUMNS
    assert list(zip(t["controller.kind"], t["controller.R"])) == [("sdre", 0.1), ("sdre", 1.0), ("lqr", 0.1), ("lqr", 1.0)]
    for _, row in t.iterrows():
        single = ballast.run(SCEN / "paper-arm.toml", {**SHORT, "controller.kind": row["controller.kind"], "controller.R": row["controller.R"]})
        assert row["max_abs_joint_error_rad"] == single.summary["max_abs_joint_error_rad"]
        assert row["control_steps"] == single.summary["control_steps"]
    with pytest.raises(ballast.ScenarioError):
        ballast.sweep(SCEN / "paper-arm.toml", {"controller.kind": ["sdre", "bogus"]}, SHORT)
    with pytest.raises(ballast.InvalidInput):
        ballast.sweep(SCEN / "paper-arm.toml", {}, SHORT)
    with pytest.raises(ballast.InvalidInput):
        ballast.sweep(SCEN / "paper-arm.toml", {"controller.R": 1.0}, SHORT)


def test_shard_bounds_partition():
    for total in (0, 1, 7, 10):
        for count in (1, 2, 3, 4):
            spans = [ballast._sim.shard_bounds(total, i, count) for i in range(count)]
            assert spans[0][0] == 0 and spans[-1][1] == total
            assert all(a[1] == b[0] for a, b in zip(spans, spans[1:]))
    with pytest.raises(ballast.InvalidInput):
        ballast._sim.shard_bounds(10, 3, 3)
    with pytest.raises(ballast.InvalidInput):
        ballast._sim.shard_bounds(10, 0, 0)


def test_sweep_monte_carlo_samples_like_the_cli():
    params = {"controller.kind": ["sdre", "lqr"]}
    sample = {"controller.R": "uniform(0.05, 1)"}
    t = ballast.sweep(SCEN / "paper-arm.toml", params, SHORT, jobs=2, sample=sample, samples=3, seed=7)
    assert list(t.columns[:4]) == ["controller.kind", "controller.R", "run", "seed"]
    assert list(t.columns[4:]) == ballast._sim.SWEEP_COLUMNS
    # run r = grid point r // samples, sample k = r % samples, as `ballast sweep --sample`
    assert list(t["controller.kind"]) == ["sdre"] * 3 + ["lqr"] * 3 and list(t["run"]) == list(range(6))
    assert list(t["controller.R"][:3]) == list(t["controller.R"][3:]) and len(set(t["controller.R"][:3])) == 3
    assert all(0.05 <= r <= 1 for r in t["controller.R"])
    # sample k depends only on the seed and k
    fewer = ballast.sweep(SCEN / "paper-arm.toml", None, SHORT, sample=sample, samples=2, seed=7)
    assert list(fewer["controller.R"]) == list(t["controller.R"][:2]) and list(fewer["seed"]) == list(t["seed"][:2])
    other = ballast.sweep(SCEN / "paper-arm.toml", None, SHORT, sample=sample, samples=2, seed=8)
    assert list(other["controller.R"]) != list(fewer["controller.R"])
    # each row is the single run with the sampled value
    row = t.iloc[4]
    single = ballast.run(SCEN / "paper-arm.toml", {**SHORT, "controller.kind": "lqr", "controller.R": row["controller.R"]})
    assert row["max_abs_joint_error_rad"] == single.summary["max_abs_joint_error_rad"]
    with pytest.raises(ballast.ScenarioError):
        ballast.sweep(SCEN / "paper-arm.toml", None, SHORT, sample={"controller.R": "uniform(1, 0)"})
    with pytest.raises(ballast.InvalidInput):
        ballast.sweep(SCEN / "paper-arm.toml", None, SHORT, sample=sample, samples=0)


def test_sweep_columns_are_the_cli_header(tmp_path):
    """The Python table's columns are those of `ballast sweep`'s sweep.csv (the CLI built by
    `cargo test --workspace --release`, which the README's test command runs first)."""
    import csv
    import subprocess

    exe = ROOT / "target" / "release" / "ballast"
    if not exe.exists():
        pytest.skip("target/release/ballast not built (run cargo test --workspace --release first)")
    out = tmp_path / "sw"
    subprocess.run(
        [str(exe), "sweep", str(SCEN / "paper-arm.toml"), "--param", "controller.R=0.1,1.0",
         "--set", "sim.duration=0.05", "--out", str(out), "--quiet"],
        check=True, capture_output=True,
    )
    with open(out / "sweep.csv", newline="") as f:
        header = next(csv.reader(f))
    t = ballast.sweep(SCEN / "paper-arm.toml", {"controller.R": [0.1, 1.0]}, {"sim.duration": 0.05})
    assert header == list(t.columns)
    assert header[1:] == ballast._sim.SWEEP_COLUMNS

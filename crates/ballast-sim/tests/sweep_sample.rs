//! Issue 16, the CI version of the Monte Carlo: 50 samples of a payload on the paper arm
//! through `ballast sweep --sample`, run with 1 and with 2 jobs. The two CSVs are identical but
//! for `wall_s` (sample k depends only on the seed and k), the sampled column lies in its
//! bounds, and the quantiles of `sweep_summary.json` equal the order statistics of the CSV's
//! column recomputed here.
use std::path::{Path, PathBuf};
use std::process::Command;

fn sweep(jobs: &str, out: &Path) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let st = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args([
            "sweep",
            root.join("scenarios/paper-arm.toml").to_str().unwrap(),
            "--set",
            "sim.duration=0.5",
            "--set",
            "controller.kind=\"lqr\"",
            "--sample",
            "truth.payload.mass=uniform(0,0.2)",
            "--samples",
            "50",
            "--seed",
            "3",
            "--quiet",
            "--jobs",
            jobs,
            "--out",
            out.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(st.success());
}

fn rows(out: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    (h, rows)
}

#[test]
fn sampled_sweep_is_deterministic_and_its_quantiles_match_the_csv() {
    let base = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sweep_sample");
    let (a, b) = (base.join("j1"), base.join("j2"));
    let _ = std::fs::remove_dir_all(&base);
    sweep("1", &a);
    sweep("2", &b);
    let (h, ra) = rows(&a);
    let (_, rb) = rows(&b);
    assert_eq!(&h[..3], ["truth.payload.mass", "run", "seed"]);
    assert_eq!(ra.len(), 50);
    let wall = h.iter().position(|c| c == "wall_s").unwrap();
    for (x, y) in ra.iter().zip(&rb) {
        for (i, (u, v)) in x.iter().zip(y).enumerate() {
            if i != wall {
                assert_eq!(u, v, "column {}", h[i]);
            }
        }
    }
    let m: Vec<f64> = ra.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(m.iter().all(|x| (0.0..0.2).contains(x)));
    // numpy.quantile's default (linear) on the CSV column, recomputed independently.
    let col = h.iter().position(|c| c == "final_tip_error_mm").unwrap();
    let mut e: Vec<f64> = ra.iter().map(|r| r[col].parse().unwrap()).collect();
    e.sort_by(|x, y| x.total_cmp(y));
    let q = |p: f64| {
        let h = p * 49.0;
        let i = h.floor() as usize;
        e[i] + (h - i as f64) * (e[(i + 1).min(49)] - e[i])
    };
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("sweep_summary.json")).unwrap())
            .unwrap();
    let t = &s["points"][0]["quantiles"]["final_tip_error_mm"];
    for (k, p) in [("p50", 0.5), ("p95", 0.95), ("p99", 0.99), ("max", 1.0)] {
        let v = t[k].as_f64().unwrap();
        assert!(
            (v - q(p)).abs() <= 1e-12 * q(p).abs(),
            "{k}: {v} vs {}",
            q(p)
        );
    }
    assert_eq!(s["points"][0]["runs"], 50);
}

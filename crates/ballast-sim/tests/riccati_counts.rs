//! `ballast run --json` reports `riccati_warm_steps` / `riccati_cold_steps` (issue 13): for the
//! SDRE they add up to `control_steps`, the first update is cold and the rest of a smooth run is
//! warm; for every other kind both are null.
use std::process::Command;

fn run(kind: &str) -> serde_json::Value {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out_dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "ballast-riccati-counts-{}-{kind}",
        std::process::id()
    ));
    let out = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .arg("run")
        .arg(root.join("scenarios/panda.toml"))
        .args(["--json", "--no-figures", "--set", "sim.duration=0.2"])
        .args(["--set", &format!("controller.kind={kind}")])
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&out_dir).ok();
    serde_json::from_slice(&out.stdout).expect("stdout is only JSON")
}

#[test]
fn sdre_counts_warm_and_cold_updates() {
    let v = run("sdre");
    let steps = v["control_steps"].as_u64().unwrap();
    let warm = v["riccati_warm_steps"].as_u64().expect("warm count");
    let cold = v["riccati_cold_steps"].as_u64().expect("cold count");
    assert_eq!(warm + cold, steps);
    assert!(cold >= 1, "the first update has no previous solution: cold");
    assert!(20 * cold <= steps, "cold {cold} of {steps}");
}

#[test]
fn other_kinds_report_null_counts() {
    for kind in ["lqr", "pd-gravity"] {
        let v = run(kind);
        assert!(v["riccati_warm_steps"].is_null(), "{kind}");
        assert!(v["riccati_cold_steps"].is_null(), "{kind}");
    }
}

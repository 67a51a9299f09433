//! CLI tests of `ballast run/repro/compare/sweep`: hostile scenarios give one clear error line
//! and a non-zero exit; every subcommand has `--help`.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ballast"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("ballast-cli-sim-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a scenario next to the shipped ones' models (paths relative to `<root>/scenarios`).
fn write_scenario(dir: &Path, name: &str, text: &str) -> PathBuf {
    let models = root().join("models").canonicalize().unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text.replace("@MODELS@", models.to_str().unwrap())).unwrap();
    p
}

const ARM: &str = r#"
[plant]
urdf = "@MODELS@/paper_arm.urdf"
tip = "tip"
[controller]
kind = "sdre"
Q = [1, 1, 1, 0.5, 0.5, 0.5]
R = [0.1, 0.1, 0.1]
input_limits = "none"
[initial]
q = [-1.5708, 0.2419, 2.1235]
[target]
q = [0.6747, -0.9529, 0.4510]
[sim]
duration = 0.05
step = 0.001
"#;

/// `ballast SUB SCENARIO ARGS... --out <d>/out`.
fn ballast(sub: &str, scenario: &Path, args: &[&str], d: &Path) -> Output {
    bin()
        .arg(sub)
        .arg(scenario)
        .args(args)
        .arg("--out")
        .arg(d.join("out"))
        .output()
        .unwrap()
}

fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn run_scen(text: &str, name: &str) -> Output {
    let d = tmp(name);
    let p = write_scenario(&d, name, text);
    let out = ballast("run", &p, &["--no-figures"], &d);
    std::fs::remove_dir_all(&d).ok();
    out
}

/// Asserts a failure with exactly one stderr line (ignoring URDF loader warnings) containing all
/// of `needles`.
fn assert_one_error(out: &Output, needles: &[&str]) {
    assert!(
        !out.status.success(),
        "expected failure, got success: {out:?}"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("warning:")).collect();
    assert_eq!(lines.len(), 1, "expected one error line, got {lines:?}");
    assert!(lines[0].starts_with("error: "), "{}", lines[0]);
    for n in needles {
        assert!(
            lines[0].contains(n),
            "{:?} does not contain {n:?}",
            lines[0]
        );
    }
}

#[test]
fn valid_scenario_runs_and_prints_json() {
    let d = tmp("ok");
    let p = write_scenario(&d, "ok", ARM);
    let out = ballast("run", &p, &["--json", "--no-figures"], &d);
    assert_ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is only JSON");
    for k in [
        "final_joint_error_rad",
        "max_abs_joint_error_rad",
        "final_tip_error_mm",
        "peak_input",
        "saturated_steps",
        "fastest_closed_loop_pole",
        "wall_s",
        "failure",
        "failure_time_s",
        "pole_hold_product",
        "warnings",
    ] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
    assert_eq!(v["final_joint_error_rad"].as_array().unwrap().len(), 3);
    assert!(v["failure"].is_null() && v["failure_time_s"].is_null());
    assert!(d.join("out/run.csv").exists() && d.join("out/summary.json").exists());
    std::fs::remove_dir_all(&d).ok();
}

/// A hostile edit of `ARM`: (case name, text replaced, replacement, what the error line names).
type Hostile = (
    &'static str,
    &'static str,
    &'static str,
    &'static [&'static str],
);

/// Each hostile file gives one error line naming the key (and a non-zero exit): missing and
/// unknown keys, wrong sizes, NaN, a URDF that does not exist, a target outside the workspace.
const HOSTILE: &[Hostile] = &[
    (
        "missing",
        "duration = 0.05\n",
        "",
        &["sim.duration", "missing"],
    ),
    (
        "missing2",
        "[initial]\nq = [-1.5708, 0.2419, 2.1235]\n",
        "",
        &["[initial]", "missing"],
    ),
    (
        "unknown",
        "step = 0.001",
        "stepsize = 0.001",
        &["sim.stepsize", "unknown key"],
    ),
    (
        "size_r",
        "R = [0.1, 0.1, 0.1]",
        "R = [0.1, 0.1]",
        &["controller.R", "expected 3"],
    ),
    (
        "size_q",
        "q = [0.6747, -0.9529, 0.4510]",
        "q = [0.6747]",
        &["target.q", "expected 3", "joint1"],
    ),
    (
        "size_rows",
        "Q = [1, 1, 1, 0.5, 0.5, 0.5]",
        "Q = [[1, 0], [0, 1]]",
        &["controller.Q", "rows"],
    ),
    (
        "nan",
        "q = [-1.5708,",
        "q = [nan,",
        &["initial.q[0]", "finite"],
    ),
    (
        "nourdf",
        "paper_arm.urdf",
        "no_such_arm.urdf",
        &["plant.urdf", "does not exist"],
    ),
    (
        "reach",
        "q = [0.6747, -0.9529, 0.4510]",
        "tip_position = [3.0, 3.0, 3.0]",
        &["target.tip_position", "Unreachable"],
    ),
];

#[test]
fn hostile_scenarios_give_one_error_line_naming_the_key() {
    for (name, from, to, needles) in HOSTILE {
        assert!(ARM.contains(from), "{name}: {from:?} is not in ARM");
        let out = run_scen(&ARM.replace(from, to), name);
        assert_one_error(&out, needles);
    }
}

#[test]
fn unstable_setting_diverges_with_time() {
    // PD with huge gains and a coarse RK4 step: |λ| h ≫ 2.8, RK4 is unstable.
    let text = ARM
        .replace(
            "kind = \"sdre\"",
            "kind = \"pd-gravity\"\nkp = 1e6\nkd = 1e5",
        )
        .replace("step = 0.001", "step = 0.01")
        .replace("duration = 0.05", "duration = 1.0");
    let out = run_scen(&text, "diverge");
    assert_one_error(&out, &["Diverged", "at t = "]);
}

#[test]
fn bad_override_is_named() {
    let d = tmp("ovr");
    let p = write_scenario(&d, "ovr", ARM);
    let out = ballast("run", &p, &["--no-figures", "--set", "sim.bogus=1"], &d);
    assert_one_error(&out, &["sim.bogus"]);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["run", "repro", "compare", "sweep", "dynamics", "riccati"] {
        let out = bin().args([sub, "--help"]).output().unwrap();
        assert!(out.status.success(), "{sub} --help failed");
        let s = String::from_utf8_lossy(&out.stdout);
        assert!(s.contains("Usage"), "{sub}: {s}");
    }
}

#[test]
fn sweep_writes_a_csv_of_summaries() {
    let d = tmp("sweep");
    let p = write_scenario(&d, "sw", ARM);
    let args = ["--param", "controller.kind=sdre,lqr", "--jobs", "2"];
    assert_ok(&ballast("sweep", &p, &args, &d));
    let csv = std::fs::read_to_string(d.join("out/sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(lines[0].starts_with("controller.kind,max_abs_joint_error_rad"));
    // Extended at the end only: the new columns follow `failure_time_s`.
    assert!(
        lines[0].ends_with("failure,failure_time_s,pole_hold_product,warnings"),
        "{}",
        lines[0]
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn compare_runs_each_controller_with_both_gravity_settings() {
    let d = tmp("cmp");
    let p = write_scenario(&d, "cmp", ARM);
    let out = ballast(
        "compare",
        &p,
        &["--controllers", "sdre,pd-gravity", "--json"],
        &d,
    );
    assert_ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 4);
    assert!(d.join("out/compare_q0.png").exists() && d.join("out/compare_u2.svg").exists());
    std::fs::remove_dir_all(&d).ok();
}

//! Issue 10, "output a user reads": the exit status of every subcommand, the CSV's appended
//! columns and `summary.json`'s column list, warnings printed once (per run and per compare),
//! each warning firing where its condition really holds, and `pd-gravity` gains scaled to the
//! model on light arms.
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::run_scenario;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("ballast-first-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ballast(args: &[&str], stdin: Option<&str>) -> Output {
    use std::io::Write;
    let mut c = Command::new(env!("CARGO_BIN_EXE_ballast"));
    c.args(args).current_dir(root());
    c.stdin(if stdin.is_some() {
        Stdio::piped()
    } else {
        Stdio::null()
    });
    c.stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = c.spawn().unwrap();
    if let Some(s) = stdin {
        // A command that fails before it reads its input (e.g. on the model) closes the pipe
        // first; the exit status and stderr are what the test checks.
        if let Err(e) = child.stdin.take().unwrap().write_all(s.as_bytes()) {
            assert_eq!(
                e.kind(),
                std::io::ErrorKind::BrokenPipe,
                "writing stdin: {e}"
            );
        }
    }
    child.wait_with_output().unwrap()
}

fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The paper arm with a PD law far too fast for a 10 ms RK4 step (|λ| h ≫ 2.8): it diverges
/// at once. `kp`/`kd` are ignored (with a note) by the other kinds.
fn arm_scenario(d: &Path, extra: &str) -> PathBuf {
    let models = root().join("models").canonicalize().unwrap();
    let text = format!(
        r#"name = "exit"
[plant]
urdf = "{}/paper_arm.urdf"
tip = "tip"
[controller]
kind = "sdre"
Q = [1, 1, 1, 0.5, 0.5, 0.5]
R = [0.1, 0.1, 0.1]
input_limits = "none"
kp = 1e6
kd = 1e5
[initial]
q = [-1.5708, 0.2419, 2.1235]
[target]
q = [0.6747, -0.9529, 0.4510]
[sim]
duration = 0.5
step = 0.01
integrator = "rk4"
{extra}"#,
        models.display()
    );
    let p = d.join("exit.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn exit_status_of_every_subcommand() {
    let d = tmp("exit");
    let scen = arm_scenario(&d, "");
    let s = scen.to_str().unwrap();
    let out = |n: &str| d.join(n).display().to_string();
    let pd = "controller.kind=\"pd-gravity\"";
    // run: 0 done, 1 diverged (files still written), 2 refused (nothing written).
    let o = ballast(&["run", s, "--no-figures", "--out", &out("r0")], None);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = ballast(
        &["run", s, "--no-figures", "--set", pd, "--out", &out("r1")],
        None,
    );
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("Diverged"));
    assert!(d.join("r1/summary.json").exists());
    let o = ballast(
        &["run", s, "--set", "sim.bogus=1", "--out", &out("r2")],
        None,
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(!d.join("r2").exists());
    // compare: a diverged run is a result (0), and the figures mark it; 2 when refused.
    let o = ballast(
        &[
            "compare",
            s,
            "--controllers",
            "sdre,pd-gravity",
            "--out",
            &out("c0"),
        ],
        None,
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert_eq!(table.matches("Diverged").count(), 2, "{table}");
    let svg = std::fs::read_to_string(d.join("c0/compare_q0.svg")).unwrap();
    assert!(
        svg.contains("pd-gravity+gc (diverged at"),
        "the legend marks it"
    );
    let o = ballast(
        &[
            "compare",
            s,
            "--controllers",
            "sdre,bogus",
            "--out",
            &out("c2"),
        ],
        None,
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    // sweep (helper `scale` owns it; only its exit status is checked): 0 with a diverged run,
    // 2 when refused.
    let o = ballast(
        &[
            "sweep",
            s,
            "--param",
            "controller.kind=sdre,pd-gravity",
            "--jobs",
            "1",
            "--out",
            &out("s0"),
        ],
        None,
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let csv = std::fs::read_to_string(d.join("s0/sweep.csv")).unwrap();
    assert!(csv.contains("Diverged"), "{csv}");
    let o = ballast(
        &["sweep", s, "--param", "sim.bogus=1,2", "--out", &out("s2")],
        None,
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    // repro: 0 done, 2 refused. (Its 1 — a gravity-compensated paper run failed — has no
    // override that reaches it without being refused first.)
    let o = ballast(&["repro", "--no-figures", "--out", &out("p0")], None);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let o = ballast(
        &["repro", "--set", "sim.bogus=1", "--out", &out("p2")],
        None,
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    // dynamics: 2 for a missing URDF, 1 when the computation overflows.
    let o = ballast(
        &[
            "dynamics",
            "--urdf",
            "models/none.urdf",
            "--input",
            "models/samples/paper_arm_samples.json",
        ],
        None,
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let o = ballast(
        &[
            "dynamics",
            "--urdf",
            "models/paper_arm.urdf",
            "--input",
            "-",
        ],
        Some(r#"[{"q": [0.1, 0.2, 0.3], "qd": [1e200, 1e200, 1e200]}]"#),
    );
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("NonFinite"), "{}", stderr(&o));
    // riccati: 2 for input it refuses, 1 when the equation has no solution it can deliver.
    let case = |f: &str| {
        root()
            .join("tests/data/riccati")
            .join(f)
            .display()
            .to_string()
    };
    for (f, want) in [
        ("edge_care_nan_in_A.json", 2),
        ("edge_dare_dim_mismatch_R.json", 2),
        ("edge_care_unstabilizable.json", 1),
        ("edge_lyap_c_singular.json", 1),
    ] {
        let o = ballast(&["riccati", &case(f)], None);
        assert_eq!(code(&o), want, "{f}: {}", stderr(&o));
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn csv_and_summary_describe_every_column() {
    // Z1 to a tool point (target.tip_position), short.
    let d = tmp("csv");
    let o = ballast(
        &[
            "run",
            "scenarios/z1-tip.toml",
            "--set",
            "sim.duration=3",
            "--out",
            d.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let n_files = std::fs::read_dir(&d).unwrap().count();
    assert!(
        stdout.contains(&format!("files      {n_files} in")),
        "{stdout}"
    );
    let text = std::fs::read_to_string(d.join("run.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let nv = 6;
    // The recorded columns first, unchanged; the appended ones after `fastest_pole`.
    let base = header.iter().position(|h| *h == "fastest_pole").unwrap() + 1;
    assert_eq!(&header[..3], &["t", "q0", "q1"]);
    let mut want: Vec<String> = (0..nv).map(|i| format!("q_des{i}")).collect();
    want.extend(["tip_x", "tip_y", "tip_z"].map(String::from));
    want.extend((0..nv).map(|i| format!("g{i}")));
    assert_eq!(&header[base..], want.as_slice());
    let last: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let col = |n: &str| last[header.iter().position(|h| *h == n).unwrap()];
    let sum: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    // The tip columns: at the end the tip sits where the summary says, relative to the point
    // asked for (0.35, 0.15, 0.35) m.
    let dist = ((col("tip_x") - 0.35).powi(2)
        + (col("tip_y") - 0.15).powi(2)
        + (col("tip_z") - 0.35).powi(2))
    .sqrt()
        * 1e3;
    let want_mm = sum["final_tip_error_to_point_mm"].as_f64().unwrap();
    assert!((dist - want_mm).abs() < 1e-6, "{dist} vs {want_mm}");
    // The g columns: settled under gravity compensation, the applied torque is g(q) plus the
    // feedback on the remaining error (|L e| bounded by the summary's error and the soft gain).
    for i in 0..nv {
        let (u, g) = (col(&format!("u{i}")), col(&format!("g{i}")));
        assert!(
            (u - g).abs() < 0.05 * g.abs().max(0.2),
            "joint {i}: u {u}, g {g}"
        );
    }
    // q_des: the solved IK target, also in summary.json with the tip frame.
    let tq: Vec<f64> = sum["target_q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(tq.len(), nv);
    for (i, q) in tq.iter().enumerate() {
        assert_eq!(col(&format!("q_des{i}")), *q);
    }
    assert_eq!(sum["tip_frame"], "gripperMover");
    // columns: one entry per CSV column, in order, with joint names and units.
    let cols = sum["columns"].as_array().unwrap();
    assert_eq!(cols.len(), header.len());
    for (c, h) in cols.iter().zip(&header) {
        assert_eq!(c["name"], *h);
    }
    let find = |n: &str| cols.iter().find(|c| c["name"] == n).unwrap();
    assert_eq!(find("q0")["joint"], "joint1");
    assert_eq!(find("q0")["unit"], "rad");
    assert_eq!(find("qd5")["unit"], "rad/s");
    assert_eq!(find("g5")["joint"], "joint6");
    assert_eq!(find("u2")["unit"], "N m");
    assert_eq!(find("tip_z")["unit"], "m");
    assert!(find("t")["joint"].is_null());
    // A joint-target run has neither key.
    let d2 = tmp("csv2");
    let o = ballast(
        &[
            "run",
            "scenarios/xarm7.toml",
            "--set",
            "sim.duration=0.01",
            "--json",
            "--no-figures",
            "--out",
            d2.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.get("target_q").is_none() && v.get("tip_frame").is_none());
    assert!(v["columns"].is_array());
    // --json still writes the files, and its help says so.
    assert!(d2.join("run.csv").exists() && d2.join("summary.json").exists());
    let h = ballast(&["run", "--help"], None);
    assert!(String::from_utf8_lossy(&h.stdout).contains("still written"));
    std::fs::remove_dir_all(&d).ok();
    std::fs::remove_dir_all(&d2).ok();
}

#[test]
fn warnings_print_once_per_run_and_once_per_compare() {
    // The paper arm's URDF draws three loader warnings (inertias violating the triangle
    // inequality); every run of a comparison has them.
    let d = tmp("once");
    let s = arm_scenario(&d, "");
    let s = s.to_str().unwrap();
    let count = |o: &Output, needle: &str| {
        stderr(o)
            .lines()
            .filter(|l| l.starts_with("warning") && l.contains(needle))
            .count()
    };
    let o = ballast(
        &[
            "compare",
            s,
            "--controllers",
            "sdre,lqr,pd-gravity",
            "--no-figures",
            "--out",
            d.join("c").to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(count(&o, "link 'link1'"), 1, "{}", stderr(&o));
    // The hold warning of the diverging PD runs: once, naming both runs.
    let hold: Vec<String> = stderr(&o)
        .lines()
        .filter(|l| l.contains("x RK4 step") || l.contains("spectral radius"))
        .map(String::from)
        .collect();
    assert_eq!(hold.len(), 1, "{hold:?}");
    assert!(
        hold[0].contains("pd-gravity+gc, pd-gravity no-gc"),
        "{}",
        hold[0]
    );
    let o = ballast(
        &[
            "run",
            s,
            "--no-figures",
            "--out",
            d.join("r").to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(count(&o, "link 'link1'"), 1, "{}", stderr(&o));
    std::fs::remove_dir_all(&d).ok();
}

fn scen(text: &str, over: &[&str]) -> Scenario {
    let over: Vec<String> = over.iter().map(|s| s.to_string()).collect();
    Scenario::parse_str(text, "t.toml", &root(), &over).unwrap()
}

const SO101: &str = r#"name = "so101-pd"
[plant]
urdf = "models/so101.urdf"
lock = { gripper = 0.0 }
tip = "gripper_frame_link"
[controller]
kind = "pd-gravity"
input_limits = "none"
[initial]
q = [0.0, 0.0, 0.0, 0.0, 0.0]
[target]
q = [0.5, -0.4, 0.6, 0.3, -0.5]
[sim]
duration = 5.0
step = 0.001
control_period = 0.001
"#;

const Z1: &str = r#"name = "z1-pd"
[plant]
urdf = "models/z1.urdf"
[controller]
kind = "pd-gravity"
input_limits = "none"
[initial]
q = [0.0, 1.2, -1.2, 0.0, 0.0, 0.0, -0.3]
[target]
q = [0.3, 1.5, -1.0, 0.2, 0.1, 0.0, -0.8]
[sim]
duration = 5.0
step = 0.001
control_period = 0.001
"#;

#[test]
fn pd_gravity_defaults_do_not_diverge_on_light_arms() {
    // SO-101 (links of ~0.1 kg) and the Z1 with its gripper (URDF damping on light joints: a
    // passive pole of 3.4e3 rad/s). The former fixed kp = 50, kd = 10 put the closed loop far
    // beyond the 1 ms hold: both diverge within milliseconds (and the hold warning says so).
    // The model-scaled defaults (10 rad/s, critically damped per joint) settle: the error after
    // 5 s = 50 time constants is at rounding level with exact gravity compensation; 1e-6 rad
    // leaves room for the coupling and the hold. Without GC the arm sags by > 0.1 rad.
    for (name, text) in [("so101", SO101), ("z1", Z1)] {
        let (_, out, sum) = run_scenario(&scen(text, &[])).unwrap();
        assert!(out.failure.is_none(), "{name}: {:?}", out.failure);
        assert!(sum.max_abs_joint_error_rad < 1e-6, "{name}: {sum:?}");
        assert!(sum.sampled_loop_spectral_radius.unwrap() < 1.0);
        assert!(sum.warnings.is_empty(), "{name}: {:?}", sum.warnings);
        let (_, out, sum) = run_scenario(&scen(
            text,
            &["controller.kp=50", "controller.kd=10", "sim.duration=0.5"],
        ))
        .unwrap();
        assert!(
            out.failure
                .as_ref()
                .is_some_and(|f| f.to_string().contains("Diverged")),
            "{name}: explicit 50/10 kept: {:?}",
            out.failure
        );
        assert!(
            sum.warnings.iter().any(|w| w.contains("spectral radius")),
            "{name}: {:?}",
            sum.warnings
        );
        let (_, out, sum) = run_scenario(&scen(
            text,
            &["controller.gravity_compensation=false", "sim.duration=2"],
        ))
        .unwrap();
        assert!(out.failure.is_none());
        assert!(sum.max_abs_joint_error_rad > 0.1, "{name}: {sum:?}");
    }
}

#[test]
fn each_warning_fires_where_its_condition_holds() {
    let d = tmp("warn");
    let paper = |over: &[&str]| {
        let p = arm_scenario(&d, "");
        let over: Vec<String> = over.iter().map(|s| s.to_string()).collect();
        Scenario::from_file(&p, &over).unwrap()
    };
    // Continuous control (control_period = 0) under RK4 with |λ| h ≫ 2: the run diverges and
    // the pole-step warning names the step.
    let (_, out, sum) = run_scenario(&paper(&[
        "controller.kind=\"pd-gravity\"",
        "sim.control_period=0",
    ]))
    .unwrap();
    assert!(out.failure.is_some(), "it really diverges");
    assert!(
        sum.warnings.iter().any(|w| w.contains("x RK4 step")),
        "{:?}",
        sum.warnings
    );
    // The same law with sane gains at 1 ms: silent.
    let (_, out, sum) = run_scenario(&paper(&[
        "controller.kind=\"pd-gravity\"",
        "controller.kp=50",
        "controller.kd=10",
        "sim.control_period=0",
        "sim.step=0.001",
    ]))
    .unwrap();
    assert!(out.failure.is_none());
    assert!(
        sum.warnings.iter().all(|w| !w.contains("RK4")),
        "{:?}",
        sum.warnings
    );
    // Gravity at the target beyond the input limits: the arm really settles short of it.
    let (_, _, sum) = run_scenario(&paper(&[
        "controller.input_limits=[[-1, 1], [-1, 1], [-1, 1]]",
        "sim.step=0.001",
        "sim.duration=3",
    ]))
    .unwrap();
    assert!(sum
        .warnings
        .iter()
        .any(|w| w.contains("gravity torque at the target")));
    assert!(sum.max_abs_joint_error_rad > 0.1, "{sum:?}");
    assert!(2 * sum.saturated_steps > sum.control_steps);
    assert!(sum
        .warnings
        .iter()
        .any(|w| w.contains("inputs at their limits")));
    // RK4 named on the damped xArm7 at 1 ms: the damping warning, and the run really diverges.
    let x = root().join("scenarios/xarm7.toml");
    let s = Scenario::from_file(
        &x,
        &["sim.integrator=\"rk4\"".into(), "sim.duration=0.1".into()],
    )
    .unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_some(), "RK4 at 1 ms diverges on the xArm7");
    assert!(
        sum.warnings.iter().any(|w| w.contains("open-loop pole")),
        "{:?}",
        sum.warnings
    );
    // The same arm at the defaults (auto -> implicit): no warning at all (tests/stiff_arms.rs
    // checks the other damped arms of the acceptance).
    let s = Scenario::from_file(&x, &["sim.duration=0.5".into()]).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none());
    assert!(sum.warnings.is_empty(), "{:?}", sum.warnings);
    std::fs::remove_dir_all(&d).ok();
}

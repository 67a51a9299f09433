//! `ballast dynamics` end to end: output against the Pinocchio reference (Panda, fingers
//! locked), f64 round trip against the library, warnings, and every error path (one stderr
//! line `error: <Variant>: ...`, non-zero exit, empty stdout).
use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::{json, Value};

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ballast(args: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ballast"));
    cmd.arg("dynamics").args(args).current_dir(root());
    cmd.stdin(if stdin.is_some() {
        Stdio::piped()
    } else {
        Stdio::null()
    });
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = cmd.spawn().unwrap();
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
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn tmp(name: &str, content: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("ballast-cli-dyn-{}-{name}", std::process::id()));
    std::fs::write(&p, content).unwrap();
    p.display().to_string()
}

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => panic!("not numeric: {v}"),
    }
}

/// README tolerance of the reference data: 1e-9 relative to the largest entry (absolute
/// below 1).
fn close(what: &str, got: &Value, want: &Value) {
    let (g, w) = (flat(got), flat(want));
    assert_eq!(g.len(), w.len(), "{what}");
    let scale = w.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let err = g
        .iter()
        .zip(&w)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(err <= 1e-9 * scale, "{what}: {err:e}");
}

/// Runs `ballast dynamics ARGS --input -` on the samples of the Pinocchio reference file
/// `reference` (relative to the repository) and checks every output against it. The
/// reported tip must be `tip`, and its pose `tip_pose(sample)`.
fn check_against_reference(
    reference: &str,
    args: &[&str],
    tip: &str,
    tip_pose: impl Fn(&Value) -> &Value,
) {
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join(reference)).unwrap()).unwrap();
    let samples: Vec<Value> = r["samples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| json!({"q": s["q"], "qd": s["qd"], "qdd": s["qdd"], "tau": s["tau_random"]}))
        .collect();
    let input = serde_json::to_string(&samples).unwrap();
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--input", "-"]);
    let (code, out, err) = ballast(&all, Some(&input));
    assert_eq!(code, 0, "{reference}: {err}");
    let o: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(o["format"], "ballast-dynamics/1");
    let names: Vec<Value> = r["model"]["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["name"].clone())
        .collect();
    assert_eq!(o["joints"].as_array().unwrap(), &names);
    let os = o["samples"].as_array().unwrap();
    assert_eq!(os.len(), samples.len());
    for (k, (s, g)) in r["samples"].as_array().unwrap().iter().zip(os).enumerate() {
        close(&format!("{k} M"), &g["M"], &s["M"]);
        close(&format!("{k} g"), &g["g"], &s["g"]);
        close(&format!("{k} C"), &g["C"], &s["C"]);
        close(&format!("{k} nle"), &g["nle"], &s["nle"]);
        close(&format!("{k} rnea"), &g["rnea"], &s["tau"]);
        close(&format!("{k} aba"), &g["aba"], &s["qdd_fd"]);
        assert_eq!(g["tip"]["frame"], tip);
        let p = tip_pose(s);
        close(
            &format!("{k} tip t"),
            &g["tip"]["translation"],
            &p["translation"],
        );
        close(&format!("{k} tip R"), &g["tip"]["rotation"], &p["rotation"]);
    }
}

#[test]
fn matches_pinocchio_reference_panda_arm() {
    check_against_reference(
        "tests/data/dynamics/panda_arm.json",
        &[
            "--urdf",
            "tests/data/dynamics/panda.urdf",
            "--lock",
            "panda_finger_joint1=0",
            "--lock",
            "panda_finger_joint2=0",
            "--tip",
            "panda_hand_tcp",
        ],
        "panda_hand_tcp",
        |s| &s["tip_poses"]["panda_hand_tcp"],
    );
}

/// Kinova Jaco (example-robot-data): continuous joints (one angle each), fingers (a tree).
#[test]
fn matches_pinocchio_reference_kinova_continuous_joints() {
    let f = "j2s6s200_end_effector";
    check_against_reference(
        "tests/data/dynamics-extra/kinova.json",
        &[
            "--urdf",
            "tests/data/dynamics-extra/kinova.urdf",
            "--tip",
            f,
        ],
        f,
        |s| &s["tip_poses"][f],
    );
}

/// UR10: a serial arm with three leaf links (`base` welded to the world, `ee_link` and
/// `tool0` on the last body); without `--tip` the last moving link `wrist_3_link` is
/// reported, whose pose is that of the frame of `wrist_3_joint`.
#[test]
fn matches_pinocchio_reference_ur10_default_tip() {
    check_against_reference(
        "tests/data/dynamics-extra/ur10.json",
        &["--urdf", "tests/data/dynamics-extra/ur10_robot.urdf"],
        "wrist_3_link",
        |s| &s["joint_frame_poses"]["wrist_3_joint"],
    );
}

/// Panda with the finger mimic coupled (`--enforce-mimic`): 8 coordinates; Pinocchio's
/// `buildModelFromUrdf(mimic=True)`.
#[test]
fn matches_pinocchio_reference_panda_mimic_coupled() {
    check_against_reference(
        "tests/data/dynamics-extra/panda_mimic.json",
        &[
            "--urdf",
            "tests/data/dynamics-extra/panda.urdf",
            "--enforce-mimic",
            "--tip",
            "panda_rightfinger",
        ],
        "panda_rightfinger",
        |s| &s["tip_poses"]["panda_rightfinger"],
    );
}

/// TIAGo without hand, cut to the chain base_footprint -> arm_7_link (`--chain`): the
/// wheels and the head are locked at 0, the default tip is the chain's tip.
#[test]
fn matches_pinocchio_reference_tiago_arm_chain() {
    check_against_reference(
        "tests/data/dynamics-extra/tiago_no_hand_arm_chain.json",
        &[
            "--urdf",
            "tests/data/dynamics-extra/tiago_no_hand.urdf",
            "--chain",
            "base_footprint,arm_7_link",
        ],
        "arm_7_link",
        |s| &s["tip_poses"]["arm_7_link"],
    );
}

/// `--floating`: free-flyer base (Pinocchio's `JointModelFreeFlyer`), q of length nq = nv + 1.
#[test]
fn matches_pinocchio_reference_floating_panda() {
    check_against_reference(
        "tests/data/dynamics-floating/panda_arm_floating.json",
        &[
            "--urdf",
            "tests/data/dynamics/panda.urdf",
            "--floating",
            "--lock",
            "panda_finger_joint1=0",
            "--lock",
            "panda_finger_joint2=0",
            "--tip",
            "panda_hand_tcp",
        ],
        "panda_hand_tcp",
        |s| &s["tip_poses"]["panda_hand_tcp"],
    );
}

/// A floating tree (solo12, four legs) without `--tip`: `tip` is null, no error; `nq`, `nv`
/// and the joint names (the URDF's moving joints only) are reported.
#[test]
fn floating_quadruped_without_tip() {
    let r: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("tests/data/dynamics-floating/solo12.json")).unwrap(),
    )
    .unwrap();
    let s = &r["samples"][0];
    let input = json!([{"q": s["q"], "qd": s["qd"], "qdd": s["qdd"], "tau": s["tau_random"]}, {}]);
    let (code, out, err) = ballast(
        &[
            "--urdf",
            "tests/data/dynamics-floating/solo12.urdf",
            "--floating",
            "--input",
            "-",
        ],
        Some(&input.to_string()),
    );
    assert_eq!(code, 0, "{err}");
    let o: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(o["nq"], 19);
    assert_eq!(o["nv"], 18);
    assert_eq!(o["joints"].as_array().unwrap().len(), 12);
    assert_eq!(o["joints"][0], r["model"]["joints"][0]["name"]);
    let g = &o["samples"][0];
    assert!(g["tip"].is_null());
    close("M", &g["M"], &s["M"]);
    close("aba", &g["aba"], &s["qdd_fd"]);
    // a sample without q is the neutral configuration (unit quaternion)
    assert_eq!(o["samples"][1]["g"].as_array().unwrap().len(), 18);
    // a quaternion that is not unit is an error naming q[3..7]
    let mut q: Vec<f64> = serde_json::from_value(s["q"].clone()).unwrap();
    q[6] += 0.01;
    expect_error(
        &[
            "--urdf",
            "tests/data/dynamics-floating/solo12.urdf",
            "--floating",
            "--input",
            "-",
        ],
        Some(&json!([{"q": q}]).to_string()),
        "InvalidQuaternion",
        "q[3..7]",
    );
}

#[test]
fn numbers_round_trip_and_warnings_go_to_stderr() {
    let (code, out, err) = ballast(
        &[
            "--urdf",
            "models/paper_arm.urdf",
            "--input",
            "models/samples/paper_arm_samples.json",
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    // the printed inertias violate the triangle inequality: three warnings, exit 0
    assert_eq!(
        err.lines()
            .filter(|l| l.starts_with("warning: TriangleInequality"))
            .count(),
        3,
        "{err}"
    );
    let o: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(out.trim_end().lines().count(), 1);
    assert_eq!(o["joints"], json!(["joint1", "joint2", "joint3"]));
    // bit-for-bit against the library
    let m = ballast_dynamics::Model::from_urdf_file(
        root().join("models/paper_arm.urdf"),
        &Default::default(),
    )
    .unwrap()
    .model;
    let mut d = ballast_dynamics::Data::new(&m);
    let q = [0.6747, -0.9529, 0.4510];
    let mm = ballast_dynamics::crba(&m, &mut d, &q).unwrap().clone();
    let s1 = &o["samples"][1];
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(
                s1["M"][i][j].as_f64().unwrap().to_bits(),
                mm[(i, j)].to_bits()
            );
        }
    }
    let t = &s1["tip"];
    assert_eq!(t["frame"], "tip");
    let p = flat(&t["translation"]);
    assert!((p[0] - 0.5).abs() < 1e-3 && (p[1] - 0.4).abs() < 1e-3 && (p[2] - 1.2).abs() < 1e-3);
    // missing vectors are zeros: sample 0 has only q, so rnea = g and aba = M^-1 (-g)
    let s0 = &o["samples"][0];
    assert_eq!(s0["rnea"], s0["g"]);
    // --gravity 0,0,0 gives zero g
    let (code, out, _) = ballast(
        &[
            "--urdf",
            "models/paper_arm_consistent.urdf",
            "--gravity",
            "0,0,0",
            "--strict",
            "--input",
            "models/samples/paper_arm_samples.json",
        ],
        None,
    );
    assert_eq!(code, 0);
    let o: Value = serde_json::from_str(&out).unwrap();
    assert!(flat(&o["samples"][1]["g"]).iter().all(|&x| x == 0.0));
}

fn expect_error(args: &[&str], stdin: Option<&str>, variant: &str, mention: &str) {
    let (code, out, err) = ballast(args, stdin);
    assert_ne!(code, 0, "{args:?} should fail");
    assert!(out.is_empty(), "stdout must be empty: {out}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("warning: "))
        .collect();
    assert_eq!(lines.len(), 1, "one error line: {err}");
    assert!(
        lines[0].starts_with(&format!("error: {variant}: ")),
        "{}",
        lines[0]
    );
    assert!(
        lines[0].contains(mention),
        "{} should mention {mention}",
        lines[0]
    );
}

#[test]
fn error_paths() {
    let arm = "models/paper_arm.urdf";
    let s = "models/samples/paper_arm_samples.json";
    expect_error(
        &["--urdf", "models/none.urdf", "--input", s],
        None,
        "Io",
        "none.urdf",
    );
    let bad = tmp("bad.urdf", "<robot name='x'><link name='a'></robot>");
    expect_error(&["--urdf", &bad, "--input", s], None, "MalformedXml", "");
    let cyc = tmp(
        "missing.urdf",
        &std::fs::read_to_string(root().join(arm))
            .unwrap()
            .replace(r#"<child link="link2"/>"#, r#"<child link="nolink"/>"#),
    );
    expect_error(
        &["--urdf", &cyc, "--input", s],
        None,
        "MissingLink",
        "joint2",
    );
    for f in [&bad, &cyc] {
        let _ = std::fs::remove_file(f);
    }
    expect_error(
        &["--urdf", arm, "--strict", "--input", s],
        None,
        "TriangleInequality",
        "link1",
    );
    expect_error(
        &["--urdf", arm, "--lock", "joint9=0", "--input", s],
        None,
        "UnknownJoint",
        "joint9",
    );
    expect_error(
        &["--urdf", arm, "--lock", "joint2", "--input", s],
        None,
        "InvalidArgument",
        "JOINT=VALUE",
    );
    expect_error(
        &["--urdf", arm, "--lock", "joint2=abc", "--input", s],
        None,
        "InvalidArgument",
        "abc",
    );
    expect_error(
        &["--urdf", arm, "--tip", "hand", "--input", s],
        None,
        "UnknownFrame",
        "hand",
    );
    expect_error(
        &["--urdf", arm, "--gravity", "0,-9.81", "--input", s],
        None,
        "InvalidArgument",
        "X,Y,Z",
    );
    expect_error(
        &["--urdf", arm, "--chain", "base_link", "--input", s],
        None,
        "InvalidArgument",
        "BASE,TIP",
    );
    // a floating base: an error, unless a chain starts below it (see the tiago test)
    let floating = "tests/data/dynamics-extra/z1_floating.urdf";
    expect_error(
        &["--urdf", floating, "--input", s],
        None,
        "UnsupportedJointType",
        "base_static_joint",
    );
    let (code, _, err) = ballast(
        &[
            "--urdf",
            floating,
            "--chain",
            "link00,gripperMover",
            "--input",
            "-",
        ],
        Some("[{}]"),
    );
    assert_eq!(code, 0, "{err}");
    expect_error(
        &["--urdf", arm, "--chain", "link2,link1", "--input", s],
        None,
        "NoChain",
        "link1",
    );
    expect_error(
        &["--urdf", "tests/data/dynamics/panda.urdf", "--input", "-"],
        Some("[]"),
        "AmbiguousTip",
        "panda_leftfinger",
    );
    expect_error(
        &["--urdf", arm, "--input", "-"],
        Some(r#"[{"q": [0, 0]}]"#),
        "DimensionMismatch",
        "sample 0",
    );
    expect_error(
        &["--urdf", arm, "--input", "-"],
        Some(r#"[{"q": [0, "x", 0]}]"#),
        "InvalidInput",
        "q[1]",
    );
    expect_error(
        &["--urdf", arm, "--input", "-"],
        Some("{not json"),
        "InvalidInput",
        "JSON",
    );
    expect_error(
        &["--urdf", arm, "--input", "-"],
        Some(r#"{"q": [0, 0, 0]}"#),
        "InvalidInput",
        "array",
    );
    expect_error(
        &["--urdf", arm, "--input", "models/none.json"],
        None,
        "Io",
        "none.json",
    );
}

/// `--help` states the sample format, and the example it prints is valid input: it runs on
/// the 3-joint paper arm and gives one output sample per input sample.
#[test]
fn help_gives_the_sample_format_and_its_example_runs() {
    let (code, out, err) = ballast(&["--help"], None);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Sample format"), "{out}");
    let example = out
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("[{\"q\""))
        .unwrap_or_else(|| panic!("no example line in\n{out}"));
    let (code, res, err) = ballast(
        &["--urdf", "models/paper_arm.urdf", "--input", "-"],
        Some(example),
    );
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&res).unwrap();
    let n_in = serde_json::from_str::<Value>(example)
        .unwrap()
        .as_array()
        .unwrap()
        .len();
    assert_eq!(v["samples"].as_array().unwrap().len(), n_in);
}

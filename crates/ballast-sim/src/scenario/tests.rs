//! Unit tests of the scenario schema (the issue-6 example, key names in errors, overrides).
use super::text::parse_toml;
use super::*;
use std::path::PathBuf;
#[test]
fn blank_lines_inside_a_scenario_are_bounded_before_parsing() {
    let text = format!(
        "name = \"x\"\n{}[sim]\nduration = 1.0\n",
        "\n".repeat(crate::input::MAX_TOML_LINES + 1)
    );
    let e = parse_toml(&text, "big.toml").unwrap_err().to_string();
    assert!(e.contains("big.toml") && e.contains("lines"), "{e}");
    // Trailing whitespace is cut first, so it does not count.
    let text = format!(
        "name = \"x\"\n{}",
        "\n".repeat(2 * crate::input::MAX_TOML_LINES)
    );
    assert!(parse_toml(&text, "tail.toml").is_ok());
}

/// The example of issue 6, verbatim.
pub(crate) const ISSUE_EXAMPLE: &str = r#"
[plant]
urdf = "../models/panda.urdf"      # or: vehicle = "../models/hexacopter.toml"
lock = { panda_finger_joint1 = 0.0, panda_finger_joint2 = 0.0 }
tip = "panda_hand_tcp"
[controller]
kind = "sdre"        # lqr | dlqr | sdre | sddre | dsdre | pd-gravity | computed-torque
gravity_compensation = true
Q = [100, 100, 100, 100, 100, 100, 100, 1, 1, 1, 1, 1, 1, 1]
R = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
# F = [...]; horizon = 10.0; sample_time = 0.2083; steps = 49   (finite-horizon and discrete kinds)
input_limits = "urdf"              # "urdf" | "none" | [[lo, hi], ...]
[initial]
q = [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854]
[target]
q = [0.5, -0.4854, -0.4, -1.8562, 0.3, 1.1708, 1.2854]   # or: tip_position = [x, y, z] (inverse kinematics)
[sim]
duration = 5.0
integrator = "rk4"                 # rk4 | dopri5
step = 0.001
control_period = 0.001             # 0: the law is evaluated at every integrator stage
"#;

fn parse(s: &str) -> Result<Scenario, SimError> {
    Scenario::parse_str(s, "t.toml", Path::new("/base/scen"), &[])
}

fn err_key(s: &str) -> String {
    match parse(s) {
        Err(SimError::Scenario { key, .. }) => key,
        other => panic!("expected a scenario error, got {other:?}"),
    }
}

#[test]
fn issue_example_parses() {
    let s = parse(ISSUE_EXAMPLE).unwrap();
    match &s.plant {
        PlantSpec::Arm {
            urdf, lock, tip, ..
        } => {
            assert_eq!(urdf, &PathBuf::from("/base/scen/../models/panda.urdf"));
            assert_eq!(lock.len(), 2);
            assert_eq!(tip.as_deref(), Some("panda_hand_tcp"));
        }
        _ => panic!(),
    }
    assert_eq!(s.controller.kind, ControllerKind::Sdre);
    let q = s
        .controller
        .q
        .as_ref()
        .unwrap()
        .to_matrix("f", "controller.Q", 14)
        .unwrap();
    assert_eq!(q[(0, 0)], 100.0);
    assert_eq!(q[(13, 13)], 1.0);
    assert_eq!(q[(0, 1)], 0.0);
    assert_eq!(s.sim.control_period, Some(0.001));
    assert_eq!(s.initial_q.len(), 7);
}

#[test]
fn matrix_forms() {
    let rows = MatrixSpec::Rows(vec![vec![1.0, 2.0], vec![3.0, 4.0]]);
    let m = rows.to_matrix("f", "k", 2).unwrap();
    assert_eq!(m[(0, 1)], 2.0);
    assert_eq!(m[(1, 0)], 3.0);
    assert_eq!(
        MatrixSpec::Scalar(2.0).to_matrix("f", "k", 3).unwrap()[(2, 2)],
        2.0
    );
    let e = MatrixSpec::Diag(vec![1.0; 3])
        .to_matrix("f", "controller.R", 7)
        .unwrap_err();
    assert!(e.to_string().contains("controller.R") && e.to_string().contains("expected 7"));
}

#[test]
fn unknown_and_missing_keys_are_named() {
    assert_eq!(
        err_key(&ISSUE_EXAMPLE.replace("step = 0.001", "stepp = 0.001")),
        "sim.stepp"
    );
    assert_eq!(
        err_key(&ISSUE_EXAMPLE.replace("kind = \"sdre\"", "")),
        "controller.kind"
    );
    assert_eq!(
        err_key(&ISSUE_EXAMPLE.replace("duration = 5.0", "")),
        "sim.duration"
    );
    assert_eq!(
        err_key(&ISSUE_EXAMPLE.replace("R = [", "RR = [")),
        "controller.RR"
    );
    assert_eq!(
        err_key(&ISSUE_EXAMPLE.replace("Q = [100,", "Q = [nan,")),
        "controller.Q[0]"
    );
    assert_eq!(
        err_key(&ISSUE_EXAMPLE.replace("\"sdre\"", "\"mpc\"")),
        "controller.kind"
    );
    assert_eq!(err_key(&ISSUE_EXAMPLE.replace("[sim]", "[simm]")), "simm");
}

#[test]
fn vehicle_mixer_force_and_dynamics_are_checked() {
    let veh = ISSUE_EXAMPLE
        .lines()
        .filter(|l| !l.starts_with("urdf") && !l.starts_with("lock") && !l.starts_with("tip"))
        .collect::<Vec<_>>()
        .join("\n")
        .replace("[plant]", "[plant]\nvehicle = \"v.toml\"");
    let s = parse(&veh).unwrap();
    assert!(matches!(
        &s.plant,
        PlantSpec::Vehicle { mixer_force, dynamics, .. }
            if *mixer_force == ballast_multirotor::MixerForceInput::Body && *dynamics == VehicleDynamics::RigidBody
    ));
    let ok = veh.replace(
        "[plant]",
        "[plant]\nmixer_force = \"world_unrotated\"\ndynamics = \"hover\"",
    );
    assert!(matches!(
        &parse(&ok).unwrap().plant,
        PlantSpec::Vehicle { mixer_force, dynamics, .. }
            if *mixer_force == ballast_multirotor::MixerForceInput::WorldUnrotated && *dynamics == VehicleDynamics::Hover
    ));
    let bad = veh.replace("[plant]", "[plant]\nmixer_force = \"world\"");
    assert_eq!(err_key(&bad), "plant.mixer_force");
    let bad = veh.replace("[plant]", "[plant]\ndynamics = \"sdc\"");
    assert_eq!(err_key(&bad), "plant.dynamics");
    let arm = ISSUE_EXAMPLE.replace("[plant]", "[plant]\ndynamics = \"hover\"");
    assert_eq!(err_key(&arm), "plant.dynamics");
}

#[test]
fn overrides_apply_and_are_checked() {
    let s = Scenario::parse_str(
        ISSUE_EXAMPLE,
        "t",
        Path::new("."),
        &["sim.duration=0.5".into(), "controller.kind=lqr".into()],
    )
    .unwrap();
    assert_eq!(s.sim.duration, 0.5);
    assert_eq!(s.controller.kind, ControllerKind::Lqr);
    let e = Scenario::parse_str(ISSUE_EXAMPLE, "t", Path::new("."), &["sim.bogus=1".into()]);
    assert!(matches!(e, Err(SimError::Scenario { key, .. }) if key == "sim.bogus"));
}

/// The keys of a docs table: the backticked names of each row's first cell, up to the first
/// space or `=` (`kp`, `kd` / `payload = { … }`), between `heading` and the next heading.
fn doc_keys(doc: &str, heading: &str) -> Vec<String> {
    let mut keys = Vec::new();
    let mut inside = false;
    for line in doc.lines() {
        if line.starts_with('#') {
            inside = line.trim() == heading;
            continue;
        }
        if !inside || !line.starts_with("| `") {
            continue;
        }
        let cell = line.split('|').nth(1).unwrap_or_default();
        for name in cell.split('`').skip(1).step_by(2) {
            let k = name.split([' ', '=']).next().unwrap_or_default();
            keys.push(k.to_string());
        }
    }
    keys.sort();
    keys
}

/// docs/scenarios.md (and, for `[truth]`, docs/robustness.md as well) list exactly the keys
/// of the schema, table by table: the schema is the one source of the key tables.
#[test]
fn docs_key_tables_are_the_schema() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs");
    let scen = std::fs::read_to_string(root.join("scenarios.md")).unwrap();
    let rob = std::fs::read_to_string(root.join("robustness.md")).unwrap();
    let mut checked = 0;
    for (table, keys) in schema_keys() {
        let mut want: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
        want.sort();
        let got = match table {
            "" => {
                // the top level: one section per key
                let mut got: Vec<String> = want
                    .iter()
                    .filter(|k| {
                        let h = if k.as_str() == "name" {
                            "## `name` (optional)".to_string()
                        } else {
                            format!("## `[{k}]`")
                        };
                        scen.lines().any(|l| l.starts_with(&h))
                    })
                    .cloned()
                    .collect();
                got.sort();
                got
            }
            "truth" => {
                // docs/robustness.md (the equations) lists them too
                let rob = doc_keys(&rob, "## Keys");
                assert_eq!(
                    rob, want,
                    "docs/robustness.md key table of [truth] vs the schema"
                );
                doc_keys(&scen, "## `[truth]` (optional)")
            }
            t => doc_keys(&scen, &format!("## `[{t}]`")),
        };
        assert_eq!(got, want, "docs key table of [{table}] vs the schema");
        checked += want.len();
    }
    assert!(checked > 50, "only {checked} keys checked");
}

/// The scenario names of the controller kinds and integrators, as serde reads them and as
/// `ControllerKind::{ALL, parse, name}` and `IntegratorKind::as_str` spell them.
#[test]
fn option_names_are_the_scenario_spellings() {
    let names: Vec<&str> = ControllerKind::ALL.iter().map(|(n, _)| *n).collect();
    let want = [
        "lqr",
        "dlqr",
        "sdre",
        "sddre",
        "dsdre",
        "pd-gravity",
        "computed-torque",
    ];
    assert_eq!(names, want);
    for (n, k) in ControllerKind::ALL {
        assert_eq!((ControllerKind::parse(n), k.name()), (Some(k), n));
        let s = parse(&ISSUE_EXAMPLE.replace("\"sdre\"", &format!("{n:?}"))).unwrap();
        assert_eq!(s.controller.kind, k);
    }
    for bad in ["SDRE", "PdGravity", "pd_gravity", " lqr", ""] {
        assert_eq!(ControllerKind::parse(bad), None, "{bad:?}");
    }
    match parse(&ISSUE_EXAMPLE.replace("\"sdre\"", "\"mpc\"")) {
        Err(SimError::Scenario { key, reason, .. }) => assert_eq!(
            (key.as_str(), reason.as_str()),
            (
                "controller.kind",
                "unknown kind \"mpc\" (expected one of: lqr, dlqr, sdre, sddre, dsdre, \
                 pd-gravity, computed-torque)"
            )
        ),
        other => panic!("{other:?}"),
    }
    for (n, k) in [
        ("rk4", IntegratorKind::Rk4),
        ("dopri5", IntegratorKind::Dopri5),
        ("implicit", IntegratorKind::Implicit),
        ("auto", IntegratorKind::Auto),
    ] {
        assert_eq!(k.as_str(), n);
        let s = parse(&ISSUE_EXAMPLE.replace("\"rk4\"", &format!("{n:?}"))).unwrap();
        assert_eq!(s.sim.integrator, k);
    }
    match parse(&ISSUE_EXAMPLE.replace("\"rk4\"", "\"Rk4\"")) {
        Err(SimError::Scenario { key, reason, .. }) => assert_eq!(
            (key.as_str(), reason.as_str()),
            (
                "sim.integrator",
                "unknown \"Rk4\" (expected auto, rk4, dopri5 or implicit)"
            )
        ),
        other => panic!("{other:?}"),
    }
}

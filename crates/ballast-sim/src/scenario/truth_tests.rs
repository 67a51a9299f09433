//! Unit tests of `[truth]`: every error message (key and reason) and the order in which the
//! errors are found, pinned from the hand-written walker the schema replaced, and the values
//! read.
use super::tests::ISSUE_EXAMPLE;
use super::*;
use crate::truth::{LinkScale, Payload, TruthSpec};
use std::collections::BTreeMap;

const ARM: &str = "payload, link_mass_scale, link_inertia_scale, damping, viscous, coulomb, \
                   input_gain, input_delay";
const VEHICLE: &str =
    "mass_scale, inertia_scale, thrust_coefficient_scale, drag_coefficient_scale, rotor_efficiency";

/// The issue's example on a vehicle (the arm keys dropped).
fn vehicle() -> String {
    ISSUE_EXAMPLE
        .lines()
        .filter(|l| !l.starts_with("urdf") && !l.starts_with("lock") && !l.starts_with("tip"))
        .collect::<Vec<_>>()
        .join("\n")
        .replace("[plant]", "[plant]\nvehicle = \"v.toml\"")
}

fn parse(base: &str, truth: &str) -> Result<Scenario, SimError> {
    let text = format!("{base}\n[truth]\n{truth}\n");
    Scenario::parse_str(&text, "t.toml", Path::new("/b"), &[])
}

fn truth(base: &str, truth: &str) -> TruthSpec {
    match parse(base, truth) {
        Ok(s) => s.truth.expect("a [truth] table"),
        Err(e) => panic!("{truth}: {e}"),
    }
}

/// `(key, reason)` of the error of `truth` on `base`.
fn error(base: &str, truth: &str) -> (String, String) {
    match parse(base, truth) {
        Err(SimError::Scenario { key, reason, .. }) => (key, reason),
        other => panic!("{truth}: expected a scenario error, got {other:?}"),
    }
}

fn check(base: &str, cases: &[(&str, &str, &str)]) {
    for (text, key, reason) in cases {
        assert_eq!(
            error(base, text),
            (key.to_string(), reason.to_string()),
            "[truth] {text}"
        );
    }
}

#[test]
fn arm_truth_errors_name_the_key() {
    let not_arm = format!("not valid for an arm (valid: {ARM})");
    let unknown = format!("unknown key (valid for an arm: {ARM})");
    let payload_unknown = "unknown key (valid: mass, frame, com, inertia)";
    let not_table = "expected a table {mass, frame, com, inertia}";
    let inertia_len = "expected [ixx, iyy, izz] or [ixx, ixy, ixz, iyy, iyz, izz]";
    check(
        ISSUE_EXAMPLE,
        &[
            ("mass_scale = 1.1", "truth.mass_scale", &not_arm),
            (
                "rotor_efficiency = \"x\"",
                "truth.rotor_efficiency",
                &not_arm,
            ),
            ("mass = 2.0", "truth.mass", &unknown),
            // the first key not of the family, in key order, before any value
            ("zzz = 1\nmass_scale = 1", "truth.mass_scale", &not_arm),
            ("aaa = 1\nmass_scale = 1", "truth.aaa", &unknown),
            ("damping = -1\nzzz = 1", "truth.zzz", &unknown),
            ("payload = 3", "truth.payload", not_table),
            ("payload = \"p\"", "truth.payload", not_table),
            ("payload = 1979-05-27", "truth.payload", not_table),
            ("payload = [1]", "truth.payload", not_table),
            (
                "payload = { mass = 1, foo = 2 }",
                "truth.payload.foo",
                payload_unknown,
            ),
            (
                "payload = { mass = -1, foo = 2 }",
                "truth.payload.foo",
                payload_unknown,
            ),
            (
                "payload = { frame = \"x\" }",
                "truth.payload.mass",
                "missing",
            ),
            ("payload = {}", "truth.payload.mass", "missing"),
            (
                "payload = { mass = \"a\" }",
                "truth.payload.mass",
                "expected a number, got string",
            ),
            (
                "payload = { mass = true }",
                "truth.payload.mass",
                "expected a number, got boolean",
            ),
            (
                "payload = { mass = 0 }",
                "truth.payload.mass",
                "must be > 0, got 0",
            ),
            (
                "payload = { mass = -0.0 }",
                "truth.payload.mass",
                "must be > 0, got -0",
            ),
            (
                "payload = { mass = -1.5 }",
                "truth.payload.mass",
                "must be > 0, got -1.5",
            ),
            (
                "payload = { mass = nan }",
                "truth.payload.mass",
                "must be finite, got NaN",
            ),
            (
                "payload = { mass = inf }",
                "truth.payload.mass",
                "must be finite, got inf",
            ),
            (
                "payload = { mass = -inf }",
                "truth.payload.mass",
                "must be finite, got -inf",
            ),
            (
                "payload = { mass = 1979-05-27T07:32:00Z }",
                "truth.payload.mass",
                "expected a number, got datetime",
            ),
            (
                "payload = { mass = 1, frame = 3 }",
                "truth.payload.frame",
                "expected a frame name, got integer",
            ),
            (
                "payload = { mass = 1, frame = { a = 1 } }",
                "truth.payload.frame",
                "expected a frame name, got table",
            ),
            // mass, frame, com, inertia: in that order
            (
                "payload = { mass = -1, frame = 3 }",
                "truth.payload.mass",
                "must be > 0, got -1",
            ),
            (
                "payload = { mass = 1, frame = 3, com = 1 }",
                "truth.payload.frame",
                "expected a frame name, got integer",
            ),
            (
                "payload = { mass = 1, com = [1, 2], inertia = [1] }",
                "truth.payload.com",
                "expected [x, y, z] in m",
            ),
            (
                "payload = { mass = 1, com = 1 }",
                "truth.payload.com",
                "expected [x, y, z] in m",
            ),
            (
                "payload = { mass = 1, com = [] }",
                "truth.payload.com",
                "empty array",
            ),
            (
                "payload = { mass = 1, com = [1, \"a\", 3] }",
                "truth.payload.com[1]",
                "expected a number, got string",
            ),
            (
                "payload = { mass = 1, com = [1, 2, nan] }",
                "truth.payload.com[2]",
                "must be finite, got NaN",
            ),
            (
                "payload = { mass = 1, com = \"c\" }",
                "truth.payload.com",
                "expected a number, got string",
            ),
            (
                "payload = { mass = 1, inertia = [1, 2] }",
                "truth.payload.inertia",
                inertia_len,
            ),
            (
                "payload = { mass = 1, inertia = 1 }",
                "truth.payload.inertia",
                inertia_len,
            ),
            (
                "payload = { mass = 1, inertia = [] }",
                "truth.payload.inertia",
                "empty array",
            ),
            (
                "payload = { mass = 1, inertia = [nan, 1, 1] }",
                "truth.payload.inertia[0]",
                "must be finite, got NaN",
            ),
            (
                "payload = { mass = 1, inertia = [[1], 1, 1] }",
                "truth.payload.inertia[0]",
                "expected a number, got array",
            ),
            (
                "payload = { mass = 1, inertia = [1, 0, 0] }",
                "truth.payload.inertia",
                "not a rigid body's inertia (principal moments [0.0, 0.0, 1.0] must be >= 0 and \
                 satisfy the triangle inequality)",
            ),
            (
                "payload = { mass = 1, inertia = [-1, 1, 1] }",
                "truth.payload.inertia",
                "not a rigid body's inertia (principal moments [-1.0, 1.0, 1.0] must be >= 0 and \
                 satisfy the triangle inequality)",
            ),
            (
                "link_mass_scale = 0",
                "truth.link_mass_scale",
                "must be > 0, got 0",
            ),
            (
                "link_mass_scale = -2",
                "truth.link_mass_scale",
                "must be > 0, got -2",
            ),
            (
                "link_mass_scale = \"x\"",
                "truth.link_mass_scale",
                "expected a number, got string",
            ),
            (
                "link_mass_scale = [1]",
                "truth.link_mass_scale",
                "expected a number, got array",
            ),
            (
                "link_mass_scale = 1979-05-27T07:32:00Z",
                "truth.link_mass_scale",
                "expected a number, got datetime",
            ),
            (
                "link_mass_scale = nan",
                "truth.link_mass_scale",
                "must be finite, got NaN",
            ),
            (
                "link_mass_scale = { a = 1, b = -1 }",
                "truth.link_mass_scale.b",
                "must be > 0, got -1",
            ),
            (
                "link_mass_scale = { b = -1, a = \"x\" }",
                "truth.link_mass_scale.a",
                "expected a number, got string",
            ),
            (
                "link_inertia_scale = { a = 1979-05-27 }",
                "truth.link_inertia_scale.a",
                "expected a number, got datetime",
            ),
            (
                "link_inertia_scale = { \"[x]\" = 0 }",
                "truth.link_inertia_scale.[x]",
                "must be > 0, got 0",
            ),
            (
                "link_inertia_scale = { \"\" = 0 }",
                "truth.link_inertia_scale.",
                "must be > 0, got 0",
            ),
            (
                "link_inertia_scale = 0",
                "truth.link_inertia_scale",
                "must be > 0, got 0",
            ),
            ("damping = []", "truth.damping", "empty array"),
            (
                "damping = [1, -1]",
                "truth.damping[1]",
                "must be >= 0, got -1",
            ),
            ("damping = -0.5", "truth.damping", "must be >= 0, got -0.5"),
            (
                "damping = [[1]]",
                "truth.damping[0]",
                "expected a number, got array",
            ),
            (
                "viscous = \"x\"",
                "truth.viscous",
                "expected a number, got string",
            ),
            (
                "viscous = { a = 1 }",
                "truth.viscous",
                "expected a number, got table",
            ),
            (
                "coulomb = [1, nan]",
                "truth.coulomb[1]",
                "must be finite, got NaN",
            ),
            ("coulomb = -0.1", "truth.coulomb", "must be >= 0, got -0.1"),
            ("input_gain = 0", "truth.input_gain", "must be > 0, got 0"),
            (
                "input_gain = [1, -inf]",
                "truth.input_gain[1]",
                "must be finite, got -inf",
            ),
            (
                "input_gain = [1, -0.0]",
                "truth.input_gain[1]",
                "must be > 0, got -0",
            ),
            (
                "input_delay = -0.1",
                "truth.input_delay",
                "must be >= 0, got -0.1",
            ),
            (
                "input_delay = [0.1]",
                "truth.input_delay",
                "expected a number, got array",
            ),
            (
                "input_delay = 1979-05-27",
                "truth.input_delay",
                "expected a number, got datetime",
            ),
            (
                "input_delay = inf",
                "truth.input_delay",
                "must be finite, got inf",
            ),
            // the values in declaration order, not in key order
            (
                "coulomb = -1\ndamping = -1",
                "truth.damping",
                "must be >= 0, got -1",
            ),
            (
                "damping = -1\npayload = {}",
                "truth.payload.mass",
                "missing",
            ),
            (
                "link_inertia_scale = 0\nlink_mass_scale = -1",
                "truth.link_mass_scale",
                "must be > 0, got -1",
            ),
            (
                "viscous = -1\ndamping = -2",
                "truth.damping",
                "must be >= 0, got -2",
            ),
            (
                "input_gain = 0\ncoulomb = -1",
                "truth.coulomb",
                "must be >= 0, got -1",
            ),
            (
                "input_delay = -1\ninput_gain = 0",
                "truth.input_gain",
                "must be > 0, got 0",
            ),
        ],
    );
}

#[test]
fn vehicle_truth_errors_name_the_key() {
    let veh = vehicle();
    // (sic: "an vehicle", the walker's wording)
    let not_vehicle = format!("not valid for an vehicle (valid: {VEHICLE})");
    let unknown = format!("unknown key (valid for an vehicle: {VEHICLE})");
    check(
        &veh,
        &[
            ("payload = { mass = 1 }", "truth.payload", &not_vehicle),
            ("damping = \"x\"", "truth.damping", &not_vehicle),
            ("mass = 1", "truth.mass", &unknown),
            ("aaa = 1\ndamping = 1", "truth.aaa", &unknown),
            ("zzz = 1\ndamping = 1", "truth.damping", &not_vehicle),
            ("mass_scale = -1\nzzz = 1", "truth.zzz", &unknown),
            ("mass_scale = 0", "truth.mass_scale", "must be > 0, got 0"),
            (
                "mass_scale = -0.0",
                "truth.mass_scale",
                "must be > 0, got -0",
            ),
            (
                "mass_scale = \"x\"",
                "truth.mass_scale",
                "expected a number, got string",
            ),
            (
                "mass_scale = [1.0]",
                "truth.mass_scale",
                "expected a number, got array",
            ),
            (
                "mass_scale = nan",
                "truth.mass_scale",
                "must be finite, got NaN",
            ),
            (
                "inertia_scale = -1",
                "truth.inertia_scale",
                "must be > 0, got -1",
            ),
            (
                "thrust_coefficient_scale = 0",
                "truth.thrust_coefficient_scale",
                "must be > 0, got 0",
            ),
            (
                "drag_coefficient_scale = true",
                "truth.drag_coefficient_scale",
                "expected a number, got boolean",
            ),
            (
                "rotor_efficiency = []",
                "truth.rotor_efficiency",
                "empty array",
            ),
            (
                "rotor_efficiency = [1, -1]",
                "truth.rotor_efficiency[1]",
                "must be >= 0, got -1",
            ),
            (
                "rotor_efficiency = -0.5",
                "truth.rotor_efficiency",
                "must be >= 0, got -0.5",
            ),
            (
                "rotor_efficiency = [1, \"x\"]",
                "truth.rotor_efficiency[1]",
                "expected a number, got string",
            ),
            // the values in declaration order
            (
                "drag_coefficient_scale = 0\nmass_scale = 0",
                "truth.mass_scale",
                "must be > 0, got 0",
            ),
            (
                "inertia_scale = 0\nrotor_efficiency = -1",
                "truth.inertia_scale",
                "must be > 0, got 0",
            ),
            (
                "drag_coefficient_scale = 0\nthrust_coefficient_scale = 0",
                "truth.thrust_coefficient_scale",
                "must be > 0, got 0",
            ),
            (
                "rotor_efficiency = -1\ndrag_coefficient_scale = 0",
                "truth.drag_coefficient_scale",
                "must be > 0, got 0",
            ),
        ],
    );
}

#[test]
fn truth_table_errors_of_the_document() {
    let (k, r) = match Scenario::parse_str(
        &format!("truth = 3\n{ISSUE_EXAMPLE}"),
        "t.toml",
        Path::new("/b"),
        &[],
    ) {
        Err(SimError::Scenario { key, reason, .. }) => (key, reason),
        other => panic!("{other:?}"),
    };
    assert_eq!(
        (k.as_str(), r.as_str()),
        ("truth", "expected a table, got integer")
    );
    // [plant] is checked before [truth]
    let text = ISSUE_EXAMPLE.replace("tip = ", "tipp = ");
    assert_eq!(error(&text, "mass = 1").0, "plant.tipp");
    // an override is read like the file
    let e = Scenario::parse_str(
        ISSUE_EXAMPLE,
        "t.toml",
        Path::new("/b"),
        &["truth.input_delay=abc".into()],
    );
    assert!(
        matches!(&e, Err(SimError::Scenario { key, reason, .. })
            if key == "truth.input_delay" && reason == "expected a number, got string"),
        "{e:?}"
    );
}

#[test]
fn truth_values_are_read() {
    assert_eq!(truth(ISSUE_EXAMPLE, ""), TruthSpec::default());
    assert_eq!(truth(&vehicle(), ""), TruthSpec::default());
    let t = truth(
        ISSUE_EXAMPLE,
        "payload = { mass = 2, frame = \"panda_link5\", com = [0.1, 0, -0.2], inertia = [1, 2, 2] }\n\
         link_mass_scale = 1.1\nlink_inertia_scale = { a = 2, b = 0.5 }\ndamping = 0.1\n\
         viscous = [0, 0.2]\ncoulomb = 0\ninput_gain = [0.9, 1]\ninput_delay = 0",
    );
    let links: BTreeMap<String, f64> = [("a".to_string(), 2.0), ("b".to_string(), 0.5)].into();
    assert_eq!(
        t,
        TruthSpec {
            payload: Some(Payload {
                mass: 2.0,
                frame: Some("panda_link5".into()),
                com: [0.1, 0.0, -0.2],
                inertia: [1.0, 0.0, 0.0, 2.0, 0.0, 2.0],
            }),
            link_mass_scale: Some(LinkScale::All(1.1)),
            link_inertia_scale: Some(LinkScale::Links(links)),
            damping: Some(vec![0.1]),
            viscous: Some(vec![0.0, 0.2]),
            coulomb: Some(vec![0.0]),
            input_gain: Some(vec![0.9, 1.0]),
            input_delay: Some(0.0),
            ..TruthSpec::default()
        }
    );
    let p = truth(
        ISSUE_EXAMPLE,
        "payload = { mass = 1, inertia = [1, 0.1, 0, 2, 0, 2] }\nlink_mass_scale = {}",
    );
    assert_eq!(
        p.payload,
        Some(Payload {
            mass: 1.0,
            frame: None,
            com: [0.0; 3],
            inertia: [1.0, 0.1, 0.0, 2.0, 0.0, 2.0],
        })
    );
    assert_eq!(p.link_mass_scale, Some(LinkScale::Links(BTreeMap::new())));
    let v = truth(
        &vehicle(),
        "mass_scale = 1.1\ninertia_scale = 2\nthrust_coefficient_scale = 0.9\n\
         drag_coefficient_scale = 1\nrotor_efficiency = [1, 0, 0.5, 1, 1, 1]",
    );
    assert_eq!(
        v,
        TruthSpec {
            mass_scale: Some(1.1),
            inertia_scale: Some(2.0),
            thrust_coefficient_scale: Some(0.9),
            drag_coefficient_scale: Some(1.0),
            rotor_efficiency: Some(vec![1.0, 0.0, 0.5, 1.0, 1.0, 1.0]),
            ..TruthSpec::default()
        }
    );
    assert_eq!(
        truth(&vehicle(), "rotor_efficiency = 0").rotor_efficiency,
        Some(vec![0.0])
    );
}

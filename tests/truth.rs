//! Issue 16: the simulated truth differs from the controller's model (`[truth]`).
//!
//! The Panda (fingers locked) under GC-SDRE carries a 1.5 kg payload at `panda_hand_tcp` that
//! the controller does not know: it rests where −K_q(q) e + g_model(q) = g_truth(q). The
//! reference rest point is computed independently by `tests/data/truth_payload/generate.py`
//! (Pinocchio with the payload appended to the last joint's body, python-control `lqr` for
//! the SDRE gain at rest, scipy `fsolve`).
use ballast_integration_tests::{data_dir, repo_root};
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{run_scenario, RunSummary};

const PANDA: &str = include_str!("../scenarios/panda.toml");
const PAYLOAD: &str = "\n[truth]\npayload = { mass = 1.5, com = [0.01, -0.02, 0.05], \
                       inertia = [2e-3, 3e-3, 1e-3] }\n";

fn run(text: &str) -> RunSummary {
    let s = Scenario::parse_str(text, "panda.toml", &repo_root().join("scenarios"), &[]).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    sum
}

fn reference() -> Vec<f64> {
    let t = std::fs::read_to_string(data_dir().join("truth_payload/reference.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&t).unwrap();
    v["e_ss"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn panda_payload_offset_matches_pinocchio_and_the_prediction() {
    let sum = run(&format!("{PANDA}{PAYLOAD}"));
    let e = sum.steady_state_offset_rad.clone().unwrap();
    let r = reference();
    // Per joint within 5 % of the reference (joints with |e| > 1e-3 rad; joint 1 carries no
    // gravity, its reference is 1e-14 and ours 6e-7: within 1e-5 rad absolute). Measured: the
    // largest relative difference 7e-5 (the run's 5 s tail).
    for (i, (a, b)) in e.iter().zip(&r).enumerate() {
        if b.abs() > 1e-3 {
            assert!(
                (a - b).abs() < 0.05 * b.abs(),
                "joint {i}: {a} vs reference {b}"
            );
        } else {
            assert!((a - b).abs() < 1e-5, "joint {i}: {a} vs reference {b}");
        }
    }
    // The linearised prediction (gravity mismatch at the target through the DC gain of the
    // loop at the target) within 10 % of the reference in the 2-norm (measured 6.2 %: the
    // 0.23 rad offset is where the first-order model starts to bend).
    let p = sum.predicted_offset_rad.clone().unwrap();
    let d: Vec<f64> = p.iter().zip(&r).map(|(a, b)| a - b).collect();
    assert!(norm(&d) < 0.10 * norm(&r), "{p:?} vs {r:?}");
}

#[test]
fn without_truth_the_panda_run_is_unchanged() {
    let sum = run(PANDA);
    // `ballast run scenarios/panda.toml --json` at the commit before `[truth]` existed
    // (4f7cb90), printed with full precision: the run must be bit-identical.
    let before = [
        -4.810720238834776e-08,
        -1.3027332190773677e-07,
        -4.69517118517615e-08,
        6.799034424354033e-08,
        6.378894634728738e-10,
        3.4614222599316236e-09,
        -1.6613155295885917e-11,
    ];
    assert_eq!(sum.final_joint_error_rad, before);
    // With compensation and no truth the predicted offset is 0.
    assert!(sum
        .predicted_offset_rad
        .unwrap()
        .iter()
        .all(|v| v.abs() < 1e-12));
}

fn err(text: &str) -> String {
    match Scenario::parse_str(text, "t.toml", &repo_root().join("scenarios"), &[])
        .and_then(|s| run_scenario(&s).map(|_| ()))
    {
        Err(ballast_sim::SimError::Scenario { key, .. }) => key,
        other => panic!("expected a scenario error, got {other:?}"),
    }
}

#[test]
fn bad_truth_input_names_the_key() {
    assert_eq!(
        err(&format!("{PANDA}\n[truth]\nmass = 2.0\n")),
        "truth.mass"
    );
    assert_eq!(
        err(&format!("{PANDA}\n[truth]\nmass_scale = 1.1\n")),
        "truth.mass_scale"
    );
    assert_eq!(
        err(&format!(
            "{PANDA}\n[truth]\npayload = {{ mass = 1.0, frame = \"nowhere\" }}\n"
        )),
        "truth.payload.frame"
    );
    assert_eq!(
        err(&format!("{PANDA}\n[truth]\npayload = {{ mass = -1.0 }}\n")),
        "truth.payload.mass"
    );
    assert_eq!(
        err(&format!("{PANDA}\n[truth]\ninput_gain = [1, 1]\n")),
        "truth.input_gain"
    );
    assert_eq!(
        err(&format!(
            "{PANDA}\n[truth]\nlink_mass_scale = {{ nolink = 1.1 }}\n"
        )),
        "truth.link_mass_scale.nolink"
    );
    assert_eq!(
        err(&format!("{PANDA}\n[truth]\ncoulomb = -0.1\n")),
        "truth.coulomb"
    );
}

//! Gravity compensation on an arm the library was not written for (Unitree Z1, MPL-2.0 URDF from
//! example-robot-data), checked against an independent computation: Pinocchio 4.1 for M(q),
//! g(q) and the URDF damping, python-control 0.10.2 `lqr` for the gain, scipy `fsolve` for the
//! static equilibrium (`tests/support/gc_offset_ref.py`, output pasted below).
//!
//! Without compensation the LQR law u = −K e rests where −K_q e = g(q_des + e) (q̇ = 0: only the
//! position block of K acts); with compensation it rests at e = 0 holding u = g(q_des). The
//! discrete LQR (ZOH at Ts = 0.01 s) obeys the same static relation with its gain L_q.
use ballast_integration_tests::repo_root;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::run_scenario;

const Z1: &str = r#"
[plant]
urdf = "../models/z1.urdf"
lock = { jointGripper = 0.0 }
tip = "gripperMover"
[controller]
kind = "lqr"
Q = [100, 100, 100, 100, 100, 100, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
R = 1.0
input_limits = "none"
[initial]
q = [0.0, 1.2, -1.2, 0.0, 0.0, 0.0]
[target]
q = [0.3, 1.5, -1.0, 0.2, 0.1, 0.0]
[sim]
duration = 6.0
step = 0.0005
control_period = 0.0005
"#;

/// Pinocchio + python-control + scipy (see the module doc).
const E_SS_REF: [f64; 6] = [
    7.69979167e-04,
    1.00654413e+00,
    6.36743749e-02,
    -4.66265639e-02,
    -1.21864342e-02,
    1.21208345e-04,
];
const G_DES_REF: [f64; 6] = [
    1.73472348e-18,
    -6.64743578e+00,
    -7.42044431e+00,
    -2.13148667e+00,
    1.05183609e-01,
    8.51571089e-03,
];

/// The same with the discrete LQR at Ts = 0.01 s (scipy `cont2discrete` ZOH + python-control
/// `dlqr`; at rest the held input is −L_q e).
const E_SS_DLQR_REF: [f64; 6] = [
    9.30900226e-04,
    1.03152436e+00,
    5.28512388e-02,
    -5.21891210e-02,
    -1.25578094e-02,
    1.41480538e-04,
];

fn run_with(gc: bool, extra: &[&str]) -> ballast_sim::setup::RunSummary {
    let mut ov = vec![format!("controller.gravity_compensation={gc}")];
    ov.extend(extra.iter().map(|s| s.to_string()));
    let s = Scenario::parse_str(Z1, "z1.toml", &repo_root().join("scenarios"), &ov).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    sum
}

fn run(gc: bool) -> ballast_sim::setup::RunSummary {
    run_with(gc, &[])
}

#[test]
fn uncompensated_dlqr_offset_matches_the_static_equilibrium() {
    let sum = run_with(
        false,
        &["controller.kind=\"dlqr\"", "controller.sample_time=0.01"],
    );
    // Measured agreement ~2e-6 rad (the run's slow tail); tolerance 1e-5 rad.
    for (i, (e, r)) in sum
        .final_joint_error_rad
        .iter()
        .zip(E_SS_DLQR_REF)
        .enumerate()
    {
        assert!((e - r).abs() < 1e-5, "joint {i}: {e} vs reference {r}");
    }
}

#[test]
fn uncompensated_lqr_offset_matches_the_static_equilibrium() {
    let sum = run(false);
    // The references carry 9 significant digits; the run is 6 s into an exponential approach
    // whose slowest mode leaves ~3e-7 rad on joint 2 (measured): tolerance 1e-5 rad.
    for (i, (e, r)) in sum.final_joint_error_rad.iter().zip(E_SS_REF).enumerate() {
        assert!((e - r).abs() < 1e-5, "joint {i}: {e} vs reference {r}");
    }
    // A 1 rad offset on joint 2: the documented failure without compensation.
    assert!(sum.final_tip_error_mm.unwrap() > 100.0);
}

#[test]
fn compensated_lqr_rests_at_the_target_holding_gravity() {
    let sum = run(true);
    assert!(
        sum.max_abs_joint_error_rad < 1e-8,
        "{:?}",
        sum.final_joint_error_rad
    );
    // u → g(q_des): the reference values are printed to 9 digits, tolerance 1e-6 N m.
    for (i, (u, g)) in sum.final_input.iter().zip(G_DES_REF).enumerate() {
        assert!((u - g).abs() < 1e-6, "joint {i}: u = {u} vs g = {g}");
    }
}

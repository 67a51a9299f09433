//! Issue 19's acceptance on the shipped aerial manipulator (`scenarios/aerial-manipulator.toml`,
//! `models/aerial-manipulator.{toml,urdf}`): with gravity compensation under `sdre` and `dsdre`
//! the body holds its pose (final position error ≤ 5 mm) while the arm reaches its target (≤ 1e-3
//! rad) with at most 5 % of the control steps saturated; without it the vehicle sinks and its
//! rotors are asked for negative ω² (clipped), the failure reported as for the hexacopter.

use ballast_integration_tests::repo_root;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{run_scenario, RunSummary};

fn run(set: &[&str]) -> RunSummary {
    let p = repo_root().join("scenarios/aerial-manipulator.toml");
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let s = Scenario::from_file(&p, &set).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    sum
}

fn check_gc(sum: &RunSummary) {
    let pos = sum.position_error_mm.unwrap();
    let joints = &sum.final_joint_error_rad[6..];
    let jmax = joints.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(pos <= 5.0, "final body position error {pos} mm");
    assert!(jmax <= 1e-3, "arm joint error {jmax} rad");
    let frac = sum.saturated_steps as f64 / sum.control_steps as f64;
    assert!(
        frac <= 0.05,
        "saturated {} of {}",
        sum.saturated_steps,
        sum.control_steps
    );
    // The arm's motion disturbs the body: a peak deviation exists, is positive and bounded
    // (measured 20.8 mm sdre, 20.5 mm dsdre), and is not the final error.
    let peak = sum.body_peak_deviation_mm.unwrap();
    assert!(peak > 1.0 && peak < 100.0 && peak > pos, "peak {peak} mm");
    // Attitude held too.
    for k in 3..6 {
        assert!(sum.final_joint_error_rad[k].abs() < 1e-3);
    }
    let r = sum.rotors.as_ref().unwrap();
    assert_eq!(r.negative_omega_sq_steps, 0);
}

#[test]
fn gravity_compensated_sdre_holds_the_body_while_the_arm_moves() {
    check_gc(&run(&[]));
}

#[test]
fn gravity_compensated_dsdre_holds_the_body_while_the_arm_moves() {
    check_gc(&run(&[
        "controller.kind=dsdre",
        "controller.horizon=2.0",
        "controller.sample_time=0.01",
        "controller.after_horizon=receding",
        "controller.F=[2000,2000,2000,1000,1000,1000,200,200,200,100,100,100,10,10,10,10,10,10]",
    ]));
}

#[test]
fn without_gravity_compensation_the_vehicle_sinks_and_saturates() {
    for kind in ["sdre", "dsdre"] {
        let sum = run(&[
            &format!("controller.kind={kind}"),
            "controller.gravity_compensation=false",
            "controller.horizon=2.0",
            "controller.sample_time=0.01",
            "controller.after_horizon=receding",
        ]);
        let pos = sum.position_error_mm.unwrap();
        let frac = sum.saturated_steps as f64 / sum.control_steps as f64;
        let r = sum.rotors.as_ref().unwrap();
        // Falls (far below the 5 mm of the compensated run) and saturates beyond the 5 % budget,
        // asking for negative ω² from the first update on.
        assert!(pos > 100.0, "{kind}: {pos} mm");
        assert!(frac > 0.05, "{kind}: saturated {frac}");
        assert_eq!(r.first_negative_omega_sq_s, Some(0.0), "{kind}");
        assert!(
            sum.final_joint_error_rad[2] < -0.1,
            "{kind}: the body ends below its target"
        );
    }
}

#[test]
fn the_same_controller_regulates_hextilt_flying_arm_5() {
    // example-robot-data's hextilt_flying_arm_5 with the rotor list of its published platform
    // (tests/data/aerial/hextilt_flying_arm_5.toml): body to a new pose (0.3 m away, yaw 0.3 rad)
    // and the 5-DoF arm to a target together, under sdre and dsdre. Measured: body 0.0004 /
    // 0.0024 mm, arm 2.9e-7 / 1.5e-6 rad, no saturated step.
    let p = repo_root().join("tests/data/aerial/hextilt-scenario.toml");
    for kind in ["sdre", "dsdre"] {
        let set: Vec<String> = [
            format!("controller.kind={kind}"),
            "controller.horizon=2.0".into(),
            "controller.sample_time=0.01".into(),
            "controller.after_horizon=receding".into(),
        ]
        .into();
        let s = Scenario::from_file(&p, &set).unwrap();
        let (setup, out, sum) = run_scenario(&s).unwrap();
        assert!(out.failure.is_none(), "{kind}: {:?}", out.failure);
        assert_eq!(setup.x0.len(), 22, "6 base + 5 arm coordinates and rates");
        let pos = sum.position_error_mm.unwrap();
        let e = &sum.final_joint_error_rad;
        let jmax = e[6..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let amax = e[3..6].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(pos <= 5.0, "{kind}: body {pos} mm");
        assert!(amax <= 1e-3, "{kind}: attitude {amax} rad");
        assert!(jmax <= 1e-3, "{kind}: arm {jmax} rad");
        assert!(sum.saturated_steps as f64 <= 0.05 * sum.control_steps as f64);
        // It did move: the start was 300 mm from the target pose.
        assert!(sum.body_peak_deviation_mm.unwrap() > 250.0);
    }
}

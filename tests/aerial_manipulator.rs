//! Issue 19's acceptance on the shipped aerial manipulator (`scenarios/aerial-manipulator.toml`,
//! `models/aerial-manipulator.{toml,urdf}`): with gravity compensation under `sdre` and `dsdre`
//! the body holds its pose (final position error ≤ 5 mm) while the arm reaches its target (≤ 1e-3
//! rad) with at most 5 % of the control steps saturated; without it the vehicle sinks and its
//! rotors are asked for negative ω² (clipped), the failure reported as for the hexacopter.

use ballast_control::ControlError;
use ballast_integration_tests::repo_root;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{run_scenario, RunSummary, Setup};
use ballast_sim::sim::SimOutcome;
use ballast_sim::SimError;
use std::path::Path;

fn run(set: &[&str]) -> RunSummary {
    let p = repo_root().join("scenarios/aerial-manipulator.toml");
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let s = Scenario::from_file(&p, &set).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    sum
}

/// Runs the scenario at `p` under `kind` with a 2 s horizon, 0.01 s samples and a receding
/// horizon after it (the discrete settings; the continuous SDRE ignores them), plus `extra`.
fn run_kind(p: &Path, kind: &str, extra: &[&str]) -> (Setup, SimOutcome, RunSummary) {
    let mut set: Vec<String> = vec![
        format!("controller.kind={kind}"),
        "controller.horizon=2.0".into(),
        "controller.sample_time=0.01".into(),
        "controller.after_horizon=receding".into(),
    ];
    set.extend(extra.iter().map(|s| s.to_string()));
    let s = Scenario::from_file(p, &set).unwrap();
    run_scenario(&s).unwrap()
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
    // The paper's point: without gravity compensation the regulation fails. The vehicle sinks
    // (its rotors are asked for negative ω² from the first update on and clipped), saturates,
    // and then falls and tumbles. That late trajectory (rotors at their bounds, attitude near
    // ±π/2) is chaotic: rounding-level changes in the gains (e.g. the product order of the
    // discrete sweep) change how it ends — the run completes far below its target, or stops on
    // divergence or on a Riccati solve that fails at a tumbling state. Each ending is the
    // regulation failing, so each is accepted; what is asserted holds on every one of them, on
    // the part of the run before any failure: the body falls more than 100 mm below its target
    // height, more than 5 % of the control steps saturate, negative ω² is asked for at t = 0.
    // A failure is only accepted after the fall, and only a divergence or a failed Riccati solve.
    let p = repo_root().join("scenarios/aerial-manipulator.toml");
    for kind in ["sdre", "dsdre"] {
        let (setup, out, sum) = run_kind(&p, kind, &["controller.gravity_compensation=false"]);
        let z_des = setup.x_des[2];
        let (t, z) = (
            out.record.column_by_name("t"),
            out.record.column_by_name("z"),
        );
        // first recorded time the body is 100 mm below its target height
        let t_sunk = t
            .iter()
            .zip(&z)
            .find(|(_, z)| **z < z_des - 0.1)
            .map(|(t, _)| *t);
        let frac = sum.saturated_steps as f64 / sum.control_steps as f64;
        let r = sum.rotors.as_ref().unwrap();
        let t_sunk = t_sunk.unwrap_or_else(|| panic!("{kind}: never 100 mm below the target"));
        assert!(frac > 0.05, "{kind}: saturated {frac}");
        assert_eq!(r.first_negative_omega_sq_s, Some(0.0), "{kind}");
        match &out.failure {
            None => {
                // completed: it ends far below its target
                let pos = sum.position_error_mm.unwrap();
                assert!(pos > 100.0, "{kind}: {pos} mm");
                assert!(
                    sum.final_joint_error_rad[2] < -0.1,
                    "{kind}: the body ends below its target"
                );
            }
            Some(e) => {
                let tf = sum.failure_time_s.unwrap();
                assert!(t_sunk < tf, "{kind}: failed at {tf} s before sinking: {e}");
                let riccati = matches!(
                    e,
                    SimError::Control { source, .. }
                        if matches!(**source, ControlError::Riccati { .. })
                );
                assert!(
                    riccati || matches!(e, SimError::Diverged { .. }),
                    "{kind}: {e}"
                );
            }
        }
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
        let (setup, out, sum) = run_kind(&p, kind, &[]);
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

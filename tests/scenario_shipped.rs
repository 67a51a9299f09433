//! Every shipped scenario in `scenarios/` parses, builds and runs (durations shortened by an
//! override so that the suite stays fast).
use ballast_integration_tests::repo_root;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::run_scenario;

#[test]
fn every_shipped_scenario_runs() {
    let dir = repo_root().join("scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        // Full scenario parses as written.
        Scenario::from_file(&p, &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let s = Scenario::from_file(&p, &["sim.duration=0.3".into()]).unwrap();
        let (_, out, sum) = run_scenario(&s).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(out.failure.is_none(), "{}: {:?}", p.display(), out.failure);
        assert!(out.record.rows() > 2);
        assert!((sum.final_time_s - 0.3).abs() < 1e-9);
        n += 1;
    }
    assert!(n >= 7, "expected the seven shipped scenarios, found {n}");
}

#[test]
fn panda_example_of_the_issue_reaches_its_target() {
    // The issue's example runs as written (5 s, SDRE + gravity compensation, URDF limits).
    let p = repo_root().join("scenarios/panda.toml");
    let s = Scenario::from_file(&p, &[]).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert!(
        sum.max_abs_joint_error_rad < 1e-2,
        "{:?}",
        sum.final_joint_error_rad
    );
}

#[test]
fn ur5_tip_target_is_reached() {
    let p = repo_root().join("scenarios/ur5.toml");
    let s = Scenario::from_file(&p, &[]).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    let e = sum.final_tip_error_to_point_mm.unwrap();
    assert!(e < 1.0, "tip error to the asked point {e} mm");
}

/// Runs a shipped scenario as written (plus `overrides`) and returns its summary.
fn shipped(file: &str, overrides: &[&str]) -> ballast_sim::setup::RunSummary {
    let p = repo_root().join("scenarios").join(file);
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let s = Scenario::from_file(&p, &ov).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{file}: {:?}", out.failure);
    sum
}

#[test]
fn z1_tip_target_is_reached_and_missed_without_compensation() {
    // 0.024 mm from the IK point at 3 s (measured); without g the wrist sags by ~0.5 m.
    let sum = shipped("z1-tip.toml", &[]);
    let e = sum.final_tip_error_to_point_mm.unwrap();
    assert!(e < 0.1, "tip error to the asked point {e} mm");
    assert!(sum.warnings.is_empty(), "{:?}", sum.warnings);
    let sum = shipped("z1-tip.toml", &["controller.gravity_compensation=false"]);
    assert!(sum.final_tip_error_to_point_mm.unwrap() > 100.0);
}

#[test]
fn so101_discrete_sdre_keeps_regulating_after_its_horizon() {
    // t_f = 1 s of a 2 s run, receding afterwards: 1.9e-9 rad at 2 s (measured).
    let sum = shipped("so101-dsdre.toml", &[]);
    assert!(
        sum.max_abs_joint_error_rad < 1e-6,
        "{:?}",
        sum.final_joint_error_rad
    );
    let sum = shipped(
        "so101-dsdre.toml",
        &["controller.gravity_compensation=false"],
    );
    assert!(sum.max_abs_joint_error_rad > 0.05);
}

#[test]
fn tilted_hexacopter_variant_reaches_its_pose() {
    // 1.17 mm at 10 s through the bounded least-squares mixer, no rotor at a bound (measured).
    let sum = shipped("hexacopter-tilt20.toml", &[]);
    let e = sum.position_error_mm.unwrap();
    assert!(e < 5.0, "position error {e} mm");
    let r = sum.rotors.as_ref().unwrap();
    assert!(r.rotor_rpm_min.unwrap() > 1500.0 && r.rotor_rpm_max.unwrap() < 4500.0);
    assert!(sum.warnings.is_empty(), "{:?}", sum.warnings);
    // Without g the vehicle cannot hold its altitude: it ends metres away.
    let sum = shipped(
        "hexacopter-tilt20.toml",
        &["controller.gravity_compensation=false"],
    );
    assert!(sum.position_error_mm.unwrap() > 1000.0);
}

/// `sim.integrator = "auto"` (the default when the key is absent) is bit-identical to the
/// named `rk4` on every shipped RK4 scenario: none of their plants is stiff at its step, so
/// auto resolves to RK4 and runs the very same arithmetic (0.3 s of each).
#[test]
fn auto_is_bit_identical_to_rk4_on_the_shipped_rk4_scenarios() {
    let dir = repo_root().join("scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let Ok(text) = std::fs::read_to_string(&p) else {
            continue;
        };
        if p.extension().and_then(|x| x.to_str()) != Some("toml")
            || !text
                .lines()
                .any(|l| l.trim_start().starts_with("integrator = \"rk4\""))
        {
            continue;
        }
        let stripped: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("integrator"))
            .map(|l| format!("{l}\n"))
            .collect();
        let ov = ["sim.duration=0.3".to_string()];
        let named = Scenario::parse_str(&text, "named.toml", &dir, &ov).unwrap();
        let auto = Scenario::parse_str(&stripped, "auto.toml", &dir, &ov).unwrap();
        let (_, a, sa) = run_scenario(&named).unwrap();
        let (_, b, sb) = run_scenario(&auto).unwrap();
        assert_eq!(sb.integrator, "rk4", "{}", p.display());
        assert_eq!(
            sa.final_joint_error_rad,
            sb.final_joint_error_rad,
            "{}",
            p.display()
        );
        assert_eq!(a.final_x, b.final_x, "{}", p.display());
        assert_eq!(a.record.rows(), b.record.rows());
        n += 1;
    }
    assert!(n >= 5, "expected the shipped RK4 scenarios, found {n}");
}

/// The xArm7 scenario (no integrator key, URDF damping giving a 1.5e4 rad/s pole) resolves to
/// the implicit integrator, and the same file with `rk4` named diverges at once.
#[test]
fn auto_picks_implicit_on_the_stiff_xarm7_where_rk4_diverges() {
    let s = shipped("xarm7.toml", &["sim.duration=0.3"]);
    assert_eq!(s.integrator, "implicit");
    assert!(s.failure.is_none());
    let p = repo_root().join("scenarios/xarm7.toml");
    let rk = Scenario::from_file(
        &p,
        &["sim.duration=0.3".into(), "sim.integrator=\"rk4\"".into()],
    )
    .unwrap();
    let (_, out, sum) = run_scenario(&rk).unwrap();
    assert!(
        matches!(out.failure, Some(ballast_sim::SimError::Diverged { .. })),
        "{:?}",
        out.failure
    );
    assert!(sum.failure_time_s.unwrap() < 0.05);
    assert!(
        sum.warnings.iter().any(|w| w.contains("implicit")),
        "{:?}",
        sum.warnings
    );
}

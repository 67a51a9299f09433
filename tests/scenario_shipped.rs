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
    assert!(n >= 4, "expected the four shipped scenarios, found {n}");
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

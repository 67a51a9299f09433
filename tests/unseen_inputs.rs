//! Regression tests for scenarios the shipped files do not exercise: a horizon shorter than the
//! run, keys without effect for the chosen kind, closed loops too fast for their control period,
//! targets whose gravity torque exceeds the limits, stiff URDF damping, base→tip chains, and
//! vehicles that are not fully actuated or cannot hover in their rotor band.
use ballast_integration_tests::repo_root;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::run_scenario;
use ballast_sim::SimError;
use std::path::PathBuf;

/// Parses `text` as if it were a file in `scenarios/` (so `../models/...` resolves).
fn scen(text: &str, overrides: &[&str]) -> Result<Scenario, SimError> {
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::parse_str(text, "t.toml", &repo_root().join("scenarios"), &ov)
}

fn err_key<T>(r: Result<T, SimError>) -> (String, String) {
    match r {
        Err(SimError::Scenario { key, reason, .. }) => (key, reason),
        Err(other) => panic!("expected a scenario error, got {other:?}"),
        Ok(_) => panic!("expected a scenario error, got Ok"),
    }
}

/// A scratch directory of this test binary (written files are small).
fn scratch(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("ballast-unseen-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The shipped paper-arm scenario (SDDRE, 5 ms ZOH) with a 3 s horizon in a 5 s run, plus
/// `overrides`.
fn paper_arm(overrides: &[&str]) -> Result<Scenario, SimError> {
    let mut ov: Vec<String> = vec!["controller.horizon=3.0".into(), "sim.duration=5.0".into()];
    ov.extend(overrides.iter().map(|s| s.to_string()));
    Scenario::from_file(&repo_root().join("scenarios/paper-arm.toml"), &ov)
}

#[test]
fn sddre_with_a_horizon_shorter_than_the_run_keeps_regulating() {
    // Default after the horizon: receding (time-to-go = t_f again). The paper arm, t_f = 3 s of a
    // 5 s run, starting 1.3 m from B, must end near it: 1.3 mm measured (the paper's weights are
    // soft, the slowest closed-loop pole is ~2 rad/s), bound 5 mm.
    let (_, out, sum) = run_scenario(&paper_arm(&[]).unwrap()).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert!(
        sum.final_tip_error_mm.unwrap() < 5.0,
        "{:?}",
        sum.final_tip_error_mm
    );
    // `after_horizon = "hold"` keeps K = F after t_f. With a diagonal F that gain has no position
    // feedback and a velocity gain R⁻¹ M⁻¹ F_vv whose pole (~1.7e4 rad/s) the 5 ms hold cannot
    // follow: the run diverges. This is the old default, kept as an explicit option (the key is
    // read, not ignored).
    let (_, out, _) =
        run_scenario(&paper_arm(&["controller.after_horizon=\"hold\""]).unwrap()).unwrap();
    assert!(
        matches!(out.failure, Some(SimError::Diverged { .. })),
        "{:?}",
        out.failure
    );
    let (k, _) = err_key(paper_arm(&["controller.after_horizon=\"forever\""]));
    assert_eq!(k, "controller.after_horizon");
}

#[test]
fn dsdre_with_a_short_horizon_keeps_regulating() {
    // dsdre over 2 s (20 moves of 0.1 s) in a 4 s run: receding by default. From 2.2 rad away
    // the soft paper weights leave 0.0096 rad at 4 s (measured); bound 0.03 rad.
    let s = paper_arm(&[
        "controller.kind=\"dsdre\"",
        "controller.horizon=2.0",
        "controller.steps=20",
        "sim.duration=4.0",
    ])
    .unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert!(
        sum.max_abs_joint_error_rad < 0.03,
        "{:?}",
        sum.final_joint_error_rad
    );
}

#[test]
fn keys_without_effect_for_the_kind_are_reported() {
    // `F`, `horizon` and `route` mean nothing to the infinite-horizon SDRE; `kp` nothing to any
    // Riccati kind; `Q` nothing to computed torque.
    let s = paper_arm(&["controller.kind=\"sdre\"", "controller.kp=5"]).unwrap();
    for k in [
        "controller.F",
        "controller.horizon",
        "controller.kp",
        "controller.steps",
    ] {
        let found = s.warnings.iter().any(|w| w.contains(&format!("`{k}`")));
        assert_eq!(found, k != "controller.steps", "{k}: {:?}", s.warnings);
    }
    let s = paper_arm(&["controller.kind=\"computed-torque\""]).unwrap();
    assert!(s.warnings.iter().any(|w| w.contains("`controller.Q`")));
    // The finite-horizon kind reads all of them: no warning.
    assert!(paper_arm(&[]).unwrap().warnings.is_empty());
    // The warnings reach the run summary (`ballast run` prints them, `--json` carries them).
    let s = paper_arm(&["controller.kind=\"lqr\"", "sim.duration=0.05"]).unwrap();
    let (_, _, sum) = run_scenario(&s).unwrap();
    assert!(sum.warnings.iter().any(|w| w.contains("`controller.F`")));
}

#[test]
fn a_law_too_fast_for_its_control_period_is_reported() {
    // Paper arm, LQR with Q = 1e4 I (positions), R = 1e-4: the fastest closed-loop pole is far
    // above 2 / (10 ms). The held law then chatters or diverges; the summary must say why.
    let s = paper_arm(&[
        "controller.kind=\"lqr\"",
        "controller.Q=[1e4, 1e4, 1e4, 1, 1, 1]",
        "controller.R=1e-4",
        "sim.control_period=0.01",
        "sim.duration=0.5",
    ])
    .unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.pole_hold_product > 2.0, "{}", out.pole_hold_product);
    assert!(
        sum.warnings
            .iter()
            .any(|w| w.contains("spectral radius") && w.contains("control_period")),
        "{:?}",
        sum.warnings
    );
    assert!(sum.sampled_loop_spectral_radius.unwrap() > 1.0);
    // The paper case itself is not flagged: its poles stay below ~94 rad/s until the last
    // tenth of a second, where K(τ → 0) → F raises them to 212 rad/s at τ = 5 ms (1.06 for the
    // 5 ms hold, measured); the pole of K = F at the final instant t = t_f (1.75e4 rad/s, never
    // flown) is not counted.
    let (_, out, sum) = run_scenario(&paper_arm(&["controller.horizon=5.0"]).unwrap()).unwrap();
    assert!(out.pole_hold_product < 2.0, "{}", out.pole_hold_product);
    assert!(sum.fastest_closed_loop_pole.unwrap() < 500.0);
    assert!(
        !sum.warnings.iter().any(|w| w.contains("closed-loop pole")),
        "{:?}",
        sum.warnings
    );
}

#[test]
fn gravity_beyond_the_input_limits_is_reported() {
    // g(q_des) of the paper arm is ~(0, 3.6, 0.7) N m (docs/reproduction.md); limits of 1 N m
    // cannot hold joint 2 at the target.
    let s = paper_arm(&[
        "controller.input_limits=[[-1, 1], [-1, 1], [-1, 1]]",
        "sim.duration=0.05",
    ])
    .unwrap();
    let (_, _, sum) = run_scenario(&s).unwrap();
    assert!(
        sum.warnings
            .iter()
            .any(|w| w.contains("gravity torque at the target") && w.contains("joint2")),
        "{:?}",
        sum.warnings
    );
}

/// A one-link pendulum with a small inertia and a large URDF damping: open-loop pole
/// d / I = 10 / (0.01 · 0.1²) = 1e5 rad/s.
const STIFF_PENDULUM: &str = r#"<robot name="stiff">
  <link name="base"/>
  <link name="bob">
    <inertial><origin xyz="0 0 -0.1"/><mass value="0.01"/>
      <inertia ixx="1e-8" iyy="1e-8" izz="1e-8" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="base"/><child link="bob"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
    <dynamics damping="10"/>
  </joint>
</robot>"#;

#[test]
fn urdf_damping_too_stiff_for_rk4_is_reported() {
    let d = scratch("stiff");
    std::fs::write(d.join("stiff.urdf"), STIFF_PENDULUM).unwrap();
    let text = r#"
[plant]
urdf = "stiff.urdf"
[controller]
kind = "pd-gravity"
kp = 0.01
kd = 0.0
[initial]
q = [0.1]
[target]
q = [0.0]
[sim]
duration = 0.01
step = 0.001
"#;
    // No integrator key: `auto` sees the stiff damping and integrates implicitly, no warning.
    let s = Scenario::parse_str(text, "t.toml", &d, &[]).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert_eq!(sum.integrator, "implicit");
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert!(
        !sum.warnings.iter().any(|w| w.contains("damping")),
        "{:?}",
        sum.warnings
    );
    // RK4 named: the warning.
    let s = Scenario::parse_str(text, "t.toml", &d, &["sim.integrator=\"rk4\"".into()]).unwrap();
    let (_, _, sum) = run_scenario(&s).unwrap();
    let w = sum
        .warnings
        .iter()
        .find(|w| w.contains("damping"))
        .unwrap_or_else(|| panic!("{:?}", sum.warnings));
    // Pole d/I with I = m l² + I_xx = 1e-4 + 1e-8: 9.999e4 rad/s.
    assert!(w.contains("9.9990e4"), "{w}");
    // dopri5 adapts its step: no warning.
    let s = Scenario::parse_str(text, "t.toml", &d, &["sim.integrator=\"dopri5\"".into()]).unwrap();
    let (_, _, sum) = run_scenario(&s).unwrap();
    assert!(!sum.warnings.iter().any(|w| w.contains("damping")));
}

#[test]
fn a_base_to_tip_chain_selects_the_arm_of_a_tree() {
    // Panda with its fingers: the chain panda_link0 -> panda_hand drops the two prismatic finger
    // joints (locked at 0), leaving the seven arm joints.
    let text = r#"
[plant]
urdf = "../models/panda.urdf"
base = "panda_link0"
tip = "panda_hand"
[controller]
kind = "computed-torque"
[initial]
q = [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854]
[target]
q = [0.1, -0.6854, 0.0, -2.2562, 0.0, 1.5708, 0.7854]
[sim]
duration = 0.5
"#;
    let (setup, out, sum) = run_scenario(&scen(text, &[]).unwrap()).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert_eq!(setup.x0.len(), 14);
    assert!(sum.max_abs_joint_error_rad < 1e-2, "{:?}", sum);
    // Errors name the key: an unknown base link, a tip that is not below the base, a base
    // without a tip.
    let (k, r) = err_key(run_scenario(
        &scen(text, &["plant.base=\"nowhere\""]).unwrap(),
    ));
    assert_eq!(k, "plant.base", "{r}");
    let (k, r) = err_key(run_scenario(
        &scen(
            text,
            &["plant.base=\"panda_hand\"", "plant.tip=\"panda_link0\""],
        )
        .unwrap(),
    ));
    assert_eq!(k, "plant.base", "{r}");
    let text_no_tip = text.replace("tip = \"panda_hand\"\n", "");
    let (k, _) = err_key(scen(&text_no_tip, &[]));
    assert_eq!(k, "plant.base");
}

fn vehicle_file(dir: &std::path::Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(repo_root().join("models/hexacopter.toml")).unwrap();
    for (k, v) in edits {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{k} ")))
            .unwrap()
            .to_string();
        text = text.replace(&line, &format!("{k} = {v}"));
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn vehicle_scenario(vehicle: &std::path::Path) -> String {
    format!(
        r#"
[plant]
vehicle = "{}"
rotor_limits_rpm = "vehicle"
[controller]
kind = "dsdre"
Q = [0.1, 0.1, 0.1, 0.01, 0.01, 0.01, 0.2, 0.2, 0.2, 0.001, 0.001, 0.001]
R = 1.0
steps = 10
[initial]
q = [0, 0, 0, 0, 0, 0]
[target]
q = [0.2, 0.1, 0.3, 0.0, 0.0, 0.1]
[sim]
duration = 1.0
"#,
        vehicle.display()
    )
}

#[test]
fn a_vehicle_that_is_not_fully_actuated_is_refused() {
    let d = scratch("vehicles");
    // Untilted hexacopter: rank 4 (docs/multirotor.md). Four tilted rotors: rank <= 4.
    for (name, edits) in [
        ("flat.toml", vec![("alpha", "0.0"), ("beta", "0.0")]),
        ("quad.toml", vec![("rotor_count", "4")]),
    ] {
        let v = vehicle_file(&d, name, &edits);
        let (k, r) = err_key(run_scenario(
            &Scenario::parse_str(&vehicle_scenario(&v), "t.toml", &d, &[]).unwrap(),
        ));
        assert_eq!(k, "plant.vehicle", "{name}: {r}");
        assert!(
            r.contains("not fully actuated") && r.contains("rank 4"),
            "{r}"
        );
    }
    // Computed torque needs M(q), h(q, q̇): refused at setup on a vehicle, naming the kind.
    let v = repo_root().join("models/hexacopter.toml");
    let s = Scenario::parse_str(
        &vehicle_scenario(&v),
        "t.toml",
        &d,
        &["controller.kind=\"computed-torque\"".into()],
    )
    .unwrap();
    let (k, r) = err_key(run_scenario(&s));
    assert_eq!(k, "controller.kind", "{r}");
    // Eight tilted rotors are fully actuated (pseudo-inverse allocation) and fly.
    let v = vehicle_file(&d, "octo.toml", &[("rotor_count", "8")]);
    let s = Scenario::parse_str(
        &vehicle_scenario(&v),
        "t.toml",
        &d,
        &["plant.rotor_limits_rpm=\"none\"".into()],
    )
    .unwrap();
    let (_, out, _) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
}

#[test]
fn a_vehicle_that_cannot_hover_in_its_band_is_reported() {
    let d = scratch("heavy");
    // 3 kg on the paper's rotors: hover needs ~4474 rpm, far above the band's 2970 rpm.
    let v = vehicle_file(&d, "heavy.toml", &[("mass", "3.0")]);
    let s = Scenario::parse_str(&vehicle_scenario(&v), "t.toml", &d, &[]).unwrap();
    let (_, _, sum) = run_scenario(&s).unwrap();
    assert!(
        sum.warnings
            .iter()
            .any(|w| w.contains("hover at the initial attitude") && w.contains("4473")),
        "{:?}",
        sum.warnings
    );
    // The paper's vehicle in its own band [2700.8, 2970] rpm cannot hold the paper's target
    // attitude (0.1, 0.05, -0.05) rad: it needs 2318 to 3226 rpm (docs/multirotor.md works this
    // out by hand); the warning names those speeds.
    let paper = repo_root().join("scenarios/paper-hexacopter.toml");
    let s = Scenario::from_file(
        &paper,
        &[
            "plant.rotor_limits_rpm=\"vehicle\"".into(),
            "sim.duration=0.5".into(),
        ],
    )
    .unwrap();
    let (_, _, sum) = run_scenario(&s).unwrap();
    let w = sum
        .warnings
        .iter()
        .find(|w| w.contains("hover at the target attitude"))
        .unwrap_or_else(|| panic!("{:?}", sum.warnings));
    assert!(w.contains("2318.0 rpm") && w.contains("3226.1 rpm"), "{w}");
    // A target at the ZYX gimbal lock is refused, naming the pitch entry.
    let (k, r) = err_key(run_scenario(
        &Scenario::from_file(
            &paper,
            &["target.q=[0, 0, 1, 0, 1.5707963267948966, 0]".into()],
        )
        .unwrap(),
    ));
    assert_eq!(k, "target.q[4]", "{r}");
    // The paper's own vehicle hovers level inside its band (2829 rpm in [2700.8, 2970]) and the
    // small target attitude of this scenario is within it too: no warning.
    let v = repo_root().join("models/hexacopter.toml");
    let s = Scenario::parse_str(&vehicle_scenario(&v), "t.toml", &d, &[]).unwrap();
    let (_, _, sum) = run_scenario(&s).unwrap();
    assert!(
        !sum.warnings.iter().any(|w| w.contains("hover")),
        "{:?}",
        sum.warnings
    );
}

#[test]
fn controller_config_errors_name_the_scenario_key() {
    // Refusals from the controller constructors carry the field; the scenario error names the
    // key a user edits, not just `controller`.
    for (ov, key) in [
        (
            vec!["controller.Q=[1, 1, -1, 0.5, 0.5, 0.5]"],
            "controller.Q",
        ),
        (vec!["controller.R=[0.1, 0.0, 0.1]"], "controller.R"),
        (vec!["controller.F=[1, 1, 1, 1, 1, -1]"], "controller.F"),
        (
            vec!["controller.kind=\"dsdre\"", "controller.sample_time=0.7"],
            "controller.sample_time",
        ),
        (
            vec!["controller.kind=\"pd-gravity\"", "controller.kp=-5"],
            "controller.kp/kd",
        ),
    ] {
        let (k, r) = err_key(run_scenario(&paper_arm(&ov).unwrap()));
        assert_eq!(k, key, "{ov:?}: {r}");
    }
}

#[test]
fn mimic_joints_can_be_coupled() {
    // models/panda.urdf: panda_finger_joint2 mimics panda_finger_joint1. Independent (default):
    // 9 coordinates; `plant.enforce_mimic = true`: 8, the second finger follows the first.
    let text = r#"
[plant]
urdf = "../models/panda.urdf"
tip = "panda_hand"
enforce_mimic = true
[controller]
kind = "computed-torque"
[initial]
q = [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854, 0.01]
[target]
q = [0.1, -0.6854, 0.0, -2.2562, 0.0, 1.5708, 0.7854, 0.02]
[sim]
duration = 0.5
"#;
    let (setup, out, sum) = run_scenario(&scen(text, &[]).unwrap()).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert_eq!(setup.x0.len(), 16);
    assert!(sum.max_abs_joint_error_rad < 1e-2, "{:?}", sum);
    let (k, r) = err_key(run_scenario(
        &scen(text, &["plant.enforce_mimic=false"]).unwrap(),
    ));
    assert_eq!(k, "initial.q", "{r}");
    assert!(r.contains("expected 9 values"), "{r}");
    // An arm-only key on a vehicle is an error naming it.
    let v = vehicle_scenario(&repo_root().join("models/hexacopter.toml")).replace(
        "rotor_limits_rpm = \"vehicle\"",
        "rotor_limits_rpm = \"vehicle\"\nenforce_mimic = true",
    );
    let (k, _) = err_key(scen(&v, &[]));
    assert_eq!(k, "plant.enforce_mimic");
}

#[test]
fn a_run_saturated_most_of_the_time_is_reported() {
    // Paper arm with ±1 N m on every joint: gravity alone (~3.6 N m on joint 2) keeps joint 2 at
    // its bound at every step.
    let s = paper_arm(&[
        "controller.input_limits=[[-1, 1], [-1, 1], [-1, 1]]",
        "sim.duration=0.5",
    ])
    .unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(2 * out.saturated_steps > out.control_steps);
    assert!(
        sum.warnings
            .iter()
            .any(|w| w.contains("inputs at their limits in")),
        "{:?}",
        sum.warnings
    );
    // The unsaturated paper case is not flagged.
    let (_, _, sum) = run_scenario(&paper_arm(&["sim.duration=0.5"]).unwrap()).unwrap();
    assert!(!sum
        .warnings
        .iter()
        .any(|w| w.contains("inputs at their limits")));
}

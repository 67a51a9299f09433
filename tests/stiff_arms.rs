//! Issue 10 acceptance: published arms with their URDF damping (tests/data/stiff-arms/
//! cases.json: xArm7 and Unitree Z1 with its gripper, both stiff at 1 ms — open-loop damping
//! poles 1.5e4 and 3.4e3 rad/s —, the Talos left arm, and the Panda with `damping = "none"`),
//! no `sim.integrator` key, step = control period = 1 ms, no input limits, SDRE + GC,
//! Q = diag(10 I, 0.01 I), R = I, 10 s:
//! - no divergence, and `auto` picks the implicit integrator exactly where RK4 cannot go;
//! - `max_abs_joint_error_rad` agrees with a stiff-accurate reference within 2 % (or 1e-6 rad
//!   where the error is below 5e-5 rad). The reference here is Dormand–Prince 5(4) at
//!   rtol 1e-10, atol 1e-12 over each hold interval (the "dopri5 at tight tolerance";
//!   its local error control follows the stiff mode with steps ≈ 2e-4 s). The independent
//!   Pinocchio + scipy Radau reference `tests/data/stiff-arms/generate.py` is committed but
//!   was too slow (~0.3 s per hold interval) to complete in the session that wrote this test;
//! - without gravity compensation the run misses by more than 0.5 rad.
use ballast_integration_tests::repo_root;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{run_scenario, RunSummary};
use serde_json::Value;

fn scenario(c: &Value, cfg: &Value, extra: &[String]) -> RunSummary {
    let v = |k: &str| serde_json::to_string(&c[k]).unwrap();
    let nv = c["q0"].as_array().unwrap().len();
    let q: Vec<String> = (0..2 * nv)
        .map(|i| {
            let w = if i < nv {
                &cfg["q_weight"]
            } else {
                &cfg["qd_weight"]
            };
            w.to_string()
        })
        .collect();
    let lock: Vec<String> = c["lock"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, x)| format!("{k} = {x}"))
        .collect();
    let text = format!(
        "name = {name}\n[plant]\nurdf = {urdf}\nlock = {{ {lock} }}\ndamping = {damping}\n\
         [controller]\nkind = \"sdre\"\nQ = [{q}]\nR = {r}\ninput_limits = \"none\"\n\
         [initial]\nq = {q0}\n[target]\nq = {qd}\n[sim]\nduration = {t}\nstep = {h}\n\
         control_period = {h}\n",
        name = v("name"),
        urdf = v("urdf"),
        lock = lock.join(", "),
        damping = v("damping"),
        q = q.join(", "),
        r = cfg["r_weight"],
        q0 = v("q0"),
        qd = v("q_des"),
        t = cfg["duration"],
        h = cfg["step"],
    );
    let s = Scenario::parse_str(&text, "case.toml", &repo_root(), extra).unwrap();
    let (_, out, sum) = run_scenario(&s).unwrap();
    assert!(out.failure.is_none(), "{}: {:?}", c["name"], out.failure);
    sum
}

#[test]
fn damped_arms_run_at_the_default_step_and_match_a_stiff_accurate_reference() {
    let cfg: Value = serde_json::from_str(
        &std::fs::read_to_string(repo_root().join("tests/data/stiff-arms/cases.json")).unwrap(),
    )
    .unwrap();
    let cases = cfg["cases"].as_array().unwrap();
    assert!(cases.len() >= 4);
    let mut stiff = 0;
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let ours = scenario(c, &cfg, &[]);
        let reference = scenario(
            c,
            &cfg,
            &[
                "sim.integrator=\"dopri5\"".into(),
                "sim.rtol=1e-10".into(),
                "sim.atol=1e-12".into(),
            ],
        );
        let (a, b) = (
            ours.max_abs_joint_error_rad,
            reference.max_abs_joint_error_rad,
        );
        let ok = if b < 5e-5 {
            (a - b).abs() <= 1e-6
        } else {
            (a - b).abs() <= 0.02 * b
        };
        assert!(ok, "{name}: max |e| {a:e} rad vs reference {b:e} rad");
        // Warnings that are true: the held loop is stable (the 1.5e4 rad/s damping mode is
        // passive), so nothing is reported.
        let rho = ours.sampled_loop_spectral_radius.unwrap();
        assert!(rho < 1.0, "{name}: sampled radius {rho}");
        assert!(ours.warnings.is_empty(), "{name}: {:?}", ours.warnings);
        if ours.integrator == "implicit" {
            stiff += 1;
        }
        let no_gc = scenario(c, &cfg, &["controller.gravity_compensation=false".into()]);
        assert!(
            no_gc.max_abs_joint_error_rad > 0.5,
            "{name}: without GC max |e| = {} rad",
            no_gc.max_abs_joint_error_rad
        );
        eprintln!(
            "{name}: {} max |e| {a:.6e} rad (reference {b:.6e}), without GC {:.3} rad, wall {:.2} s",
            ours.integrator, no_gc.max_abs_joint_error_rad, ours.wall_s
        );
    }
    assert!(
        stiff >= 2,
        "xArm7 and Z1 with gripper need the implicit integrator"
    );
}

/// The hold warning fires on a loop that really chatters: the Unitree Z1 under SDRE with
/// Q = 100·I, R = 0.1·I has a 4.4e3 rad/s law; held for 1 ms (URDF effort limits) the sampled
/// loop has spectral radius > 1 and the run chatters between the bounds, far from the target.
/// With the shipped z1-tip weights (Q = diag(100 I, 0.1 I), R = I) at a 0.5 ms hold the loop
/// is stable (ρ = 0.9986), converges (4e-4 rad after 2 s) and is silent.
#[test]
fn the_hold_warning_fires_on_a_chattering_held_loop_only() {
    let text = |h: f64, q: &str, r: f64| {
        format!(
            "[plant]\nurdf = \"models/z1.urdf\"\nlock = {{ jointGripper = 0.0 }}\n\
             [controller]\nkind = \"sdre\"\nQ = {q}\nR = {r}\ninput_limits = \"urdf\"\n\
             [initial]\nq = [0.0, 1.2, -1.2, 0.0, 0.0, 0.0]\n[target]\nq = [0.3, 1.5, -1.0, 0.2, 0.1, 0.0]\n\
             [sim]\nduration = 2.0\nstep = {h}\ncontrol_period = {h}\n"
        )
    };
    let run = |h: f64, q: &str, r: f64| {
        let s = Scenario::parse_str(&text(h, q, r), "z1.toml", &repo_root(), &[]).unwrap();
        run_scenario(&s).unwrap()
    };
    let (_, out, sum) = run(1e-3, "100.0", 0.1);
    let chatters = out.failure.is_some()
        || (sum.max_abs_joint_error_rad > 1e-2 && 4 * sum.saturated_steps > sum.control_steps);
    assert!(chatters, "expected the 1 ms hold to chatter: {sum:?}");
    assert!(sum.sampled_loop_spectral_radius.unwrap() > 1.0);
    let n = sum
        .warnings
        .iter()
        .filter(|w| w.contains("spectral radius"))
        .count();
    assert_eq!(n, 1, "{:?}", sum.warnings);
    let (_, out, sum) = run(
        5e-4,
        "[100, 100, 100, 100, 100, 100, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]",
        1.0,
    );
    assert!(out.failure.is_none(), "{:?}", out.failure);
    assert!(sum.max_abs_joint_error_rad < 1e-2, "{sum:?}");
    assert!(sum.sampled_loop_spectral_radius.unwrap() < 1.0);
    assert!(
        !sum.warnings
            .iter()
            .any(|w| w.contains("spectral radius") || w.contains("pole")),
        "{:?}",
        sum.warnings
    );
}

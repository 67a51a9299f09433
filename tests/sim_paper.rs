//! The paper's two simulations (Section 5) through `ballast_sim::paper`, asserting the acceptance
//! properties of issue 6. Settings are the shipped scenarios' (they are fast in release).
use ballast_integration_tests::repo_root;
use ballast_sim::paper::{run_arm, run_hexa, run_hexa_unrotated};

#[test]
fn arm_reaches_target_with_gravity_compensation() {
    let r = run_arm(&repo_root(), true, &[]).result;
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let ee = r.ee_error_mm.unwrap();
    // Acceptance: <= 0.005 mm (paper 0.0015 mm).
    assert!(ee <= 0.005, "ee_error_mm {ee}");
    // The printed targets are rounded to 1e-4 rad: the tip of x_des is ~0.035 mm from B.
    let to_b = r.ee_error_to_point_mm.unwrap();
    assert!(to_b > 0.01 && to_b < 0.1, "to point B {to_b} mm");
    let tau = r.final_torque.unwrap();
    let g = r.gravity_at_target.unwrap();
    // First joint carries no gravity (vertical axis): steady torque within 1e-3 N m of 0; the
    // other two within 1e-3 N m of g(q_des).
    assert!(tau[0].abs() < 1e-3, "tau1 {}", tau[0]);
    assert!(g[0].abs() < 1e-9, "g1 {}", g[0]);
    for i in 1..3 {
        assert!(
            (tau[i] - g[i]).abs() < 1e-3,
            "tau{} {} vs g {}",
            i + 1,
            tau[i],
            g[i]
        );
        assert!(g[i].abs() > 1.0, "g(q_des) must be non-trivial");
    }
}

#[test]
fn arm_without_gravity_compensation_misses_by_more_than_100_mm() {
    let r = run_arm(&repo_root(), false, &[]).result;
    let ee = r.ee_error_mm.expect("run completes");
    assert!(ee > 100.0, "ee_error_mm {ee}");
}

#[test]
fn arm_result_is_converged_in_the_step() {
    // Halving the integration step (and the control period with it) changes ee_error_mm by
    // less than 10 %.
    let a = run_arm(&repo_root(), true, &[]).result.ee_error_mm.unwrap();
    let b = run_arm(
        &repo_root(),
        true,
        &["sim.step=0.0005".into(), "sim.control_period=0.0025".into()],
    )
    .result
    .ee_error_mm
    .unwrap();
    assert!(((a - b) / b).abs() < 0.1, "{a} vs {b}");
}

#[test]
fn hexacopter_reaches_target_with_gravity_compensation() {
    let r = run_hexa(&repo_root(), true, &[]).result;
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let e = r.position_error_mm.unwrap();
    assert!(e <= 30.0, "position_error_mm {e} (paper 24)");
    let hover = r.hover_rpm.unwrap();
    // m g = 6 k w^2 cos(a) cos(b): w = sqrt(11.772 / (6 * 2.98e-5 * 0.75)) = 296.29 rad/s
    // = 2829.3 rpm; the paper says ~2830.
    assert!((hover - 2830.0).abs() < 15.0, "hover {hover}");
    assert_eq!(
        r.control_steps,
        Some(49),
        "48 moves of Ts = 10/48 s plus the hold at t_f"
    );
    let f = r.final_rotor_rpm.unwrap();
    assert_eq!(f.len(), 6);
    // The target attitude needs unequal speeds ("not similar because of the desired pose").
    let spread =
        f.iter().cloned().fold(f64::MIN, f64::max) - f.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 100.0, "{f:?}");
    assert!(r.negative_omega_sq_time_s.is_none());
}

#[test]
fn hexacopter_without_gravity_compensation_reports_negative_omega_sq_and_falls() {
    let r = run_hexa(&repo_root(), false, &[]).result;
    let t = r
        .negative_omega_sq_time_s
        .expect("negative omega^2 is reported");
    assert!((0.0..10.0).contains(&t));
    assert!(!r.negative_omega_sq_rotors.is_empty());
    let fail = r.failure.expect("failure string");
    assert!(fail.contains("negative omega^2"), "{fail}");
    // What follows: the vehicle falls far below the start instead of rising to z = 0.8 m.
    assert!(r.final_z_m.unwrap() < -1.0, "z {:?}", r.final_z_m);
    assert_eq!(
        r.final_time_s,
        Some(10.0),
        "the run goes on to t_f (no crash)"
    );
}

#[test]
fn hexacopter_with_the_paper_band_saturates_and_cannot_hold_the_pose() {
    let r = run_hexa(
        &repo_root(),
        true,
        &["plant.rotor_limits_rpm=\"vehicle\"".into()],
    )
    .result;
    // Commanded speeds stay inside the clipping band, and most steps saturate.
    assert!(r.rotor_rpm_min.unwrap() >= 2700.0 && r.rotor_rpm_max.unwrap() <= 2970.0 + 1e-6);
    assert!(r.saturated_steps.unwrap() > 40);
    assert!(r.position_error_mm.unwrap() > 1000.0);
}

/// Issue 11: the paper's own simulation as Fig. 12 reads it. The hover/SDC model is flown by the
/// commanded wrench and the rotor speeds come from eq. 43 with the world force unrotated: they
/// stay inside the paper's band [2700, 2970] rpm and settle at the level-hover speed
/// ω² = m g / (6 k cos α cos β) (2829.3 rpm, the paper's "≈ 2830"), whatever the tilt.
#[test]
fn hexacopter_as_the_paper_simulated_it_stays_in_the_paper_band() {
    let r = run_hexa_unrotated(&repo_root(), &[]).result;
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let e = r.position_error_mm.unwrap();
    assert!(e <= 30.0, "position_error_mm {e} (paper 24)");
    let (lo, hi) = (r.rotor_rpm_min.unwrap(), r.rotor_rpm_max.unwrap());
    assert!(lo >= 2700.0 && hi <= 2970.0, "[{lo}, {hi}] rpm");
    assert_eq!(r.saturated_steps, Some(0));
    // Table 1: m = 1.2 kg, k = 2.98e-5, alpha = beta = 30 deg, g = 9.81.
    let level =
        (1.2 * 9.81 / (6.0 * 2.98e-5 * 0.75f64)).sqrt() * 60.0 / (2.0 * std::f64::consts::PI);
    // At t_f the vehicle is at rest at x_des (attitude error < 1e-9 rad) holding its weight: the
    // command is the weight plus a small regulator term, so the speeds sit within 5 rpm of the
    // level speed (measured: 2826.4..2831.1).
    for w in r.final_rotor_rpm.unwrap() {
        assert!((w - level).abs() < 5.0, "{w} vs {level}");
    }
    // The same plant with the physical (body-force) reading reports the spread the tilted
    // pose needs: the band comes from the mixer input, not from the plant.
    let b = run_hexa_unrotated(&repo_root(), &["plant.mixer_force=\"body\"".into()]).result;
    assert!(b.rotor_rpm_min.unwrap() < 2400.0 && b.rotor_rpm_max.unwrap() > 3150.0);
    assert_eq!(
        b.position_error_mm, r.position_error_mm,
        "the plant ignores the mixer"
    );
}

//! The paper's 3-DoF arm (Section 5.1), `models/paper_arm.urdf`: forward kinematics at the
//! printed start and goal, the triangle-inequality warnings of the printed inertias, the
//! consistent variant, damping, gravity at the goal, and inverse kinematics.
use ballast_dynamics::*;
use nalgebra::Vector3;

fn model_path(f: &str) -> std::path::PathBuf {
    ballast_testkit::models_dir().join(f)
}

fn tip(m: &Model, q: &[f64]) -> Vector3<f64> {
    let mut d = Data::new(m);
    frame_placement(m, &mut d, q, m.frame("tip").unwrap())
        .unwrap()
        .translation
}

/// Closed form of the lead's check: r = a2 cos q2 + a3 cos(q2 + q3),
/// tip = (r cos q1, r sin q1, d1 - a2 sin q2 - a3 sin(q2 + q3)).
fn closed_form(q: &[f64]) -> Vector3<f64> {
    let r = 0.5 * q[1].cos() + 0.4 * (q[1] + q[2]).cos();
    Vector3::new(
        r * q[0].cos(),
        r * q[0].sin(),
        0.6 - 0.5 * q[1].sin() - 0.4 * (q[1] + q[2]).sin(),
    )
}

#[test]
#[allow(clippy::approx_constant)] // -1.5708 is the paper's printed joint value, not pi/2
fn printed_points_within_one_millimetre() {
    for file in ["paper_arm.urdf", "paper_arm_consistent.urdf"] {
        let m = Model::from_urdf_file(model_path(file), &LoadOptions::default())
            .unwrap()
            .model;
        assert_eq!(m.nv(), 3);
        // B = x(tf) and A = x(0) of the paper; joint targets printed to 4 decimals, so 1 mm
        for (q, p) in [
            ([0.6747, -0.9529, 0.4510], Vector3::new(0.5, 0.4, 1.2)),
            ([-1.5708, 0.2419, 2.1235], Vector3::new(0.0, -0.2, 0.2)),
        ] {
            let t = tip(&m, &q);
            assert!((t - p).norm() < 1e-3, "{file}: tip {t:?} vs {p:?}");
            // the frame named `payload` is the same point
            let mut d = Data::new(&m);
            let tp = frame_placement(&m, &mut d, &q, m.frame("payload").unwrap())
                .unwrap()
                .translation;
            assert!((tp - t).norm() < 1e-15);
        }
        // and the closed form everywhere (round-off level)
        for q in [[0.1, 0.2, 0.3], [-2.0, 1.0, -0.5], [3.0, -2.5, 2.2]] {
            assert!((tip(&m, &q) - closed_form(&q)).norm() < 1e-14);
        }
        assert_eq!(m.default_tip_frame().unwrap(), m.frame("tip").unwrap());
    }
}

#[test]
fn printed_inertias_warn_strict_errors_consistent_is_clean() {
    let l = Model::from_urdf_file(model_path("paper_arm.urdf"), &LoadOptions::default()).unwrap();
    let tri: Vec<_> = l
        .warnings
        .iter()
        .filter(|w| matches!(w, Warning::TriangleInequality { .. }))
        .collect();
    assert_eq!(tri.len(), 3, "{:?}", l.warnings);
    let strict = LoadOptions {
        strict: true,
        ..Default::default()
    };
    let e = Model::from_urdf_file(model_path("paper_arm.urdf"), &strict).unwrap_err();
    assert_eq!(e.variant_name(), "TriangleInequality");
    assert!(e.to_string().contains("link1"), "{e}");
    let c = Model::from_urdf_file(model_path("paper_arm_consistent.urdf"), &strict).unwrap();
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    assert_eq!(l.model.damping().as_slice(), &[0.05, 0.05, 0.05]);
    assert!((l.model.moving_mass() - 6.25).abs() < 1e-12);
}

#[test]
fn gravity_at_goal_and_hand_computed_terms() {
    let m = Model::from_urdf_file(model_path("paper_arm.urdf"), &LoadOptions::default())
        .unwrap()
        .model;
    let mut d = Data::new(&m);
    let q = [0.6747, -0.9529, 0.4510];
    let g = gravity(&m, &mut d, &q).unwrap().clone();
    // joint 1 is vertical: no gravity torque
    assert!(g[0].abs() < 1e-12);
    // joint 3 holds link 3 (CoM at a3/2) and the payload (at a3):
    // g3 = -9.81 (m3 a3/2 + mp a3) cos(q2 + q3)   (positive q turns the arm down)
    let c23 = (q[1] + q[2]).cos();
    let c2 = q[1].cos();
    let g3 = -9.81 * (2.0 * 0.2 + 0.25 * 0.4) * c23;
    let g2 = -9.81 * (2.0 * 0.25 * c2 + (2.0 + 0.25) * 0.5 * c2) + g3;
    assert!((g[2] - g3).abs() < 1e-12, "{} vs {g3}", g[2]);
    assert!((g[1] - g2).abs() < 1e-12, "{} vs {g2}", g[1]);
    // M_33 about the elbow axis (URDF y): link 3 Iyy 6.25e-4 + m3 (a3/2)^2 + mp a3^2
    let mm = crba(&m, &mut d, &q).unwrap();
    let m33 = 6.25e-4 + 2.0 * 0.04 + 0.25 * 0.16;
    assert!((mm[(2, 2)] - m33).abs() < 1e-12);
}

#[test]
fn inverse_kinematics_reaches_the_goal_and_reports_unreachable() {
    let m = Model::from_urdf_file(model_path("paper_arm.urdf"), &LoadOptions::default())
        .unwrap()
        .model;
    let mut d = Data::new(&m);
    let f = m.frame("tip").unwrap();
    let target = Vector3::new(0.5, 0.4, 1.2);
    let q = inverse_kinematics(
        &m,
        &mut d,
        f,
        &target,
        &[0.5, -0.8, 0.5],
        &IkOptions::default(),
    )
    .unwrap();
    assert!((tip(&m, q.as_slice()) - target).norm() < 1e-9);
    // reach is a2 + a3 = 0.9 m from the shoulder at (0, 0, 0.6)
    let far = Vector3::new(2.0, 0.0, 0.6);
    let e = inverse_kinematics(&m, &mut d, f, &far, &[0.0, 0.0, 0.0], &IkOptions::default())
        .unwrap_err();
    assert_eq!(e.variant_name(), "Unreachable");
    assert!(e.to_string().contains("'tip'"));
}

//! The warm-started SDRE agrees with a cold CARE on every step of whole closed-loop runs, and the
//! warm path is taken (issue 13): the Panda of `scenarios/panda.toml`, the UR10 and the xArm7 at
//! Q = diag(10 I, 0.01 I), R = I (multi-scale closed loops), and the paper arm with its Section 5.1
//! weights, and a synthetic 20-joint chain (n = 40, the same multi-scale weights, over its
//! fast first 0.4 s, where the start residual of a warm solve reaches 1e-1 relative and the
//! line-searched Newton steps and non-stabilizing starts of the warm path are exercised), each
//! under a zero-order hold with RK4.
//!
//! Tolerance: 1e-10 relative in X (Frobenius). Both solves reach a relative residual at the
//! rounding level (≤ 1e-12, the warm path refuses more); the forward error is that times the
//! conditioning of the CARE, which on these well-posed arms leaves agreement at 1e-13 – 1e-15
//! (printed), so 1e-10 has a wide margin yet fails on any real divergence (a warm iterate stopped
//! early, or a different solution). Warm share: at least 95 % of the steps (the acceptance of
//! issue 13); the first step is always cold. Each arm also without the pole diagnostic
//! (`compute_poles = false`), where the warm solve keeps its anchor Schur form across steps and
//! certifies stability by a Lyapunov function only.

// joint values copied from the scenario files (4 decimals), not the π constants
#![allow(clippy::approx_constant)]

use ballast_control::arm::ArmPlant;
use ballast_control::{Controller, Plant, Sdre, SdreConfig};
use ballast_dynamics::{LoadOptions, Model};
use ballast_riccati::Care;
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;
use std::sync::Arc;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

mod common;

struct Case {
    name: &'static str,
    /// a URDF file, or (`None`) the synthetic chain of `common::chain_urdf` with `q0.len()` joints
    urdf: Option<PathBuf>,
    lock: Vec<(String, f64)>,
    q_weights: Vec<f64>,
    r_weights: Vec<f64>,
    q0: Vec<f64>,
    q_des: Vec<f64>,
    hold: f64,
    /// RK4 step within the hold (the xArm7's URDF damping on light links makes its open loop
    /// stiff: its scenario uses dopri5; RK4 needs 0.1 ms there).
    rk4_step: f64,
    duration: f64,
    /// `CommonOptions::compute_poles` (off: the anchor is kept across steps)
    poles: bool,
}

fn run(case: &Case) {
    let opts = LoadOptions {
        lock: case.lock.clone(),
        ..Default::default()
    };
    let mut plant = match &case.urdf {
        Some(path) => ArmPlant::from_urdf_file(path, &opts).expect(case.name),
        None => {
            let xml = common::chain_urdf(case.q0.len());
            let loaded = Model::from_urdf_str(&xml, &opts).expect(case.name);
            ArmPlant::new(Arc::new(loaded.model)).expect(case.name)
        }
    };
    let (n, m) = (plant.state_dim(), plant.input_dim());
    let nq = n / 2;
    let q = DMatrix::from_diagonal(&DVector::from_vec(case.q_weights.clone()));
    let r = DMatrix::from_diagonal(&DVector::from_vec(case.r_weights.clone()));
    let mut x_des = DVector::zeros(n);
    x_des.rows_mut(0, nq).copy_from_slice(&case.q_des);
    let mut cfg = SdreConfig::new(q.clone(), r.clone(), x_des);
    cfg.common.compute_poles = case.poles;
    let mut ctrl = Sdre::new(cfg, &mut plant).unwrap();
    let mut cold = Care::new(n, m);
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
    let mut x = DVector::zeros(n);
    x.rows_mut(0, nq).copy_from_slice(&case.q0);
    let mut u = DVector::zeros(m);
    let (mut k1, mut k2, mut k3, mut k4, mut xs) = (
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
    );
    let steps = (case.duration / case.hold).round() as usize;
    let sub = ((case.hold / case.rk4_step).round() as usize).max(1);
    let h = case.hold / sub as f64;
    let (mut worst, mut warm) = (0.0f64, 0usize);
    for k in 0..=steps {
        let t = k as f64 * case.hold;
        let d = ctrl.control(t, &x, &mut plant, &mut u).expect(case.name);
        assert!(!d.held_gain, "{}: held gain at t = {t}", case.name);
        if d.riccati_warm == Some(true) {
            warm += 1;
        }
        let xw = d.gain.clone();
        plant.sdc(&x, &mut a, &mut b).unwrap();
        let xc = &cold.solve(&a, &b, &q, &r, None).expect(case.name).x;
        let rel = (&xw - xc).norm() / xc.norm();
        assert!(
            rel <= 1e-10,
            "{}: warm and cold X differ by {rel:e} at step {k} (t = {t})",
            case.name
        );
        worst = worst.max(rel);
        if k == steps {
            break;
        }
        for _ in 0..sub {
            plant.dynamics(&x, &u, &mut k1).unwrap();
            xs.copy_from(&x);
            xs.axpy(0.5 * h, &k1, 1.0);
            plant.dynamics(&xs, &u, &mut k2).unwrap();
            xs.copy_from(&x);
            xs.axpy(0.5 * h, &k2, 1.0);
            plant.dynamics(&xs, &u, &mut k3).unwrap();
            xs.copy_from(&x);
            xs.axpy(h, &k3, 1.0);
            plant.dynamics(&xs, &u, &mut k4).unwrap();
            x.axpy(h / 6.0, &k1, 1.0);
            x.axpy(h / 3.0, &k2, 1.0);
            x.axpy(h / 3.0, &k3, 1.0);
            x.axpy(h / 6.0, &k4, 1.0);
        }
        assert!(x.iter().all(|v| v.is_finite()), "{}: diverged", case.name);
    }
    let total = steps + 1;
    println!(
        "{} (poles {}): {total} steps, warm {warm}, worst warm/cold difference {worst:.2e}",
        case.name, case.poles
    );
    assert_eq!(ctrl.riccati_warm_steps, warm, "{}", case.name);
    assert_eq!(ctrl.riccati_cold_steps, total - warm, "{}", case.name);
    assert!(
        20 * (total - warm) <= total,
        "{}: warm path taken on {warm} of {total} steps only",
        case.name
    );
}

fn multi_scale(k: usize) -> (Vec<f64>, Vec<f64>) {
    let mut q = vec![10.0; k];
    q.extend(vec![0.01; k]);
    (q, vec![1.0; k])
}

#[test]
fn panda_scenario_warm_matches_cold() {
    let mut qw = vec![100.0; 7];
    qw.extend(vec![1.0; 7]);
    for poles in [true, false] {
        run(&Case {
            name: "panda",
            urdf: Some(root().join("models/panda.urdf")),
            lock: vec![
                ("panda_finger_joint1".into(), 0.0),
                ("panda_finger_joint2".into(), 0.0),
            ],
            q_weights: qw.clone(),
            r_weights: vec![0.1; 7],
            q0: vec![0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854],
            q_des: vec![0.5, -0.4854, -0.4, -1.8562, 0.3, 1.1708, 1.2854],
            hold: 1e-3,
            rk4_step: 1e-3,
            duration: 5.0,
            poles,
        });
    }
}

#[test]
fn ur10_multi_scale_warm_matches_cold() {
    let (q_weights, r_weights) = multi_scale(6);
    for poles in [true, false] {
        run(&Case {
            name: "ur10",
            urdf: Some(root().join("tests/data/dynamics-extra/ur10_robot.urdf")),
            lock: vec![],
            q_weights: q_weights.clone(),
            r_weights: r_weights.clone(),
            q0: vec![0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0],
            q_des: vec![0.6, -1.2, 1.2, -1.2, -1.0, 0.5],
            hold: 1e-3,
            rk4_step: 1e-3,
            duration: 5.0,
            poles,
        });
    }
}

#[test]
fn xarm7_multi_scale_warm_matches_cold() {
    let (q_weights, r_weights) = multi_scale(7);
    for poles in [true, false] {
        run(&Case {
            name: "xarm7",
            urdf: Some(root().join("tests/data/dynamics-extra/xarm7.urdf")),
            lock: vec![],
            q_weights: q_weights.clone(),
            r_weights: r_weights.clone(),
            q0: vec![0.0, 0.0, 0.0, 0.5, 0.0, 0.5, 0.0],
            q_des: vec![0.5, -0.3, 0.4, 0.9, -0.3, 0.8, 0.5],
            hold: 1e-3,
            rk4_step: 1e-4,
            duration: 5.0,
            poles,
        });
    }
}

#[test]
fn paper_arm_warm_matches_cold() {
    for poles in [true, false] {
        run(&Case {
            name: "paper arm",
            urdf: Some(root().join("models/paper_arm.urdf")),
            lock: vec![],
            q_weights: vec![1.0, 1.0, 1.0, 0.5, 0.5, 0.5],
            r_weights: vec![0.1; 3],
            q0: vec![-1.5708, 0.2419, 2.1235],
            q_des: vec![0.6747, -0.9529, 0.4510],
            hold: 5e-3,
            rk4_step: 1e-3,
            duration: 10.0,
            poles,
        });
    }
}

#[test]
fn chain20_multi_scale_warm_matches_cold() {
    let (q_weights, r_weights) = multi_scale(20);
    for poles in [true, false] {
        run(&Case {
            name: "chain20",
            urdf: None,
            lock: vec![],
            q_weights: q_weights.clone(),
            r_weights: r_weights.clone(),
            q0: (0..20).map(|i| 0.2 * (0.7 * i as f64).cos()).collect(),
            q_des: (0..20).map(|i| 0.3 * (1.3 * i as f64).sin()).collect(),
            hold: 1e-3,
            rk4_step: 1e-3,
            duration: 0.4,
            poles,
        });
    }
}

//! The finite-horizon SDDRE with its closed form warm-started (issue 13 item 3) agrees with the
//! cold closed form on every control update of whole closed-loop runs, and the warm path is
//! taken: the paper arm of `scenarios/paper-arm.toml` (Section 5.1 weights, F = 2Q, 10 s
//! horizon, 5 ms hold, RK4 at 1 ms, gravity compensation) and the Panda at the weights of
//! `scenarios/panda.toml` with F = Q.
//!
//! Reference per update: `FiniteHorizonCare::closed_form` (cold CARE) at the same frozen
//! A(x), B(x) and time-to-go. Tolerance: 1e-10 relative in K (Frobenius). Both CARE solutions
//! reach a relative residual at the rounding level, so Kss agrees to ~1e-14; K = Kss + P(τ)
//! then differs by that times the conditioning of W∞ and of I + P0 W(τ), well conditioned on
//! these arms (the worst difference is printed), so 1e-10 has a wide margin yet fails on a
//! warm CARE stopped early or converged to another solution. Warm share: at least 95 % of the
//! updates (the first one is cold). The fastest-pole diagnostic of every update matches
//! nalgebra's eigenvalues of A − B L.

// joint values copied from the scenario files (4 decimals), not the π constants
#![allow(clippy::approx_constant)]

use ballast_control::arm::ArmPlant;
use ballast_control::{Controller, Plant, Sddre, SddreConfig};
use ballast_dynamics::LoadOptions;
use ballast_riccati::FiniteHorizonCare;
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Case {
    name: &'static str,
    urdf: PathBuf,
    lock: Vec<(String, f64)>,
    q_weights: Vec<f64>,
    r_weights: Vec<f64>,
    f_weights: Vec<f64>,
    q0: Vec<f64>,
    q_des: Vec<f64>,
    horizon: f64,
    hold: f64,
    rk4_step: f64,
    duration: f64,
}

fn diag(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_vec(v.to_vec()))
}

fn run(case: &Case) {
    let opts = LoadOptions {
        lock: case.lock.clone(),
        ..Default::default()
    };
    let mut plant = ArmPlant::from_urdf_file(&case.urdf, &opts).expect(case.name);
    let (n, m) = (plant.state_dim(), plant.input_dim());
    let nq = n / 2;
    let (q, r, f) = (
        diag(&case.q_weights),
        diag(&case.r_weights),
        diag(&case.f_weights),
    );
    let mut x_des = DVector::zeros(n);
    x_des.rows_mut(0, nq).copy_from_slice(&case.q_des);
    let mut cfg = SddreConfig::new(q.clone(), r.clone(), f.clone(), case.horizon, x_des);
    cfg.gravity_compensation = true;
    let mut ctrl = Sddre::new(cfg, &mut plant).unwrap();
    let mut cold = FiniteHorizonCare::new(n, m);
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
    let mut x = DVector::zeros(n);
    x.rows_mut(0, nq).copy_from_slice(&case.q0);
    let mut u = DVector::zeros(m);
    let mut k = [(); 4].map(|_| DVector::zeros(n));
    let mut xs = DVector::zeros(n);
    let steps = (case.duration / case.hold).round() as usize;
    let sub = ((case.hold / case.rk4_step).round() as usize).max(1);
    let h = case.hold / sub as f64;
    let (mut worst, mut warm, mut worst_pole) = (0.0f64, 0usize, 0.0f64);
    for step in 0..=steps {
        let t = step as f64 * case.hold;
        let d = ctrl.control(t, &x, &mut plant, &mut u).expect(case.name);
        assert!(!d.held_gain, "{}: held gain at t = {t}", case.name);
        if d.riccati_warm == Some(true) {
            warm += 1;
        }
        let (kw, lw, pole) = (
            d.gain.clone(),
            d.feedback.clone(),
            d.fastest_closed_loop_pole,
        );
        plant.sdc(&x, &mut a, &mut b).unwrap();
        let tau = ctrl.time_to_go(t);
        let kc = cold
            .closed_form(&a, &b, &q, &r, None, &f, tau)
            .expect(case.name);
        let rel = (&kw - kc).norm() / kc.norm();
        assert!(
            rel <= 1e-10,
            "{}: warm and cold K differ by {rel:e} at update {step} (t = {t})",
            case.name
        );
        worst = worst.max(rel);
        // the pole diagnostic (computed in the Schur basis of the steady-state closed loop)
        // against nalgebra's eigenvalues of A − B L: both backward stable, the fastest pole of
        // these arms is well conditioned (simple, |λ| ≈ 10..400), so 1e-10 relative is wide
        let acl = &a - &b * &lw;
        let fastest = acl
            .complex_eigenvalues()
            .iter()
            .fold(0.0f64, |m, z| m.max(z.re.abs()));
        let pole_err = (pole - fastest).abs() / fastest;
        assert!(
            pole_err <= 1e-10,
            "{}: fastest pole {} vs {fastest} at update {step}",
            case.name,
            pole
        );
        worst_pole = worst_pole.max(pole_err);
        if step == steps {
            break;
        }
        for _ in 0..sub {
            plant.dynamics(&x, &u, &mut k[0]).unwrap();
            for (s, c) in [(1, 0.5), (2, 0.5), (3, 1.0)] {
                xs.copy_from(&x);
                xs.axpy(c * h, &k[s - 1], 1.0);
                let (done, next) = k.split_at_mut(s);
                let _ = done;
                plant.dynamics(&xs, &u, &mut next[0]).unwrap();
            }
            x.axpy(h / 6.0, &k[0], 1.0);
            x.axpy(h / 3.0, &k[1], 1.0);
            x.axpy(h / 3.0, &k[2], 1.0);
            x.axpy(h / 6.0, &k[3], 1.0);
        }
        assert!(x.iter().all(|v| v.is_finite()), "{}: diverged", case.name);
    }
    let total = steps + 1;
    println!(
        "{}: {total} updates, warm {warm}, worst warm/cold difference {worst:.2e}, worst pole \
         difference {worst_pole:.2e}",
        case.name
    );
    assert_eq!(ctrl.riccati_warm_steps, warm, "{}", case.name);
    assert_eq!(ctrl.riccati_cold_steps, total - warm, "{}", case.name);
    assert!(
        20 * (total - warm) <= total,
        "{}: warm path taken on {warm} of {total} updates only",
        case.name
    );
    // After a reset the next update is cold again (a reused controller repeats a fresh run).
    ctrl.reset();
    let mut x0 = DVector::zeros(n);
    x0.rows_mut(0, nq).copy_from_slice(&case.q0);
    let d = ctrl.control(0.0, &x0, &mut plant, &mut u).unwrap();
    assert_eq!(d.riccati_warm, Some(false), "{}", case.name);
    assert_eq!((ctrl.riccati_warm_steps, ctrl.riccati_cold_steps), (0, 1));
}

#[test]
fn paper_arm_sddre_warm_matches_cold() {
    run(&Case {
        name: "paper arm",
        urdf: root().join("models/paper_arm.urdf"),
        lock: vec![],
        q_weights: vec![1.0, 1.0, 1.0, 0.5, 0.5, 0.5],
        r_weights: vec![0.1; 3],
        f_weights: vec![2.0, 2.0, 2.0, 1.0, 1.0, 1.0],
        q0: vec![-1.5708, 0.2419, 2.1235],
        q_des: vec![0.6747, -0.9529, 0.4510],
        horizon: 10.0,
        hold: 0.005,
        rk4_step: 0.001,
        duration: 10.0,
    });
}

#[test]
fn panda_sddre_warm_matches_cold() {
    let mut qw = vec![100.0; 7];
    qw.extend(vec![1.0; 7]);
    run(&Case {
        name: "panda",
        urdf: root().join("models/panda.urdf"),
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
        q_weights: qw.clone(),
        r_weights: vec![0.1; 7],
        f_weights: qw,
        q0: vec![0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854],
        q_des: vec![0.5, -0.4854, -0.4, -1.8562, 0.3, 1.1708, 1.2854],
        horizon: 3.0,
        hold: 0.005,
        rk4_step: 0.001,
        duration: 3.0,
    });
}

/// The multi-scale UR10 of issue 13 (Q = diag(10 I, 0.01 I), R = I, F = Q, 1 ms hold): slow
/// position and fast wrist modes, where the warm closed form's Schur-form exponential meets
/// eigenvalues 1e3–1e4 apart.
#[test]
fn ur10_multiscale_sddre_warm_matches_cold() {
    let mut qw = vec![10.0; 6];
    qw.extend(vec![0.01; 6]);
    run(&Case {
        name: "ur10 multi-scale",
        urdf: root().join("tests/data/dynamics-extra/ur10_robot.urdf"),
        lock: vec![],
        q_weights: qw.clone(),
        r_weights: vec![1.0; 6],
        f_weights: qw,
        q0: vec![0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0],
        q_des: vec![0.6, -1.2, 1.2, -1.2, -1.0, 0.5],
        horizon: 5.0,
        hold: 0.001,
        rk4_step: 0.001,
        duration: 2.0,
    });
}

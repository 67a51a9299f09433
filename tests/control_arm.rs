//! Theorem 1 on the paper's 3-DoF arm (`models/paper_arm.urdf`), Section 5.1 set-up:
//! x(0) = [-π/2 (printed -1.5708), 0.2419, 2.1235, 0, 0, 0], x_des = [0.6747, -0.9529, 0.4510, 0, 0, 0],
//! Q = diag(1, 1, 1, 0.5, 0.5, 0.5), R = 0.1 I, F = 2Q, t_f = 10 s.
//! Closed loops with a fixed-step RK4 (h = 1 ms), controllers evaluated at every RK4 stage.

#[path = "../crates/ballast-control/tests/common/mod.rs"]
mod common;

use std::sync::Arc;

use ballast_control::arm::ArmPlant;
use ballast_control::{Controller, Lqr, LqrConfig, Sddre, SddreConfig, Sdre, SdreConfig};
use ballast_dynamics::{frame_placement, LoadOptions, Model};
use common::{simulate, vdot_stats};
use nalgebra::{DMatrix, DVector};

fn arm() -> ArmPlant {
    let path = ballast_integration_tests::repo_root().join("models/paper_arm.urdf");
    let loaded = Model::from_urdf_file(path, &LoadOptions::default()).expect("paper arm URDF");
    ArmPlant::new(Arc::new(loaded.model)).unwrap()
}

fn setup() -> (DVector<f64>, DVector<f64>, DMatrix<f64>, DMatrix<f64>) {
    // -1.5708 as printed is -π/2 to 4 decimals.
    let x0 = DVector::from_vec(vec![
        -std::f64::consts::FRAC_PI_2,
        0.2419,
        2.1235,
        0.0,
        0.0,
        0.0,
    ]);
    let x_des = DVector::from_vec(vec![0.6747, -0.9529, 0.4510, 0.0, 0.0, 0.0]);
    let q = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 1.0, 1.0, 0.5, 0.5, 0.5]));
    let r = DMatrix::identity(3, 3) * 0.1;
    (x0, x_des, q, r)
}

const H: f64 = 1e-3;

#[test]
fn theorem1_constant_gain_lqr_with_gravity_compensation_never_increases_v() {
    let mut plant = arm();
    let (x0, x_des, q, r) = setup();
    let mut lqr = Lqr::new(LqrConfig::new(q, r, x_des.clone()), &mut plant).unwrap();
    let run = simulate(&mut lqr, &mut plant, &x0, H, 10.0, 1).unwrap();
    let st = vdot_stats(&run.samples);
    let v0 = run.samples[0].v;
    let v_end = run.samples.last().unwrap().v;
    eprintln!(
        "LQR+GC paper arm: V0 = {v0:.4e}, V(10 s) = {v_end:.3e}, max dV/dt = {:.3e}, share dV>0 = {:.4}, max relative one-step increase = {:.3e}, final |e| = {:.3e}",
        st.max_vdot,
        st.share_positive,
        st.max_relative_increase,
        (&run.x_final - &x_des).amax()
    );
    // Theorem 1 with constant K: V̇ = eᵀ(A(x)ᵀK + KA(x))e − 2eᵀKB(x)R⁻¹B(x_des)ᵀKe. It is ≤ 0
    // along this run; we allow one-step increases of RK4's local error, ~h⁵ relative (1e-12).
    assert!(
        st.max_relative_increase < 1e-9,
        "V increased: {}",
        st.max_relative_increase
    );
    assert!(v_end < 1e-8 * v0);
}

#[test]
fn sdre_with_gravity_compensation_converges_and_reports_vdot() {
    let mut plant = arm();
    let (x0, x_des, q, r) = setup();
    let mut sdre = Sdre::new(SdreConfig::new(q, r, x_des.clone()), &mut plant).unwrap();
    let run = simulate(&mut sdre, &mut plant, &x0, H, 10.0, 1).unwrap();
    let st = vdot_stats(&run.samples);
    let v0 = run.samples[0].v;
    let v_end = run.samples.last().unwrap().v;
    let max_res = run.samples.iter().map(|s| s.residual).fold(0.0, f64::max);
    let max_pole = run
        .samples
        .iter()
        .map(|s| s.fastest_pole)
        .fold(0.0, f64::max);
    eprintln!(
        "SDRE+GC paper arm: V0 = {v0:.4e}, V(10 s) = {v_end:.3e}, max dV/dt = {:.3e}, share of time dV/dt > 0 = {:.4}, max CARE residual = {max_res:.1e}, fastest pole = {max_pole:.1} rad/s, final |e| = {:.3e}",
        st.max_vdot,
        st.share_positive,
        (&run.x_final - &x_des).amax()
    );
    // V → ~0: the loop is exponentially stable near x_des.
    assert!(v_end < 1e-8 * v0, "{v_end}");
    assert!((&run.x_final - &x_des).amax() < 1e-4);
    assert!(max_res < 1e-8);
}

#[test]
fn sddre_with_gravity_compensation_converges_and_reports_vdot() {
    let mut plant = arm();
    let (x0, x_des, q, r) = setup();
    let f = &q * 2.0;
    let mut sddre = Sddre::new(SddreConfig::new(q, r, f, 10.0, x_des.clone()), &mut plant).unwrap();
    let run = simulate(&mut sddre, &mut plant, &x0, H, 10.0, 1).unwrap();
    let st = vdot_stats(&run.samples);
    let v0 = run.samples[0].v;
    let v_end = run.samples.last().unwrap().v;
    // End-effector error against the forward kinematics of x_des (NOTES.md).
    let model = plant.model().clone();
    let tip = model.frame_id("tip").expect("tip frame");
    let p_end =
        frame_placement(&model, plant.data_mut(), &run.x_final.as_slice()[..3], tip).unwrap();
    let p_des = frame_placement(&model, plant.data_mut(), &x_des.as_slice()[..3], tip).unwrap();
    let ee = (p_end.translation - p_des.translation).norm();
    eprintln!(
        "SDDRE+GC paper arm: V0 = {v0:.4e}, V(t_f) = {v_end:.3e}, max dV/dt = {:.3e}, share of time dV/dt > 0 = {:.4}, final |e| = {:.3e} rad, end-effector error = {:.3e} mm",
        st.max_vdot,
        st.share_positive,
        (&run.x_final - &x_des).amax(),
        ee * 1e3
    );
    assert!(v_end < 1e-6 * v0, "{v_end}");
    assert!((&run.x_final - &x_des).amax() < 1e-3);
}

#[test]
fn without_gravity_compensation_the_arm_settles_at_an_offset() {
    let mut plant = arm();
    let (x0, x_des, q, r) = setup();
    let mut cfg = LqrConfig::new(q, r, x_des.clone());
    cfg.gravity_compensation = false;
    let mut lqr = Lqr::new(cfg, &mut plant).unwrap();
    let run = simulate(&mut lqr, &mut plant, &x0, H, 10.0, 1).unwrap();
    let e = &run.x_final - &x_des;
    eprintln!(
        "LQR without GC paper arm: final joint errors {:?}",
        e.as_slice()
    );
    // Settled (velocities ~0) but with a gravity offset on the joints that carry weight:
    // u → 0 as e → 0, so the loop rests where −L e = g(q).
    assert!(e.rows(3, 3).amax() < 1e-3, "not settled: {e}");
    assert!(e[1].abs() > 0.05 || e[2].abs() > 0.05, "no offset: {e}");
    // and that rest point is where −L e + 0 balances gravity: check the residual.
    let mut g = DVector::zeros(3);
    ballast_control::Plant::gravity(&mut plant, &run.x_final, &mut g).unwrap();
    let u = -(&lqr.diagnostics().feedback * &e);
    assert!((u - g).amax() < 1e-3);
}

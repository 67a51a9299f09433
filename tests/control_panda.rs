//! The Panda (fingers locked) as a full rigid-body plant with the URDF effort limits as input
//! saturation, regulated by the gravity-compensated SDRE from
//! q0 = [0, −π/4, 0, −3π/4, 0, π/2, π/4] to q_des = q0 + [0.5, 0.3, −0.4, 0.5, 0.3, −0.4, 0.5]
//! in 5 s (RK4, h = 1 ms, controller at every stage).
//!
//! Weights: Q = diag(100·I₇, 1·I₇), R = 0.01·I₇. With M ≈ I per joint this gives
//! L ≈ [100, 10]: s² + 10/I s + 100/I, slowest real part ≈ −5 /s on the heavy joints, fastest
//! ≈ −1e3 /s on the light wrist (well inside RK4's 2.78/h = 2.8e3 /s).

#[path = "../crates/ballast-control/tests/common/mod.rs"]
mod common;

use std::f64::consts::PI;
use std::sync::Arc;

use ballast_control::arm::ArmPlant;
use ballast_control::{Controller, Sdre, SdreConfig};
use ballast_dynamics::{LoadOptions, Model};
use common::simulate;
use nalgebra::{DMatrix, DVector};

fn panda() -> ArmPlant {
    let path = ballast_integration_tests::repo_root().join("models/panda.urdf");
    let opts = LoadOptions {
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
        ..LoadOptions::default()
    };
    let loaded = Model::from_urdf_file(path, &opts).expect("panda URDF");
    ArmPlant::new(Arc::new(loaded.model)).unwrap()
}

fn run(gc: bool) -> (DVector<f64>, f64, usize, f64) {
    let mut plant = panda();
    assert_eq!(plant.nv(), 7);
    let q0 = [
        0.0,
        -PI / 4.0,
        0.0,
        -3.0 * PI / 4.0,
        0.0,
        PI / 2.0,
        PI / 4.0,
    ];
    let dq = [0.5, 0.3, -0.4, 0.5, 0.3, -0.4, 0.5];
    let mut x0 = DVector::zeros(14);
    let mut x_des = DVector::zeros(14);
    for i in 0..7 {
        x0[i] = q0[i];
        x_des[i] = q0[i] + dq[i];
    }
    let mut qd = vec![100.0; 7];
    qd.extend(vec![1.0; 7]);
    let q = DMatrix::from_diagonal(&DVector::from_vec(qd));
    let r = DMatrix::identity(7, 7) * 0.01;
    let mut cfg = SdreConfig::new(q, r, x_des.clone());
    cfg.gravity_compensation = gc;
    let mut sdre = Sdre::new(cfg, &mut plant).unwrap();
    assert!(plant.input_bounds_present());
    let run = simulate(&mut sdre, &mut plant, &x0, 1e-3, 5.0, 1).unwrap();
    let e = (&run.x_final - &x_des).rows(0, 7).amax();
    let sat_steps = run.samples.iter().filter(|s| s.saturated).count();
    let fastest = run
        .samples
        .iter()
        .map(|s| s.fastest_pole)
        .fold(0.0, f64::max);
    let _ = sdre.diagnostics();
    (run.x_final - x_des, e, sat_steps, fastest)
}

trait Bounds {
    fn input_bounds_present(&self) -> bool;
}
impl Bounds for ArmPlant {
    fn input_bounds_present(&self) -> bool {
        ballast_control::Plant::input_bounds(self).is_some()
    }
}

#[test]
fn panda_gravity_compensated_sdre_reaches_target_and_without_gc_does_not() {
    let (e_gc, max_gc, sat_gc, pole_gc) = run(true);
    eprintln!(
        "Panda SDRE+GC: max joint error after 5 s = {max_gc:.3e} rad, saturated steps = {sat_gc}, fastest pole = {pole_gc:.1} rad/s, errors = {:?}",
        &e_gc.as_slice()[..7]
    );
    assert!(max_gc < 1e-3, "{max_gc}");
    let (e, max_nogc, sat, _) = run(false);
    eprintln!(
        "Panda SDRE without GC: max joint error after 5 s = {max_nogc:.3e} rad, saturated steps = {sat}, errors = {:?}",
        &e.as_slice()[..7]
    );
    assert!(max_nogc > 1e-2, "{max_nogc}");
}

//! One control step timed ALONG a recorded closed-loop trajectory (states recorded first with
//! the same controller, then cycled through), so warm starts see realistic step-to-step changes.
//!
//! - `sddre_paper_arm`: SDDRE (closed form), paper arm n = 6, states every 1 ms over 10 s.
//! - `sdre_panda`: SDRE (warm-started CARE), Panda n = 14, states every 1 ms over 5 s; also
//!   without the per-step diagnostics (eigenvalues, rank test) and the plant's SDC alone.
//! - `dsdre_sweep_12`: discrete finite-horizon SDRE, 12-state chain of double integrators,
//!   N_d = 49 (ZOH + one 48-step sweep of eq. 33 per call).
//! - `sdre_panda_scenario`: the weights and move of `scenarios/panda.toml` (R = 0.1 I);
//!   `sdre_ur10_multiscale`: the UR10 at Q = diag(10 I, 0.01 I), R = I (issue 13's multi-scale
//!   case, `docs/performance/scenarios/ur10-sdre.toml`); both along their own 1 ms RK4 runs.
//! - `sdre_paper_arm_scenario`, `sdre_xarm7_multiscale`: the SDRE on the paper arm (weights of
//!   `scenarios/paper-arm.toml`, 5 ms apart) and on the damped xArm7 (Q = diag(10 I, 0.01 I),
//!   R = I, 1 ms apart, recorded at 0.1 ms): the other two arms of issue 13's real-run check.
//!
//! The recorded trajectories are written to `$CTL_TRAJ_DIR` (default: the system temp dir) as
//! CSV for the Python side (`docs/performance/control.md`).
// joint values copied from the scenario files (4 decimals), not the π constants
#![allow(clippy::approx_constant)]

#[path = "../tests/common/mod.rs"]
mod common;

use std::f64::consts::PI;
use std::hint::black_box;
use std::io::Write;
use std::sync::Arc;

use ballast_control::arm::ArmPlant;
use ballast_control::{
    Controller, DiscreteSdre, DiscreteSdreConfig, HorizonSpec, LinearPlant, Plant, Sddre,
    SddreConfig, Sdre, SdreConfig,
};
use ballast_dynamics::{LoadOptions, Model};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};

fn models() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

fn write_csv(name: &str, states: &[(f64, DVector<f64>)]) {
    let dir = std::env::var("CTL_TRAJ_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| std::env::temp_dir());
    let path = dir.join(name);
    let mut f = std::fs::File::create(&path).expect("trajectory csv");
    for (t, x) in states {
        let row: Vec<String> = std::iter::once(*t)
            .chain(x.iter().copied())
            .map(|v| format!("{v:e}"))
            .collect();
        writeln!(f, "{}", row.join(",")).unwrap();
    }
}

fn record(
    ctrl: &mut dyn Controller,
    plant: &mut dyn Plant,
    x0: &DVector<f64>,
    h: f64,
    tf: f64,
) -> Vec<(f64, DVector<f64>)> {
    let run = common::simulate(ctrl, plant, x0, h, tf, 1).expect("recording run");
    run.samples.into_iter().map(|s| (s.t, s.x)).collect()
}

fn bench_step(
    c: &mut Criterion,
    name: &str,
    ctrl: &mut dyn Controller,
    plant: &mut dyn Plant,
    states: &[(f64, DVector<f64>)],
) {
    let mut u = DVector::zeros(plant.input_dim());
    ctrl.reset();
    let mut i = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (t, x) = &states[i];
            i = (i + 1) % states.len();
            if i == 0 {
                ctrl.reset();
            }
            black_box(ctrl.control(*t, x, plant, &mut u).expect("step").v)
        })
    });
}

fn paper_arm(c: &mut Criterion) {
    let loaded =
        Model::from_urdf_file(models().join("paper_arm.urdf"), &LoadOptions::default()).unwrap();
    let mut plant = ArmPlant::new(Arc::new(loaded.model)).unwrap();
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
    let f = &q * 2.0;
    let mut ctrl = Sddre::new(SddreConfig::new(q, r, f, 10.0, x_des), &mut plant).unwrap();
    let states = record(&mut ctrl, &mut plant, &x0, 1e-3, 10.0);
    write_csv("ctl_traj_paper_arm.csv", &states);
    bench_step(c, "sddre_paper_arm", &mut ctrl, &mut plant, &states);
}

fn panda(c: &mut Criterion) {
    let opts = LoadOptions {
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
        ..LoadOptions::default()
    };
    let loaded = Model::from_urdf_file(models().join("panda.urdf"), &opts).unwrap();
    let mut plant = ArmPlant::new(Arc::new(loaded.model)).unwrap();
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
    let mut w = vec![100.0; 7];
    w.extend(vec![1.0; 7]);
    let q = DMatrix::from_diagonal(&DVector::from_vec(w));
    let r = DMatrix::identity(7, 7) * 0.01;
    let cfg = SdreConfig::new(q, r, x_des);
    let mut ctrl = Sdre::new(cfg.clone(), &mut plant).unwrap();
    let states = record(&mut ctrl, &mut plant, &x0, 1e-3, 5.0);
    write_csv("ctl_traj_panda.csv", &states);
    bench_step(c, "sdre_panda", &mut ctrl, &mut plant, &states);
    let mut lean = cfg.clone();
    lean.common.compute_poles = false;
    lean.common.check_controllability = false;
    let mut ctrl = Sdre::new(lean, &mut plant).unwrap();
    bench_step(
        c,
        "sdre_panda_no_diagnostics",
        &mut ctrl,
        &mut plant,
        &states,
    );
    let mut cold = cfg;
    cold.warm_start = false;
    let mut ctrl = Sdre::new(cold, &mut plant).unwrap();
    bench_step(c, "sdre_panda_cold", &mut ctrl, &mut plant, &states);
    // the weights and move of the shipped `scenarios/panda.toml` (R = 0.1 I), 1 ms steps
    let q0s = [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854];
    let qds = [0.5, -0.4854, -0.4, -1.8562, 0.3, 1.1708, 1.2854];
    let mut w = vec![100.0; 7];
    w.extend(vec![1.0; 7]);
    sdre_arm(
        c,
        "sdre_panda_scenario",
        &mut plant,
        &q0s,
        &qds,
        w,
        vec![0.1; 7],
    );
    let (mut a, mut b) = (DMatrix::zeros(14, 14), DMatrix::zeros(14, 7));
    let mut i = 0usize;
    c.bench_function("panda_sdc_only", |bch| {
        bch.iter(|| {
            let x = &states[i].1;
            i = (i + 1) % states.len();
            plant.sdc(x, &mut a, &mut b).unwrap();
            black_box(a[(7, 7)])
        })
    });
}

/// SDRE step of an arm along its own recorded closed loop (RK4, 1 ms, 5 s), diagonal weights.
fn sdre_arm(
    c: &mut Criterion,
    name: &str,
    plant: &mut ArmPlant,
    q0: &[f64],
    q_des: &[f64],
    q_weights: Vec<f64>,
    r_weights: Vec<f64>,
) {
    sdre_arm_every(
        c,
        name,
        plant,
        q0,
        q_des,
        q_weights,
        r_weights,
        (1e-3, 5.0, 1),
    );
}

/// [`sdre_arm`] recorded with step `h` over `tf`, timing every `every`-th state (a control
/// period of `every · h`: the states the controller sees step to step in the real run).
#[allow(clippy::too_many_arguments)]
fn sdre_arm_every(
    c: &mut Criterion,
    name: &str,
    plant: &mut ArmPlant,
    q0: &[f64],
    q_des: &[f64],
    q_weights: Vec<f64>,
    r_weights: Vec<f64>,
    (h, tf, every): (f64, f64, usize),
) {
    let n = 2 * q0.len();
    let mut x0 = DVector::zeros(n);
    let mut x_des = DVector::zeros(n);
    x0.rows_mut(0, q0.len()).copy_from_slice(q0);
    x_des.rows_mut(0, q0.len()).copy_from_slice(q_des);
    let q = DMatrix::from_diagonal(&DVector::from_vec(q_weights));
    let r = DMatrix::from_diagonal(&DVector::from_vec(r_weights));
    let mut ctrl = Sdre::new(SdreConfig::new(q, r, x_des), plant).unwrap();
    let states = record(&mut ctrl, plant, &x0, h, tf);
    let states: Vec<_> = states.into_iter().step_by(every).collect();
    bench_step(c, name, &mut ctrl, plant, &states);
}

/// The multi-scale case of issue 13: the UR10 at Q = diag(10 I, 0.01 I), R = I
/// (`docs/performance/scenarios/ur10-sdre.toml`).
fn ur10(c: &mut Criterion) {
    let path = models().join("../tests/data/dynamics-extra/ur10_robot.urdf");
    let loaded = Model::from_urdf_file(path, &LoadOptions::default()).unwrap();
    let mut plant = ArmPlant::new(Arc::new(loaded.model)).unwrap();
    let mut w = vec![10.0; 6];
    w.extend(vec![0.01; 6]);
    sdre_arm(
        c,
        "sdre_ur10_multiscale",
        &mut plant,
        &[0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0],
        &[0.6, -1.2, 1.2, -1.2, -1.0, 0.5],
        w,
        vec![1.0; 6],
    );
}

fn sweep12(c: &mut Criterion) {
    let mut plant = LinearPlant::double_integrator_chain(6);
    let q = DMatrix::identity(12, 12);
    let r = DMatrix::identity(6, 6);
    let f = &q * 10.0;
    let spec = HorizonSpec {
        horizon: Some(10.0),
        sample_time: None,
        points: Some(49),
    };
    let x_des = DVector::zeros(12);
    let mut ctrl =
        DiscreteSdre::new(DiscreteSdreConfig::new(q, r, f, spec, x_des), &mut plant).unwrap();
    let x0 = DVector::from_element(12, 0.5);
    let ts = ctrl.horizon().sample_time;
    let h = ts / 100.0;
    let states: Vec<(f64, DVector<f64>)> = record(&mut ctrl, &mut plant, &x0, h, 10.0 - ts)
        .into_iter()
        .step_by(100)
        .collect();
    write_csv("ctl_traj_chain12.csv", &states);
    bench_step(c, "dsdre_sweep_12_nd49", &mut ctrl, &mut plant, &states);
}

/// The other two arms of issue 13's real-run acceptance under the SDRE: the paper arm at the
/// weights of `scenarios/paper-arm.toml` (its 5 ms control period: every 5th state of a 1 ms
/// recording) and the damped xArm7 at Q = diag(10 I, 0.01 I), R = I
/// (`docs/performance/scenarios/xarm7-sdre.toml`; recorded at 0.1 ms, as its stiff URDF damping
/// needs, every 10th state timed: a 1 ms period).
fn more_arms(c: &mut Criterion) {
    let loaded =
        Model::from_urdf_file(models().join("paper_arm.urdf"), &LoadOptions::default()).unwrap();
    let mut plant = ArmPlant::new(Arc::new(loaded.model)).unwrap();
    sdre_arm_every(
        c,
        "sdre_paper_arm_scenario",
        &mut plant,
        &[-1.5708, 0.2419, 2.1235],
        &[0.6747, -0.9529, 0.4510],
        vec![1.0, 1.0, 1.0, 0.5, 0.5, 0.5],
        vec![0.1; 3],
        (1e-3, 10.0, 5),
    );
    let path = models().join("../tests/data/dynamics-extra/xarm7.urdf");
    let loaded = Model::from_urdf_file(path, &LoadOptions::default()).unwrap();
    let mut plant = ArmPlant::new(Arc::new(loaded.model)).unwrap();
    let mut w = vec![10.0; 7];
    w.extend(vec![0.01; 7]);
    sdre_arm_every(
        c,
        "sdre_xarm7_multiscale",
        &mut plant,
        &[0.0, 0.0, 0.0, 0.5, 0.0, 0.5, 0.0],
        &[0.5, -0.3, 0.4, 0.9, -0.3, 0.8, 0.5],
        w,
        vec![1.0; 7],
        (1e-4, 5.0, 10),
    );
}

criterion_group!(benches, paper_arm, panda, ur10, more_arms, sweep12);
criterion_main!(benches);

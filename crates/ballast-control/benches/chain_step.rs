//! The SDRE step on synthetic N-joint serial chains (issue 13: "the SDRE step on a 20-joint and
//! a 30-joint chain ≤ 0.5× one cold CARE of that size, with the warm path taken"), next to one
//! cold CARE on the same frozen SDC.
//!
//! The chain (URDF text, `chain_urdf` in `tests/common`): N revolute joints, axes alternating z, y, 0.1 m links,
//! link i a rod of mass 2·0.95^(i−1) kg, radius 6 cm, no damping; x = [q; q̇] (n = 2N), start
//! `q_i = 0.2 cos(0.7 i)`, target `q_i = 0.3 sin(1.3 i)`. Weights of issue 13's multi-scale case:
//! Q = diag(10 I, 0.01 I), R = I. The closed loop is recorded first with the same controller
//! under a 1 ms hold (one control update per 1 ms RK4 step, as `ballast run` with
//! `control_period = 0.001`), over `CHAIN_T` seconds (default 1 s), then cycled through.
//!
//! Each timed SDRE step (at every 7th state of the run) follows two untimed steps at the two
//! states before it, so the warm start and its predictor see the recorded 1 ms changes and the
//! timed steps cover the whole run, not only its first states (a step takes milliseconds).
//!
//! - `sdre_chain{N}`: `Controller::control` (SDC, warm-started CARE, gain, gravity, the default
//!   diagnostics: controllability rank test and closed-loop poles);
//! - `sdre_chain{N}_no_diagnostics`: the same without the rank test and the poles;
//! - `care_cold_chain{N}`: one cold `Care::solve_ab` on the SDC (A, B) of every 10th recorded
//!   state (the SDC evaluated at setup, not timed).
//!
//! Before the benches, the warm and cold counts of one pass over the recorded states are printed
//! (`riccati_warm_steps` / `riccati_cold_steps`). `CHAIN_N=20,30` (default) selects the sizes.
#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ballast_control::arm::ArmPlant;
use ballast_control::{Controller, Plant, Sdre, SdreConfig};
use ballast_dynamics::{LoadOptions, Model};
use ballast_riccati::Care;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};

/// States of the closed loop under a 1 ms hold (RK4 with the input held over each step).
fn record(
    ctrl: &mut Sdre,
    plant: &mut ArmPlant,
    x0: &DVector<f64>,
    tf: f64,
) -> Vec<(f64, DVector<f64>)> {
    let (n, h) = (x0.len(), 1e-3);
    let mut x = x0.clone();
    let mut u = DVector::zeros(plant.input_dim());
    let mut k = [(); 4].map(|_| DVector::zeros(n));
    let mut xs = DVector::zeros(n);
    let mut out = Vec::new();
    for i in 0..(tf / h).round() as usize {
        let t = i as f64 * h;
        out.push((t, x.clone()));
        ctrl.control(t, &x, plant, &mut u).expect("recording run");
        for s in 0..4 {
            xs.copy_from(&x);
            if s > 0 {
                let c = if s == 3 { h } else { 0.5 * h };
                xs.axpy(c, &k[s - 1], 1.0);
            }
            let (ks, _) = k.split_at_mut(s + 1);
            plant.dynamics(&xs, &u, &mut ks[s]).expect("dynamics");
        }
        for (s, w) in [1.0, 2.0, 2.0, 1.0].iter().enumerate() {
            x.axpy(h / 6.0 * w, &k[s], 1.0);
        }
    }
    out
}

fn chain(c: &mut Criterion, k: usize, tf: f64) {
    let loaded = Model::from_urdf_str(&common::chain_urdf(k), &LoadOptions::default()).unwrap();
    let mut plant = ArmPlant::new(Arc::new(loaded.model)).unwrap();
    let n = 2 * k;
    let mut w = vec![10.0; k];
    w.extend(vec![0.01; k]);
    let q = DMatrix::from_diagonal(&DVector::from_vec(w));
    let r = DMatrix::identity(k, k);
    let (mut x0, mut x_des) = (DVector::zeros(n), DVector::zeros(n));
    for i in 0..k {
        x0[i] = 0.2 * (0.7 * i as f64).cos();
        x_des[i] = 0.3 * (1.3 * i as f64).sin();
    }
    let cfg = SdreConfig::new(q.clone(), r.clone(), x_des);
    let mut lean = cfg.clone();
    lean.common.compute_poles = false;
    lean.common.check_controllability = false;
    let mut ctrl = Sdre::new(cfg, &mut plant).unwrap();
    let states = record(&mut ctrl, &mut plant, &x0, tf);
    let mut group = c.benchmark_group(format!("chain{k}"));
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    for (name, mut ctrl) in [
        (format!("sdre_chain{k}"), ctrl),
        (
            format!("sdre_chain{k}_no_diagnostics"),
            Sdre::new(lean.clone(), &mut plant).unwrap(),
        ),
    ] {
        let mut u = DVector::zeros(k);
        ctrl.reset();
        for (t, x) in &states {
            ctrl.control(*t, x, &mut plant, &mut u).unwrap();
        }
        eprintln!(
            "{name}: {} states, riccati_warm_steps {}, riccati_cold_steps {}",
            states.len(),
            ctrl.riccati_warm_steps,
            ctrl.riccati_cold_steps
        );
        // each timed step follows two untimed consecutive steps (the warm start and its
        // predictor see the recorded 1 ms changes), at every 7th state of the whole run
        let idx: Vec<usize> = (2..states.len()).step_by(7).collect();
        let mut pos = 0usize;
        group.bench_function(&name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let j = idx[pos];
                    pos = (pos + 1) % idx.len();
                    for (t, x) in &states[j - 2..j] {
                        ctrl.control(*t, x, &mut plant, &mut u).expect("step");
                    }
                    let (t, x) = &states[j];
                    let start = Instant::now();
                    black_box(ctrl.control(*t, x, &mut plant, &mut u).expect("step").v);
                    total += start.elapsed();
                }
                total
            })
        });
    }
    let frozen: Vec<(DMatrix<f64>, DMatrix<f64>)> = states
        .iter()
        .step_by(10)
        .map(|(_, x)| {
            let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, k));
            plant.sdc(x, &mut a, &mut b).unwrap();
            (a, b)
        })
        .collect();
    let mut care = Care::new(n, k);
    care.set_weights(&q, &r, None).unwrap();
    let mut i = 0usize;
    group.bench_function(format!("care_cold_chain{k}"), |bch| {
        bch.iter(|| {
            let (a, b) = &frozen[i];
            i = (i + 1) % frozen.len();
            black_box(care.solve_ab(a, b).expect("cold CARE").rel_residual)
        })
    });
    group.finish();
}

fn chains(c: &mut Criterion) {
    let tf: f64 = std::env::var("CHAIN_T")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1.0);
    let sizes = std::env::var("CHAIN_N").unwrap_or_else(|_| "20,30".into());
    for k in sizes.split(',').filter_map(|s| s.trim().parse().ok()) {
        chain(c, k, tf);
    }
}

criterion_group!(benches, chains);
criterion_main!(benches);

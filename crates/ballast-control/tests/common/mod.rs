//! Minimal fixed-step RK4 closed loop for the tests (the simulation crate has the real one).
#![allow(dead_code)]

use ballast_control::{ControlError, Controller, Diagnostics, Plant};
use nalgebra::{DMatrix, DVector};

/// One record per integration step (taken at the start of the step).
#[derive(Clone, Debug)]
pub struct Sample {
    pub t: f64,
    pub x: DVector<f64>,
    pub u: DVector<f64>,
    pub v: f64,
    pub saturated: bool,
    pub fastest_pole: f64,
    pub residual: f64,
}

pub struct Run {
    pub samples: Vec<Sample>,
    pub x_final: DVector<f64>,
}

fn record(t: f64, x: &DVector<f64>, u: &DVector<f64>, d: &Diagnostics) -> Sample {
    Sample {
        t,
        x: x.clone(),
        u: u.clone(),
        v: d.v,
        saturated: d.saturated,
        fastest_pole: d.fastest_closed_loop_pole,
        residual: d.riccati_residual,
    }
}

/// Integrate ẋ = f(x, u) with classical RK4, step `h`, from 0 to `tf`.
///
/// Continuous controllers are evaluated at each of the four RK4 stages (a continuous-time law).
/// Sampled controllers are called at t = k·Ts (Ts must be a multiple of h); between samples the
/// held value is applied, through `held_output` when the controller supports it.
pub fn simulate(
    ctrl: &mut dyn Controller,
    plant: &mut dyn Plant,
    x0: &DVector<f64>,
    h: f64,
    tf: f64,
    keep_every: usize,
) -> Result<Run, ControlError> {
    let n = plant.state_dim();
    let m = plant.input_dim();
    let steps = (tf / h).round() as usize;
    let ts_steps = ctrl.sample_time().map(|ts| {
        let k = (ts / h).round() as usize;
        assert!(
            ((k as f64) * h - ts).abs() < 1e-9 * ts,
            "Ts must be a multiple of h"
        );
        k
    });
    let mut x = x0.clone();
    let mut u = DVector::zeros(m);
    let mut held = DVector::zeros(m);
    let (mut k1, mut k2, mut k3, mut k4) = (
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
        DVector::zeros(n),
    );
    let mut xs = DVector::zeros(n);
    let mut samples = Vec::new();
    for i in 0..steps {
        let t = i as f64 * h;
        // Stage 1
        let rec = match ts_steps {
            None => {
                let d = ctrl.control(t, &x, plant, &mut u)?;
                record(t, &x, &u, d)
            }
            Some(ks) => {
                if i % ks == 0 {
                    let d = ctrl.control(t, &x, plant, &mut held)?;
                    let r = record(t, &x, &held, d);
                    u.copy_from(&held);
                    r
                } else {
                    u.copy_from(&held);
                    ctrl.held_output(t, &x, plant, &mut u)?;
                    let mut r = record(t, &x, &u, ctrl.diagnostics());
                    r.u.copy_from(&u);
                    r
                }
            }
        };
        if i % keep_every == 0 {
            samples.push(rec);
        }
        plant.dynamics(&x, &u, &mut k1)?;
        let mut stage =
            |tt: f64, xs: &DVector<f64>, k: &mut DVector<f64>| -> Result<(), ControlError> {
                match ts_steps {
                    None => {
                        ctrl.control(tt, xs, plant, &mut u)?;
                    }
                    Some(_) => {
                        u.copy_from(&held);
                        ctrl.held_output(tt, xs, plant, &mut u)?;
                    }
                }
                plant.dynamics(xs, &u, k)
            };
        xs.copy_from(&x);
        xs.axpy(0.5 * h, &k1, 1.0);
        stage(t + 0.5 * h, &xs, &mut k2)?;
        xs.copy_from(&x);
        xs.axpy(0.5 * h, &k2, 1.0);
        stage(t + 0.5 * h, &xs, &mut k3)?;
        xs.copy_from(&x);
        xs.axpy(h, &k3, 1.0);
        stage(t + h, &xs, &mut k4)?;
        x.axpy(h / 6.0, &k1, 1.0);
        x.axpy(h / 3.0, &k2, 1.0);
        x.axpy(h / 3.0, &k3, 1.0);
        x.axpy(h / 6.0, &k4, 1.0);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "x (RK4)",
                t: Some(t),
                state: x.as_slice().to_vec(),
            });
        }
    }
    Ok(Run {
        samples,
        x_final: x,
    })
}

/// Statistics of V̇ estimated by forward differences of the recorded V.
pub struct VdotStats {
    pub max_vdot: f64,
    pub share_positive: f64,
    pub max_relative_increase: f64,
}

pub fn vdot_stats(samples: &[Sample]) -> VdotStats {
    let mut max_vdot = f64::NEG_INFINITY;
    let mut pos = 0usize;
    let mut max_rel = f64::NEG_INFINITY;
    for w in samples.windows(2) {
        let dt = w[1].t - w[0].t;
        let dv = w[1].v - w[0].v;
        max_vdot = max_vdot.max(dv / dt);
        if dv > 0.0 {
            pos += 1;
        }
        max_rel = max_rel.max(dv / w[0].v.max(1e-300));
    }
    VdotStats {
        max_vdot,
        share_positive: pos as f64 / (samples.len().saturating_sub(1)).max(1) as f64,
        max_relative_increase: max_rel,
    }
}

/// K and L after `steps` steps of the discrete Riccati recursion (eq. 33) from `F`, written out
/// with nalgebra (explicit inverse of BᵀKB + R, products in the paper's order): the reference
/// of the discrete controllers' tests.
pub fn riccati_recursion(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    f: &DMatrix<f64>,
    steps: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut k = f.clone();
    let mut l = DMatrix::zeros(b.ncols(), a.nrows());
    for _ in 0..steps {
        let x = b.transpose() * &k * b + r;
        l = x.try_inverse().unwrap() * (b.transpose() * &k * a);
        k = a.transpose() * &k * a + q - (a.transpose() * &k * b) * &l;
    }
    (k, l)
}

/// URDF text of a synthetic serial chain with `k` revolute joints (issue 13's large-n SDRE
/// case, `benches/chain_step.rs`): axes alternating z, y, 0.1 m links, link i a rod of mass
/// 2·0.95^(i−1) kg and radius 6 cm (inertia about its centre of mass), no damping, effort
/// limit 1000 N m.
pub fn chain_urdf(k: usize) -> String {
    let mut s = String::from("<robot name=\"chain\">\n<link name=\"l0\"/>\n");
    let (len, rad) = (0.1, 0.06);
    for i in 1..=k {
        let m = 2.0 * 0.95f64.powi(i as i32 - 1);
        let ixx = m * len * len / 12.0 + m * rad * rad / 4.0;
        let izz = m * rad * rad / 2.0;
        s += &format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0 0 {c}\"/><mass value=\"{m}\"/>\
             <inertia ixx=\"{ixx}\" iyy=\"{ixx}\" izz=\"{izz}\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>\
             </inertial></link>\n",
            c = len / 2.0
        );
        let axis = if i % 2 == 1 { "0 0 1" } else { "0 1 0" };
        let z = if i == 1 { 0.0 } else { len };
        s += &format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{p}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"0 0 {z}\"/><axis xyz=\"{axis}\"/>\
             <limit effort=\"1000\" velocity=\"10\" lower=\"-3\" upper=\"3\"/></joint>\n",
            p = i - 1
        );
    }
    s + "</robot>\n"
}

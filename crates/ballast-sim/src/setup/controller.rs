//! From the `[controller]` table to a `ballast_control` controller: the keys mapped onto each
//! kind's config (Q, R, F, horizon, sample time, gains), the controller's own saturation off
//! (the simulation applies the actuator limits), its construction errors filed under the
//! scenario key of the refused field; and the spectral radius of the sampled closed loop
//! ρ = max |eig(Φ − Γ L)| under the zero-order hold.

use super::pieces::{scen_err, Setup};
use crate::reuse::Reuse;
use crate::scenario::{check_len, ControllerKind, ControllerSpec, MatrixSpec};
use crate::SimError;
use ballast_control::{
    CommonOptions, ComputedTorque, Controller, DiscreteSdre, DiscreteSdreConfig, Dlqr, DlqrConfig,
    GravityEvaluation, HorizonSpec, Lqr, LqrConfig, PdConfig, PdGravity, Plant,
    Saturation as CtlSaturation, Sddre, SddreConfig, Sdre, SdreConfig,
};
use nalgebra::{DMatrix, DVector};

/// A controller construction error, under the scenario key of the refused field when there is
/// one (`InvalidConfig { field: "Q" }` → `controller.Q`, `points` → `controller.steps`,
/// `x_des` → `target.q`), else under `key`.
fn ctl_err(file: &str, key: &str, e: ballast_control::ControlError) -> SimError {
    let key = match &e {
        ballast_control::ControlError::InvalidConfig { field, .. } => match *field {
            "Q" => "controller.Q",
            "R" => "controller.R",
            "F" => "controller.F",
            "horizon" => "controller.horizon",
            "sample_time" => "controller.sample_time",
            "points" => "controller.steps",
            "kp/kd" => "controller.kp/kd",
            "x_des" => "target.q",
            "plant" => "controller.kind",
            _ => key,
        },
        _ => key,
    };
    // A dynamics failure while the controller is built (a massless link makes M(q) singular)
    // is the model's fault: blame the URDF (its source error, without the state).
    if let ballast_control::ControlError::Dynamics { source, .. } = &e {
        return scen_err(
            file,
            "plant.urdf",
            format!("{source} (while building the controller at the target state)"),
        );
    }
    scen_err(file, key, e.to_string())
}

fn mat(
    file: &str,
    key: &str,
    spec: Option<&MatrixSpec>,
    n: usize,
) -> Result<Option<DMatrix<f64>>, SimError> {
    spec.map(|s| s.to_matrix(file, key, n)).transpose()
}

fn gains(
    file: &str,
    key: &str,
    spec: Option<&MatrixSpec>,
    n: usize,
    default: f64,
) -> Result<DVector<f64>, SimError> {
    match spec {
        None => Ok(DVector::from_element(n, default)),
        Some(MatrixSpec::Scalar(s)) => Ok(DVector::from_element(n, *s)),
        Some(MatrixSpec::Diag(v)) => {
            check_len(file, key, v, n, "one gain per joint")?;
            Ok(DVector::from_column_slice(v))
        }
        Some(MatrixSpec::Rows(_)) => Err(scen_err(
            file,
            key,
            "expected a scalar or one gain per joint",
        )),
    }
}

/// Builds the controller of `spec` for `plant` with target `x_des`; `duration` is the default
/// horizon. The actuator limits are applied by the simulation (the controller's own saturation is
/// off), so that the same limits act on every controller.
pub fn build_controller(
    file: &str,
    spec: &ControllerSpec,
    plant: &mut dyn Plant,
    x_des: &DVector<f64>,
    duration: f64,
    gravity_at_sample: bool,
) -> Result<Box<dyn Controller + Send>, SimError> {
    let n = plant.state_dim();
    let m = plant.input_dim();
    let q = mat(file, "controller.Q", spec.q.as_ref(), n)?;
    let r = mat(file, "controller.R", spec.r.as_ref(), m)?;
    let f = mat(file, "controller.F", spec.f.as_ref(), n)?;
    let common = CommonOptions {
        saturation: CtlSaturation::None,
        failure_policy: spec.on_failure,
        ..CommonOptions::default()
    };
    let gc = spec.gravity_compensation;
    let need = |v: Option<DMatrix<f64>>, k: &str| v.ok_or_else(|| scen_err(file, k, "missing"));
    let horizon = spec.horizon.unwrap_or(duration);
    let after = spec.after_horizon;
    let c: Box<dyn Controller + Send> = match spec.kind {
        ControllerKind::Lqr => {
            let mut cfg = LqrConfig::new(
                need(q, "controller.Q")?,
                need(r, "controller.R")?,
                x_des.clone(),
            );
            cfg.gravity_compensation = gc;
            cfg.common = common;
            Box::new(Lqr::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::Dlqr => {
            let ts = spec.sample_time.ok_or_else(|| {
                scen_err(
                    file,
                    "controller.sample_time",
                    "missing (required for dlqr)",
                )
            })?;
            let mut cfg = DlqrConfig::new(
                need(q, "controller.Q")?,
                need(r, "controller.R")?,
                x_des.clone(),
                ts,
            );
            cfg.gravity_compensation = gc;
            cfg.common = common;
            Box::new(Dlqr::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::Sdre => {
            let mut cfg = SdreConfig::new(
                need(q, "controller.Q")?,
                need(r, "controller.R")?,
                x_des.clone(),
            );
            cfg.gravity_compensation = gc;
            cfg.common = common;
            Box::new(Sdre::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::Sddre => {
            let q = need(q, "controller.Q")?;
            let f = f.unwrap_or_else(|| q.clone());
            let mut cfg = SddreConfig::new(q, need(r, "controller.R")?, f, horizon, x_des.clone());
            cfg.gravity_compensation = gc;
            cfg.common = common;
            cfg.after_horizon = after;
            cfg.route = spec.route;
            Box::new(Sddre::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::Dsdre => {
            let q = need(q, "controller.Q")?;
            let f = f.unwrap_or_else(|| q.clone());
            let hs = HorizonSpec {
                horizon: Some(horizon),
                sample_time: spec.sample_time,
                // `steps` is the number of moves N; the controller counts points N_d = N + 1.
                points: spec.steps.map(|s| s + 1),
            };
            let hs = if hs.sample_time.is_none() && hs.points.is_none() {
                return Err(scen_err(
                    file,
                    "controller.steps",
                    "dsdre needs `steps` (control moves N) or `sample_time`",
                ));
            } else {
                hs
            };
            let mut cfg =
                DiscreteSdreConfig::new(q, need(r, "controller.R")?, f, hs, x_des.clone());
            cfg.gravity_compensation = gc;
            cfg.common = common;
            cfg.after_horizon = after;
            if gravity_at_sample {
                cfg.gravity_evaluation = GravityEvaluation::AtSample;
            }
            Box::new(DiscreteSdre::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::PdGravity | ControllerKind::ComputedTorque => {
            let dof = plant.dof();
            let ct = spec.kind == ControllerKind::ComputedTorque;
            let (kp0, kd0) = if ct { (100.0, 20.0) } else { (50.0, 10.0) };
            let mut kp = gains(file, "controller.kp", spec.kp.as_ref(), dof, kp0)?;
            let mut kd = gains(file, "controller.kd", spec.kd.as_ref(), dof, kd0)?;
            // pd-gravity without kp/kd on a plant with M(q): gains scaled to M_ii(q_des) for
            // PD_BANDWIDTH and PD_DAMPING_RATIO (docs/control.md); an explicit key keeps its
            // value; vehicles keep 50, 10.
            if !ct && (spec.kp.is_none() || spec.kd.is_none()) {
                if let Some((mkp, mkd)) = PdConfig::model_gains(
                    plant,
                    x_des,
                    ballast_control::PD_BANDWIDTH,
                    ballast_control::PD_DAMPING_RATIO,
                )
                .map_err(|e| ctl_err(file, "controller.kp/kd", e))?
                {
                    if spec.kp.is_none() {
                        kp = mkp;
                    }
                    if spec.kd.is_none() {
                        kd = mkd;
                    }
                }
            }
            let mut cfg = PdConfig::new(kp, kd, x_des.clone());
            cfg.gravity_compensation = gc;
            cfg.common = common;
            if ct {
                Box::new(
                    ComputedTorque::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?,
                )
            } else {
                Box::new(PdGravity::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
            }
        }
    };
    Ok(c)
}

/// Spectral radius ρ of the sampled closed loop at the hold h (the controller's own sample
/// time, else `sim.control_period`), linearised at the start and at the target, the larger of
/// the two: with the SDC pair (A(x), B(x)) the controller sees, the zero-order-hold pair
/// (Φ, Γ) = (e^{Ah}, ∫₀ʰ e^{As} ds B) and the controller's gain L at x (u = −L e, a probe
/// controller built like the run's), ρ = max |eig(Φ − Γ L)|. ρ < 1: the held law is stable
/// near both points; ρ ≥ 1: it chatters or diverges. Unlike |λ_fastest|·h this counts a fast
/// passive mode (a heavily damped light joint: e^{λh} ≈ 0) as the stable mode it is. `None`
/// under continuous control or when a probe step fails. Allocates (setup only).
pub fn sampled_loop_spectral_radius(
    file: &str,
    spec: &ControllerSpec,
    setup: &mut Setup,
    duration: f64,
    gravity_at_sample: bool,
) -> Option<f64> {
    loop_radius(
        file,
        spec,
        setup,
        duration,
        gravity_at_sample,
        &mut Reuse::fresh(),
    )
}

/// [`sampled_loop_spectral_radius`] with its probe controller from `reuse` (under the key of the
/// setup's own controller, [`Reuse::lent`]) and given back.
pub(crate) fn loop_radius(
    file: &str,
    spec: &ControllerSpec,
    setup: &mut Setup,
    duration: f64,
    gravity_at_sample: bool,
    reuse: &mut Reuse,
) -> Option<f64> {
    let h = setup
        .controller
        .sample_time()
        .unwrap_or(setup.settings.resolved_control_period());
    if h.is_nan() || h <= 0.0 {
        return None;
    }
    let plant = setup.plant.as_mut();
    let (n, m) = (plant.state_dim(), plant.input_dim());
    let key = reuse.lent().cloned();
    let x_des = &setup.x_des;
    let mut build = || build_controller(file, spec, plant, x_des, duration, gravity_at_sample);
    let mut probe = match &key {
        Some(k) => reuse.controller(k, build).ok()?,
        None => build().ok()?,
    };
    let (mut a, mut b, mut u) = (
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, m),
        DVector::zeros(m),
    );
    let mut rho = 0.0f64;
    for x in [setup.x0.clone(), setup.x_des.clone()] {
        probe.reset();
        let l = probe.control(0.0, &x, plant, &mut u).ok()?.feedback.clone();
        plant.sdc(&x, &mut a, &mut b).ok()?;
        let (ad, bd) = ballast_riccati::zoh(&a, &b, h).ok()?;
        let cl = ad - bd * l;
        if cl.iter().any(|v| !v.is_finite()) {
            return None;
        }
        rho = rho.max(
            cl.complex_eigenvalues()
                .iter()
                .fold(0.0, |r, z| r.max(z.norm())),
        );
    }
    if let Some(k) = key {
        reuse.give_back(k, probe);
    }
    Some(rho)
}

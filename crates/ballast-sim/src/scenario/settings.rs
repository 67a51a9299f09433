//! The `[sim]` table: how long, with which integrator, at which periods.
//!
//! Contract: `duration` (s, > 0) is required; `step` (s, default 1e-3, in (0, duration]),
//! `rtol` (1e-8), `atol` (1e-10) and `divergence_limit` (1e6) are positive normal numbers;
//! `control_period` is > 0 or 0 (the law evaluated at every integrator stage), default `step`;
//! `record_period` is > 0, default max(step, control period, duration / 2000);
//! `integrator` is `auto` (default), `rk4`, `dopri5` or `implicit`. A control period longer
//! than the run is a warning (the law is evaluated once, at t = 0).

use super::controller::positive_normal;
use super::value::{Choice, Named, Num};
use crate::SimError;
use serde::Deserialize;

/// Integrator choice (`sim.integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum IntegratorKind {
    /// Fixed-step RK4.
    #[serde(rename = "rk4")]
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    #[serde(rename = "dopri5")]
    Dopri5,
    /// Fixed-step linearly implicit Rosenbrock ROS2 (order 2, L-stable; `ode::Ros2`).
    #[serde(rename = "implicit")]
    Implicit,
    /// The default when the key is absent: RK4 when every mode of the plant's stiff Jacobian at
    /// the initial state lies inside RK4's stability region at `sim.step` with a 25 % margin,
    /// else `Implicit` (`sim::resolve_integrator`).
    #[serde(rename = "auto")]
    Auto,
}

impl IntegratorKind {
    /// The scenario spelling (`"rk4"`, `"dopri5"`, `"implicit"`, `"auto"`).
    pub fn as_str(self) -> &'static str {
        match self {
            IntegratorKind::Rk4 => "rk4",
            IntegratorKind::Dopri5 => "dopri5",
            IntegratorKind::Implicit => "implicit",
            IntegratorKind::Auto => "auto",
        }
    }
}

impl Choice for IntegratorKind {
    fn unknown(name: &str) -> String {
        format!("unknown {name:?} (expected auto, rk4, dopri5 or implicit)")
    }
}

/// The `[sim]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSpec {
    /// Simulated time, s.
    pub duration: f64,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Step (RK4) or first trial step / max step (dopri5), s.
    pub step: f64,
    /// Control update period, s; 0 = the law is evaluated at every integrator stage. Default: `step`.
    /// Discrete controllers always use their own sample time.
    pub control_period: Option<f64>,
    /// Recording period, s (default: max(step, control period, duration / 2000)).
    pub record_period: Option<f64>,
    /// dopri5 relative tolerance (default 1e-8).
    pub rtol: f64,
    /// dopri5 absolute tolerance (default 1e-10).
    pub atol: f64,
    /// |x_i| beyond this counts as divergence (default 1e6).
    pub divergence_limit: f64,
}

/// Schema of `[sim]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSim {
    pub duration: Num,
    pub integrator: Option<Named<IntegratorKind>>,
    pub step: Option<Num>,
    pub control_period: Option<Num>,
    pub record_period: Option<Num>,
    pub rtol: Option<Num>,
    pub atol: Option<Num>,
    pub divergence_limit: Option<Num>,
}

/// The checked settings of `raw`, and the warnings (a control period longer than the run).
pub(super) fn build(file: &str, raw: RawSim) -> Result<(SimSpec, Vec<String>), SimError> {
    let err = |k: &str, reason: String| SimError::Scenario {
        file: file.to_string(),
        key: format!("sim.{k}"),
        reason,
    };
    let duration = raw.duration.0;
    positive_normal(duration).map_err(|r| err("duration", r))?;
    let step = raw.step.map_or(1e-3, |x| x.0);
    positive_normal(step).map_err(|r| err("step", r))?;
    if step > duration {
        return Err(err(
            "step",
            format!("must be in (0, duration], got {step} > sim.duration = {duration}"),
        ));
    }
    let mut warnings = Vec::new();
    let control_period = raw.control_period.map(|x| x.0);
    if let Some(cp) = control_period {
        // 0 keeps its meaning: continuous control.
        if cp != 0.0 {
            positive_normal(cp)
                .map_err(|r| err("control_period", format!("{r} (or 0: continuous control)")))?;
        }
        if cp > duration {
            warnings.push(format!(
                "`sim.control_period` = {cp} s is longer than `sim.duration` = {duration} s: \
                 the law is evaluated once, at t = 0"
            ));
        }
    }
    let record_period = raw.record_period.map(|x| x.0);
    if let Some(rp) = record_period {
        positive_normal(rp).map_err(|r| err("record_period", r))?;
    }
    let rtol = raw.rtol.map_or(1e-8, |x| x.0);
    let atol = raw.atol.map_or(1e-10, |x| x.0);
    let divergence_limit = raw.divergence_limit.map_or(1e6, |x| x.0);
    for (k, v) in [
        ("rtol", rtol),
        ("atol", atol),
        ("divergence_limit", divergence_limit),
    ] {
        positive_normal(v).map_err(|r| err(k, r))?;
    }
    let sim = SimSpec {
        duration,
        integrator: raw.integrator.map_or(IntegratorKind::Auto, |x| x.0),
        step,
        control_period,
        record_period,
        rtol,
        atol,
        divergence_limit,
    };
    Ok((sim, warnings))
}

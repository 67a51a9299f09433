//! The `[sim]` table: how long, with which integrator, at which periods.
//!
//! Contract: `duration` (s, > 0) is required; `step` (s, default 1e-3, in (0, duration]),
//! `rtol` (1e-8), `atol` (1e-10) and `divergence_limit` (1e6) are positive normal numbers;
//! `control_period` is > 0 or 0 (the law evaluated at every integrator stage), default `step`;
//! `record_period` is > 0, default max(step, control period, duration / 2000);
//! `integrator` is `auto` (default), `rk4`, `dopri5` or `implicit`. A control period longer
//! than the run is a warning (the law is evaluated once, at t = 0).

use super::controller::positive_normal;
use super::value::{de_named, de_num, de_opt_num, Choice};
use crate::SimError;
use serde::Deserialize;

/// Integrator choice (`sim.integrator`); the scenario names are the variants' in lower case,
/// one spelling for serde and for [`IntegratorKind::as_str`] (strum).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, strum::IntoStaticStr)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase")]
pub enum IntegratorKind {
    /// Fixed-step RK4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
    /// Fixed-step linearly implicit Rosenbrock ROS2 (order 2, L-stable; `ode::Ros2`).
    Implicit,
    /// The default when the key is absent: RK4 when every mode of the plant's stiff Jacobian at
    /// the initial state lies inside RK4's stability region at `sim.step` with a 25 % margin,
    /// else `Implicit` (`sim::resolve_integrator`).
    Auto,
}

impl IntegratorKind {
    /// The scenario spelling (`"rk4"`, `"dopri5"`, `"implicit"`, `"auto"`).
    pub fn as_str(self) -> &'static str {
        self.into()
    }
}

impl Choice for IntegratorKind {
    fn unknown(name: &str) -> String {
        format!("unknown {name:?} (expected auto, rk4, dopri5 or implicit)")
    }
}

/// Settings of one run: the `[sim]` table itself (`serde` reads it, `#[serde(deny_unknown_fields)]`,
/// every key with the default named below), checked by `check`, and the argument of
/// [`crate::sim::simulate`]. The two periods stay optional so that a default is known as one
/// (the budget messages say so); [`SimSettings::resolved_control_period`] and
/// [`SimSettings::resolved_record_period`] are the values the run uses.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSettings {
    /// Simulated time, s (required).
    #[serde(deserialize_with = "de_num")]
    pub duration: f64,
    /// Integrator (default `auto`).
    #[serde(default = "auto", deserialize_with = "de_named")]
    pub integrator: IntegratorKind,
    /// Step (RK4, implicit) or first trial step / max step (dopri5), s (default 1e-3).
    #[serde(default = "default_step", deserialize_with = "de_num")]
    pub step: f64,
    /// Control update period, s; 0 = the law is evaluated at every integrator stage. `None`:
    /// the step. Discrete controllers always use their own sample time.
    #[serde(default, deserialize_with = "de_opt_num")]
    pub control_period: Option<f64>,
    /// Recording period, s. `None`: max(step, control period, duration / 2000).
    #[serde(default, deserialize_with = "de_opt_num")]
    pub record_period: Option<f64>,
    /// dopri5 relative tolerance (default 1e-8).
    #[serde(default = "default_rtol", deserialize_with = "de_num")]
    pub rtol: f64,
    /// dopri5 absolute tolerance (default 1e-10).
    #[serde(default = "default_atol", deserialize_with = "de_num")]
    pub atol: f64,
    /// |x_i| beyond this counts as divergence (default 1e6).
    #[serde(default = "default_divergence_limit", deserialize_with = "de_num")]
    pub divergence_limit: f64,
}

fn auto() -> IntegratorKind {
    IntegratorKind::Auto
}
fn default_step() -> f64 {
    1e-3
}
fn default_rtol() -> f64 {
    1e-8
}
fn default_atol() -> f64 {
    1e-10
}
fn default_divergence_limit() -> f64 {
    1e6
}

impl SimSettings {
    /// The control period the run uses: `control_period`, or the step when absent.
    pub fn resolved_control_period(&self) -> f64 {
        self.control_period.unwrap_or(self.step)
    }

    /// The recording period the run uses: `record_period`, or max(step, control period,
    /// duration / 2000) when absent.
    pub fn resolved_record_period(&self) -> f64 {
        self.record_period.unwrap_or_else(|| {
            self.step
                .max(self.resolved_control_period())
                .max(self.duration / 2000.0)
        })
    }
}

/// Settings for library use (not the scenario's defaults): 10 s of RK4 at 1 ms, control every
/// 1 ms, recorded every 10 ms.
impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            duration: 10.0,
            integrator: IntegratorKind::Rk4,
            step: 1e-3,
            control_period: Some(1e-3),
            record_period: Some(0.01),
            rtol: 1e-8,
            atol: 1e-10,
            divergence_limit: 1e6,
        }
    }
}

/// Checks what types cannot of the settings read from `[sim]` in `file`; returns the warnings
/// (a control period longer than the run).
pub(super) fn check(file: &str, sim: &SimSettings) -> Result<Vec<String>, SimError> {
    let err = |k: &str, reason: String| SimError::Scenario {
        file: file.to_string(),
        key: format!("sim.{k}"),
        reason,
    };
    let duration = sim.duration;
    positive_normal(duration).map_err(|r| err("duration", r))?;
    let step = sim.step;
    positive_normal(step).map_err(|r| err("step", r))?;
    if step > duration {
        return Err(err(
            "step",
            format!("must be in (0, duration], got {step} > sim.duration = {duration}"),
        ));
    }
    let mut warnings = Vec::new();
    if let Some(cp) = sim.control_period {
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
    if let Some(rp) = sim.record_period {
        positive_normal(rp).map_err(|r| err("record_period", r))?;
    }
    for (k, v) in [
        ("rtol", sim.rtol),
        ("atol", sim.atol),
        ("divergence_limit", sim.divergence_limit),
    ] {
        positive_normal(v).map_err(|r| err(k, r))?;
    }
    Ok(warnings)
}

//! The `[controller]` table: the controller family, its weights and its options.
//!
//! Contract: [`RawController`] is the table's schema (unknown keys refused); [`build`] checks
//! what the types cannot (positive times, `Q` and `R` present for the optimal-control kinds)
//! and fills the defaults: `gravity_compensation = true`, `input_limits = "urdf"`,
//! `on_failure = "stop"`, `route = "closed-form"`, `after_horizon = "receding"`. Sizes are
//! checked later, against the loaded plant ([`MatrixSpec::to_matrix`]).

use super::value::{below, num, vector, vector_error, Choice, Flag, Named, Num, Section};
use crate::SimError;
use ballast_control::{AfterHorizon, FailurePolicy, SddreRoute};
use nalgebra::DMatrix;
use serde::de::{self, Deserializer};
use serde::Deserialize;
use toml::Value;

/// Controller families (the `controller.kind` key). The scenario names are the variants' in
/// kebab case (`"pd-gravity"`), one spelling for serde and for strum's `parse`/`name`/[`ALL`](Self::ALL).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Deserialize,
    strum::EnumString,
    strum::IntoStaticStr,
    strum::VariantNames,
    strum::VariantArray,
    strum::EnumCount,
)]
#[serde(rename_all = "kebab-case")]
#[strum(serialize_all = "kebab-case")]
pub enum ControllerKind {
    /// Continuous LQR linearized at the target.
    Lqr,
    /// Discrete LQR (ZOH model at the target).
    Dlqr,
    /// Infinite-horizon SDRE (a CARE per evaluation).
    Sdre,
    /// Finite-horizon SDDRE (eq. 15).
    Sddre,
    /// Discrete finite-horizon SDRE (eqs. 24–33).
    Dsdre,
    /// PD plus gravity.
    PdGravity,
    /// Computed torque (feedback linearization).
    ComputedTorque,
}

impl ControllerKind {
    /// All kinds with their scenario names, in declaration order (derived: strum's names and
    /// variants, paired).
    pub const ALL: [(&'static str, ControllerKind); <ControllerKind as strum::EnumCount>::COUNT] = {
        let names = <ControllerKind as strum::VariantNames>::VARIANTS;
        let kinds = <ControllerKind as strum::VariantArray>::VARIANTS;
        let mut all = [("", ControllerKind::Lqr); <ControllerKind as strum::EnumCount>::COUNT];
        let mut i = 0;
        while i < all.len() {
            all[i] = (names[i], kinds[i]);
            i += 1;
        }
        all
    };

    /// Parses a scenario name (`"sdre"`, `"pd-gravity"`, ...).
    pub fn parse(s: &str) -> Option<Self> {
        s.parse().ok()
    }

    /// The scenario name.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

impl Choice for ControllerKind {
    fn unknown(name: &str) -> String {
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|(n, _)| *n).collect();
        format!(
            "unknown kind {name:?} (expected one of: {})",
            names.join(", ")
        )
    }
}

impl Choice for FailurePolicy {
    fn unknown(_: &str) -> String {
        "expected \"stop\" or \"hold\"".into()
    }
}

impl Choice for SddreRoute {
    fn unknown(_: &str) -> String {
        "expected \"closed-form\" or \"integration\"".into()
    }
}

impl Choice for AfterHorizon {
    fn unknown(_: &str) -> String {
        "expected \"receding\" or \"hold\"".into()
    }
}

/// A weight matrix as written: scalar (times identity), 1-D (diagonal) or 2-D (rows).
#[derive(Debug, Clone, PartialEq)]
pub enum MatrixSpec {
    /// `s · I`.
    Scalar(f64),
    /// `diag(v)`.
    Diag(Vec<f64>),
    /// Row-major rows.
    Rows(Vec<Vec<f64>>),
}

/// A number is a scalar, an array of numbers a diagonal, an array holding any array the rows
/// (every entry then an array of finite numbers; errors name `[i]` or `[i][j]`).
impl<'de> Deserialize<'de> for MatrixSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        match &v {
            Value::Array(a) if a.iter().any(|x| x.is_array()) => {
                let mut rows = Vec::with_capacity(a.len());
                for (i, r) in a.iter().enumerate() {
                    let row = vector(r).map_err(|(j, reason)| {
                        below(
                            &j.map_or(format!("[{i}]"), |j| format!("[{i}][{j}]")),
                            reason,
                        )
                    })?;
                    rows.push(row);
                }
                Ok(MatrixSpec::Rows(rows))
            }
            Value::Array(_) => vector(&v).map(MatrixSpec::Diag).map_err(vector_error),
            _ => num(&v).map(MatrixSpec::Scalar).map_err(de::Error::custom),
        }
    }
}

impl MatrixSpec {
    /// The `n × n` matrix, or an error naming `key` if the size is wrong.
    pub fn to_matrix(&self, file: &str, key: &str, n: usize) -> Result<DMatrix<f64>, SimError> {
        let err = |reason: String| SimError::Scenario {
            file: file.to_string(),
            key: key.to_string(),
            reason,
        };
        match self {
            MatrixSpec::Scalar(s) => Ok(DMatrix::identity(n, n) * *s),
            MatrixSpec::Diag(v) => {
                if v.len() != n {
                    return Err(err(format!(
                        "expected {n} diagonal entries (one per state/input), got {}",
                        v.len()
                    )));
                }
                Ok(DMatrix::from_diagonal(
                    &nalgebra::DVector::from_column_slice(v),
                ))
            }
            MatrixSpec::Rows(rows) => {
                if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                    let got = rows.iter().map(|r| r.len().to_string()).collect::<Vec<_>>();
                    return Err(err(format!(
                        "expected {n} rows of {n}, got {} rows of [{}]",
                        rows.len(),
                        got.join(", ")
                    )));
                }
                Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
            }
        }
    }
}

/// Actuator limits applied by the simulation to the controller's output.
#[derive(Debug, Clone, PartialEq)]
pub enum InputLimits {
    /// From the URDF effort limits (arms); no clipping on inputs for vehicles (rotor limits act).
    Urdf,
    /// No limits.
    None,
    /// Explicit `[lo, hi]` per input.
    Explicit(Vec<(f64, f64)>),
}

/// `"urdf"`, `"none"` or `[[lo, hi], ...]` with `lo <= hi`.
impl<'de> Deserialize<'de> for InputLimits {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(s) if s == "urdf" => Ok(InputLimits::Urdf),
            Value::String(s) if s == "none" => Ok(InputLimits::None),
            Value::Array(a) => {
                let mut v = Vec::with_capacity(a.len());
                for (i, pair) in a.iter().enumerate() {
                    let p2 = vector(pair).map_err(|(_, r)| {
                        de::Error::custom(format!("entry {i}: {r} (expected [lo, hi])"))
                    })?;
                    if p2.len() != 2 || p2[0] > p2[1] {
                        return Err(de::Error::custom(format!(
                            "entry {i}: expected [lo, hi] with lo <= hi"
                        )));
                    }
                    v.push((p2[0], p2[1]));
                }
                Ok(InputLimits::Explicit(v))
            }
            _ => Err(de::Error::custom(
                "expected \"urdf\", \"none\" or [[lo, hi], ...]",
            )),
        }
    }
}

/// `controller.steps`: a positive integer, written as an integer or an integral float.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Steps(pub usize);

impl<'de> Deserialize<'de> for Steps {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = Num::deserialize(d)?.0;
        if s >= 1.0 && s.fract() == 0.0 {
            Ok(Steps(s as usize))
        } else {
            Err(de::Error::custom(format!(
                "expected a positive integer, got {s}"
            )))
        }
    }
}

/// The `[controller]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    /// Controller family.
    pub kind: ControllerKind,
    /// Add g(q) to the optimal law (the paper's gravity compensation). Default true.
    pub gravity_compensation: bool,
    /// State weight (n × n).
    pub q: Option<MatrixSpec>,
    /// Input weight (m × m).
    pub r: Option<MatrixSpec>,
    /// Terminal weight (n × n), finite-horizon kinds.
    pub f: Option<MatrixSpec>,
    /// Horizon t_f, s (finite-horizon kinds; default: `sim.duration`).
    pub horizon: Option<f64>,
    /// Sample time Ts, s (discrete kinds).
    pub sample_time: Option<f64>,
    /// Number of control moves N (discrete finite horizon).
    pub steps: Option<usize>,
    /// Actuator limits.
    pub input_limits: InputLimits,
    /// Proportional gains (PD / computed torque), 1-D per joint or scalar.
    pub kp: Option<MatrixSpec>,
    /// Derivative gains.
    pub kd: Option<MatrixSpec>,
    /// `on_failure`: `"hold"` (keep the last good gain) or `"stop"` (default) when a Riccati
    /// solve fails.
    pub on_failure: FailurePolicy,
    /// `route` of SDDRE: `"closed-form"` (default) or `"integration"` (at
    /// [`SddreRoute::DEFAULT_INTEGRATION_RTOL`]).
    pub route: SddreRoute,
    /// `after_horizon` (`sddre`, `dsdre`): `"receding"` (the scenario's default: the
    /// time-to-go is the full horizon again) or `"hold"` (keep the terminal gain, K = F).
    pub after_horizon: AfterHorizon,
}

/// Schema of `[controller]`: every key, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawController {
    pub kind: Named<ControllerKind>,
    pub gravity_compensation: Option<Flag>,
    #[serde(rename = "Q")]
    pub q: Option<MatrixSpec>,
    #[serde(rename = "R")]
    pub r: Option<MatrixSpec>,
    #[serde(rename = "F")]
    pub f: Option<MatrixSpec>,
    pub horizon: Option<Num>,
    pub sample_time: Option<Num>,
    pub steps: Option<Steps>,
    pub input_limits: Option<InputLimits>,
    pub kp: Option<MatrixSpec>,
    pub kd: Option<MatrixSpec>,
    pub on_failure: Option<Named<FailurePolicy>>,
    pub route: Option<Named<SddreRoute>>,
    pub after_horizon: Option<Named<AfterHorizon>>,
}

impl RawController {
    /// Whether the key `key` (a schema field name, e.g. `"F"`) was given.
    pub fn given(&self, key: &str) -> bool {
        match key {
            "kind" => true,
            "gravity_compensation" => self.gravity_compensation.is_some(),
            "Q" => self.q.is_some(),
            "R" => self.r.is_some(),
            "F" => self.f.is_some(),
            "horizon" => self.horizon.is_some(),
            "sample_time" => self.sample_time.is_some(),
            "steps" => self.steps.is_some(),
            "input_limits" => self.input_limits.is_some(),
            "kp" => self.kp.is_some(),
            "kd" => self.kd.is_some(),
            "on_failure" => self.on_failure.is_some(),
            "route" => self.route.is_some(),
            "after_horizon" => self.after_horizon.is_some(),
            _ => false,
        }
    }
}

/// `Ok` for a positive normal number; the reason otherwise (negative, zero, subnormal).
pub(super) fn positive_normal(v: f64) -> Result<(), String> {
    if v <= 0.0 {
        Err(format!("must be > 0, got {v}"))
    } else if !v.is_normal() {
        Err(format!(
            "{v:e} is subnormal (below {:e}); give a normal positive number",
            f64::MIN_POSITIVE
        ))
    } else {
        Ok(())
    }
}

/// The checked controller of `raw` (read from `file`).
pub(super) fn build(file: &str, table: Section<RawController>) -> Result<ControllerSpec, SimError> {
    let err = |k: &str, reason: String| SimError::Scenario {
        file: file.to_string(),
        key: format!("controller.{k}"),
        reason,
    };
    let raw = table.value.clone();
    let kind = raw.kind.0;
    let horizon = raw.horizon.map(|x| x.0);
    let sample_time = raw.sample_time.map(|x| x.0);
    for (k, v) in [("horizon", horizon), ("sample_time", sample_time)] {
        if let Some(v) = v {
            positive_normal(v).map_err(|r| err(k, r))?;
        }
    }
    table.finish(file, "controller")?;
    let needs_qr = !matches!(
        kind,
        ControllerKind::PdGravity | ControllerKind::ComputedTorque
    );
    for (k, given) in [("Q", raw.q.is_some()), ("R", raw.r.is_some())] {
        if needs_qr && !given {
            return Err(err(
                k,
                format!("missing (required for kind {:?})", kind.name()),
            ));
        }
    }
    Ok(ControllerSpec {
        kind,
        gravity_compensation: raw.gravity_compensation.is_none_or(|g| g.0),
        q: raw.q,
        r: raw.r,
        f: raw.f,
        horizon,
        sample_time,
        steps: raw.steps.map(|s| s.0),
        input_limits: raw.input_limits.unwrap_or(InputLimits::Urdf),
        kp: raw.kp,
        kd: raw.kd,
        on_failure: raw.on_failure.map_or_else(FailurePolicy::default, |x| x.0),
        route: raw.route.map_or_else(SddreRoute::default, |x| x.0),
        after_horizon: raw.after_horizon.map_or(AfterHorizon::Receding, |x| x.0),
    })
}

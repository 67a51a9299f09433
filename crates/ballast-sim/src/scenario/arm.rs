//! A fixed-base arm from a URDF: the arm keys of `[plant]` and the joint-limit policy.
//!
//! Contract: [`build`] turns the arm keys of [`super::plant::RawPlant`] into
//! [`PlantSpec::Arm`]: `lock` (joint = value), `tip`, `base` (needs `tip`: a base→tip chain),
//! `enforce_mimic` (default false), `gravity` (m/s², default (0, 0, −9.81)), `damping`
//! (`"urdf"` default, `"none"`, or one value per joint). [`check_joint_limits`] applies
//! `plant.joint_limits` to an initial or target q once the URDF is loaded.

use super::plant::{err, get, PlantSpec, RawPlant};
use super::state::check_len;
use super::value::{vector, Choice};
use crate::SimError;
use ballast_dynamics::Damping;
use serde::de::{self, Deserializer};
use serde::Deserialize;
use std::path::Path;
use toml::Value;

/// `plant.damping`: `"urdf"`, `"none"` or `[d1, ...]` (one value per joint).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct DampingSpec(pub Damping);

impl<'de> Deserialize<'de> for DampingSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(x) if x == "urdf" => Ok(DampingSpec(Damping::Urdf)),
            Value::String(x) if x == "none" => Ok(DampingSpec(Damping::None)),
            v @ Value::Array(_) => vector(&v)
                .map(|v| DampingSpec(Damping::Values(v)))
                .map_err(|(_, r)| de::Error::custom(r)),
            _ => Err(de::Error::custom(
                "expected \"urdf\", \"none\" or one value per joint [d1, ...]",
            )),
        }
    }
}

/// The checked [`PlantSpec::Arm`] of `raw` (its `urdf` given), the URDF path against `base`.
pub(super) fn build(file: &str, base: &Path, raw: RawPlant) -> Result<PlantSpec, SimError> {
    let lock = get(file, "lock", raw.lock)?;
    let tip = get(file, "tip", raw.tip)?.map(|t| t.0);
    let base_link = get(file, "base", raw.base)?.map(|t| t.0);
    let enforce_mimic = get(file, "enforce_mimic", raw.enforce_mimic)?.is_some_and(|f| f.0);
    if base_link.is_some() && tip.is_none() {
        return Err(err(
            file,
            "base",
            "a base->tip chain needs `plant.tip` (the tip link) as well",
        ));
    }
    let gravity = match get(file, "gravity", raw.gravity)? {
        None => [0.0, 0.0, -9.81],
        Some(g) => {
            check_len(file, "plant.gravity", &g.0, 3, "x, y, z in m/s^2")?;
            [g.0[0], g.0[1], g.0[2]]
        }
    };
    let damping = get(file, "damping", raw.damping)?.map_or(Damping::Urdf, |d| d.0);
    Ok(PlantSpec::Arm {
        urdf: base.join(raw.urdf.map(|u| u.0).unwrap_or_default()),
        lock: lock
            .map(|l| l.0.into_iter().map(|(j, x)| (j, x.0)).collect())
            .unwrap_or_default(),
        tip,
        base: base_link,
        enforce_mimic,
        gravity,
        damping,
    })
}

/// `plant.joint_limits`: an initial or target coordinate outside the URDF position limits is an
/// error (`"error"`, the default) or a warning (`"warn"`). On joints without limits (continuous)
/// |q| > [`UNLIMITED_JOINT_BOUND`] rad is an error either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
pub enum JointLimitPolicy {
    /// Refuse the scenario.
    #[default]
    #[serde(rename = "error")]
    Error,
    /// Warn and run.
    #[serde(rename = "warn")]
    Warn,
}

impl Choice for JointLimitPolicy {
    fn unknown(name: &str) -> String {
        format!("unknown {name:?} (expected \"error\" or \"warn\")")
    }
}

/// Largest |q| accepted on a joint without position limits, rad (or m).
pub const UNLIMITED_JOINT_BOUND: f64 = 1e3;

/// Checks `q` (the vector under `key`) against the position limits `lo`, `hi` of the joints
/// `names`. Returns the warnings (policy `Warn`) or the error naming the key and joint.
pub fn check_joint_limits(
    file: &str,
    key: &str,
    q: &[f64],
    lo: &[f64],
    hi: &[f64],
    names: &[String],
    policy: JointLimitPolicy,
) -> Result<Vec<String>, SimError> {
    let err = |i: usize, reason: String| SimError::Scenario {
        file: file.to_string(),
        key: format!("{key}[{i}]"),
        reason,
    };
    let mut warnings = Vec::new();
    for (i, &v) in q.iter().enumerate() {
        let (l, h) = (
            lo.get(i).copied().unwrap_or(f64::NEG_INFINITY),
            hi.get(i).copied().unwrap_or(f64::INFINITY),
        );
        let name = names.get(i).map_or("?", |s| s.as_str());
        if !(l.is_finite() && h.is_finite()) && v.abs() > UNLIMITED_JOINT_BOUND {
            return Err(err(
                i,
                format!(
                    "{v} on joint {name:?} (no position limits): |q| must be <= {UNLIMITED_JOINT_BOUND}"
                ),
            ));
        }
        if v < l || v > h {
            let msg = format!(
                "{v} is outside the URDF limits [{l}, {h}] of joint {name:?} \
                 (plant.joint_limits = \"warn\" to run anyway)"
            );
            match policy {
                JointLimitPolicy::Error => return Err(err(i, msg)),
                JointLimitPolicy::Warn => warnings.push(format!("`{key}[{i}]`: {msg}")),
            }
        }
    }
    Ok(warnings)
}

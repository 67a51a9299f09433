//! The values of an arm's `[plant]` keys and the joint-limit policy.
//!
//! Contract: [`DampingSpec`] reads `plant.damping` (`"urdf"` default, `"none"`, or one value
//! per joint); [`JointLimitPolicy`] is `plant.joint_limits`; [`check_joint_limits`] applies it
//! to an initial or target q once the URDF is loaded (|q| ≤ [`UNLIMITED_JOINT_BOUND`] on
//! joints without limits). The table itself is read in `super::plant`, below which this file
//! sits.

use super::value::{vector, Choice};
use crate::SimError;
use ballast_dynamics::Damping;
use serde::de::{self, Deserializer};
use serde::Deserialize;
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

//! The values of a multirotor's `[plant]` keys.
//!
//! Contract: `allocation` (`"clip"`, the paper's eq. 43, default, or `"desaturate"`),
//! `rotor_limits_rpm` ([`RotorLimits`]: `"vehicle"`, the file's band, default; `"none"`:
//! (0, ∞); `[lo, hi]` rpm with 0 ≤ lo < hi), `mixer_force` (`"body"` default or
//! `"world_unrotated"`), `dynamics` ([`VehicleDynamics`]: `"rigid_body"` default or
//! `"hover"`), each refused with the reference's wording. The table itself is read in
//! `super::plant`, below which this file sits.

use super::value::{vector, Choice};
use ballast_multirotor::{AllocationStrategy, MixerForceInput};
use serde::de::{self, Deserializer};
use serde::Deserialize;
use toml::Value;

/// `plant.dynamics`: what the simulator flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
pub enum VehicleDynamics {
    /// The full Newton–Euler rigid body flown by the rotor speeds (default).
    #[default]
    #[serde(rename = "rigid_body")]
    RigidBody,
    /// The hover/SDC model of eq. 38 flown by the commanded u, held over the control period;
    /// the rotor speeds are only reported.
    #[serde(rename = "hover")]
    Hover,
}

impl Choice for VehicleDynamics {
    fn unknown(_: &str) -> String {
        "expected \"rigid_body\" or \"hover\"".into()
    }
}

impl Choice for AllocationStrategy {
    fn unknown(_: &str) -> String {
        "expected \"clip\" or \"desaturate\"".into()
    }
}

impl Choice for MixerForceInput {
    fn unknown(_: &str) -> String {
        "expected \"body\" or \"world_unrotated\"".into()
    }
}

/// `plant.rotor_limits_rpm`: `None` for the vehicle file's band, else `(lo, hi)` in rpm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RotorLimits(pub Option<(f64, f64)>);

impl<'de> Deserialize<'de> for RotorLimits {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(x) if x == "vehicle" => Ok(RotorLimits(None)),
            Value::String(x) if x == "none" => Ok(RotorLimits(Some((0.0, f64::INFINITY)))),
            v => {
                let lh = vector(&v).map_err(|(_, r)| de::Error::custom(r))?;
                if lh.len() != 2 || !(0.0 <= lh[0] && lh[0] < lh[1]) {
                    return Err(de::Error::custom(
                        "expected \"vehicle\", \"none\" or [lo, hi] with 0 <= lo < hi",
                    ));
                }
                Ok(RotorLimits(Some((lh[0], lh[1]))))
            }
        }
    }
}

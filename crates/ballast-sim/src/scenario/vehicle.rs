//! A multirotor from a vehicle file: the vehicle keys of `[plant]`.
//!
//! Contract: [`build`] turns the vehicle keys of [`super::plant::RawPlant`] into
//! [`PlantSpec::Vehicle`]: `allocation` (`"clip"`, the paper's eq. 43, default, or
//! `"desaturate"`), `rotor_limits_rpm` (`"vehicle"`: the file's band, default; `"none"`:
//! (0, ∞); `[lo, hi]` rpm with 0 ≤ lo < hi), `mixer_force` (`"body"` default or
//! `"world_unrotated"`), `dynamics` (`"rigid_body"` default or `"hover"`).

use super::plant::{get, PlantSpec, RawPlant};
use super::value::{vector, Choice};
use crate::SimError;
use ballast_multirotor::{AllocationStrategy, MixerForceInput};
use serde::de::{self, Deserializer};
use serde::Deserialize;
use std::path::Path;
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

/// The checked [`PlantSpec::Vehicle`] of `raw` (its `vehicle` given), the file path against
/// `base`.
pub(super) fn build(file: &str, base: &Path, raw: RawPlant) -> Result<PlantSpec, SimError> {
    let allocation = get(file, "allocation", raw.allocation)?;
    let rotor_limits_rpm = get(file, "rotor_limits_rpm", raw.rotor_limits_rpm)?;
    let mixer_force = get(file, "mixer_force", raw.mixer_force)?;
    let dynamics = get(file, "dynamics", raw.dynamics)?;
    Ok(PlantSpec::Vehicle {
        path: base.join(raw.vehicle.map(|v| v.0).unwrap_or_default()),
        allocation: allocation.map_or_else(AllocationStrategy::default, |x| x.0),
        rotor_limits_rpm: rotor_limits_rpm.and_then(|r| r.0),
        mixer_force: mixer_force.map_or_else(MixerForceInput::default, |x| x.0),
        dynamics: dynamics.map_or_else(VehicleDynamics::default, |x| x.0),
    })
}

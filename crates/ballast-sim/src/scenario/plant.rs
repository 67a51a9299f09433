//! The `[plant]` table: an arm from a URDF or a multirotor from a vehicle file.
//!
//! Contract: [`RawPlant`] is the table's schema, the keys of both plant families (unknown keys
//! refused); [`build`] requires exactly one of `urdf` and `vehicle`, refuses the other family's
//! keys (`only valid with …`, whatever their value: the family keys are [`Lazy`], read only
//! once they apply) and hands the rest to [`super::arm`] or [`super::vehicle`].
//! Relative paths are resolved against the scenario file's directory.

use super::arm::{self, DampingSpec, JointLimitPolicy};
use super::value::{Flag, Lazy, Named, Num, Tbl, Text, Vector};
use super::vehicle::{self, RotorLimits, VehicleDynamics};
use crate::SimError;
use ballast_multirotor::{AllocationStrategy, MixerForceInput};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The plant to simulate.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantSpec {
    /// A fixed-base arm from a URDF file.
    Arm {
        /// URDF path (resolved relative to the scenario file).
        urdf: PathBuf,
        /// Joints locked at a value (removed from the state).
        lock: Vec<(String, f64)>,
        /// Tip frame for tip errors and `target.tip_position`; `None`: the model's default tip.
        tip: Option<String>,
        /// Base link of a base→tip chain (`plant.base`): the link welded to the world; joints off
        /// the path to `tip` are locked. `None`: the URDF root.
        base: Option<String>,
        /// Couple `<mimic>` joints (`plant.enforce_mimic`, default false: independent joints).
        enforce_mimic: bool,
        /// World gravity, m/s² (default (0, 0, −9.81)).
        gravity: [f64; 3],
        /// Joint damping (`plant.damping`: `"urdf"` default, `"none"`, or one value per joint).
        damping: ballast_dynamics::Damping,
    },
    /// A multirotor from a vehicle TOML file (`ballast_multirotor::VehicleParams`).
    Vehicle {
        /// Vehicle file (resolved relative to the scenario file).
        path: PathBuf,
        /// Rotor allocation: `"clip"` (the paper's eq. 43) or `"desaturate"`.
        allocation: AllocationStrategy,
        /// Rotor-speed limits: `None` = the vehicle file's band; `Some((lo, hi))` in rpm
        /// (`rotor_limits_rpm = "none"` gives `(0, ∞)`).
        rotor_limits_rpm: Option<(f64, f64)>,
        /// `plant.mixer_force`: `"body"` (default, F_B) or `"world_unrotated"` (the world force
        /// R F_B fed to the mixer unrotated: the paper's Fig. 12 reading,
        /// `ballast_multirotor::MixerForceInput`).
        mixer_force: MixerForceInput,
        /// `plant.dynamics`: `"rigid_body"` (default: the full Newton–Euler model flown by the
        /// rotor speeds) or `"hover"` (the hover/SDC model of eq. 38 flown by the commanded u,
        /// held over the control period; the rotor speeds are only reported).
        dynamics: VehicleDynamics,
    },
}

/// Schema of `[plant]`: every key of both families, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlant {
    pub urdf: Option<Text>,
    pub vehicle: Option<Text>,
    pub lock: Option<Lazy<Tbl<BTreeMap<String, Num>>>>,
    pub tip: Option<Lazy<Text>>,
    pub base: Option<Lazy<Text>>,
    pub enforce_mimic: Option<Lazy<Flag>>,
    pub gravity: Option<Lazy<Vector>>,
    pub damping: Option<Lazy<DampingSpec>>,
    pub allocation: Option<Lazy<Named<AllocationStrategy>>>,
    pub rotor_limits_rpm: Option<Lazy<RotorLimits>>,
    pub mixer_force: Option<Lazy<Named<MixerForceInput>>>,
    pub dynamics: Option<Lazy<Named<VehicleDynamics>>>,
    pub joint_limits: Option<Named<JointLimitPolicy>>,
}

/// The value of the family key `plant.<key>`, read now.
pub(super) fn get<T: serde::de::DeserializeOwned>(
    file: &str,
    key: &str,
    v: Option<Lazy<T>>,
) -> Result<Option<T>, SimError> {
    v.map(|v| v.get(file, &format!("plant.{key}"))).transpose()
}

/// The `plant.<key>` error.
pub(super) fn err(file: &str, key: &str, reason: impl Into<String>) -> SimError {
    SimError::Scenario {
        file: file.to_string(),
        key: format!("plant.{key}"),
        reason: reason.into(),
    }
}

/// Refuses the keys of `given` that are set, in order, as `only valid with `<family>``.
fn refuse(file: &str, given: &[(&str, bool)], family: &str) -> Result<(), SimError> {
    match given.iter().find(|(_, g)| *g) {
        Some((k, _)) => Err(err(file, k, format!("only valid with `{family}`"))),
        None => Ok(()),
    }
}

/// The checked plant of `raw` and the joint-limit policy; relative paths against `base`.
pub(super) fn build(
    file: &str,
    base: &Path,
    raw: RawPlant,
) -> Result<(PlantSpec, JointLimitPolicy), SimError> {
    let joint_limits = raw
        .joint_limits
        .map_or_else(JointLimitPolicy::default, |x| x.0);
    match (&raw.urdf, &raw.vehicle) {
        (Some(_), Some(_)) => Err(err(
            file,
            "vehicle",
            "give either `urdf` or `vehicle`, not both",
        )),
        (None, None) => Err(err(file, "urdf", "missing: give `urdf` or `vehicle`")),
        (Some(_), None) => {
            let vehicle_keys = [
                ("allocation", raw.allocation.is_some()),
                ("rotor_limits_rpm", raw.rotor_limits_rpm.is_some()),
                ("mixer_force", raw.mixer_force.is_some()),
                ("dynamics", raw.dynamics.is_some()),
            ];
            let plant = arm::build(file, base, raw)?;
            refuse(file, &vehicle_keys, "vehicle")?;
            Ok((plant, joint_limits))
        }
        (None, Some(_)) => {
            refuse(
                file,
                &[
                    ("lock", raw.lock.is_some()),
                    ("tip", raw.tip.is_some()),
                    ("base", raw.base.is_some()),
                    ("enforce_mimic", raw.enforce_mimic.is_some()),
                    ("gravity", raw.gravity.is_some()),
                    ("joint_limits", raw.joint_limits.is_some()),
                    ("damping", raw.damping.is_some()),
                ],
                "urdf",
            )?;
            Ok((vehicle::build(file, base, raw)?, joint_limits))
        }
    }
}

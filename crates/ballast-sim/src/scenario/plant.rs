//! The `[plant]` table: an arm from a URDF or a multirotor from a vehicle file.
//!
//! Contract: [`RawPlant`] is the table's schema, the keys of both plant families (unknown keys
//! refused); [`build`] requires exactly one of `urdf` and `vehicle`, refuses the other family's
//! keys (`only valid with …`, whatever their value: the family keys are [`Lazy`], read only
//! once they apply) and reads the rest into [`PlantSpec::Arm`] (`lock` (joint = value), `tip`,
//! `base` (needs `tip`: a base→tip chain), `enforce_mimic` (default false), `gravity` (m/s²,
//! default (0, 0, −9.81)), `damping`) or [`PlantSpec::Vehicle`] (`allocation`,
//! `rotor_limits_rpm`, `mixer_force`, `dynamics`), with the value types of `super::arm` and
//! `super::vehicle`. Relative paths are resolved against the scenario file's directory.

use super::arm::{DampingSpec, JointLimitPolicy};
use super::state::check_len;
use super::value::{Flag, Lazy, Named, Num, Tbl, Text, Vector};
use super::vehicle::{RotorLimits, VehicleDynamics};
use crate::SimError;
use ballast_dynamics::Damping;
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
            let plant = build_arm(file, base, raw)?;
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
            Ok((build_vehicle(file, base, raw)?, joint_limits))
        }
    }
}

/// The checked [`PlantSpec::Arm`] of `raw` (its `urdf` given), the URDF path against `base`.
fn build_arm(file: &str, base: &Path, raw: RawPlant) -> Result<PlantSpec, SimError> {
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

/// The checked [`PlantSpec::Vehicle`] of `raw` (its `vehicle` given), the file path against
/// `base`.
fn build_vehicle(file: &str, base: &Path, raw: RawPlant) -> Result<PlantSpec, SimError> {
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

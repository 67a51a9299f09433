//! The values of the `[truth]` table: what differs between the simulated plant and the
//! controller's model (payload, link scales, added friction, input gain and delay for arms;
//! mass, inertia, rotor constants and efficiencies for vehicles). The scenario schema reads and
//! bounds them (`crate::scenario`, its `truth.rs`: factors > 0, frictions ≥ 0); their lengths
//! against the joints are checked here, once the model is known ([`TruthSpec::per_joint`]).

use crate::SimError;
use nalgebra::DVector;
use std::collections::BTreeMap;

/// A factor for every link, or per named link.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkScale {
    /// The same factor for every link.
    All(f64),
    /// Link name → factor (others 1).
    Links(BTreeMap<String, f64>),
}

impl LinkScale {
    pub(super) fn factor(&self, link: &str) -> f64 {
        match self {
            LinkScale::All(s) => *s,
            LinkScale::Links(m) => m.get(link).copied().unwrap_or(1.0),
        }
    }
}

/// A payload welded to a frame of the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Payload {
    /// kg (> 0).
    pub mass: f64,
    /// Link or joint frame it is welded to (`None`: the scenario's tip).
    pub frame: Option<String>,
    /// CoM in that frame, m.
    pub com: [f64; 3],
    /// [ixx, ixy, ixz, iyy, iyz, izz] about the CoM, kg m².
    pub inertia: [f64; 6],
}

/// `[truth]`: the simulated plant's own parameters (see the module docs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TruthSpec {
    /// Arms: payload.
    pub payload: Option<Payload>,
    /// Arms: link mass factors.
    pub link_mass_scale: Option<LinkScale>,
    /// Arms: link inertia factors.
    pub link_inertia_scale: Option<LinkScale>,
    /// Arms: added viscous damping (`damping`), per joint (len 1 = all joints).
    pub damping: Option<Vec<f64>>,
    /// Arms: added viscous friction (`viscous`), per joint.
    pub viscous: Option<Vec<f64>>,
    /// Arms: Coulomb friction, per joint.
    pub coulomb: Option<Vec<f64>>,
    /// Arms: input gain, per joint.
    pub input_gain: Option<Vec<f64>>,
    /// Arms: input delay, s.
    pub input_delay: Option<f64>,
    /// Vehicles: mass factor.
    pub mass_scale: Option<f64>,
    /// Vehicles: inertia factor.
    pub inertia_scale: Option<f64>,
    /// Vehicles: lift-constant factor.
    pub thrust_coefficient_scale: Option<f64>,
    /// Vehicles: reaction-torque-constant factor.
    pub drag_coefficient_scale: Option<f64>,
    /// Vehicles: per rotor efficiency.
    pub rotor_efficiency: Option<Vec<f64>>,
}

/// The `truth.<key>` error.
pub(super) fn err(file: &str, key: &str, reason: impl Into<String>) -> SimError {
    SimError::Scenario {
        file: file.into(),
        key: format!("truth.{key}"),
        reason: reason.into(),
    }
}

impl TruthSpec {
    /// True when the arm's URDF itself changes (payload or link scales).
    pub fn changes_urdf(&self) -> bool {
        self.payload.is_some()
            || self.link_mass_scale.is_some()
            || self.link_inertia_scale.is_some()
    }

    /// A per-joint vector (scalar broadcast) of `n`, or `default`.
    pub fn per_joint(
        file: &str,
        key: &str,
        v: &Option<Vec<f64>>,
        n: usize,
        default: f64,
    ) -> Result<DVector<f64>, SimError> {
        match v {
            None => Ok(DVector::from_element(n, default)),
            Some(v) if v.len() == 1 => Ok(DVector::from_element(n, v[0])),
            Some(v) if v.len() == n => Ok(DVector::from_column_slice(v)),
            Some(v) => Err(err(
                file,
                key,
                format!(
                    "expected a number or {n} values (one per joint), got {}",
                    v.len()
                ),
            )),
        }
    }
}

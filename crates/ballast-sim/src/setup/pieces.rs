//! The pieces of a run, as [`build`](super::build) assembles them: the [`Setup`] (plant,
//! controller, actuator, initial and target state, settings) and the [`PlantInfo`] the summary
//! and the figures need; the scenario error helper [`scen_err`].

use crate::sim::{Actuator, SimSettings};
use crate::SimError;
use ballast_control::{Controller, Plant};
use ballast_dynamics::{FrameId, Model};
use ballast_multirotor::VehicleParams;
use nalgebra::DVector;
use std::sync::Arc;

/// What the summary and the figures need of an aerial manipulator.
pub struct AerialInfo {
    /// The floating-base model.
    pub model: Arc<Model>,
    /// Rotor centres in the base frame, m.
    pub rotor_positions: Vec<[f64; 3]>,
    /// Per-rotor band, rpm.
    pub rotor_band_rpm: Vec<(f64, f64)>,
    /// Speed of every rotor at hover with the arm at the target (unconstrained allocation of
    /// g(x_des)), rpm (mean over rotors).
    pub hover_rpm: f64,
    /// Frame drawn as the arm's end (the model's default tip), if it has one.
    pub tip: Option<FrameId>,
    /// Number of arm joints.
    pub joints: usize,
}

/// What kind of plant a run has, with what the summary needs.
pub enum PlantInfo {
    /// An arm.
    Arm {
        /// The model (shared).
        model: Arc<Model>,
        /// Tip frame.
        tip: FrameId,
        /// Tip frame name.
        tip_name: String,
        /// The point asked for in `target.tip_position`, if any.
        tip_target: Option<[f64; 3]>,
    },
    /// A multirotor.
    Vehicle {
        /// Parameters.
        params: VehicleParams,
        /// Level-hover rotor speed, rpm (unconstrained allocation of [0, 0, m g, 0, 0, 0]).
        hover_rpm: f64,
    },
    /// A multibody vehicle (airframe + arm on a floating base; built by `setup::aerial`).
    Aerial(Box<AerialInfo>),
}

/// Everything a run needs.
pub struct Setup {
    /// Scenario name.
    pub name: String,
    /// The plant the controller sees.
    pub plant: Box<dyn Plant + Send>,
    /// The controller.
    pub controller: Box<dyn Controller + Send>,
    /// Between controller and truth.
    pub actuator: Box<dyn Actuator + Send>,
    /// Initial state.
    pub x0: DVector<f64>,
    /// Target state.
    pub x_des: DVector<f64>,
    /// State names.
    pub state_names: Vec<String>,
    /// Simulation settings.
    pub settings: SimSettings,
    /// Plant kind and details.
    pub info: PlantInfo,
    /// Loader warnings (URDF).
    pub warnings: Vec<String>,
    /// Arms: the rest offset predicted from the gravity mismatch at the target through the
    /// linearised loop (`crate::truth::predicted_offset`), rad.
    pub predicted_offset: Option<Vec<f64>>,
    /// Spectral radius of the closed loop sampled under the zero-order hold
    /// ([`sampled_loop_spectral_radius`](crate::setup::sampled_loop_spectral_radius)); `None` under continuous control.
    pub sampled_loop_spectral_radius: Option<f64>,
}

/// A [`SimError::Scenario`] naming `file`, the dotted `key` and the `reason`.
pub(crate) fn scen_err(file: &str, key: &str, reason: impl Into<String>) -> SimError {
    SimError::Scenario {
        file: file.into(),
        key: key.into(),
        reason: reason.into(),
    }
}

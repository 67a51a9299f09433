//! ballast-multirotor: a fully-actuated tilted-rotor multirotor (the paper's hexacopter, Section
//! 5.2): rotor geometry, allocation matrix, rotor-speed saturation, and vehicle models.
#![warn(missing_docs)]

mod error;
pub mod geometry;
pub mod kinematics;
pub mod mixer;
pub mod model;
mod params;
mod plant;

pub use error::MultirotorError;
pub use mixer::{AllocationReport, AllocationStrategy, AllocationWeights, Mixer};
pub use model::{ActuatedVehicle, AllocationStats, HoverModel, RigidBodyModel, State};
pub use params::{rad_s_to_rpm, rpm_to_rad_s, Spin, VehicleParams};

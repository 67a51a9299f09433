//! # ballast-multirotor
//!
//! A fully-actuated tilted-rotor multirotor (the paper's hexacopter, Section 5.2): rotor geometry
//! and the allocation matrix M_X ([`geometry`]), the mixer with rotor-speed saturation
//! ω_min ≤ ω ≤ ω_max ([`Mixer`]: the paper's clipping or a bounded least squares that keeps the
//! torque), and the vehicle models ([`model`]): the full rigid body, the paper's hover model
//! (eq. 38) with its unified SDC (eq. 39) for `ballast_control`, and the [`ActuatedVehicle`] that
//! puts the mixer between the controller and the rigid body. The multibody vehicle (airframe and
//! arm from a URDF, rotors from a list) is [`aerial`].
//!
//! Typed models only: this crate reads no files. Vehicle files (TOML) are read by `ballast-sim`
//! (`ballast_sim::setup::vehicle_file`); with the `serde` feature [`VehicleParams`],
//! [`RotorSpec`] and the option enums derive `Deserialize` for it.
//!
//! Conventions (details in `docs/multirotor.md`): world Z up, gravity −g e3; body x along arm 1;
//! state x = [x, y, z, φ, θ, ψ, u, v, w, p, q, r] (world position, ZYX Euler angles, body
//! velocity, body rates); controller input u = [F_B; τ_η] (body force in N, generalized torque on
//! the Euler angles in N m); the mixer receives the body wrench [F_B; τ_B], τ_B = W⁻ᵀ τ_η.
//!
//! ```
//! use ballast_control::Plant;
//! use ballast_multirotor::{
//!     rad_s_to_rpm, ActuatedVehicle, AllocationStrategy, Mixer, State, VehicleParams,
//! };
//! use nalgebra::{DVector, Vector6};
//!
//! // Table 1 (also in models/hexacopter.toml).
//! let p = VehicleParams::default();
//! let mut mixer = Mixer::new(&p, AllocationStrategy::BoundedLeastSquares)?;
//! assert_eq!(mixer.conditioning().rank, 6);
//!
//! // Level hover: six equal speeds, 6 k ω² cos α cos β = m g → 2829.3 rpm.
//! let mg = p.mass * p.gravity;
//! let r = mixer.allocate(&Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0))?;
//! assert!((rad_s_to_rpm(r.omega[0]) - 2829.3).abs() < 0.1);
//!
//! // A lateral force of 1 N does not fit the band [2700, 2970] rpm: some rotors saturate, the
//! // report says which and what is left unallocated; the torque (zero) is kept.
//! let r = mixer.allocate(&Vector6::new(1.0, 0.0, mg, 0.0, 0.0, 0.0))?;
//! assert!(r.saturated());
//! assert!(r.unallocated.fixed_rows::<3>(3).norm() < 1e-6);
//!
//! // The vehicle as a ballast_control plant: hover-model SDC, truth = mixer + rigid body.
//! let mut v = ActuatedVehicle::new(&p, AllocationStrategy::Clip)?;
//! let x = DVector::zeros(12);
//! let mut g = DVector::zeros(6);
//! v.gravity(&x, &mut g)?; // [0, 0, m g, 0, 0, 0] at level attitude
//! let mut xdot = DVector::zeros(12);
//! v.dynamics(&x, &g, &mut xdot)?;
//! assert!(xdot.norm() < 1e-12); // gravity-compensated hover is an equilibrium
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod aerial;
pub mod allocation;
mod error;
pub mod geometry;
pub mod kinematics;
pub mod mixer;
pub mod model;
mod names;
mod params;
mod plant;

pub use aerial::{AerialManipulator, Rotor, RotorSpec};
pub use error::MultirotorError;
pub use mixer::{AllocationReport, AllocationStrategy, AllocationWeights, Mixer};
pub use model::{
    ActuatedVehicle, AllocationStats, HoverModel, MixerForceInput, RigidBodyModel, State,
};
pub use params::{rad_s_to_rpm, rpm_to_rad_s, Spin, VehicleParams};

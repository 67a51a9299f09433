//! # ballast-control
//!
//! Optimal regulators with gravity compensation (the paper's eq. 7–15 and 24–33): constant-gain
//! LQR and discrete LQR, infinite-horizon SDRE, finite-horizon SDDRE, discrete finite-horizon SDRE,
//! and the classical PD-plus-gravity and computed-torque baselines. All work in error coordinates
//! e = x − x_des on a [`Plant`] whose state-dependent coefficients A(x), B(x) EXCLUDE gravity
//! (eq. 7); with `gravity_compensation` on, g(q) is added to the optimal feedback
//! (u = −R⁻¹BᵀK e + g, eq. 10 / Remark 3), which is what lets the loop hold a target where
//! gravity is not zero.
//!
//! Every step writes the input into a caller buffer, returns [`Diagnostics`] (K, V = eᵀKe, the
//! Riccati residual, controllability, fastest closed-loop pole, saturation, held gain) and makes
//! no heap allocation after construction. Failures are typed [`ControlError`]s carrying the
//! state and the time; [`FailurePolicy`] chooses between stopping and holding the last gain.
//!
//! Rigid-body arms from a URDF: [`arm::ArmPlant`]. See `docs/control.md` for the laws and equation
//! numbers.
//!
//! ```
//! use ballast_control::{Controller, Lqr, LqrConfig, Plant, PointMass};
//! use nalgebra::{dmatrix, dvector, DVector};
//!
//! // A 2 kg mass on a vertical line under gravity: m q̈ = u − m g0.
//! let mut plant = PointMass { mass: 2.0, g0: 9.81 };
//! let cfg = LqrConfig::new(dmatrix![100.0, 0.0; 0.0, 10.0], dmatrix![1.0], dvector![1.0, 0.0]);
//! let mut lqr = Lqr::new(cfg, &mut plant).unwrap();
//!
//! // Closed loop with explicit Euler, 1 ms, 10 s.
//! let (mut x, mut u, mut xdot) = (dvector![0.0, 0.0], DVector::zeros(1), DVector::zeros(2));
//! for k in 0..10_000 {
//!     lqr.control(k as f64 * 1e-3, &x, &mut plant, &mut u).unwrap();
//!     plant.dynamics(&x, &u, &mut xdot).unwrap();
//!     x += &xdot * 1e-3;
//! }
//! // The mass sits at q = 1 m, held by u = m g0 (gravity compensation); without it, it would
//! // settle m g0 / L_1 = 19.62 / 10 ≈ 2 m below the target.
//! assert!((lqr.diagnostics().feedback[0] - 10.0).abs() < 1e-9); // L_1 = sqrt(q1 / r)
//! assert!((x[0] - 1.0).abs() < 1e-6);
//! assert!((u[0] - 2.0 * 9.81).abs() < 1e-4);
//! ```

// `!(x > 0.0)` is deliberate throughout: it also rejects NaN, which `x <= 0.0` would let through.

pub mod arm;
mod baseline;
mod dsdre;
mod error;
mod law;
mod lqr;
mod plant;
mod sddre;
mod sdre;

use nalgebra::DVector;

/// The rigid-body crate the arm plant composes (`Model`, `LoadOptions`, `Damping`, ...),
/// re-exported for the same reason.
pub use ballast_dynamics;
/// The linear-algebra crate of every public signature (nalgebra 0.35), re-exported so that a
/// library user builds matrices of the same version: `ballast_control::nalgebra::DMatrix`.
pub use nalgebra;

pub use crate::baseline::{ComputedTorque, PdConfig, PdGravity, PD_BANDWIDTH, PD_DAMPING_RATIO};
pub use crate::dsdre::{DiscreteSdre, DiscreteSdreConfig, Horizon, HorizonSpec};
pub use crate::error::ControlError;
pub use crate::law::{
    AfterHorizon, CommonOptions, Diagnostics, FailurePolicy, GravityEvaluation, Saturation,
};
pub use crate::lqr::{Dlqr, DlqrConfig, Lqr, LqrConfig};
pub use crate::plant::{LinearPlant, Pendulum, Plant, PointMass};
pub use crate::sddre::{Sddre, SddreConfig, SddreRoute};
pub use crate::sdre::{Sdre, SdreConfig};

/// A feedback controller.
///
/// Continuous controllers are evaluated whenever [`Controller::control`] is called (e.g. at every
/// integrator stage). Sampled controllers ([`Controller::sample_time`] is `Some(Ts)`) are called at
/// the sample instants; the simulator holds the returned input (zero-order hold) and, between
/// samples, calls [`Controller::held_output`], which re-adds g(q(t)) to the held feedback when the
/// controller evaluates gravity continuously (the paper's Section 4 Implementation).
pub trait Controller {
    /// Compute u at time t (s) for state x into `u` (length m). No allocation.
    fn control(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<&Diagnostics, ControlError>;
    /// Some(Ts) for sampled controllers (Dlqr, DiscreteSdre).
    fn sample_time(&self) -> Option<f64> {
        None
    }
    /// For sampled controllers, between samples: write the input to apply at time t into `u`
    /// and return Ok(true), or return Ok(false) when the plain zero-order hold of the last
    /// `control` output applies (leaving `u` untouched). Default: Ok(false).
    fn held_output(
        &mut self,
        _t: f64,
        _x: &DVector<f64>,
        _plant: &mut dyn Plant,
        _u: &mut DVector<f64>,
    ) -> Result<bool, ControlError> {
        Ok(false)
    }
    /// Short name, e.g. "sdre+gc".
    fn name(&self) -> &str;
    /// Forget warm starts and held gains (the next step starts cold).
    fn reset(&mut self);
    /// Diagnostics of the last step.
    fn diagnostics(&self) -> &Diagnostics;
}

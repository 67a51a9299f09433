//! ballast-sim: the simulation layer of Ballast — integration, sampling, recording, scenario
//! files, paper reproduction, plotting and I/O for the `ballast` command. Nothing numerical that
//! belongs to dynamics, Riccati solvers, controllers or the multirotor lives here: this crate
//! composes them.
//!
//! ```
//! use ballast_sim::ode::{OdeSystem, Rk4};
//! use ballast_sim::SimError;
//! use nalgebra::DVector;
//!
//! // ẋ = −x integrated over 1 s with RK4 at h = 0.01 matches e^{−1} to 1e-9.
//! struct Decay;
//! impl OdeSystem for Decay {
//!     fn rhs(&mut self, _t: f64, x: &DVector<f64>, xd: &mut DVector<f64>) -> Result<(), SimError> {
//!         xd[0] = -x[0];
//!         Ok(())
//!     }
//! }
//! let mut rk = Rk4::new(1);
//! let mut x = DVector::from_element(1, 1.0);
//! for i in 0..100 {
//!     rk.step(&mut Decay, i as f64 * 0.01, &mut x, 0.01).unwrap();
//! }
//! assert!((x[0] - (-1.0f64).exp()).abs() < 1e-9);
//! ```

pub mod actuator;
mod error;
pub mod input;
pub mod limits;
pub mod ode;
pub mod output;
pub mod paper;
pub mod plot;
pub mod record;
pub mod report;
pub mod reuse;
pub mod sample;
pub mod scenario;
pub mod setup;
pub mod sim;
pub mod sweep;
pub mod sweep_plot;
pub mod sweep_summary;
pub mod truth;
pub mod warnings;

pub use error::SimError;

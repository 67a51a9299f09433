//! Algebraic, differential and discrete Riccati equations, Lyapunov/Stein equations, the matrix
//! exponential and zero-order-hold discretization, in pure Rust.
//!
//! See `docs/riccati.md` for the equations, methods and error meanings.
#![warn(missing_docs)]

mod care;
mod control;
mod dare;
mod dense;
mod discrete;
mod error;
mod expm;
mod finite;
mod lyap;
mod residual;
mod validate;

pub use care::{care, Care, CareSolution, CARE_RESIDUAL_THRESHOLD};
pub use control::is_controllable;
pub use dare::{dare, Dare, DareSolution, DARE_RESIDUAL_THRESHOLD};
pub use discrete::{dre_d, DiscreteRiccatiSweep};
pub use error::RiccatiError;
pub use expm::{expm, zoh, Expm, Zoh};
pub use finite::{dre_c, dre_c_time_varying, DreRoute, FiniteHorizonCare};
pub use lyap::{dlyap, lyap, Dlyap, Lyap, LyapSolution};
pub use residual::{care_rel_residual, dare_rel_residual};

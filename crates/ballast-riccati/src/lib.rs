//! Algebraic, differential and discrete Riccati equations, Lyapunov/Stein equations, the matrix
//! exponential and zero-order-hold discretization, in pure Rust.
//!
//! See `docs/riccati.md` for the equations, methods and error meanings. Every solver has an
//! allocating free function (`care`, `dare`, `lyap`, `dlyap`, `expm`, `zoh`, `dre_c`, `dre_d`)
//! and a solver object per shape (`Care::new(n, m)`, ...) that keeps its buffers so that
//! repeated solves make no heap allocation.
//!
//! ```
//! use ballast_riccati::{care, care_rel_residual, Care, RiccatiError};
//! use nalgebra::DMatrix;
//!
//! // double integrator, LQR with Q = I, R = 1: X = [[√3, 1], [1, √3]]
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
//! let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
//! let q = DMatrix::identity(2, 2);
//! let r = DMatrix::identity(1, 1);
//! let sol = care(&a, &b, &q, &r, None)?;
//! assert!((sol.x[(0, 0)] - 3f64.sqrt()).abs() < 1e-14);
//! assert!(sol.rel_residual < 1e-14 && sol.closed_loop_max_real_part < 0.0);
//! assert!(care_rel_residual(&a, &b, &q, &r, None, &sol.x) < 1e-14);
//!
//! // a solver object for repeated solves of one shape (e.g. one per SDRE step)
//! let mut solver = Care::new(2, 1);
//! let k = solver.solve(&a, &b, &q, &r, None)?.gain.clone(); // u = −K x
//! assert!((k[(0, 0)] - 1.0).abs() < 1e-14);
//!
//! // no stabilizing solution: an undamped oscillator with Q = 0 (modes on the imaginary axis)
//! let osc = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
//! let err = care(&osc, &b, &DMatrix::zeros(2, 2), &r, None).unwrap_err();
//! assert_eq!(err.category(), "no_stabilizing_solution");
//! # Ok::<(), RiccatiError>(())
//! ```

mod care;
mod dare;
mod dre_c;
mod dre_d;
mod error;
mod expm;
mod fold;
mod lyap;
mod reflect;
mod rescale;
mod residual;
mod sda;
mod validate;

pub use ballast_linalg::is_controllable;
pub use care::{care, Care, CareSolution, CARE_RESIDUAL_THRESHOLD};
pub use dare::{dare, Dare, DareSolution, DARE_RESIDUAL_THRESHOLD};
pub use dre_c::{dre_c, dre_c_time_varying, DreRoute, FiniteHorizonCare};
pub use dre_d::{dre_d, DiscreteRiccatiSweep, DiscreteSweepResult};
pub use error::RiccatiError;
pub use expm::{expm, zoh, Expm, Zoh};
pub use lyap::{dlyap, lyap, Dlyap, Lyap, LyapSolution};
pub use residual::{care_rel_residual, dare_rel_residual};

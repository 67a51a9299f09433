//! Integrators for `ẋ = f(t, x)`: fixed-step classical Runge–Kutta 4 ([`Rk4`], `rk4.rs`),
//! adaptive Dormand–Prince 5(4) with local error control ([`Dopri5`], `dopri5.rs`, a view of
//! `ballast_linalg::ode::Dopri`), and the fixed-step linearly implicit Rosenbrock method ROS2
//! ([`Ros2`], `ros2.rs`) for stiff plants (heavily damped light joints).
//!
//! All own their stage buffers (allocated once in `new`), so a step makes no heap allocation.
//! The right-hand side is an [`OdeSystem`]; an error it returns aborts the step unchanged.
//!
//! Stability on ẋ = λx (z = hλ): RK4 is stable for |1 + z + z²/2 + z³/6 + z⁴/24| ≤ 1 (on the
//! negative real axis down to z = −2.785); ROS2 is L-stable (stable on the whole left
//! half-plane, R(z) → 0 as z → −∞) when its matrix J is the exact Jacobian, and stays stable
//! where J captures the stiff modes.

mod dopri5;
mod rk4;
mod ros2;

pub use dopri5::{Dopri5, Dopri5Options};
pub use rk4::{rk4_amplification, Rk4};
pub use ros2::{forward_difference_jacobian, Ros2, ROS2_GAMMA};

use crate::SimError;
use nalgebra::{DMatrix, DVector};

/// A right-hand side `ẋ = f(t, x)`.
pub trait OdeSystem {
    /// Writes `f(t, x)` into `xdot` (same length as `x`).
    fn rhs(&mut self, t: f64, x: &DVector<f64>, xdot: &mut DVector<f64>) -> Result<(), SimError>;
    /// For linearly implicit methods: writes J ≈ ∂f/∂x at `(t, x)` into `jac` (n × n) and
    /// returns Ok(true), or Ok(false) when the system has none (the integrator then uses
    /// forward differences of `rhs`). Default: Ok(false).
    fn jacobian(
        &mut self,
        _t: f64,
        _x: &DVector<f64>,
        _jac: &mut DMatrix<f64>,
    ) -> Result<bool, SimError> {
        Ok(false)
    }
}

/// Test systems with closed-form solutions, shared by the integrators' tests.
#[cfg(test)]
mod test_systems {
    use super::OdeSystem;
    use crate::SimError;
    use nalgebra::{DMatrix, DVector};

    /// ẋ = A x for a damped oscillator x'' + 0.4 x' + 4 x = 0.
    pub(super) struct Osc;
    impl OdeSystem for Osc {
        fn rhs(
            &mut self,
            _t: f64,
            x: &DVector<f64>,
            xd: &mut DVector<f64>,
        ) -> Result<(), SimError> {
            xd[0] = x[1];
            xd[1] = -4.0 * x[0] - 0.4 * x[1];
            Ok(())
        }
    }

    /// The oscillator with its exact Jacobian.
    pub(super) struct OscJ;
    impl OdeSystem for OscJ {
        fn rhs(&mut self, t: f64, x: &DVector<f64>, xd: &mut DVector<f64>) -> Result<(), SimError> {
            Osc.rhs(t, x, xd)
        }
        fn jacobian(
            &mut self,
            _t: f64,
            _x: &DVector<f64>,
            jac: &mut DMatrix<f64>,
        ) -> Result<bool, SimError> {
            jac.copy_from_slice(&[0.0, -4.0, 1.0, -0.4]);
            Ok(true)
        }
    }

    /// The error norm at t = 2 of the fixed step `h` taken by `step` on [`Osc`] from (1, 0).
    pub(super) fn global_error(
        h: f64,
        mut step: impl FnMut(&mut Osc, f64, &mut DVector<f64>, f64) -> Result<(), SimError>,
    ) -> f64 {
        let mut x = DVector::from_vec(vec![1.0, 0.0]);
        let n = (2.0 / h).round() as usize;
        for i in 0..n {
            step(&mut Osc, i as f64 * h, &mut x, h).unwrap();
        }
        let (xe, ve) = exact(2.0);
        ((x[0] - xe).powi(2) + (x[1] - ve).powi(2)).sqrt()
    }

    /// Exact solution of x'' + 0.4 x' + 4 x = 0, x(0) = 1, x'(0) = 0 (ζω = 0.2,
    /// ω_d = sqrt(3.96)).
    pub(super) fn exact(t: f64) -> (f64, f64) {
        let wd = 3.96f64.sqrt();
        let a = 0.2 / wd;
        let e = (-0.2 * t).exp();
        let x = e * ((wd * t).cos() + a * (wd * t).sin());
        let v = e * (-4.0 / wd) * (wd * t).sin();
        (x, v)
    }
}

//! The two-stage, second-order, L-stable linearly implicit Rosenbrock method ROS2 (Verwer,
//! Spee, Blom & Hundsdorfer, SIAM J. Sci. Comput. 20, 1999), fixed step h:
//!
//! ```text
//!   W  = I − γ h J,  γ = 1 + 1/√2,  J ≈ ∂f/∂x at (t, x)
//!   W k1 = f(t, x)
//!   W k2 = f(t + h, x + h k1) − 2 k1
//!   x⁺ = x + 3/2 h k1 + 1/2 h k2
//! ```
//!
//! `W` is factored by `ballast_linalg`'s LU with partial pivoting (`P W = L U`); J comes from
//! the system or from forward differences ([`forward_difference_jacobian`]).

use super::OdeSystem;
use crate::SimError;
use ballast_linalg::{lu_factor, lu_solve};
use nalgebra::{DMatrix, DVector};

/// γ of ROS2: 1 + 1/√2 (L-stability).
pub const ROS2_GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// The smallest |pivot| of `I − γhJ` that is not treated as singular.
const PIVOT_FLOOR: f64 = 1e-300;

/// ROS2 (see the module docs), fixed step h.
///
/// - **Order 2 for any J** (it is a W-method: the order conditions do not involve J), so J may
///   hold only the stiff part — for an arm the joint damping `[[0, I], [0, −M⁻¹D]]` (the
///   implicit-damping idea of MuJoCo's integrator, here inside a second-order scheme).
/// - **Stability:** with J exact, R(z) = (1 + (1 − 2γ) z + (γ² − 2γ + ½) z²)/(1 − γz)², with
///   |R| ≤ 1 on Re z ≤ 0 and R(−∞) = 0 (L-stable: a 1.5e4 rad/s damping mode at h = 1 ms is
///   damped in one step, not rung).
/// - **Cost per step:** two evaluations of f, one of J, one LU factorisation of the n × n
///   matrix W (n³/3 flops; n = 14 for a 7-joint arm) and two triangular solves. Allocation-free:
///   W, the pivots and the stage vectors are allocated in `new`.
#[derive(Debug, Clone)]
pub struct Ros2 {
    w: DMatrix<f64>,
    jac: DMatrix<f64>,
    piv: Vec<usize>,
    k1: DVector<f64>,
    k2: DVector<f64>,
    tmp: DVector<f64>,
    f0: DVector<f64>,
    /// Steps taken whose J came from forward differences (the system offered none).
    pub fd_jacobians: usize,
}

impl Ros2 {
    /// Buffers for an `n`-dimensional state.
    pub fn new(n: usize) -> Self {
        let z = DVector::zeros(n);
        Ros2 {
            w: DMatrix::zeros(n, n),
            jac: DMatrix::zeros(n, n),
            piv: vec![0; n],
            k1: z.clone(),
            k2: z.clone(),
            tmp: z.clone(),
            f0: z,
            fd_jacobians: 0,
        }
    }

    /// One step of size `h` from `(t, x)`; `x` is overwritten with the new state. Fails with
    /// [`SimError::SingularIteration`] when `I − γ h J` is singular.
    pub fn step(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut DVector<f64>,
        h: f64,
    ) -> Result<(), SimError> {
        let n = x.len();
        sys.rhs(t, x, &mut self.f0)?;
        if !sys.jacobian(t, x, &mut self.jac)? {
            self.fd_jacobians += 1;
            forward_difference_jacobian(
                |y, fy| sys.rhs(t, y, fy),
                x,
                &self.f0,
                &mut self.tmp,
                &mut self.k1,
                &mut self.jac,
            )?;
        }
        let gh = ROS2_GAMMA * h;
        for j in 0..n {
            for i in 0..n {
                self.w[(i, j)] = -gh * self.jac[(i, j)];
            }
            self.w[(j, j)] += 1.0;
        }
        lu_factor(n, self.w.as_mut_slice(), &mut self.piv);
        if let Some(col) = (0..n).find(|&k| {
            let d = self.w[(k, k)].abs();
            !(d > PIVOT_FLOOR) || d.is_infinite()
        }) {
            return Err(SimError::SingularIteration {
                time: t,
                reason: format!("ROS2: I - gamma h J is singular at column {col} (h = {h:e} s)"),
            });
        }
        self.k1.copy_from(&self.f0);
        lu_solve(n, self.w.as_slice(), &self.piv, self.k1.as_mut_slice(), 1);
        self.tmp.copy_from(x);
        self.tmp.axpy(h, &self.k1, 1.0);
        sys.rhs(t + h, &self.tmp, &mut self.k2)?;
        self.k2.axpy(-2.0, &self.k1, 1.0);
        lu_solve(n, self.w.as_slice(), &self.piv, self.k2.as_mut_slice(), 1);
        for i in 0..n {
            x[i] += h * (1.5 * self.k1[i] + 0.5 * self.k2[i]);
        }
        Ok(())
    }
}

/// Forward-difference Jacobian of `f` at `x` (with `fx = f(x)` given): column j is
/// (f(x + δ_j e_j) − f(x))/δ_j, δ_j = √ε · max(|x_j|, 1). `xp`, `fp` are scratch vectors of
/// the state's length; no allocation.
pub fn forward_difference_jacobian(
    mut f: impl FnMut(&DVector<f64>, &mut DVector<f64>) -> Result<(), SimError>,
    x: &DVector<f64>,
    fx: &DVector<f64>,
    xp: &mut DVector<f64>,
    fp: &mut DVector<f64>,
    jac: &mut DMatrix<f64>,
) -> Result<(), SimError> {
    for j in 0..x.len() {
        let d = f64::EPSILON.sqrt() * x[j].abs().max(1.0);
        xp.copy_from(x);
        xp[j] += d;
        f(xp, fp)?;
        for i in 0..x.len() {
            jac[(i, j)] = (fp[i] - fx[i]) / d;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_systems::{exact, global_error, Osc, OscJ};
    use super::super::{rk4_amplification, Rk4};
    use super::*;

    #[test]
    fn ros2_is_second_order() {
        // Halving h divides the global error by ~4 (3.5..4.5).
        let err = |h: f64| {
            let mut ro = Ros2::new(2);
            global_error(h, |sys, t, x, h| ro.step(sys, t, x, h))
        };
        let ratio = err(0.01) / err(0.005);
        assert!((3.5..4.5).contains(&ratio), "ratio {ratio}");
    }

    /// A stiff autonomous pair: s' = −s, y' = λ(y − s) − s with λ = −1e5 (z = hλ = −100 at
    /// h = 1 ms); from y(0) = s(0) = 1 the exact solution is y = s = e^(−t) (the stiff mode is
    /// never excited, a stable method must not excite it). J exact.
    struct Stiff;
    const LAMBDA: f64 = -1e5;
    impl OdeSystem for Stiff {
        fn rhs(
            &mut self,
            _t: f64,
            x: &DVector<f64>,
            xd: &mut DVector<f64>,
        ) -> Result<(), SimError> {
            xd[0] = LAMBDA * (x[0] - x[1]) - x[1];
            xd[1] = -x[1];
            Ok(())
        }
        fn jacobian(
            &mut self,
            _t: f64,
            _x: &DVector<f64>,
            jac: &mut DMatrix<f64>,
        ) -> Result<bool, SimError> {
            jac.copy_from_slice(&[LAMBDA, 0.0, -LAMBDA - 1.0, -1.0]);
            Ok(true)
        }
    }

    #[test]
    fn ros2_is_stable_where_rk4_is_not() {
        let h = 1e-3;
        let (mut ro, mut rk) = (Ros2::new(2), Rk4::new(2));
        let x0 = DVector::from_vec(vec![1.0, 1.0]);
        let (mut xr, mut xk) = (x0.clone(), x0);
        // A perturbation of the stiff mode, as a step error would make.
        xr[0] += 1e-3;
        xk[0] += 1e-3;
        for i in 0..2000 {
            let t = i as f64 * h;
            ro.step(&mut Stiff, t, &mut xr, h).unwrap();
            rk.step(&mut Stiff, t, &mut xk, h).unwrap();
        }
        let e = (-2.0f64).exp();
        // Second order on the slow mode: |error| ≈ h²/12·e^(−t) ≈ 1e-8; 1e-6 allows 100×.
        assert!(
            (xr[0] - e).abs() < 1e-6 && (xr[1] - e).abs() < 1e-6,
            "ROS2 {xr:?}"
        );
        assert!(
            xk[0].is_nan() || xk[0].abs() >= 1e3,
            "RK4 should have blown up: {}",
            xk[0]
        );
        assert_eq!(ro.fd_jacobians, 0);
        // The stability function behind it: |R_RK4(-100)| ≫ 1, and RK4's real-axis limit.
        assert!(rk4_amplification(nalgebra::Complex::new(-100.0, 0.0)) > 1e5);
        assert!(rk4_amplification(nalgebra::Complex::new(-2.78, 0.0)) < 1.0);
        assert!(rk4_amplification(nalgebra::Complex::new(-2.79, 0.0)) > 1.0);
    }

    #[test]
    fn ros2_differences_a_missing_jacobian() {
        // Osc has no jacobian(): forward differences (relative error ~1e-8 of the entries)
        // give the same steps as the exact J to ~1e-9 over 400 steps.
        let (mut a, mut b) = (Ros2::new(2), Ros2::new(2));
        let mut xa = DVector::from_vec(vec![1.0, 0.0]);
        let mut xb = xa.clone();
        for i in 0..400 {
            a.step(&mut Osc, i as f64 * 0.005, &mut xa, 0.005).unwrap();
            b.step(&mut OscJ, i as f64 * 0.005, &mut xb, 0.005).unwrap();
        }
        assert!((&xa - &xb).norm() < 1e-7, "{xa:?} vs {xb:?}");
        let (xe, _) = exact(2.0);
        assert!((xb[0] - xe).abs() < 1e-3);
        assert_eq!((a.fd_jacobians, b.fd_jacobians), (400, 0));
    }

    /// ẋ = J x with I − γhJ singular at h = 1 (J = I/γ): the step names the column.
    struct Singular;
    impl OdeSystem for Singular {
        fn rhs(
            &mut self,
            _t: f64,
            x: &DVector<f64>,
            xd: &mut DVector<f64>,
        ) -> Result<(), SimError> {
            xd.copy_from(&(x / ROS2_GAMMA));
            Ok(())
        }
        fn jacobian(
            &mut self,
            _t: f64,
            _x: &DVector<f64>,
            jac: &mut DMatrix<f64>,
        ) -> Result<bool, SimError> {
            jac.fill_with_identity();
            *jac /= ROS2_GAMMA;
            Ok(true)
        }
    }

    #[test]
    fn ros2_reports_a_singular_iteration_matrix() {
        let mut ro = Ros2::new(2);
        let mut x = DVector::from_vec(vec![1.0, 1.0]);
        match ro.step(&mut Singular, 0.5, &mut x, 1.0) {
            Err(SimError::SingularIteration { time, reason }) => {
                assert_eq!(time, 0.5);
                assert!(reason.contains("column 0"), "{reason}");
            }
            r => panic!("{r:?}"),
        }
        assert_eq!(x.as_slice(), &[1.0, 1.0], "state unchanged");
        // The same system at h = 0.5 is regular and steps.
        ro.step(&mut Singular, 0.5, &mut x, 0.5).unwrap();
    }
}

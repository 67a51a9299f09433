//! Integrators for `ẋ = f(t, x)`: fixed-step classical Runge–Kutta 4, adaptive
//! Dormand–Prince 5(4) with local error control, and the fixed-step linearly implicit
//! Rosenbrock method ROS2 ([`Ros2`]) for stiff plants (heavily damped light joints).
//!
//! All own their stage buffers (allocated once in `new`), so a step makes no heap allocation.
//! The right-hand side is an [`OdeSystem`]; an error it returns aborts the step unchanged.
//!
//! Stability on ẋ = λx (z = hλ): RK4 is stable for |1 + z + z²/2 + z³/6 + z⁴/24| ≤ 1 (on the
//! negative real axis down to z = −2.785); ROS2 is L-stable (stable on the whole left
//! half-plane, R(z) → 0 as z → −∞) when its matrix J is the exact Jacobian, and stays stable
//! where J captures the stiff modes.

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

/// The stability function of classical RK4, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24: a mode
/// ẋ = λx is damped by one RK4 step of size h when |R(hλ)| ≤ 1.
pub fn rk4_amplification(z: nalgebra::Complex<f64>) -> f64 {
    let z2 = z * z;
    let r = nalgebra::Complex::new(1.0, 0.0) + z + z2 / 2.0 + z2 * z / 6.0 + z2 * z2 / 24.0;
    r.norm()
}

/// γ of ROS2: 1 + 1/√2 (L-stability).
pub const ROS2_GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// The two-stage, second-order, L-stable linearly implicit Rosenbrock method ROS2 (Verwer,
/// Spee, Blom & Hundsdorfer, SIAM J. Sci. Comput. 20, 1999), fixed step h:
///
/// ```text
///   W  = I − γ h J,  γ = 1 + 1/√2,  J ≈ ∂f/∂x at (t, x)
///   W k1 = f(t, x)
///   W k2 = f(t + h, x + h k1) − 2 k1
///   x⁺ = x + 3/2 h k1 + 1/2 h k2
/// ```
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
        lu_in_place(&mut self.w, &mut self.piv).map_err(|col| SimError::SingularIteration {
            time: t,
            reason: format!("ROS2: I - gamma h J is singular at column {col} (h = {h:e} s)"),
        })?;
        self.k1.copy_from(&self.f0);
        lu_solve(&self.w, &self.piv, &mut self.k1);
        self.tmp.copy_from(x);
        self.tmp.axpy(h, &self.k1, 1.0);
        sys.rhs(t + h, &self.tmp, &mut self.k2)?;
        self.k2.axpy(-2.0, &self.k1, 1.0);
        lu_solve(&self.w, &self.piv, &mut self.k2);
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

/// LU factorisation with partial pivoting in place (`P a = L U`, unit L below the diagonal,
/// U on and above it; `piv[k]` is the row swapped with row k). Err(k) when column k has no
/// usable pivot (|pivot| ≤ 1e-300 or not finite).
fn lu_in_place(a: &mut DMatrix<f64>, piv: &mut [usize]) -> Result<(), usize> {
    let n = a.nrows();
    for k in 0..n {
        let mut p = k;
        let mut best = a[(k, k)].abs();
        for i in k + 1..n {
            if a[(i, k)].abs() > best {
                best = a[(i, k)].abs();
                p = i;
            }
        }
        if best.is_nan() || best <= 1e-300 || best.is_infinite() {
            return Err(k);
        }
        piv[k] = p;
        if p != k {
            a.swap_rows(k, p);
        }
        let d = a[(k, k)];
        for i in k + 1..n {
            a[(i, k)] /= d;
        }
        for j in k + 1..n {
            let akj = a[(k, j)];
            if akj != 0.0 {
                for i in k + 1..n {
                    a[(i, j)] -= a[(i, k)] * akj;
                }
            }
        }
    }
    Ok(())
}

/// Solves `a x = b` in place with the factors of [`lu_in_place`].
fn lu_solve(lu: &DMatrix<f64>, piv: &[usize], b: &mut DVector<f64>) {
    let n = lu.nrows();
    for (k, &p) in piv.iter().enumerate().take(n) {
        b.swap_rows(k, p);
    }
    for j in 0..n {
        let bj = b[j];
        if bj != 0.0 {
            for i in j + 1..n {
                b[i] -= lu[(i, j)] * bj;
            }
        }
    }
    for j in (0..n).rev() {
        b[j] /= lu[(j, j)];
        let bj = b[j];
        for i in 0..j {
            b[i] -= lu[(i, j)] * bj;
        }
    }
}

/// Classical fourth-order Runge–Kutta, fixed step `h`:
/// `x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)`, local error O(h⁵).
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: DVector<f64>,
    k2: DVector<f64>,
    k3: DVector<f64>,
    k4: DVector<f64>,
    tmp: DVector<f64>,
}

impl Rk4 {
    /// Buffers for an `n`-dimensional state.
    pub fn new(n: usize) -> Self {
        let z = DVector::zeros(n);
        Rk4 {
            k1: z.clone(),
            k2: z.clone(),
            k3: z.clone(),
            k4: z.clone(),
            tmp: z,
        }
    }

    /// One step of size `h` from `(t, x)`; `x` is overwritten with `x(t + h)`.
    pub fn step(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut DVector<f64>,
        h: f64,
    ) -> Result<(), SimError> {
        sys.rhs(t, x, &mut self.k1)?;
        self.tmp.copy_from(x);
        self.tmp.axpy(0.5 * h, &self.k1, 1.0);
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k2)?;
        self.tmp.copy_from(x);
        self.tmp.axpy(0.5 * h, &self.k2, 1.0);
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k3)?;
        self.tmp.copy_from(x);
        self.tmp.axpy(h, &self.k3, 1.0);
        sys.rhs(t + h, &self.tmp, &mut self.k4)?;
        for i in 0..x.len() {
            x[i] += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        Ok(())
    }
}

/// Settings of the adaptive integrator (error per component: `|e_i| ≤ atol + rtol·max(|x_i|, |x⁺_i|)`).
#[derive(Debug, Clone, Copy)]
pub struct Dopri5Options {
    /// Relative tolerance (default 1e-8).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-10).
    pub atol: f64,
    /// Smallest step before giving up with [`SimError::StepSizeTooSmall`] (default 1e-12 s).
    pub h_min: f64,
    /// Largest step (default: unbounded, `f64::INFINITY`).
    pub h_max: f64,
    /// Cap on rejected steps in one `advance` call (default 10 000).
    pub max_rejects: usize,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Dopri5Options {
            rtol: 1e-8,
            atol: 1e-10,
            h_min: 1e-12,
            h_max: f64::INFINITY,
            max_rejects: 10_000,
        }
    }
}

/// Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.5): 7 stages with FSAL, the
/// 5th-order solution is propagated, the embedded 4th-order one estimates the local error, and the
/// step is chosen by `h_new = h · min(5, max(0.2, 0.9 · err^(-1/5)))`.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    k: [DVector<f64>; 7],
    tmp: DVector<f64>,
    xnew: DVector<f64>,
    opts: Dopri5Options,
    /// Suggested next step (carried between calls).
    h: f64,
    /// Accepted and rejected step counts since construction.
    pub accepted: usize,
    /// Rejected step count since construction.
    pub rejected: usize,
}

// Butcher tableau of Dormand & Prince (1980).
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
// 5th-order weights are row 6 of A (FSAL); E = b5 - b4.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl Dopri5 {
    /// Buffers for an `n`-dimensional state.
    pub fn new(n: usize, opts: Dopri5Options) -> Self {
        let z = DVector::zeros(n);
        Dopri5 {
            k: std::array::from_fn(|_| z.clone()),
            tmp: z.clone(),
            xnew: z,
            opts,
            h: 0.0,
            accepted: 0,
            rejected: 0,
        }
    }

    /// Integrates from `t0` to `t1` (`t1 > t0`), overwriting `x`, with as many accepted steps as the
    /// tolerances need; `h0` is the first trial step when none is carried over. The right-hand side
    /// must be smooth on `[t0, t1]` (the simulation calls this between control samples).
    pub fn advance(
        &mut self,
        sys: &mut dyn OdeSystem,
        t0: f64,
        t1: f64,
        x: &mut DVector<f64>,
        h0: f64,
    ) -> Result<(), SimError> {
        let mut t = t0;
        if self.h <= 0.0 || !self.h.is_finite() {
            self.h = h0;
        }
        let mut rejects = 0usize;
        sys.rhs(t, x, &mut self.k[0])?;
        while t < t1 {
            let remaining = t1 - t;
            let mut h = self.h.min(self.opts.h_max);
            let last = h >= remaining * (1.0 - 1e-12);
            if last {
                h = remaining;
            }
            // Stages 2..7.
            for s in 1..7 {
                self.tmp.copy_from(x);
                for (aj, kj) in A[s][..s].iter().zip(&self.k) {
                    if *aj != 0.0 {
                        self.tmp.axpy(h * aj, kj, 1.0);
                    }
                }
                if s == 6 {
                    self.xnew.copy_from(&self.tmp);
                }
                let (head, tail) = self.k.split_at_mut(s);
                let _ = head;
                sys.rhs(t + C[s] * h, &self.tmp, &mut tail[0])?;
            }
            // Error estimate, RMS norm scaled by the tolerances.
            let n = x.len().max(1);
            let mut acc = 0.0;
            for i in 0..x.len() {
                let mut e = 0.0;
                for (es, ks) in E.iter().zip(&self.k) {
                    e += es * ks[i];
                }
                e *= h;
                let sc = self.opts.atol + self.opts.rtol * x[i].abs().max(self.xnew[i].abs());
                acc += (e / sc) * (e / sc);
            }
            let err = (acc / n as f64).sqrt();
            if !err.is_finite() {
                rejects += 1;
                self.rejected += 1;
                self.h = h * 0.2;
            } else if err <= 1.0 {
                t = if last { t1 } else { t + h };
                x.copy_from(&self.xnew);
                let (first, rest) = self.k.split_at_mut(6);
                first[0].copy_from(&rest[0]); // FSAL
                self.accepted += 1;
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                // Do not let the forced final shortening shrink the carried step.
                self.h = if last { self.h.max(h * fac) } else { h * fac };
                continue;
            } else {
                rejects += 1;
                self.rejected += 1;
                self.h = h * (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
            }
            if self.h < self.opts.h_min {
                return Err(SimError::StepSizeTooSmall {
                    time: t,
                    step: self.h,
                });
            }
            if rejects > self.opts.max_rejects {
                return Err(SimError::StepSizeTooSmall {
                    time: t,
                    step: self.h,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẋ = A x for a damped oscillator; exact solution through the 2x2 matrix exponential.
    struct Osc;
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

    /// Exact solution of x'' + 0.4 x' + 4 x = 0, x(0) = 1, x'(0) = 0 (ζω = 0.2, ω_d = sqrt(3.96)).
    fn exact(t: f64) -> (f64, f64) {
        let wd = 3.96f64.sqrt();
        let a = 0.2 / wd;
        let e = (-0.2 * t).exp();
        let x = e * ((wd * t).cos() + a * (wd * t).sin());
        let v = e * (-4.0 / wd) * (wd * t).sin();
        (x, v)
    }

    #[test]
    fn rk4_is_fourth_order() {
        // Halving h must divide the global error by ~16 (between 12 and 20 allows for the
        // pre-asymptotic regime at these step sizes).
        let err = |h: f64| {
            let mut rk = Rk4::new(2);
            let mut x = DVector::from_vec(vec![1.0, 0.0]);
            let n = (2.0 / h).round() as usize;
            for i in 0..n {
                rk.step(&mut Osc, i as f64 * h, &mut x, h).unwrap();
            }
            let (xe, ve) = exact(2.0);
            ((x[0] - xe).powi(2) + (x[1] - ve).powi(2)).sqrt()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((12.0..20.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn dopri5_meets_tolerance() {
        // Global error over 5 s of a stable oscillator stays within a few hundred times rtol.
        let mut dp = Dopri5::new(
            2,
            Dopri5Options {
                rtol: 1e-9,
                atol: 1e-12,
                ..Default::default()
            },
        );
        let mut x = DVector::from_vec(vec![1.0, 0.0]);
        dp.advance(&mut Osc, 0.0, 5.0, &mut x, 0.01).unwrap();
        let (xe, ve) = exact(5.0);
        assert!(
            (x[0] - xe).abs() < 1e-7 && (x[1] - ve).abs() < 1e-7,
            "{x:?} vs {xe} {ve}"
        );
        assert!(
            dp.accepted > 10 && dp.accepted < 2000,
            "accepted {}",
            dp.accepted
        );
        // Looser tolerance takes fewer steps.
        let mut dp2 = Dopri5::new(
            2,
            Dopri5Options {
                rtol: 1e-4,
                atol: 1e-6,
                ..Default::default()
            },
        );
        let mut x2 = DVector::from_vec(vec![1.0, 0.0]);
        dp2.advance(&mut Osc, 0.0, 5.0, &mut x2, 0.01).unwrap();
        assert!(dp2.accepted < dp.accepted);
        assert!((x2[0] - xe).abs() < 1e-3);
    }

    #[test]
    fn dopri5_lands_exactly_on_segment_ends() {
        let mut dp = Dopri5::new(2, Dopri5Options::default());
        let mut x = DVector::from_vec(vec![1.0, 0.0]);
        for k in 0..10 {
            dp.advance(&mut Osc, k as f64 * 0.3, (k + 1) as f64 * 0.3, &mut x, 0.01)
                .unwrap();
        }
        let (xe, _) = exact(3.0);
        assert!((x[0] - xe).abs() < 1e-7);
    }

    #[test]
    fn ros2_is_second_order() {
        // Halving h divides the global error by ~4 (3.5..4.5).
        let err = |h: f64| {
            let mut ro = Ros2::new(2);
            let mut x = DVector::from_vec(vec![1.0, 0.0]);
            let n = (2.0 / h).round() as usize;
            for i in 0..n {
                ro.step(&mut Osc, i as f64 * h, &mut x, h).unwrap();
            }
            let (xe, ve) = exact(2.0);
            ((x[0] - xe).powi(2) + (x[1] - ve).powi(2)).sqrt()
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

    /// The oscillator with its exact Jacobian.
    struct OscJ;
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

    #[test]
    fn lu_solves_a_pivoting_system() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0]);
        let xs = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let mut b = &a * &xs;
        let (mut lu, mut piv) = (a.clone(), vec![0; 3]);
        lu_in_place(&mut lu, &mut piv).unwrap();
        lu_solve(&lu, &piv, &mut b);
        assert!((b - xs).norm() < 1e-14);
        let mut sing = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        assert_eq!(lu_in_place(&mut sing, &mut piv[..2]), Err(1));
    }
}

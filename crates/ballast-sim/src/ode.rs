//! Explicit integrators for `ẋ = f(t, x)`: fixed-step classical Runge–Kutta 4 and adaptive
//! Dormand–Prince 5(4) with local error control.
//!
//! Both own their stage buffers (allocated once in `new`), so a step makes no heap allocation.
//! The right-hand side is an [`OdeSystem`]; an error it returns aborts the step unchanged.

use crate::SimError;
use nalgebra::DVector;

/// A right-hand side `ẋ = f(t, x)`.
pub trait OdeSystem {
    /// Writes `f(t, x)` into `xdot` (same length as `x`).
    fn rhs(&mut self, t: f64, x: &DVector<f64>, xdot: &mut DVector<f64>) -> Result<(), SimError>;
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
}

//! Dormand–Prince 5(4) for the simulator (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.5):
//! 7 stages with FSAL, the 5th-order solution propagated, the embedded 4th-order one
//! estimating the local error `e`, accepted when
//!
//! ```text
//!   err = sqrt(1/n Σ_i (e_i / (atol + rtol max(|x_i|, |x⁺_i|)))²) ≤ 1,
//!   h_new = h · clamp(0.9 err^(−1/5), 0.2, 5)   after an accepted step,
//!   h_new = h · clamp(0.9 err^(−1/5), 0.2, 1)   after a rejected one.
//! ```
//!
//! The integrator is `ballast_linalg::ode::Dopri` (the workspace's one tableau) with
//! [`DopriOptions::rms`]; this file only adapts it to an [`OdeSystem`] on `DVector`s and to
//! [`SimError`].

use super::OdeSystem;
use crate::SimError;
use ballast_linalg::ode::{Dopri, DopriError, DopriOptions, MinStep};
use nalgebra::DVector;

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

impl Dopri5Options {
    /// The integrator's options: Hairer's RMS control with these tolerances and limits.
    fn dopri(&self) -> DopriOptions {
        DopriOptions {
            h_min: MinStep::Absolute(self.h_min),
            h_max: self.h_max,
            max_rejects: self.max_rejects,
            ..DopriOptions::rms(self.rtol, self.atol)
        }
    }
}

/// Dormand–Prince 5(4) with adaptive steps (see the module docs); the step is carried from
/// one [`advance`](Dopri5::advance) to the next.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    dp: Dopri,
    /// The state and derivative handed to the [`OdeSystem`].
    x: DVector<f64>,
    xdot: DVector<f64>,
}

impl Dopri5 {
    /// Buffers for an `n`-dimensional state.
    pub fn new(n: usize, opts: Dopri5Options) -> Self {
        Dopri5 {
            dp: Dopri::new(n, opts.dopri()),
            x: DVector::zeros(n),
            xdot: DVector::zeros(n),
        }
    }

    /// Accepted steps since construction.
    pub fn accepted(&self) -> usize {
        self.dp.accepted()
    }

    /// Rejected steps since construction.
    pub fn rejected(&self) -> usize {
        self.dp.rejected()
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
        let (xs, xdot) = (&mut self.x, &mut self.xdot);
        let r = self.dp.integrate(x.as_mut_slice(), t0, t1, h0, |t, y, dy| {
            xs.copy_from_slice(y);
            sys.rhs(t, xs, xdot)?;
            dy.copy_from_slice(xdot.as_slice());
            Ok(())
        });
        r.map_err(|e| match e {
            DopriError::Rhs(e) => e,
            DopriError::StepSizeTooSmall { t, h, .. } => {
                SimError::StepSizeTooSmall { time: t, step: h }
            }
            // Not reached with these options (no step cap; a non-finite estimate shrinks the
            // step), reported as what they would mean.
            DopriError::TooManySteps { t, .. } | DopriError::NotFinite { t } => {
                SimError::StepSizeTooSmall {
                    time: t,
                    step: self.dp.step_size(),
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_systems::{exact, Osc};
    use super::*;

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
            dp.accepted() > 10 && dp.accepted() < 2000,
            "accepted {}",
            dp.accepted()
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
        assert!(dp2.accepted() < dp.accepted());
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

    /// ẋ = x²: from x(0) = 1, x = 1/(1 − t) escapes at t = 1.
    struct Escape;
    impl OdeSystem for Escape {
        fn rhs(
            &mut self,
            _t: f64,
            x: &DVector<f64>,
            xd: &mut DVector<f64>,
        ) -> Result<(), SimError> {
            xd[0] = x[0] * x[0];
            Ok(())
        }
    }

    #[test]
    fn dopri5_reports_a_step_below_h_min() {
        let mut dp = Dopri5::new(1, Dopri5Options::default());
        let mut x = DVector::from_element(1, 1.0);
        match dp.advance(&mut Escape, 0.0, 2.0, &mut x, 0.01) {
            Err(SimError::StepSizeTooSmall { time, step }) => {
                assert!(time > 0.99 && time < 1.001 && step < 1e-12, "{time} {step}");
            }
            r => panic!("{r:?}"),
        }
        assert!(dp.rejected() > 0);
    }
}

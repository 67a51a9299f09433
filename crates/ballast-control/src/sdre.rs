//! SDRE (infinite horizon, a CARE per step); the finite-horizon SDDRE is in `sddre.rs`.

use ballast_riccati::Care;
use nalgebra::{DMatrix, DVector};

use crate::error::ControlError;
use crate::law::{CommonOptions, Core, Diagnostics};
use crate::lqr::{check_weights, riccati_err};
use crate::plant::Plant;
use crate::Controller;

/// Configuration of [`Sdre`].
#[derive(Clone, Debug)]
pub struct SdreConfig {
    /// State weight Q (n × n, constant).
    pub q: DMatrix<f64>,
    /// Input weight R (m × m, constant).
    pub r: DMatrix<f64>,
    /// Optional cross weight S (n × m).
    pub s: Option<DMatrix<f64>>,
    /// Target state.
    pub x_des: DVector<f64>,
    /// Add g(q) (eq. 10 / Remark 3). Default true.
    pub gravity_compensation: bool,
    /// Warm-start each CARE from the previous solution (default true). A warm result must meet
    /// the same residual as a cold solve (the riccati crate guarantees it); if the warm solve
    /// fails, a cold solve is tried before the failure policy applies.
    pub warm_start: bool,
    /// Saturation, failure policy, diagnostics.
    pub common: CommonOptions,
}

impl SdreConfig {
    /// Q, R, x_des with gravity compensation and warm start on, default options.
    pub fn new(q: DMatrix<f64>, r: DMatrix<f64>, x_des: DVector<f64>) -> Self {
        SdreConfig {
            q,
            r,
            s: None,
            x_des,
            gravity_compensation: true,
            warm_start: true,
            common: CommonOptions::default(),
        }
    }
}

/// Infinite-horizon SDRE with gravity compensation (eq. 10 / Remark 3):
/// u = −R⁻¹(B(x)ᵀK(x) + Sᵀ)(x − x_des) + g(q), K(x) the stabilizing solution of the CARE
/// A(x)ᵀK + KA(x) − (KB(x) + S)R⁻¹(B(x)ᵀK + Sᵀ) + Q = 0 at the current state (eq. 15 with K̇ = 0).
///
/// Diagnostics: `riccati_residual` is the CARE's relative residual (riccati crate definition).
pub struct Sdre {
    core: Core,
    care: Care,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    s: Option<DMatrix<f64>>,
    warm: bool,
    /// `care` holds Q, R, S (solves with `solve_ab` / `solve_warm_ab`)
    fixed_weights: bool,
    /// Number of steps on which `Care::solve_warm` returned an error and a second, cold solve
    /// was tried here. `solve_warm` already falls back to a cold solve internally when the warm
    /// iteration is refused, so its error means that cold solve failed too; the retry here then
    /// fails the same way (deterministic) and the failure policy applies. Warm-to-cold
    /// fallbacks inside the riccati crate are not counted.
    pub cold_fallbacks: usize,
    /// Steps whose CARE solution came from the warm path (since construction or `reset`).
    pub riccati_warm_steps: usize,
    /// Steps whose CARE solution came from a cold solve, including fallbacks inside
    /// `Care::solve_warm` and the first step (since construction or `reset`).
    pub riccati_cold_steps: usize,
    /// The solutions of the two steps before the last one and the times of the last three
    /// solves, `consecutive` (≤ 2) of them consecutive solves before the last one, for the
    /// predictor of the warm start (see [`Sdre::warm_guess`]).
    k_prev: DMatrix<f64>,
    k_prev2: DMatrix<f64>,
    guess: DMatrix<f64>,
    t_prev2: f64,
    t_prev: f64,
    t_last: f64,
    consecutive: u8,
}

impl Sdre {
    /// Build the controller (no solve yet).
    pub fn new(cfg: SdreConfig, plant: &mut dyn Plant) -> Result<Self, ControlError> {
        let core = Core::new(plant, &cfg.x_des, cfg.gravity_compensation, &cfg.common)?;
        check_weights(&cfg.q, &cfg.r, cfg.s.as_ref(), core.n, core.m)?;
        let mut care = Care::new(core.n, core.m);
        // the weights are validated and R factored once; if the riccati crate refuses them
        // (e.g. R positive definite here but not to its Cholesky tolerance), every step passes
        // them again and fails there as before
        let fixed_weights = care.set_weights(&cfg.q, &cfg.r, cfg.s.as_ref()).is_ok();
        // the warm solve's eigenvalues are the pole diagnostic; without it, a Lyapunov
        // certificate proves stability more cheaply
        care.set_closed_loop_eigenvalues(core.opts.compute_poles);
        Ok(Sdre {
            care,
            fixed_weights,
            q: cfg.q,
            r: cfg.r,
            s: cfg.s,
            warm: cfg.warm_start,
            cold_fallbacks: 0,
            riccati_warm_steps: 0,
            riccati_cold_steps: 0,
            k_prev: DMatrix::zeros(core.n, core.n),
            k_prev2: DMatrix::zeros(core.n, core.n),
            guess: DMatrix::zeros(core.n, core.n),
            t_prev2: f64::NAN,
            t_prev: f64::NAN,
            t_last: f64::NAN,
            consecutive: 0,
            core,
        })
    }

    /// Change the target.
    pub fn set_target(&mut self, x_des: &DVector<f64>) -> Result<(), ControlError> {
        self.core.set_target(x_des)
    }

    /// Predictor of the warm start from the last solutions when they were consecutive solves
    /// and `0 < θ = (t − t_k)/(t_k − t_{k−1}) ≤ 1.5` (a uniform hold gives θ = 1): from three
    /// (earlier spacing within 2x of the last) the quadratic Lagrange extrapolation
    /// `c₀K_k + c₁K_{k−1} + c₂K_{k−2}` (uniform: `c = (3, −3, 1)`), else the linear one
    /// `K_k + θ (K_k − K_{k−1})`. They remove the first- (and second-) order change of K along
    /// a smooth trajectory: the warm iteration's first, full Newton step lands at the rounding
    /// level more often (Panda run: 1.38 Lyapunov solves per step linear, 1.10 quadratic).
    fn warm_guess(&mut self, t: f64) -> bool {
        let (t0, t1, t2) = (self.t_last, self.t_prev, self.t_prev2);
        let theta = (t - t0) / (t0 - t1);
        if self.consecutive == 0 || !(theta > 0.0 && theta <= 1.5) {
            return false;
        }
        let (k, kp, kq) = (&self.core.diag.gain, &self.k_prev, &self.k_prev2);
        let spacing = (t1 - t2) / (t0 - t1);
        let c = if self.consecutive == 2 && (0.5..=2.0).contains(&spacing) {
            let c0 = (t - t1) * (t - t2) / ((t0 - t1) * (t0 - t2));
            let c1 = (t - t0) * (t - t2) / ((t1 - t0) * (t1 - t2));
            [c0, c1, (t - t0) * (t - t1) / ((t2 - t0) * (t2 - t1))]
        } else {
            [1.0 + theta, -theta, 0.0]
        };
        let (k, kp, kq) = (k.as_slice(), kp.as_slice(), kq.as_slice());
        for (i, g) in self.guess.as_mut_slice().iter_mut().enumerate() {
            *g = c[0] * k[i] + c[1] * kp[i] + c[2] * kq[i];
        }
        true
    }

    fn solve(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
    ) -> Result<(), ControlError> {
        self.core.diag.riccati_warm = None;
        self.core.sdc(Some(t), x, plant)?;
        let predicted = self.warm && self.core.l_valid && self.warm_guess(t);
        let was = std::mem::replace(&mut self.consecutive, 0); // set again on success below
        let c = &mut self.core;
        let had_k = c.l_valid;
        if had_k {
            std::mem::swap(&mut self.k_prev, &mut self.k_prev2);
            self.k_prev.copy_from(&c.diag.gain);
        }
        let x0 = if predicted { &self.guess } else { &c.diag.gain };
        let warm_result = if self.warm && c.l_valid {
            let solved = if self.fixed_weights {
                self.care.solve_warm_ab(&c.a, &c.b, x0)
            } else {
                self.care
                    .solve_warm(&c.a, &c.b, &self.q, &self.r, self.s.as_ref(), x0)
            };
            solved
                .map(|sol| {
                    c.diag.gain.copy_from(&sol.x);
                    c.diag.feedback.copy_from(&sol.gain);
                    c.diag.riccati_residual = sol.rel_residual;
                })
                .is_ok()
        } else {
            false
        };
        if !warm_result {
            if self.warm && c.l_valid {
                self.cold_fallbacks += 1;
            }
            let solved = if self.fixed_weights {
                self.care.solve_ab(&c.a, &c.b)
            } else {
                self.care
                    .solve(&c.a, &c.b, &self.q, &self.r, self.s.as_ref())
            };
            match solved {
                Ok(sol) => {
                    c.diag.gain.copy_from(&sol.x);
                    c.diag.feedback.copy_from(&sol.gain);
                    c.diag.riccati_residual = sol.rel_residual;
                }
                Err(e) => return Err(riccati_err(t, x, e)),
            }
        }
        c.l_valid = true;
        self.consecutive = if had_k { 1 + u8::from(was > 0) } else { 0 };
        self.t_prev2 = self.t_prev;
        self.t_prev = self.t_last;
        self.t_last = t;
        let warm = warm_result && self.care.last_solve_warm();
        c.diag.riccati_warm = Some(warm);
        if warm {
            self.riccati_warm_steps += 1;
        } else {
            self.riccati_cold_steps += 1;
        }
        Ok(())
    }
}

impl Controller for Sdre {
    fn control(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<&Diagnostics, ControlError> {
        self.core.begin(t, x, u)?;
        let solved = match self.solve(t, x, plant) {
            Ok(()) => true,
            Err(e) => {
                self.core.on_failure(e)?;
                false
            }
        };
        self.core.apply_law(t, x, plant, u, true, false)?;
        if solved {
            // the CARE solve already has the closed-loop eigenvalues (of A − B L on a warm
            // step, of the closed loop one rounding-level Newton correction earlier on a cold one)
            let (wr, wi) = self.care.closed_loop_eigenvalues();
            self.core.poles_from_eigenvalues(wr, wi, None);
        } else {
            self.core.poles(None);
        }
        Ok(&self.core.diag)
    }
    fn name(&self) -> &str {
        self.core.label("sdre", "sdre+gc")
    }
    fn reset(&mut self) {
        self.core.reset();
        self.cold_fallbacks = 0;
        self.riccati_warm_steps = 0;
        self.riccati_cold_steps = 0;
        self.consecutive = 0;
    }
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

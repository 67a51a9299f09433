//! SDRE (infinite horizon, a CARE per step) and SDDRE (finite horizon, eq. 15).

use ballast_riccati::{Care, FiniteHorizonCare};
use nalgebra::{DMatrix, DVector};

use crate::error::{invalid, ControlError};
use crate::law::{check_weight, AfterHorizon, CommonOptions, Core, Diagnostics};
use crate::lqr::{check_weights, riccati_err};
use crate::plant::Plant;
use crate::Controller;
use ballast_linalg::{chol_solve, cholesky, mul};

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
    /// The solution of the step before the last one and the times of the last two solves,
    /// for the linear predictor of the warm start (see [`Sdre::warm_guess`]).
    k_prev: DMatrix<f64>,
    guess: DMatrix<f64>,
    t_prev: f64,
    t_last: f64,
    prev_valid: bool,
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
            guess: DMatrix::zeros(core.n, core.n),
            t_prev: f64::NAN,
            t_last: f64::NAN,
            prev_valid: false,
            core,
        })
    }

    /// Change the target.
    pub fn set_target(&mut self, x_des: &DVector<f64>) -> Result<(), ControlError> {
        self.core.set_target(x_des)
    }

    /// Linear predictor of the warm start: `guess = K_k + θ (K_k − K_{k−1})`,
    /// `θ = (t − t_k)/(t_k − t_{k−1})`, from the last two solutions when they were consecutive
    /// solves and `0 < θ ≤ 1.5` (a uniform hold gives θ = 1). Along a smooth trajectory it removes
    /// the first-order change of K, so the warm iteration starts about `‖ΔK‖/‖K‖` closer (one
    /// or two Newton corrections fewer). The warm solve checks its start like any other (a
    /// non-stabilizing guess falls back to the cold path). Returns whether `guess` was set.
    fn warm_guess(&mut self, t: f64) -> bool {
        if !self.prev_valid {
            return false;
        }
        let theta = (t - self.t_last) / (self.t_last - self.t_prev);
        if !(theta > 0.0 && theta <= 1.5) {
            return false;
        }
        let k = &self.core.diag.gain;
        for ((g, kk), kp) in self.guess.iter_mut().zip(k.iter()).zip(self.k_prev.iter()) {
            *g = kk + theta * (kk - kp);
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
        self.prev_valid = false; // set again only by a successful solve below
        let c = &mut self.core;
        let had_k = c.l_valid;
        if had_k {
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
        self.prev_valid = had_k;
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
        self.prev_valid = false;
    }
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

/// How the SDDRE gain K(x, t) is evaluated for the frozen SDC.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum SddreRoute {
    /// Closed form of the finite-horizon Riccati solution for frozen A, B at time-to-go τ
    /// (riccati crate, stable arrangement with decaying exponentials only). Default.
    #[default]
    ClosedForm,
    /// Adaptive backward integration of eq. 15 from K(t_f) = F over τ, to relative tolerance.
    Integration {
        /// Relative tolerance of the integrator.
        rtol: f64,
    },
}

impl SddreRoute {
    /// Relative tolerance of [`SddreRoute::Integration`] when the route is chosen by name
    /// (`"integration"`, e.g. a scenario's `controller.route`).
    pub const DEFAULT_INTEGRATION_RTOL: f64 = 1e-9;

    /// The route named `"closed-form"` or `"integration"` (the latter at
    /// [`SddreRoute::DEFAULT_INTEGRATION_RTOL`]); `None` for any other name.
    pub fn from_name(name: &str) -> Option<SddreRoute> {
        match name {
            "closed-form" => Some(SddreRoute::ClosedForm),
            "integration" => Some(SddreRoute::Integration {
                rtol: Self::DEFAULT_INTEGRATION_RTOL,
            }),
            _ => None,
        }
    }
}

/// With the `serde` feature: deserializes from the names of [`SddreRoute::from_name`].
#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for SddreRoute {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        const NAMES: &[&str] = &["closed-form", "integration"];
        let name = <std::borrow::Cow<'de, str>>::deserialize(d)?;
        SddreRoute::from_name(&name).ok_or_else(|| serde::de::Error::unknown_variant(&name, NAMES))
    }
}

/// Configuration of [`Sddre`].
#[derive(Clone, Debug)]
pub struct SddreConfig {
    /// State weight Q.
    pub q: DMatrix<f64>,
    /// Input weight R.
    pub r: DMatrix<f64>,
    /// Optional cross weight S.
    pub s: Option<DMatrix<f64>>,
    /// Terminal weight F (n × n, symmetric positive semidefinite), K(t_f) = F.
    pub f: DMatrix<f64>,
    /// Horizon t_f, s (> 0), measured from `t0`.
    pub horizon: f64,
    /// Start time of the horizon, s (default 0): time-to-go τ = t_f − (t − t0).
    pub t0: f64,
    /// Target state.
    pub x_des: DVector<f64>,
    /// Add g(q). Default true.
    pub gravity_compensation: bool,
    /// Closed form (default) or integration.
    pub route: SddreRoute,
    /// Behaviour once t > t0 + t_f (default: hold K = F).
    pub after_horizon: AfterHorizon,
    /// Also report the residual of the differential Riccati equation (eq. 15) by a central
    /// difference in τ (two extra evaluations per step). Default false: `riccati_residual` = NaN.
    pub dre_residual: bool,
    /// Saturation, failure policy, diagnostics.
    pub common: CommonOptions,
}

impl SddreConfig {
    /// Q, R, F, t_f, x_des with defaults (closed form, gravity compensation, hold K = F after t_f).
    pub fn new(
        q: DMatrix<f64>,
        r: DMatrix<f64>,
        f: DMatrix<f64>,
        horizon: f64,
        x_des: DVector<f64>,
    ) -> Self {
        SddreConfig {
            q,
            r,
            s: None,
            f,
            horizon,
            t0: 0.0,
            x_des,
            gravity_compensation: true,
            route: SddreRoute::ClosedForm,
            after_horizon: AfterHorizon::HoldTerminal,
            dre_residual: false,
            common: CommonOptions::default(),
        }
    }
}

/// Finite-horizon SDDRE with gravity compensation (eq. 15, Theorem 1):
/// u = −R⁻¹(B(x)ᵀK(x, t) + Sᵀ)(x − x_des) + g(q), where K(x, t) solves
/// −K̇ = KA + AᵀK − (KB + S)R⁻¹(BᵀK + Sᵀ) + Q, K(t_f) = F, with A = A(x), B = B(x) frozen at the
/// current state, evaluated at time-to-go τ = t_f − t.
pub struct Sddre {
    core: Core,
    fh: FiniteHorizonCare,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    s: Option<DMatrix<f64>>,
    f: DMatrix<f64>,
    r_chol: DMatrix<f64>,
    horizon: f64,
    t0: f64,
    route: SddreRoute,
    after: AfterHorizon,
    dre_residual: bool,
    /// `fh` holds Q, R, S: the closed form warm-starts its CARE (`closed_form_warm`)
    fixed_weights: bool,
    /// Control updates whose CARE (closed-form route) came from the warm path, warm-started
    /// from the previous update's solution (since construction or `reset`).
    pub riccati_warm_steps: usize,
    /// Control updates whose CARE came from a cold solve (the first update, fallbacks inside
    /// the warm solve; since construction or `reset`).
    pub riccati_cold_steps: usize,
    bk: DMatrix<f64>,
    kp: DMatrix<f64>,
    km: DMatrix<f64>,
    ric: DMatrix<f64>,
}

impl Sddre {
    /// Build the controller.
    pub fn new(cfg: SddreConfig, plant: &mut dyn Plant) -> Result<Self, ControlError> {
        let core = Core::new(plant, &cfg.x_des, cfg.gravity_compensation, &cfg.common)?;
        let (n, m) = (core.n, core.m);
        check_weights(&cfg.q, &cfg.r, cfg.s.as_ref(), n, m)?;
        check_weight("F", &cfg.f, n, false)?;
        if !(cfg.horizon > 0.0) || !cfg.horizon.is_finite() {
            return Err(invalid(
                "horizon",
                format!("must be finite and > 0, got {}", cfg.horizon),
            ));
        }
        if !cfg.t0.is_finite() {
            return Err(invalid("t0", "must be finite"));
        }
        if let SddreRoute::Integration { rtol } = cfg.route {
            if !(rtol > 0.0 && rtol < 1.0) {
                return Err(invalid(
                    "route.rtol",
                    format!("must be in (0, 1), got {rtol}"),
                ));
            }
        }
        let mut r_chol = cfg.r.clone();
        if !cholesky(r_chol.nrows(), r_chol.as_mut_slice(), 0.0) {
            return Err(invalid("R", "Cholesky factorization failed"));
        }
        let mut fh = FiniteHorizonCare::new(n, m);
        // as for the SDRE: if the riccati crate refuses the weights here, every update passes
        // them again (cold) and fails there as before
        let fixed_weights = fh.set_weights(&cfg.q, &cfg.r, cfg.s.as_ref()).is_ok();
        Ok(Sddre {
            core,
            fh,
            fixed_weights,
            riccati_warm_steps: 0,
            riccati_cold_steps: 0,
            q: cfg.q,
            r: cfg.r,
            s: cfg.s,
            f: cfg.f,
            r_chol,
            horizon: cfg.horizon,
            t0: cfg.t0,
            route: cfg.route,
            after: cfg.after_horizon,
            dre_residual: cfg.dre_residual,
            bk: DMatrix::zeros(m, n),
            kp: DMatrix::zeros(n, n),
            km: DMatrix::zeros(n, n),
            ric: DMatrix::zeros(n, n),
        })
    }

    /// Time-to-go τ ≥ 0 used at time t (after the horizon: 0 or t_f, see [`AfterHorizon`]).
    pub fn time_to_go(&self, t: f64) -> f64 {
        let tau = self.horizon - (t - self.t0);
        if tau >= 0.0 {
            tau.min(self.horizon)
        } else {
            match self.after {
                AfterHorizon::HoldTerminal => 0.0,
                AfterHorizon::Receding => self.horizon,
            }
        }
    }

    /// Change the target.
    pub fn set_target(&mut self, x_des: &DVector<f64>) -> Result<(), ControlError> {
        self.core.set_target(x_des)
    }

    fn eval_k(&mut self, tau: f64, out: KOut) -> Result<(), ballast_riccati::RiccatiError> {
        let c = &mut self.core;
        let k = match self.route {
            SddreRoute::ClosedForm if self.fixed_weights => {
                self.fh.closed_form_warm(&c.a, &c.b, &self.f, tau)?
            }
            SddreRoute::ClosedForm => {
                self.fh
                    .closed_form(&c.a, &c.b, &self.q, &self.r, self.s.as_ref(), &self.f, tau)?
            }
            SddreRoute::Integration { rtol } => self.fh.integrate(
                &c.a,
                &c.b,
                &self.q,
                &self.r,
                self.s.as_ref(),
                &self.f,
                tau,
                rtol,
            )?,
        };
        match out {
            KOut::Gain => c.diag.gain.copy_from(k),
            KOut::Plus => self.kp.copy_from(k),
            KOut::Minus => self.km.copy_from(k),
        }
        Ok(())
    }

    fn solve(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
    ) -> Result<(), ControlError> {
        self.core.sdc(Some(t), x, plant)?;
        let tau = self.time_to_go(t);
        let mut residual = f64::NAN;
        if self.dre_residual {
            let d = 1e-5 * tau.max(1e-2);
            let (tp, tm) = if tau >= d {
                (tau + d, tau - d)
            } else {
                (tau + 2.0 * d, tau)
            };
            self.eval_k(tp, KOut::Plus)
                .map_err(|e| riccati_err(t, x, e))?;
            self.eval_k(tm, KOut::Minus)
                .map_err(|e| riccati_err(t, x, e))?;
            self.kp -= &self.km;
            self.kp /= tp - tm; // dK/dτ ≈ Ric(K) = AᵀK + KA − (KB + S)R⁻¹(BᵀK + Sᵀ) + Q
            residual = 0.0;
        }
        self.core.diag.riccati_warm = None;
        self.eval_k(tau, KOut::Gain)
            .map_err(|e| riccati_err(t, x, e))?;
        if self.route == SddreRoute::ClosedForm && self.fixed_weights {
            let warm = self.fh.last_solve_warm();
            self.core.diag.riccati_warm = Some(warm);
            if warm {
                self.riccati_warm_steps += 1;
            } else {
                self.riccati_cold_steps += 1;
            }
        }
        // L = R⁻¹(BᵀK + Sᵀ)
        let c = &mut self.core;
        mul(&mut self.bk, 1.0, &c.b, true, &c.diag.gain, 0.0);
        if let Some(s) = &self.s {
            for i in 0..self.bk.nrows() {
                for j in 0..self.bk.ncols() {
                    self.bk[(i, j)] += s[(j, i)];
                }
            }
        }
        c.diag.feedback.copy_from(&self.bk);
        {
            let nrhs = c.diag.feedback.ncols();
            chol_solve(
                self.r_chol.nrows(),
                self.r_chol.as_slice(),
                c.diag.feedback.as_mut_slice(),
                nrhs,
            )
        };
        if self.dre_residual {
            // Ric(K) = AᵀK + KA + Q − (BᵀK + Sᵀ)ᵀ L
            mul(&mut self.ric, 1.0, &c.a, true, &c.diag.gain, 0.0);
            mul(&mut self.ric, 1.0, &c.diag.gain, false, &c.a, 1.0);
            self.ric += &self.q;
            mul(&mut self.ric, -1.0, &self.bk, true, &c.diag.feedback, 1.0);
            let scale = self.ric.norm().max(self.kp.norm()).max(f64::MIN_POSITIVE);
            self.kp -= &self.ric;
            residual = self.kp.norm() / scale;
        }
        c.diag.riccati_residual = residual;
        c.l_valid = true;
        Ok(())
    }
}

#[derive(Clone, Copy)]
enum KOut {
    Gain,
    Plus,
    Minus,
}

impl Controller for Sddre {
    fn control(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<&Diagnostics, ControlError> {
        self.core.begin(t, x, u)?;
        if let Err(e) = self.solve(t, x, plant) {
            self.core.on_failure(e)?;
        }
        self.core.apply_law(t, x, plant, u, true, true)
    }
    fn name(&self) -> &str {
        self.core.label("sddre", "sddre+gc")
    }
    fn reset(&mut self) {
        self.core.reset();
        self.fh.reset_warm_start();
        self.riccati_warm_steps = 0;
        self.riccati_cold_steps = 0;
    }
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

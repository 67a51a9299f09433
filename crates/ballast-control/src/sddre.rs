//! SDDRE (finite horizon, eq. 15): the closed form of the finite-horizon Riccati solution for
//! the frozen SDC at the current state, warm-started from the previous update.

use ballast_riccati::FiniteHorizonCare;
use nalgebra::{DMatrix, DVector};

use crate::error::{invalid, ControlError};
use crate::law::{check_weight, AfterHorizon, CommonOptions, Core, Diagnostics};
use crate::lqr::{check_weights, riccati_err};
use crate::plant::Plant;
use crate::Controller;
use ballast_linalg::{chol_solve, cholesky, mul};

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
    /// `Kss` (the CARE solution behind the closed form) of the last [`KSS_HIST`] consecutive
    /// successful closed-form updates (oldest first), their times, and how many are valid, for the
    /// predictor of the warm start ([`Sddre::predict_kss`]).
    kss_hist: [DMatrix<f64>; KSS_HIST],
    kss_t: [f64; KSS_HIST],
    kss_count: u8,
    kss_guess: DMatrix<f64>,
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
            kss_hist: [(); KSS_HIST].map(|_| DMatrix::zeros(n, n)),
            kss_t: [f64::NAN; KSS_HIST],
            kss_count: 0,
            kss_guess: DMatrix::zeros(n, n),
        })
    }

    /// Predictor of the closed form's CARE start (the SDRE's `Sdre::warm_guess` extended): the
    /// Lagrange polynomial `Σ_i w_i Kss(t_i)`, `w_i = Π_{j≠i} (t − t_j)/(t_i − t_j)`, through the
    /// `Kss` of the last consecutive updates whose spacings are comparable (`0 < θ ≤ 1.5`, `θ`
    /// the ratio of each step to the one before, also for the step to `t`; at most
    /// [`KSS_HIST`] of them, degree up to 5; linear with only two), evaluated at `t`. `Kss`
    /// depends on the state only (not on the time-to-go), so along a smooth trajectory the
    /// guess is off by the next-order change of `Kss`, and the warm CARE needs fewer Newton
    /// steps (paper arm run, warm Lyapunov solves per update: 3.1 from the last `Kss`, 2.5
    /// linear, 2.04 quadratic, 1.64 cubic, 1.33 quartic, **1.17 quintic (kept)**, 1.08 with
    /// degree 7; a uniform hold gives the weights `(−1)^{k+1} C(6, k)`, whose sum of magnitudes
    /// 63 bounds the amplification of rounding in the history). The warm CARE checks the start
    /// like any other (a non-stabilizing one costs iterations or falls back to the cold path).
    /// Returns whether `kss_guess` was set.
    fn predict_kss(&mut self, t: f64) -> bool {
        let c = self.kss_count as usize;
        if c < 2 {
            return false;
        }
        let ts = &self.kss_t;
        let ok = |a: f64, b: f64, c: f64| {
            let theta = (c - b) / (b - a);
            theta > 0.0 && theta <= 1.5
        };
        if !ok(ts[c - 2], ts[c - 1], t) {
            return false;
        }
        // the points used: the last ones whose spacings are comparable
        let mut first = c - 2;
        while first > 0 && ok(ts[first - 1], ts[first], ts[first + 1]) {
            first -= 1;
        }
        let pts = &ts[first..c];
        let mut w = [0.0f64; KSS_HIST];
        for (i, wi) in w.iter_mut().enumerate().take(pts.len()) {
            let mut v = 1.0;
            for (j, tj) in pts.iter().enumerate() {
                if j != i {
                    v *= (t - tj) / (pts[i] - tj);
                }
            }
            *wi = v;
        }
        let g = self.kss_guess.as_mut_slice();
        g.fill(0.0);
        for (wi, k) in w.iter().zip(&self.kss_hist[first..c]) {
            for (gv, kv) in g.iter_mut().zip(k.as_slice()) {
                *gv += wi * kv;
            }
        }
        true
    }

    /// Record the last update's `Kss` (after a successful closed-form update at time `t`;
    /// `count` is the number of valid entries before it).
    fn record_kss(&mut self, t: f64, count: u8) {
        let Some(k) = self.fh.kss() else {
            return;
        };
        let c = count as usize;
        if c == KSS_HIST {
            self.kss_hist.rotate_left(1);
            self.kss_t.rotate_left(1);
        }
        let i = c.min(KSS_HIST - 1);
        self.kss_hist[i].copy_from(k);
        self.kss_t[i] = t;
        self.kss_count = (c + 1).min(KSS_HIST) as u8;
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

    /// K at time-to-go `tau` into `out`; with `guess`, the closed form's CARE starts from
    /// `kss_guess` (see [`Sddre::predict_kss`]).
    fn eval_k(
        &mut self,
        tau: f64,
        out: KOut,
        guess: bool,
    ) -> Result<(), ballast_riccati::RiccatiError> {
        let c = &mut self.core;
        let k = match self.route {
            SddreRoute::ClosedForm if self.fixed_weights && guess => self
                .fh
                .closed_form_warm_from(&c.a, &c.b, &self.f, tau, &self.kss_guess)?,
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
        let mut guess =
            self.route == SddreRoute::ClosedForm && self.fixed_weights && self.predict_kss(t);
        // the predictor's history is kept only through a successful closed-form update
        let count = std::mem::replace(&mut self.kss_count, 0);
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
            // the first solve of the update takes the predicted start; the others start from
            // its Kss (same A, B)
            self.eval_k(tp, KOut::Plus, std::mem::take(&mut guess))
                .map_err(|e| riccati_err(t, x, e))?;
            self.eval_k(tm, KOut::Minus, false)
                .map_err(|e| riccati_err(t, x, e))?;
            self.kp -= &self.km;
            self.kp /= tp - tm; // dK/dτ ≈ Ric(K) = AᵀK + KA − (KB + S)R⁻¹(BᵀK + Sᵀ) + Q
            residual = 0.0;
        }
        self.core.diag.riccati_warm = None;
        self.eval_k(tau, KOut::Gain, guess)
            .map_err(|e| riccati_err(t, x, e))?;
        if self.route == SddreRoute::ClosedForm && self.fixed_weights {
            self.record_kss(t, count);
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

/// Number of past `Kss` the warm-start predictor interpolates (degree up to `KSS_HIST − 1`;
/// see [`Sddre::predict_kss`]).
const KSS_HIST: usize = 6;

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
        self.core.apply_law(t, x, plant, u, true, false)?;
        // the closed loop of K(τ) is next to the one of Kss: its eigenvalue problem in the
        // Schur basis of the latter starts nearly triangular
        let basis = match self.route {
            SddreRoute::ClosedForm => self.fh.closed_loop_schur_vectors(),
            SddreRoute::Integration { .. } => None,
        };
        self.core.poles_in_basis(None, basis);
        Ok(&self.core.diag)
    }
    fn name(&self) -> &str {
        self.core.label("sddre", "sddre+gc")
    }
    fn reset(&mut self) {
        self.core.reset();
        self.fh.reset_warm_start();
        self.kss_count = 0;
        self.riccati_warm_steps = 0;
        self.riccati_cold_steps = 0;
    }
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

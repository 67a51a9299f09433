//! Constant-gain LQR (continuous, eq. 10 with K constant) and discrete LQR (ZOH + DARE).

use ballast_riccati::{Dare, Zoh};
use nalgebra::{DMatrix, DVector};

use crate::error::{invalid, ControlError};
use crate::law::{check_weight, CommonOptions, Core, Diagnostics, GravityEvaluation};
use crate::plant::{check_mat, Plant};
use crate::Controller;

/// Configuration of [`Lqr`].
#[derive(Clone, Debug)]
pub struct LqrConfig {
    /// State weight Q (n × n, symmetric positive semidefinite).
    pub q: DMatrix<f64>,
    /// Input weight R (m × m, symmetric positive definite).
    pub r: DMatrix<f64>,
    /// Optional cross weight S (n × m).
    pub s: Option<DMatrix<f64>>,
    /// Target state x_des (length n); the SDC is evaluated here for the design.
    pub x_des: DVector<f64>,
    /// Add g(q) to the input (eq. 10 / Remark 3). Default true.
    pub gravity_compensation: bool,
    /// Saturation, failure policy, diagnostics.
    pub common: CommonOptions,
}

impl LqrConfig {
    /// Q, R, x_des with gravity compensation on and default options.
    pub fn new(q: DMatrix<f64>, r: DMatrix<f64>, x_des: DVector<f64>) -> Self {
        LqrConfig {
            q,
            r,
            s: None,
            x_des,
            gravity_compensation: true,
            common: CommonOptions::default(),
        }
    }
}

/// A Riccati failure of the control step at time `t`, state `x`.
pub(crate) fn riccati_err(
    t: f64,
    x: &DVector<f64>,
    source: ballast_riccati::RiccatiError,
) -> ControlError {
    ControlError::Riccati {
        t: Some(t),
        state: x.as_slice().to_vec(),
        source,
    }
}

/// A Riccati failure of the design at construction (no time yet) at the design point `x`.
fn design_err(x: &DVector<f64>, source: ballast_riccati::RiccatiError) -> ControlError {
    ControlError::Riccati {
        t: None,
        state: x.as_slice().to_vec(),
        source,
    }
}

pub(crate) fn check_weights(
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    n: usize,
    m: usize,
) -> Result<(), ControlError> {
    check_weight("Q", q, n, false)?;
    check_weight("R", r, m, true)?;
    if let Some(s) = s {
        check_mat("S", s, n, m)?;
        if s.iter().any(|v| !v.is_finite()) {
            return Err(invalid("S", "has non-finite entries"));
        }
    }
    Ok(())
}

/// Continuous LQR on the gravity-free SDC frozen at x_des:
/// u = −R⁻¹(BᵀK + Sᵀ)(x − x_des) + g(q), K the stabilizing CARE solution for (A(x_des), B(x_des)).
///
/// The gain is constant; the diagnostics' K, residual, controllability and closed-loop pole refer
/// to the design model and are computed once in [`Lqr::new`]. Theorem 1 then gives V̇ ≤ 0 for
/// V = eᵀKe as long as A(x), B(x) stay close to the design point.
#[derive(Clone, Debug)]
pub struct Lqr {
    core: Core,
}

impl Lqr {
    /// Design the gain. Fails if the design pair is uncontrollable or the CARE fails.
    pub fn new(cfg: LqrConfig, plant: &mut dyn Plant) -> Result<Self, ControlError> {
        let mut core = Core::new(plant, &cfg.x_des, cfg.gravity_compensation, &cfg.common)?;
        check_weights(&cfg.q, &cfg.r, cfg.s.as_ref(), core.n, core.m)?;
        let x = cfg.x_des.clone();
        core.sdc(None, &x, plant)?;
        let sol = ballast_riccati::care(&core.a, &core.b, &cfg.q, &cfg.r, cfg.s.as_ref())
            .map_err(|e| design_err(&x, e))?;
        core.diag.gain.copy_from(&sol.x);
        core.diag.feedback.copy_from(&sol.gain);
        core.diag.riccati_residual = sol.rel_residual;
        core.l_valid = true;
        core.poles(None);
        Ok(Lqr { core })
    }

    /// Change the target (no re-design: the gain stays the one designed at construction).
    pub fn set_target(&mut self, x_des: &DVector<f64>) -> Result<(), ControlError> {
        self.core.set_target(x_des)
    }
}

impl Controller for Lqr {
    fn control(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<&Diagnostics, ControlError> {
        self.core.begin(t, x, u)?;
        self.core.apply_law(t, x, plant, u, true, false)
    }
    fn name(&self) -> &str {
        self.core.label("lqr", "lqr+gc")
    }
    fn reset(&mut self) {}
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

/// Configuration of [`Dlqr`].
#[derive(Clone, Debug)]
pub struct DlqrConfig {
    /// State weight Q (n × n).
    pub q: DMatrix<f64>,
    /// Input weight R (m × m).
    pub r: DMatrix<f64>,
    /// Optional cross weight S (n × m).
    pub s: Option<DMatrix<f64>>,
    /// Target state.
    pub x_des: DVector<f64>,
    /// Sample time Ts, s (> 0).
    pub sample_time: f64,
    /// Add g(q) after the hold (Section 4, Implementation). Default true.
    pub gravity_compensation: bool,
    /// Where g is evaluated (default: continuously, u_gc(t) = u\[k\] + g(q(t))).
    pub gravity_evaluation: GravityEvaluation,
    /// Saturation, failure policy, diagnostics.
    pub common: CommonOptions,
}

impl DlqrConfig {
    /// Q, R, x_des, Ts with gravity compensation on (continuous g) and default options.
    pub fn new(q: DMatrix<f64>, r: DMatrix<f64>, x_des: DVector<f64>, sample_time: f64) -> Self {
        DlqrConfig {
            q,
            r,
            s: None,
            x_des,
            sample_time,
            gravity_compensation: true,
            gravity_evaluation: GravityEvaluation::Continuous,
            common: CommonOptions::default(),
        }
    }
}

/// Discrete LQR: ZOH discretization (A_d, B_d) of the SDC frozen at x_des with period Ts, DARE,
/// u\[k\] = −(B_dᵀKB_d + R)⁻¹(B_dᵀKA_d + Sᵀ) e\[k\] (eq. 32 with K constant), held by the simulator,
/// plus g(q) (continuous or at the sample, [`GravityEvaluation`]).
#[derive(Clone, Debug)]
pub struct Dlqr {
    core: Core,
    ts: f64,
    eval: GravityEvaluation,
    u_fb: DVector<f64>,
}

impl Dlqr {
    /// Design the gain.
    pub fn new(cfg: DlqrConfig, plant: &mut dyn Plant) -> Result<Self, ControlError> {
        if !(cfg.sample_time > 0.0) || !cfg.sample_time.is_finite() {
            return Err(invalid(
                "sample_time",
                format!("must be finite and > 0, got {}", cfg.sample_time),
            ));
        }
        let mut core = Core::new(plant, &cfg.x_des, cfg.gravity_compensation, &cfg.common)?;
        check_weights(&cfg.q, &cfg.r, cfg.s.as_ref(), core.n, core.m)?;
        let x = cfg.x_des.clone();
        core.sdc(None, &x, plant)?;
        let mut zoh = Zoh::new(core.n, core.m);
        let (ad, bd) = zoh
            .discretize(&core.a, &core.b, cfg.sample_time)
            .map_err(|e| design_err(&x, e))?;
        core.a.copy_from(ad);
        core.b.copy_from(bd);
        core.check_ctrb(None, &x)?;
        let mut dare = Dare::new(core.n, core.m);
        let sol = dare
            .solve(&core.a, &core.b, &cfg.q, &cfg.r, cfg.s.as_ref())
            .map_err(|e| design_err(&x, e))?;
        core.diag.gain.copy_from(&sol.x);
        core.diag.feedback.copy_from(&sol.gain);
        core.diag.riccati_residual = sol.rel_residual;
        core.l_valid = true;
        core.poles(Some(cfg.sample_time));
        let m = core.m;
        Ok(Dlqr {
            core,
            ts: cfg.sample_time,
            eval: cfg.gravity_evaluation,
            u_fb: DVector::zeros(m),
        })
    }
}

impl Controller for Dlqr {
    fn control(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<&Diagnostics, ControlError> {
        let c = &mut self.core;
        c.begin(t, x, u)?;
        c.feedback(&mut self.u_fb);
        u.copy_from(&self.u_fb);
        c.add_gravity(t, x, plant, u)?;
        c.saturate(t, x, u)?;
        c.diag.v = c.lyapunov();
        Ok(&c.diag)
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.ts)
    }
    fn held_output(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<bool, ControlError> {
        held_output(&mut self.core, self.eval, &self.u_fb, t, x, plant, u)
    }
    fn name(&self) -> &str {
        self.core.label("dlqr", "dlqr+gc")
    }
    fn reset(&mut self) {
        self.u_fb.fill(0.0);
    }
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

/// Shared `held_output` of the sampled controllers: u(t) = sat(u_fb[k] + g(q(t))).
pub(crate) fn held_output(
    core: &mut Core,
    eval: GravityEvaluation,
    u_fb: &DVector<f64>,
    t: f64,
    x: &DVector<f64>,
    plant: &mut dyn Plant,
    u: &mut DVector<f64>,
) -> Result<bool, ControlError> {
    if !(core.gravity_compensation && eval == GravityEvaluation::Continuous) {
        return Ok(false);
    }
    crate::plant::check_vec("x", x, core.n)?;
    crate::plant::check_vec("u", u, core.m)?;
    u.copy_from(u_fb);
    core.add_gravity(t, x, plant, u)?;
    core.saturate(t, x, u)?;
    Ok(true)
}

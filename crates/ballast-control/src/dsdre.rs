//! Discrete-time finite-horizon SDRE (Section 4, eqs. 24–33, Remarks 6–7).

use ballast_riccati::{DiscreteRiccatiSweep, Zoh};
use nalgebra::{DMatrix, DVector};

use crate::error::{invalid, ControlError};
use crate::law::{check_weight, AfterHorizon, CommonOptions, Core, Diagnostics, GravityEvaluation};
use crate::lqr::{check_weights, held_output, riccati_err};
use crate::plant::Plant;
use crate::Controller;
use ballast_linalg::{chol_solve, cholesky, mul};

/// Horizon of the discrete controller, given by exactly two (or three consistent) of
/// {t_f, Ts, N_d}. Paper counting: x\[1\] = x(0), x\[N_d\] = x(t_f), so there are N = N_d − 1 control
/// moves and Ts = t_f / (N_d − 1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HorizonSpec {
    /// Horizon t_f, s.
    pub horizon: Option<f64>,
    /// Sample time Ts, s.
    pub sample_time: Option<f64>,
    /// Number of discretization points N_d (≥ 2).
    pub points: Option<usize>,
}

/// A resolved horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Horizon {
    /// t_f, s.
    pub horizon: f64,
    /// Ts, s.
    pub sample_time: f64,
    /// N_d.
    pub points: usize,
    /// N = N_d − 1 control moves.
    pub steps: usize,
}

impl HorizonSpec {
    /// Resolve to a consistent horizon or refuse (fewer than two given, non-positive values,
    /// t_f / Ts not an integer to 1e-9 relative, or an inconsistent triple).
    pub fn resolve(&self) -> Result<Horizon, ControlError> {
        let pos = |name: &'static str, v: Option<f64>| -> Result<Option<f64>, ControlError> {
            match v {
                Some(v) if !(v > 0.0 && v.is_finite()) => {
                    Err(invalid(name, format!("must be finite and > 0, got {v}")))
                }
                other => Ok(other),
            }
        };
        let tf = pos("horizon", self.horizon)?;
        let ts = pos("sample_time", self.sample_time)?;
        if let Some(nd) = self.points {
            if nd < 2 {
                return Err(invalid("points", format!("N_d must be >= 2, got {nd}")));
            }
        }
        let h = match (tf, ts, self.points) {
            (Some(tf), Some(ts), Some(nd)) => {
                let n = nd - 1;
                if (ts * n as f64 - tf).abs() > 1e-9 * tf {
                    return Err(invalid(
                        "horizon",
                        format!(
                            "inconsistent triple: t_f = {tf} s, Ts = {ts} s, N_d = {nd} \
                             (need Ts = t_f / (N_d - 1) = {} s)",
                            tf / n as f64
                        ),
                    ));
                }
                Horizon {
                    horizon: tf,
                    sample_time: ts,
                    points: nd,
                    steps: n,
                }
            }
            (Some(tf), None, Some(nd)) => Horizon {
                horizon: tf,
                sample_time: tf / (nd - 1) as f64,
                points: nd,
                steps: nd - 1,
            },
            (None, Some(ts), Some(nd)) => Horizon {
                horizon: ts * (nd - 1) as f64,
                sample_time: ts,
                points: nd,
                steps: nd - 1,
            },
            (Some(tf), Some(ts), None) => {
                let nf = tf / ts;
                let n = nf.round();
                if n < 1.0 || (nf - n).abs() > 1e-9 * nf.max(1.0) {
                    return Err(invalid(
                        "sample_time",
                        format!("t_f / Ts = {nf} is not a positive integer number of moves"),
                    ));
                }
                let n = n as usize;
                Horizon {
                    horizon: tf,
                    sample_time: ts,
                    points: n + 1,
                    steps: n,
                }
            }
            _ => {
                return Err(invalid(
                    "horizon",
                    "give two of {horizon t_f, sample time Ts, points N_d}",
                ))
            }
        };
        Ok(h)
    }
}

/// Configuration of [`DiscreteSdre`].
#[derive(Clone, Debug)]
pub struct DiscreteSdreConfig {
    /// State weight Q.
    pub q: DMatrix<f64>,
    /// Input weight R.
    pub r: DMatrix<f64>,
    /// Optional cross weight S.
    pub s: Option<DMatrix<f64>>,
    /// Terminal weight F, K_N = F.
    pub f: DMatrix<f64>,
    /// Two of {t_f, Ts, N_d}.
    pub horizon: HorizonSpec,
    /// Time of the first sample x\[1\] = x(t0), s (default 0).
    pub t0: f64,
    /// Target state.
    pub x_des: DVector<f64>,
    /// Add g after the hold. Default true.
    pub gravity_compensation: bool,
    /// Continuous g(q(t)) after the hold (default, the paper's Implementation) or g at the sample.
    pub gravity_evaluation: GravityEvaluation,
    /// Behaviour after the last move (default: one-step-to-go gain from K_N = F).
    pub after_horizon: AfterHorizon,
    /// Saturation, failure policy, diagnostics.
    pub common: CommonOptions,
}

impl DiscreteSdreConfig {
    /// Q, R, F, horizon, x_des with the defaults.
    pub fn new(
        q: DMatrix<f64>,
        r: DMatrix<f64>,
        f: DMatrix<f64>,
        horizon: HorizonSpec,
        x_des: DVector<f64>,
    ) -> Self {
        DiscreteSdreConfig {
            q,
            r,
            s: None,
            f,
            horizon,
            t0: 0.0,
            x_des,
            gravity_compensation: true,
            gravity_evaluation: GravityEvaluation::Continuous,
            after_horizon: AfterHorizon::HoldTerminal,
            common: CommonOptions::default(),
        }
    }
}

/// Discrete finite-horizon SDRE. At each sample instant t_k = t0 + k Ts (k = 0..N−1, paper index
/// k + 1): the SDC is frozen at the current state, discretized by zero-order hold
/// (A_d, B_d) = zoh(A(x), B(x), Ts), the recursion of eq. 33 is swept backward from K_N = F over
/// the remaining N − k steps (Remarks 6–7 read as: solve backward with the model frozen at the
/// current state, since propagating the state backward from x_des is degenerate), and the first
/// gain of that sweep is applied (eq. 32): u\[k\] = −(B_dᵀK_{k+1}B_d + R)⁻¹(B_dᵀK_{k+1}A_d + Sᵀ) e\[k\].
/// The simulator holds u\[k\]; gravity is added after the hold (see [`GravityEvaluation`]).
///
/// With the model frozen, sweeping N − k steps from F gives the K_k, L_k of a full N-step sweep
/// bit for bit, so each sample sweeps only the remaining N − k steps and reads index k (cost
/// N − k steps per sample, O(N²/2) per run instead of O(N²); the receding mode after the
/// horizon sweeps all N). The weights (and `K_N = F`) are checked and set in the sweep once,
/// not per sample.
///
/// `riccati_residual`: relative residual ‖K_k − RHS₃₃(K_{k+1})‖_F / ‖K_k‖_F of eq. 33 at the
/// applied step, recomputed independently of the sweep.
pub struct DiscreteSdre {
    core: Core,
    zoh: Zoh,
    sweep: DiscreteRiccatiSweep,
    h: Horizon,
    t0: f64,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    s: Option<DMatrix<f64>>,
    f: DMatrix<f64>,
    eval: GravityEvaluation,
    after: AfterHorizon,
    u_fb: DVector<f64>,
    // residual workspace
    t1: DMatrix<f64>,
    t2: DMatrix<f64>,
    xm: DMatrix<f64>,
    ym: DMatrix<f64>,
    zm: DMatrix<f64>,
    rhs: DMatrix<f64>,
    step_index: usize,
    /// whether the sweep holds Q, R, S, F ([`DiscreteRiccatiSweep::set_weights`])
    weights_kept: bool,
}

impl DiscreteSdre {
    /// Build the controller (refuses an inconsistent horizon).
    pub fn new(cfg: DiscreteSdreConfig, plant: &mut dyn Plant) -> Result<Self, ControlError> {
        let h = cfg.horizon.resolve()?;
        let core = Core::new(plant, &cfg.x_des, cfg.gravity_compensation, &cfg.common)?;
        let (n, m) = (core.n, core.m);
        check_weights(&cfg.q, &cfg.r, cfg.s.as_ref(), n, m)?;
        check_weight("F", &cfg.f, n, false)?;
        if !cfg.t0.is_finite() {
            return Err(invalid("t0", "must be finite"));
        }
        Ok(DiscreteSdre {
            core,
            zoh: Zoh::new(n, m),
            sweep: DiscreteRiccatiSweep::new(n, m, h.steps),
            h,
            t0: cfg.t0,
            q: cfg.q,
            r: cfg.r,
            s: cfg.s,
            f: cfg.f,
            eval: cfg.gravity_evaluation,
            after: cfg.after_horizon,
            u_fb: DVector::zeros(m),
            t1: DMatrix::zeros(n, n),
            t2: DMatrix::zeros(n, m),
            xm: DMatrix::zeros(m, m),
            ym: DMatrix::zeros(m, n),
            zm: DMatrix::zeros(m, n),
            rhs: DMatrix::zeros(n, n),
            step_index: 0,
            weights_kept: false,
        })
    }

    /// The resolved horizon.
    pub fn horizon(&self) -> Horizon {
        self.h
    }

    /// Recursion steps of eq. 33 swept at the last sample: `N − k` at sample k (the remaining
    /// steps only), `N` in the receding mode after the horizon.
    pub fn last_sweep_steps(&self) -> usize {
        self.sweep.last_sweep_steps()
    }

    /// Index k (0-based, paper k + 1) of the gain applied at time t; after the last move: N − 1
    /// (hold terminal) or 0 (receding).
    pub fn step_index(&self, t: f64) -> usize {
        let k = ((t - self.t0) / self.h.sample_time + 1e-9).floor();
        if k < 0.0 {
            0
        } else if (k as usize) < self.h.steps {
            k as usize
        } else {
            match self.after {
                AfterHorizon::HoldTerminal => self.h.steps - 1,
                AfterHorizon::Receding => 0,
            }
        }
    }

    /// Change the target.
    pub fn set_target(&mut self, x_des: &DVector<f64>) -> Result<(), ControlError> {
        self.core.set_target(x_des)
    }

    fn solve(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
    ) -> Result<(), ControlError> {
        let k = self.step_index(t);
        let c = &mut self.core;
        plant
            .sdc(x, &mut c.a, &mut c.b)
            .map_err(|e| e.with_time(t))?;
        if c.a
            .as_slice()
            .iter()
            .chain(c.b.as_slice())
            .any(|v| !v.is_finite())
        {
            return Err(ControlError::NonFinite {
                what: "A(x) or B(x)",
                t: Some(t),
                state: x.as_slice().to_vec(),
            });
        }
        let (ad, bd) = self
            .zoh
            .discretize(&c.a, &c.b, self.h.sample_time)
            .map_err(|e| riccati_err(t, x, e))?;
        c.a.copy_from(ad);
        c.b.copy_from(bd);
        c.check_ctrb(Some(t), x)?;
        // Q, R, S, F (their checks, K_N = F, [S; R]) are set in the sweep once, at the first
        // sample (where the per-sample call used to reject them); each sample then sweeps its
        // N − k remaining steps only.
        if !self.weights_kept {
            self.sweep
                .set_weights(&self.q, &self.r, self.s.as_ref(), &self.f)
                .map_err(|e| riccati_err(t, x, e))?;
            self.weights_kept = true;
        }
        self.sweep
            .sweep_constant_remaining_kept(k, &c.a, &c.b)
            .map_err(|e| riccati_err(t, x, e))?;
        self.step_index = k;
        c.diag.gain.copy_from(self.sweep.k(k));
        c.diag.feedback.copy_from(self.sweep.l(k));
        // Residual of eq. 33 at step k, recomputed: RHS = AᵀK₁A + Q − YᵀX⁻¹Y,
        // X = BᵀK₁B + R, Y = BᵀK₁A + Sᵀ.
        let k1 = self.sweep.k(k + 1);
        mul(&mut self.t1, 1.0, k1, false, &c.a, 0.0);
        mul(&mut self.t2, 1.0, k1, false, &c.b, 0.0);
        mul(&mut self.xm, 1.0, &c.b, true, &self.t2, 0.0);
        self.xm += &self.r;
        mul(&mut self.ym, 1.0, &c.b, true, &self.t1, 0.0);
        if let Some(s) = &self.s {
            for i in 0..self.ym.nrows() {
                for j in 0..self.ym.ncols() {
                    self.ym[(i, j)] += s[(j, i)];
                }
            }
        }
        mul(&mut self.rhs, 1.0, &c.a, true, &self.t1, 0.0);
        self.rhs += &self.q;
        self.zm.copy_from(&self.ym);
        if cholesky(self.xm.nrows(), self.xm.as_mut_slice(), 0.0) {
            {
                let nrhs = self.zm.ncols();
                chol_solve(
                    self.xm.nrows(),
                    self.xm.as_slice(),
                    self.zm.as_mut_slice(),
                    nrhs,
                )
            };
            mul(&mut self.rhs, -1.0, &self.ym, true, &self.zm, 1.0);
            self.rhs -= &c.diag.gain;
            c.diag.riccati_residual = self.rhs.norm() / c.diag.gain.norm().max(f64::MIN_POSITIVE);
        } else {
            c.diag.riccati_residual = f64::NAN;
        }
        c.l_valid = true;
        Ok(())
    }
}

impl Controller for DiscreteSdre {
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
        let c = &mut self.core;
        c.feedback(&mut self.u_fb);
        u.copy_from(&self.u_fb);
        c.add_gravity(t, x, plant, u)?;
        c.saturate(t, x, u)?;
        c.diag.v = c.lyapunov();
        c.poles(Some(self.h.sample_time));
        Ok(&c.diag)
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.h.sample_time)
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
        self.core.label("dsdre", "dsdre+gc")
    }
    fn reset(&mut self) {
        self.core.reset();
        self.u_fb.fill(0.0);
        self.step_index = 0;
    }
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

//! Shared pieces: diagnostics, options, failure policy, saturation and the per-step plumbing
//! common to all controllers (error coordinates, gravity compensation, saturation, poles).

use nalgebra::{DMatrix, DVector};

use crate::error::{invalid, ControlError};
use crate::plant::{check_mat, check_vec, Plant};
use ballast_linalg::{mul, ControllabilityTest, Eigenvalues};

/// What a user debugging a controller wants to see after each step.
#[derive(Clone, Debug)]
pub struct Diagnostics {
    /// Time of the step, s.
    pub t: f64,
    /// Lyapunov value of Theorem 1, V = eᵀ K e (NaN for the PD / computed-torque baselines).
    pub v: f64,
    /// Relative residual of the Riccati equation behind the gain (see each controller; NaN where
    /// not computed).
    pub riccati_residual: f64,
    /// Whether the SDC pair (A(x), B(x)) passed the controllability rank test (true when the test
    /// is switched off).
    pub controllable: bool,
    /// Numerical rank found by the controllability test.
    pub controllable_rank: usize,
    /// Fastest closed-loop pole, max |Re λ(A − B L)| in rad/s. Discrete controllers report the
    /// continuous equivalent max |ln|z|| / Ts of the eigenvalues z of A_d − B_d L (∞ for z = 0).
    /// NaN when pole computation is off or failed.
    pub fastest_closed_loop_pole: f64,
    /// Whether any input hit its bound this step.
    pub saturated: bool,
    /// Number of inputs at a bound.
    pub saturated_inputs: usize,
    /// True when this step used the last good gain because the solve failed
    /// ([`FailurePolicy::HoldLastGain`]).
    pub held_gain: bool,
    /// Variant name of the failure that made the gain be held, if any.
    pub failure: Option<&'static str>,
    /// SDRE: whether this step's CARE solution came from the warm-started path (`Some(true)`)
    /// or from a cold solve, including the fallbacks inside `Care::solve_warm` and the first
    /// step (`Some(false)`); `None` for the other controllers and for a step that held the last
    /// gain.
    pub riccati_warm: Option<bool>,
    /// K: the Riccati solution (n × n) behind the gain (zeros for the baselines).
    pub gain: DMatrix<f64>,
    /// L: the feedback gain in use (m × n), u = −L e (+ g).
    pub feedback: DMatrix<f64>,
    /// The unsaturated input (feedback plus gravity compensation), length m.
    pub u_unsaturated: DVector<f64>,
}

impl Diagnostics {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        Diagnostics {
            t: 0.0,
            v: f64::NAN,
            riccati_residual: f64::NAN,
            controllable: true,
            controllable_rank: n,
            fastest_closed_loop_pole: f64::NAN,
            saturated: false,
            saturated_inputs: 0,
            held_gain: false,
            failure: None,
            riccati_warm: None,
            gain: DMatrix::zeros(n, n),
            feedback: DMatrix::zeros(m, n),
            u_unsaturated: DVector::zeros(m),
        }
    }

    /// True when the fastest closed-loop pole is beyond what a fixed step `h` (s) of explicit RK4
    /// can follow stably: |λ| h > 2.78 on the negative real axis (RK4 stability limit ≈ 2.785).
    /// Also true when the pole is infinite or unknown (NaN), so that silence is never safety.
    pub fn exceeds_step(&self, h: f64) -> bool {
        !(self.fastest_closed_loop_pole * h <= 2.78)
    }
}

/// What the closed loop does when a step cannot produce a fresh gain (the SDC pair fails the
/// controllability test, or the Riccati solve fails).
///
/// With the `serde` feature it deserializes from `"hold"` / `"stop"` (a scenario's
/// `controller.on_failure`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub enum FailurePolicy {
    /// Keep applying the last good feedback gain L (with gravity compensation and saturation as
    /// usual), flag `held_gain` in the diagnostics. If there is no good gain yet (the very first
    /// step fails) the error is returned.
    #[cfg_attr(feature = "serde", serde(rename = "hold"))]
    HoldLastGain,
    /// Return the error (carrying state and time); the caller decides. Default.
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "stop"))]
    Stop,
}

/// Input saturation, applied OUTSIDE the optimal law (after gravity compensation).
#[derive(Clone, Debug, Default)]
pub enum Saturation {
    /// No saturation.
    None,
    /// The plant's bounds ([`Plant::input_bounds`], the URDF effort limits for arms); none if the
    /// plant has none. Default.
    #[default]
    PlantBounds,
    /// Explicit per-input bounds lo ≤ u ≤ hi.
    Bounds {
        /// Lower bounds, length m.
        lo: DVector<f64>,
        /// Upper bounds, length m.
        hi: DVector<f64>,
    },
}

/// Options shared by all controllers.
#[derive(Clone, Debug)]
pub struct CommonOptions {
    /// Input saturation (default: the plant's bounds).
    pub saturation: Saturation,
    /// Failure policy (default: [`FailurePolicy::Stop`]).
    pub failure_policy: FailurePolicy,
    /// Compute the closed-loop eigenvalues every step for `fastest_closed_loop_pole`
    /// (default: true; ≈ 10 n³ flops).
    pub compute_poles: bool,
    /// Run the controllability rank test on (A(x), B(x)) every step and fail when it does not
    /// pass (default: true; O(n³)).
    pub check_controllability: bool,
}

impl Default for CommonOptions {
    fn default() -> Self {
        CommonOptions {
            saturation: Saturation::PlantBounds,
            failure_policy: FailurePolicy::Stop,
            compute_poles: true,
            check_controllability: true,
        }
    }
}

/// When the gravity term g(q) is evaluated for a sampled (discrete) controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GravityEvaluation {
    /// u_gc(t) = u(t) + g(q(t)): the feedback part u\[k\] is held, g is evaluated continuously
    /// at the current state (the paper's Implementation paragraph, Section 4). Needs the
    /// simulator to call [`crate::Controller::held_output`] between samples. Default.
    #[default]
    Continuous,
    /// g(q(t_k)) is evaluated at the sample instant and held with the feedback
    /// (the paper's "for computer simulations" variant, u\[k\] + g(q(k))).
    AtSample,
}

/// What a finite-horizon controller does once t passes the horizon t_f.
///
/// With the `serde` feature it deserializes from `"hold"` / `"receding"` (a scenario's
/// `controller.after_horizon`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub enum AfterHorizon {
    /// Keep the terminal time-to-go: K = F for SDDRE (K(t_f) = F of eq. 15), the one-step-to-go
    /// gain from K_N = F for the discrete SDRE. Default.
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "hold"))]
    HoldTerminal,
    /// Receding horizon: the time-to-go is the full horizon t_f (N steps) at every step after t_f.
    #[cfg_attr(feature = "serde", serde(rename = "receding"))]
    Receding,
}

pub(crate) fn check_weight(
    what: &'static str,
    w: &DMatrix<f64>,
    n: usize,
    definite: bool,
) -> Result<(), ControlError> {
    check_mat(what, w, n, n)?;
    if w.iter().any(|v| !v.is_finite()) {
        return Err(invalid(what, "has non-finite entries"));
    }
    let scale = w.norm().max(1.0);
    for i in 0..n {
        for j in 0..i {
            if (w[(i, j)] - w[(j, i)]).abs() > 1e-12 * scale {
                return Err(invalid(what, format!("not symmetric at ({i}, {j})")));
            }
        }
    }
    let ev = w.clone().symmetric_eigenvalues();
    let min = ev.iter().copied().fold(f64::INFINITY, f64::min);
    if definite && !(min > 0.0) {
        return Err(invalid(
            what,
            format!("not positive definite (min eigenvalue {min:e})"),
        ));
    }
    if !definite && min < -1e-12 * scale {
        return Err(invalid(
            what,
            format!("not positive semidefinite (min eigenvalue {min:e})"),
        ));
    }
    Ok(())
}

/// Per-step plumbing shared by the controllers.
#[derive(Clone, Debug)]
pub(crate) struct Core {
    pub n: usize,
    pub m: usize,
    pub x_des: DVector<f64>,
    pub e: DVector<f64>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub g: DVector<f64>,
    pub acl: DMatrix<f64>,
    pub tmp_n: DVector<f64>,
    pub l_valid: bool,
    pub eig: Eigenvalues,
    pub ctrb: ControllabilityTest,
    pub diag: Diagnostics,
    pub gravity_compensation: bool,
    pub bounds: Option<(DVector<f64>, DVector<f64>)>,
    pub opts: CommonOptions,
}

impl Core {
    pub fn new(
        plant: &dyn Plant,
        x_des: &DVector<f64>,
        gravity_compensation: bool,
        opts: &CommonOptions,
    ) -> Result<Self, ControlError> {
        let n = plant.state_dim();
        let m = plant.input_dim();
        if n == 0 || m == 0 {
            return Err(invalid(
                "plant",
                format!("state_dim {n} and input_dim {m} must be > 0"),
            ));
        }
        check_vec("x_des", x_des, n)?;
        if x_des.iter().any(|v| !v.is_finite()) {
            return Err(invalid("x_des", "has non-finite entries"));
        }
        let bounds = match &opts.saturation {
            Saturation::None => None,
            Saturation::PlantBounds => plant.input_bounds().map(|(l, h)| (l.clone(), h.clone())),
            Saturation::Bounds { lo, hi } => Some((lo.clone(), hi.clone())),
        };
        if let Some((lo, hi)) = &bounds {
            check_vec("saturation lo", lo, m)?;
            check_vec("saturation hi", hi, m)?;
            for i in 0..m {
                if !(lo[i] <= hi[i]) {
                    return Err(invalid(
                        "saturation",
                        format!("input {i}: lo {} > hi {} (or NaN)", lo[i], hi[i]),
                    ));
                }
            }
        }
        Ok(Core {
            n,
            m,
            x_des: x_des.clone(),
            e: DVector::zeros(n),
            a: DMatrix::zeros(n, n),
            b: DMatrix::zeros(n, m),
            g: DVector::zeros(m),
            acl: DMatrix::zeros(n, n),
            tmp_n: DVector::zeros(n),
            l_valid: false,
            eig: Eigenvalues::new(n),
            ctrb: ControllabilityTest::new(n),
            diag: Diagnostics::new(n, m),
            gravity_compensation,
            bounds,
            opts: opts.clone(),
        })
    }

    pub fn set_target(&mut self, x_des: &DVector<f64>) -> Result<(), ControlError> {
        check_vec("x_des", x_des, self.n)?;
        self.x_des.copy_from(x_des);
        Ok(())
    }

    pub fn reset(&mut self) {
        self.l_valid = false;
        self.diag.t = 0.0;
        self.diag.v = f64::NAN;
        self.diag.held_gain = false;
        self.diag.failure = None;
        self.diag.gain.fill(0.0);
        self.diag.feedback.fill(0.0);
    }

    /// Check shapes and finiteness, form e = x − x_des, reset the per-step flags.
    pub fn begin(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<(), ControlError> {
        check_vec("x", x, self.n)?;
        check_vec("u", u, self.m)?;
        if x.as_slice().iter().any(|v| !v.is_finite()) || !t.is_finite() {
            return Err(ControlError::NonFinite {
                what: "x or t",
                t: Some(t),
                state: x.as_slice().to_vec(),
            });
        }
        self.e.copy_from(x);
        self.e -= &self.x_des;
        self.diag.t = t;
        self.diag.held_gain = false;
        self.diag.failure = None;
        Ok(())
    }

    /// Evaluate the SDC at `at` into self.a / self.b; check finiteness; run the rank test.
    /// Returns Err(Uncontrollable) when the test is on and fails. `t` is the time of the step
    /// (`None` at construction), attached to the errors.
    pub fn sdc(
        &mut self,
        t: Option<f64>,
        at: &DVector<f64>,
        plant: &mut dyn Plant,
    ) -> Result<(), ControlError> {
        plant
            .sdc(at, &mut self.a, &mut self.b)
            .map_err(|e| match t {
                Some(t) => e.with_time(t),
                None => e,
            })?;
        if self
            .a
            .as_slice()
            .iter()
            .chain(self.b.as_slice())
            .any(|v| !v.is_finite())
        {
            return Err(ControlError::NonFinite {
                what: "A(x) or B(x)",
                t,
                state: at.as_slice().to_vec(),
            });
        }
        if plant.controllable_by_structure() {
            self.diag.controllable = true;
            self.diag.controllable_rank = self.n;
            return Ok(());
        }
        self.check_ctrb(t, at)
    }

    pub fn check_ctrb(&mut self, t: Option<f64>, at: &DVector<f64>) -> Result<(), ControlError> {
        if self.opts.check_controllability {
            let rank = self.ctrb.rank(&self.a, &self.b);
            self.diag.controllable_rank = rank;
            self.diag.controllable = rank == self.n;
            if rank < self.n {
                return Err(ControlError::Uncontrollable {
                    t,
                    state: at.as_slice().to_vec(),
                    rank,
                    n: self.n,
                });
            }
        } else {
            self.diag.controllable = true;
            self.diag.controllable_rank = self.n;
        }
        Ok(())
    }

    /// Apply the failure policy to an error of this step: Ok(()) means "hold the last gain".
    pub fn on_failure(&mut self, err: ControlError) -> Result<(), ControlError> {
        match self.opts.failure_policy {
            FailurePolicy::HoldLastGain if self.l_valid => {
                self.diag.held_gain = true;
                self.diag.failure = Some(err.variant_name());
                Ok(())
            }
            _ => Err(err),
        }
    }

    /// V = eᵀ K e with K = diag.gain.
    pub fn lyapunov(&mut self) -> f64 {
        self.tmp_n.gemv(1.0, &self.diag.gain, &self.e, 0.0);
        self.e.dot(&self.tmp_n)
    }

    /// Feedback u = −L e (L = diag.feedback), written into `u`.
    pub fn feedback(&self, u: &mut DVector<f64>) {
        u.gemv(-1.0, &self.diag.feedback, &self.e, 0.0);
    }

    /// Add g(x) if gravity compensation is on.
    pub fn add_gravity(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        if self.gravity_compensation {
            plant.gravity(x, &mut self.g).map_err(|e| e.with_time(t))?;
            *u += &self.g;
        }
        Ok(())
    }

    /// Saturate `u` in place, record the unsaturated input and the saturation flags; reject
    /// non-finite inputs.
    pub fn saturate(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        u: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        if u.as_slice().iter().any(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "u",
                t: Some(t),
                state: x.as_slice().to_vec(),
            });
        }
        self.diag.u_unsaturated.copy_from(u);
        let mut count = 0;
        if let Some((lo, hi)) = &self.bounds {
            for i in 0..self.m {
                if u[i] > hi[i] {
                    u[i] = hi[i];
                    count += 1;
                } else if u[i] < lo[i] {
                    u[i] = lo[i];
                    count += 1;
                }
            }
        }
        self.diag.saturated_inputs = count;
        self.diag.saturated = count > 0;
        Ok(())
    }

    /// The common tail of a continuous law at a control update: u = −L e, plus g(q) with
    /// compensation, saturation; then V = eᵀKe when `lyapunov` and the fastest continuous
    /// closed-loop pole when `poles`. Returns the diagnostics.
    pub fn apply_law(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
        lyapunov: bool,
        poles: bool,
    ) -> Result<&Diagnostics, ControlError> {
        self.feedback(u);
        self.add_gravity(t, x, plant, u)?;
        self.saturate(t, x, u)?;
        if lyapunov {
            self.diag.v = self.lyapunov();
        }
        if poles {
            self.poles(None);
        }
        Ok(&self.diag)
    }

    /// `with_g` when gravity compensation is on, else `plain` (controller names).
    pub fn label(&self, plain: &'static str, with_g: &'static str) -> &'static str {
        if self.gravity_compensation {
            with_g
        } else {
            plain
        }
    }

    /// Fastest closed-loop pole of self.a − self.b · L (continuous), or of the discrete pair
    /// when `ts` is Some (self.a, self.b then hold A_d, B_d).
    pub fn poles(&mut self, ts: Option<f64>) {
        self.poles_in_basis(ts, None);
    }

    /// [`Core::poles`], the eigenvalue problem taken in the orthogonal basis `u` when given
    /// (`Eigenvalues::compute_similar`: the same eigenvalues, fewer QR sweeps when `u` is a
    /// Schur basis of a nearby closed loop).
    pub fn poles_in_basis(&mut self, ts: Option<f64>, u: Option<&[f64]>) {
        if !self.opts.compute_poles {
            self.diag.fastest_closed_loop_pole = f64::NAN;
            return;
        }
        self.acl.copy_from(&self.a);
        mul(
            &mut self.acl,
            -1.0,
            &self.b,
            false,
            &self.diag.feedback,
            1.0,
        );
        let ok = match u {
            Some(u) => self.eig.compute_similar(self.acl.as_slice(), u),
            None => self.eig.compute(&self.acl),
        };
        if !ok {
            self.diag.fastest_closed_loop_pole = f64::NAN;
            return;
        }
        self.diag.fastest_closed_loop_pole = fastest_pole(self.eig.real(), self.eig.imag(), ts);
    }

    /// As [`Core::poles`] from the closed-loop eigenvalues `wr + i wi` computed elsewhere (the
    /// CARE solver's, see `ballast_riccati::Care::closed_loop_eigenvalues`).
    pub fn poles_from_eigenvalues(&mut self, wr: &[f64], wi: &[f64], ts: Option<f64>) {
        self.diag.fastest_closed_loop_pole = if self.opts.compute_poles {
            fastest_pole(wr, wi, ts)
        } else {
            f64::NAN
        };
    }
}

/// max |Re λ| (continuous) or max |ln|z|| / ts (discrete, ∞ for z = 0) over `wr + i wi`.
fn fastest_pole(wr: &[f64], wi: &[f64], ts: Option<f64>) -> f64 {
    let mut fastest: f64 = 0.0;
    for (re, im) in wr.iter().zip(wi) {
        let s = match ts {
            None => re.abs(),
            Some(ts) => {
                let modulus = re.hypot(*im);
                if modulus == 0.0 {
                    f64::INFINITY
                } else {
                    modulus.ln().abs() / ts
                }
            }
        };
        fastest = fastest.max(s);
    }
    fastest
}

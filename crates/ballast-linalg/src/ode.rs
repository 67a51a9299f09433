//! Dormand–Prince 5(4) with adaptive steps for `y' = f(t, y)`, `y ∈ ℝⁿ` on a slice (Dormand &
//! Prince 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4–II.5). The one copy in the
//! workspace: the simulator's adaptive integrator and the finite-horizon Riccati integration
//! (route b) both use [`Dopri`].
//!
//! ```text
//!   k_1 = f(t, y)                                      (FSAL: = k_7 of the previous step)
//!   k_s = f(t + c_s h, y + h Σ_{j<s} a_sj k_j),   s = 2..7
//!   y⁺  = y + h Σ_j b_j k_j        (b = row 7 of a: 5th order, propagated)
//!   e   = h Σ_j (b_j − b̂_j) k_j    (b̂: the embedded 4th-order weights)
//!   accept when err(e) ≤ 1;  h_new = h · clamp(0.9 err^(−1/5), lo, hi)
//! ```
//!
//! The tableau is [`DOPRI_C`], [`DOPRI_A`] (its last row is `b`), [`DOPRI_BHAT`] and the exact
//! error weights [`DOPRI_E`] `= b − b̂`. What differs between users is a [`DopriOptions`]
//! choice: the error norm ([`ErrorNorm`]), whether `e` uses [`DOPRI_E`] or `b − b̂` rounded per
//! coefficient ([`ErrorWeights`]), the step-factor clamps after accepted and rejected steps,
//! the rule that lands the last step on `t_end` ([`LastStep`]), the step carried past it
//! ([`CarryAfterLast`]), the first trial step, and the failure limits.
//!
//! Workspace rule: [`Dopri::new`] allocates `8 n` values once ([`dopri_scratch`]); a call of
//! [`Dopri::integrate`] allocates nothing. Times `t` are in the caller's unit (s for the
//! simulator, time-to-go for the Riccati equation); `t_end ≥ t0`.

/// Nodes `c_s` of the Dormand–Prince 5(4) tableau.
pub const DOPRI_C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Coefficients `a_sj` (row `s`, columns `j < s`); row 6 is also the 5th-order weights `b`
/// (first same as last: `k_7 = f(t + h, y⁺)`).
pub const DOPRI_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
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

/// The embedded 4th-order weights `b̂_j`.
pub const DOPRI_BHAT: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// The error weights `b_j − b̂_j` as exact rationals, each rounded once.
pub const DOPRI_E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// `b_j − b̂_j` formed in floating point from the rounded `b` and `b̂` (differs from
/// [`DOPRI_E`] in the last bits of four coefficients).
const fn differenced_weights() -> [f64; 7] {
    let b = DOPRI_A[6];
    [
        b[0] - DOPRI_BHAT[0],
        b[1] - DOPRI_BHAT[1],
        b[2] - DOPRI_BHAT[2],
        b[3] - DOPRI_BHAT[3],
        b[4] - DOPRI_BHAT[4],
        b[5] - DOPRI_BHAT[5],
        -DOPRI_BHAT[6],
    ]
}

/// Values [`Dopri::new`] allocates for an `n`-dimensional state (7 stages and the trial
/// state; the state itself is the caller's).
pub const fn dopri_scratch(n: usize) -> usize {
    8 * n
}

/// How the local error estimate `e` is measured (accept when the measure is ≤ 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ErrorNorm {
    /// Hairer's RMS norm: `sqrt(1/n Σ_i (e_i / (atol + rtol max(|y_i|, |y⁺_i|)))²)`.
    Rms {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (same unit as `y`).
        atol: f64,
    },
    /// Normwise-relative max norm for a matrix state: `max_i |e_i| / (rtol (‖·‖ + max(|y_i|,
    /// |y⁺_i|)) + f64::MIN_POSITIVE)` with `‖·‖ = max(‖y‖_max, ‖y⁺‖_max)`, i.e.
    /// `|e_ij| ≤ rtol (|K_ij| + ‖K‖_max)`.
    MixedMax {
        /// Relative tolerance.
        rtol: f64,
    },
}

/// Which rounding of `b − b̂` forms the error estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorWeights {
    /// [`DOPRI_E`], the exact rationals (Hairer's `dopri5`).
    Exact,
    /// `b_j − b̂_j` computed from the rounded weights.
    Differenced,
}

/// When a step is stretched or shortened to land exactly on `t_end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LastStep {
    /// Last when `t + s·h ≥ t_end` (a step up to `s` times the proposal avoids a sliver).
    Stretch(f64),
    /// Last when `h ≥ (t_end − t)(1 − tol)` (only shortened, never stretched beyond rounding).
    Within(f64),
}

/// The step carried to the next call after the step that landed on `t_end` was accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CarryAfterLast {
    /// The (shortened or stretched) last step itself.
    LastStep,
    /// `max(proposal before shortening, last step · factor)`: the forced landing does not
    /// shrink the step the next interval starts with.
    Unshortened,
}

/// The smallest step before [`DopriError::StepSizeTooSmall`] (checked after a rejection).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MinStep {
    /// `h < h_min`.
    Absolute(f64),
    /// `h < rel · max(t_end − t0, |t|)`.
    Relative(f64),
}

/// What a non-finite error measure (a stage overflowed or became NaN) does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NonFinite {
    /// Stop with [`DopriError::NotFinite`].
    Fail,
    /// Reject the step and multiply `h` by this factor.
    Shrink(f64),
}

/// The choices of one [`Dopri`] user (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DopriOptions {
    /// The error measure.
    pub norm: ErrorNorm,
    /// The rounding of the error weights.
    pub weights: ErrorWeights,
    /// Clamp `(lo, hi)` of the factor `0.9 err^(−1/5)` after an accepted step (`hi` when
    /// `err = 0`).
    pub grow: (f64, f64),
    /// Clamp `(lo, hi)` of the factor after a rejected step.
    pub shrink: (f64, f64),
    /// Largest step (`f64::INFINITY`: none).
    pub h_max: f64,
    /// Landing on `t_end`.
    pub last: LastStep,
    /// The step carried past a landing.
    pub carry: CarryAfterLast,
    /// Smallest step.
    pub h_min: MinStep,
    /// Cap on attempted steps (accepted + rejected) in one call.
    pub max_steps: usize,
    /// Cap on rejected steps in one call.
    pub max_rejects: usize,
    /// A non-finite error measure.
    pub non_finite: NonFinite,
}

impl DopriOptions {
    /// Hairer's RMS error control with the usual clamps (0.2, 5) after accepting and
    /// (0.2, 1) after rejecting; no stretch of the last step, the carried step not shrunk by
    /// a landing, a non-finite stage shrinking the step by 5.
    pub fn rms(rtol: f64, atol: f64) -> Self {
        DopriOptions {
            norm: ErrorNorm::Rms { rtol, atol },
            weights: ErrorWeights::Exact,
            grow: (0.2, 5.0),
            shrink: (0.2, 1.0),
            h_max: f64::INFINITY,
            last: LastStep::Within(1e-12),
            carry: CarryAfterLast::Unshortened,
            h_min: MinStep::Absolute(1e-12),
            max_steps: usize::MAX,
            max_rejects: 10_000,
            non_finite: NonFinite::Shrink(0.2),
        }
    }

    /// The normwise-relative max test of a matrix ODE (Riccati), clamps (0.2, 5) and
    /// (0.1, 0.9), the last step stretched up to 1 %, a relative step floor 1e-14, at most
    /// `max_steps` attempts, failing on a non-finite estimate (the solution escaped).
    pub fn mixed_max(rtol: f64, max_steps: usize) -> Self {
        DopriOptions {
            norm: ErrorNorm::MixedMax { rtol },
            weights: ErrorWeights::Differenced,
            grow: (0.2, 5.0),
            shrink: (0.1, 0.9),
            h_max: f64::INFINITY,
            last: LastStep::Stretch(1.01),
            carry: CarryAfterLast::LastStep,
            h_min: MinStep::Relative(1e-14),
            max_steps,
            max_rejects: usize::MAX,
            non_finite: NonFinite::Fail,
        }
    }
}

/// Why [`Dopri::integrate`] stopped early (`y` then holds the last accepted state).
#[derive(Debug, Clone, PartialEq)]
pub enum DopriError<E> {
    /// The right-hand side failed.
    Rhs(E),
    /// The step fell below [`DopriOptions::h_min`] or the rejections exceeded
    /// [`DopriOptions::max_rejects`].
    StepSizeTooSmall {
        /// Time reached.
        t: f64,
        /// The step that would have been tried next.
        h: f64,
        /// Steps attempted in this call.
        steps: usize,
    },
    /// More than [`DopriOptions::max_steps`] attempts.
    TooManySteps {
        /// Time reached.
        t: f64,
        /// Steps attempted in this call.
        steps: usize,
    },
    /// The error estimate was not finite ([`NonFinite::Fail`]).
    NotFinite {
        /// Time reached.
        t: f64,
    },
}

impl<E: std::fmt::Display> std::fmt::Display for DopriError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DopriError::Rhs(e) => write!(f, "right-hand side failed: {e}"),
            DopriError::StepSizeTooSmall { t, h, steps } => {
                write!(
                    f,
                    "step size {h:e} too small at t = {t} after {steps} steps"
                )
            }
            DopriError::TooManySteps { t, steps } => {
                write!(f, "step limit reached at t = {t} ({steps} steps)")
            }
            DopriError::NotFinite { t } => write!(f, "the solution is not finite at t = {t}"),
        }
    }
}

impl<E: std::fmt::Debug + std::fmt::Display> std::error::Error for DopriError<E> {}

/// Dormand–Prince 5(4) workspace for an `n`-dimensional state (see the module docs).
#[derive(Debug, Clone)]
pub struct Dopri {
    n: usize,
    opts: DopriOptions,
    e: [f64; 7],
    /// Stages `k_1..k_7`, `n` values each.
    k: Vec<f64>,
    ynew: Vec<f64>,
    h: f64,
    accepted: usize,
    rejected: usize,
}

impl Dopri {
    /// Buffers for an `n`-dimensional state ([`dopri_scratch`]`(n)` values).
    pub fn new(n: usize, opts: DopriOptions) -> Self {
        Dopri {
            n,
            opts,
            e: Self::weights(opts.weights),
            k: vec![0.0; 7 * n],
            ynew: vec![0.0; n],
            h: 0.0,
            accepted: 0,
            rejected: 0,
        }
    }

    /// The options.
    pub fn options(&self) -> &DopriOptions {
        &self.opts
    }

    /// Replace the options (e.g. another tolerance for the next call); no allocation.
    pub fn set_options(&mut self, opts: DopriOptions) {
        self.opts = opts;
        self.e = Self::weights(opts.weights);
    }

    fn weights(w: ErrorWeights) -> [f64; 7] {
        match w {
            ErrorWeights::Exact => DOPRI_E,
            ErrorWeights::Differenced => differenced_weights(),
        }
    }

    /// The step the next call starts with (0: none carried yet).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Forget the carried step: the next call starts from its `h0`.
    pub fn reset_step(&mut self) {
        self.h = 0.0;
    }

    /// Accepted steps since construction.
    pub fn accepted(&self) -> usize {
        self.accepted
    }

    /// Rejected steps since construction.
    pub fn rejected(&self) -> usize {
        self.rejected
    }

    /// Integrates `y` from `t0` to `t_end` (nothing when `t_end ≤ t0`), landing exactly on
    /// `t_end`. The first trial step is the carried one when it is positive and finite, else
    /// `h0` when positive and finite, else `0.01 ‖y‖_max / ‖f(t0, y)‖_max` bounded to
    /// `[1e-12 (t_end − t0), t_end − t0]`. `rhs(t, y, dy)` writes `f(t, y)` into `dy`; its
    /// error stops the integration. Panics if `y.len()` is not the workspace's `n`.
    pub fn integrate<E>(
        &mut self,
        y: &mut [f64],
        t0: f64,
        t_end: f64,
        h0: f64,
        mut rhs: impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    ) -> Result<(), DopriError<E>> {
        let n = self.n;
        assert_eq!(y.len(), n, "Dopri: state length");
        let span = t_end - t0;
        if !(span > 0.0) {
            return Ok(());
        }
        let o = self.opts;
        let mut t = t0;
        rhs(t, y, &mut self.k[..n]).map_err(DopriError::Rhs)?;
        if !(self.h > 0.0 && self.h.is_finite()) {
            self.h = if h0 > 0.0 && h0.is_finite() {
                h0
            } else {
                let ny = y.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
                let nf = self.k[..n].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let h = if nf > 0.0 { 0.01 * ny / nf } else { span };
                h.min(span).max(1e-12 * span)
            };
        }
        let (mut steps, mut rejects) = (0usize, 0usize);
        while t < t_end {
            if steps > o.max_steps {
                return Err(DopriError::TooManySteps { t, steps });
            }
            steps += 1;
            let remaining = t_end - t;
            let mut h = self.h.min(o.h_max);
            let last = match o.last {
                LastStep::Stretch(s) => t + s * h >= t_end,
                LastStep::Within(tol) => h >= remaining * (1.0 - tol),
            };
            if last {
                h = remaining;
                if o.carry == CarryAfterLast::LastStep {
                    self.h = h;
                }
            }
            self.stages(y, t, h, &mut rhs)?;
            let err = self.error(y, h);
            if err <= 1.0 {
                t = if last { t_end } else { t + h };
                y.copy_from_slice(&self.ynew);
                let (first, rest) = self.k.split_at_mut(n);
                first.copy_from_slice(&rest[5 * n..]); // FSAL
                self.accepted += 1;
                let fac = if err == 0.0 {
                    o.grow.1
                } else {
                    (0.9 * err.powf(-0.2)).clamp(o.grow.0, o.grow.1)
                };
                self.h = match (last, o.carry) {
                    (false, _) => h * fac,
                    (true, CarryAfterLast::LastStep) => self.h,
                    (true, CarryAfterLast::Unshortened) => self.h.max(h * fac),
                };
                continue;
            }
            if err.is_finite() {
                self.h = h * (0.9 * err.powf(-0.2)).clamp(o.shrink.0, o.shrink.1);
            } else {
                match o.non_finite {
                    NonFinite::Fail => return Err(DopriError::NotFinite { t }),
                    NonFinite::Shrink(f) => self.h = h * f,
                }
            }
            rejects += 1;
            self.rejected += 1;
            let floor = match o.h_min {
                MinStep::Absolute(h) => h,
                MinStep::Relative(r) => r * span.max(t.abs()),
            };
            if self.h < floor || rejects > o.max_rejects {
                return Err(DopriError::StepSizeTooSmall {
                    t,
                    h: self.h,
                    steps,
                });
            }
        }
        Ok(())
    }

    /// Stages `k_2..k_7` of a step of size `h` from `(t, y)` (`k_1` given); `ynew` = `y⁺`.
    fn stages<E>(
        &mut self,
        y: &[f64],
        t: f64,
        h: f64,
        rhs: &mut impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    ) -> Result<(), DopriError<E>> {
        let n = self.n;
        for s in 1..7 {
            self.ynew.copy_from_slice(y);
            for (j, &a) in DOPRI_A[s][..s].iter().enumerate() {
                if a != 0.0 {
                    let ha = h * a;
                    for (v, kj) in self.ynew.iter_mut().zip(&self.k[j * n..(j + 1) * n]) {
                        *v += ha * kj;
                    }
                }
            }
            let ks = &mut self.k[s * n..(s + 1) * n];
            rhs(t + DOPRI_C[s] * h, &self.ynew, ks).map_err(DopriError::Rhs)?;
        }
        Ok(())
    }

    /// The error measure of the step just computed (`y` the start, `ynew` the 5th-order
    /// result); NaN or infinite when a stage is.
    fn error(&self, y: &[f64], h: f64) -> f64 {
        let n = self.n;
        let e_i = |k: &[f64], e: &[f64; 7], i: usize| {
            let mut v = 0.0;
            for (j, &ej) in e.iter().enumerate() {
                v += ej * k[j * n + i];
            }
            v * h
        };
        match self.opts.norm {
            ErrorNorm::Rms { rtol, atol } => {
                let mut acc = 0.0;
                for i in 0..n {
                    let e = e_i(&self.k, &self.e, i);
                    let sc = atol + rtol * y[i].abs().max(self.ynew[i].abs());
                    acc += (e / sc) * (e / sc);
                }
                (acc / n.max(1) as f64).sqrt()
            }
            ErrorNorm::MixedMax { rtol } => {
                let ymax = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let ynmax = self.ynew.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let norm = ymax.max(ynmax);
                let mut err = 0.0f64;
                for i in 0..n {
                    let e = e_i(&self.k, &self.e, i);
                    let sc = rtol * (norm + y[i].abs().max(self.ynew[i].abs())) + f64::MIN_POSITIVE;
                    let q = e.abs() / sc;
                    if q.is_nan() {
                        return f64::NAN;
                    }
                    err = err.max(q);
                }
                if norm.is_finite() {
                    err
                } else {
                    f64::NAN
                }
            }
        }
    }
}

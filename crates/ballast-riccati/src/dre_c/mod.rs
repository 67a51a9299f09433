//! Continuous-time finite-horizon Riccati differential equation
//!
//! `−dK/dt = AᵀK + KA − (KB + S)R⁻¹(BᵀK + Sᵀ) + Q`, `K(tf) = F`, on `t ∈ [t0, tf]`; in the
//! time-to-go `τ = tf − t`, with the cross term folded (`Ar = A − B R⁻¹Sᵀ`, `G = B R⁻¹Bᵀ`,
//! `Qr = Q − S R⁻¹Sᵀ`): `dK/dτ = ArᵀK + KAr − KGK + Qr`, `K(0) = F`.
//!
//! Route (a), closed form for frozen A, B, using only decaying exponentials. With `Kss` the
//! stabilizing CARE solution and `Acl = Ar − G Kss`, `P(τ) = K − Kss` obeys
//! `dP/dτ = AclᵀP + PAcl − PGP`, `P(0) = F − Kss`. For invertible `P`, `Z = P⁻¹` obeys the linear
//! `dZ/dτ = −Acl Z − Z Aclᵀ + G`, so `Z(τ) = e^{−Acl τ}(Z0 + W(τ))e^{−Aclᵀ τ}` with
//! `W(τ) = ∫₀^τ e^{Acl s} G e^{Aclᵀ s} ds = W∞ − e^{Acl τ} W∞ e^{Aclᵀ τ}`,
//! `Acl W∞ + W∞ Aclᵀ + G = 0`. Inverting,
//! `P(τ) = e^{Aclᵀ τ} (I + P0 W(τ))⁻¹ P0 e^{Acl τ}`,
//! which needs neither `P0⁻¹` (it holds for singular `P0` by continuity) nor the growing
//! `e^{−Acl τ}` of the textbook form. `I + P0 W(τ)` is nonsingular wherever `K` exists.
//!
//! Route (b): Dormand–Prince 5(4) with adaptive steps (`ballast_linalg::ode`, options
//! [`DopriOptions::mixed_max`]) on the symmetric n x n state, mixed error test
//! `|err_ij| ≤ rtol (|K_ij| + ‖K‖_max)` (normwise relative), step factor `0.9 err^(−1/5)`
//! clamped to (0.2, 5) after an accepted and (0.1, 0.9) after a rejected step, integrating in
//! `τ` and stopping exactly at each requested instant.

use crate::care::Care;
use crate::expm::Expm;
use crate::lyap::SchurLyap;
use crate::validate::{check_finite, check_shape, check_symmetric};
use crate::RiccatiError;
use ballast_linalg::ode::{Dopri, DopriError, DopriOptions};
use ballast_linalg::{
    gemm, lu_factor_small, lu_solve_small, mm, set_identity, symmetrize, transpose,
};
use nalgebra::DMatrix;
use std::convert::Infallible;

mod tv;
pub use tv::dre_c_time_varying;

/// Which route [`dre_c`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DreRoute {
    /// Closed form for frozen A, B (stable arrangement; needs the stabilizing CARE solution).
    ClosedForm,
    /// Adaptive backward integration (Dormand–Prince 5(4), rtol 1e-12).
    Integration,
}

/// Default relative tolerance of the integration route in [`dre_c`].
pub const DRE_DEFAULT_RTOL: f64 = 1e-12;

const MAX_STEPS: usize = 2_000_000;

/// The integrator's failure as the crate's error.
fn ode_error(e: DopriError<Infallible>) -> RiccatiError {
    match e {
        DopriError::Rhs(never) => match never {},
        DopriError::TooManySteps { steps, .. } => RiccatiError::NoConvergence {
            iterations: steps,
            reason: "Riccati ODE integration: step limit reached".into(),
        },
        DopriError::StepSizeTooSmall { steps, .. } => RiccatiError::NoConvergence {
            iterations: steps,
            reason: "Riccati ODE integration: step size underflow".into(),
        },
        DopriError::NotFinite { .. } => RiccatiError::NoStabilizingSolution {
            reason: "Riccati ODE solution escaped to infinity".into(),
        },
    }
}

/// Finite-horizon CARE workspace for a fixed shape (no allocation per evaluation).
pub struct FiniteHorizonCare {
    n: usize,
    care: Care,
    lw: SchurLyap,
    ex: Expm,
    /// The stabilizing CARE solution of the last successful preparation (the warm start of
    /// the next [`FiniteHorizonCare::closed_form_warm`]).
    kss: DMatrix<f64>,
    /// `kss` holds a solution.
    kss_valid: bool,
    /// The last preparation's CARE came from the warm path.
    last_warm: bool,
    /// The last warm closed-form call kept the Schur form of its closed loop (the anchor).
    basis_ready: bool,
    p0: Vec<f64>,
    winf: Vec<f64>,
    acl_tau: DMatrix<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    t3: Vec<f64>,
    piv: Vec<usize>,
    ode: Dopri,
    k: DMatrix<f64>,
    /// A copy of the last terminal weight `F` that passed [`check_terminal`] (the warm entry
    /// points take the same `F` on every update of a run: an equal one is not checked again).
    f_checked: Vec<f64>,
    /// `f_checked` holds a checked `F`.
    f_checked_valid: bool,
}

impl FiniteHorizonCare {
    /// Workspace for n states, m inputs.
    pub fn new(n: usize, m: usize) -> Self {
        let z = || vec![0.0; n * n];
        FiniteHorizonCare {
            n,
            care: {
                let mut care = Care::new(n, m);
                // the closed loop's eigenvalues are not needed here: a warm solve certifies
                // stability by a Lyapunov function (and keeps its anchor across updates)
                care.set_closed_loop_eigenvalues(false);
                care
            },
            lw: SchurLyap::new(n),
            ex: Expm::new(n),
            kss: DMatrix::zeros(n, n),
            kss_valid: false,
            last_warm: false,
            basis_ready: false,
            p0: z(),
            winf: z(),
            acl_tau: DMatrix::zeros(n, n),
            t1: z(),
            t2: z(),
            t3: z(),
            piv: vec![0; n],
            ode: Dopri::new(n * n, DopriOptions::mixed_max(DRE_DEFAULT_RTOL, MAX_STEPS)),
            k: DMatrix::zeros(n, n),
            f_checked: z(),
            f_checked_valid: false,
        }
    }

    /// Solve the CARE, W∞ and P0 for the data (route a preparation).
    #[allow(clippy::too_many_arguments)]
    fn prepare(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        check_terminal(self.n, f)?;
        self.kss_valid = false;
        self.last_warm = false;
        self.basis_ready = false;
        let sol = self.care.solve(a, b, q, r, s)?;
        self.kss.copy_from(&sol.x);
        self.kss_valid = true;
        self.prepare_rest(f, false)
    }

    /// Route (a) preparation after the CARE: `P0 = F − Kss` and `W∞`. With `factored`, `lw`
    /// already holds the Schur form of `Aclᵀ` (the transposed view of the CARE's anchor,
    /// refactored at this solution); otherwise `Aclᵀ` is factored here.
    fn prepare_rest(&mut self, f: &DMatrix<f64>, factored: bool) -> Result<(), RiccatiError> {
        let n = self.n;
        for i in 0..n * n {
            self.p0[i] = f.as_slice()[i] - self.kss.as_slice()[i];
        }
        symmetrize(n, &mut self.p0);
        // Acl W + W Aclᵀ + G = 0: Mᵀ X + X M = C with M = Aclᵀ, C = −G
        if !factored {
            transpose(n, n, self.care.acl_slice(), &mut self.t1);
            self.lw.factor(&self.t1)?;
        }
        for (d, g) in self.t2.iter_mut().zip(self.care.g_slice()) {
            *d = -g;
        }
        // C symmetric: the symmetric kernel (upper block triangle only, about half the work)
        self.lw.solve_continuous_sym(&self.t2, &mut self.winf)?;
        symmetrize(n, &mut self.winf);
        Ok(())
    }

    /// K at time-to-go `tau` from the prepared data into `self.k`.
    fn eval(&mut self, tau: f64) -> Result<(), RiccatiError> {
        let n = self.n;
        // E = exp(Acl τ); from the Schur form of Acl where the warm path kept it
        let schur = if self.basis_ready {
            self.care.anchor_schur()
        } else {
            None
        };
        let e = if let Some((t, u)) = schur {
            self.ex.compute_schur(self.care.acl_slice(), t, u, tau)?
        } else {
            for (d, v) in self
                .acl_tau
                .as_mut_slice()
                .iter_mut()
                .zip(self.care.acl_slice())
            {
                *d = v * tau;
            }
            self.ex.compute(&self.acl_tau)?
        }
        .as_slice();
        // W(τ) = W∞ − E W∞ Eᵀ   (t2)
        mm(n, 1.0, e, &self.winf, 0.0, &mut self.t1);
        transpose(n, n, e, &mut self.t3);
        self.t2.copy_from_slice(&self.winf);
        mm(n, -1.0, &self.t1, &self.t3, 1.0, &mut self.t2);
        symmetrize(n, &mut self.t2);
        // N = I + P0 W  (t1); Y = N⁻¹ P0  (t3)
        set_identity(n, &mut self.t1);
        mm(n, 1.0, &self.p0, &self.t2, 1.0, &mut self.t1);
        if !(lu_factor_small(n, &mut self.t1, &mut self.piv) > 1e-14) {
            return Err(RiccatiError::SingularOperator {
                operator: "finite-horizon closed form",
                reason: format!("I + P0 W(τ) is singular at τ = {tau} (K(t) escapes to infinity)"),
            });
        }
        self.t3.copy_from_slice(&self.p0);
        lu_solve_small(n, &self.t1, &self.piv, &mut self.t3, n);
        // P = Eᵀ Y E ; K = Kss + P (Eᵀ transposed explicitly: at n = 6 the transposed product
        // `gemm_tn` costs more than a transpose and `gemm`)
        let e = self.ex.output().as_slice();
        mm(n, 1.0, &self.t3, e, 0.0, &mut self.t2);
        transpose(n, n, e, &mut self.t1);
        let k = self.k.as_mut_slice();
        k.copy_from_slice(self.kss.as_slice());
        gemm(n, n, n, 1.0, &self.t1, n, &self.t2, n, 1.0, k, n);
        symmetrize(n, k);
        Ok(())
    }

    /// K at time-to-go `tau = tf − t ≥ 0` for frozen A, B: closed form (route a), stable
    /// arrangement (only `e^{Acl τ}`, no inverse of `F − Kss`); needs the stabilizing CARE
    /// solution to exist.
    #[allow(clippy::too_many_arguments)]
    pub fn closed_form(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
        tau: f64,
    ) -> Result<&DMatrix<f64>, RiccatiError> {
        check_tau(tau)?;
        self.prepare(a, b, q, r, s, f)?;
        self.eval(tau)?;
        Ok(&self.k)
    }

    /// Fix the weights `Q`, `R`, `S` for [`FiniteHorizonCare::closed_form_warm`]: validated
    /// and `R` factored once (`Care::set_weights`). Allocates (copies); call it at setup.
    pub fn set_weights(
        &mut self,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<(), RiccatiError> {
        self.care.set_weights(q, r, s)
    }

    /// As [`FiniteHorizonCare::closed_form`] with the weights of
    /// [`FiniteHorizonCare::set_weights`], the CARE warm-started from the previous successful
    /// call's stabilizing solution (`Care::solve_warm_ab`; the first call, and any call after a
    /// failure, solves cold). The warm CARE meets the cold solve's guarantee — relative
    /// residual at most `CARE_RESIDUAL_THRESHOLD`, closed loop stable with the cold margin —
    /// and falls back to the cold path itself when its iteration or certificate declines, so
    /// the result agrees with [`FiniteHorizonCare::closed_form`] to the CARE's forward error.
    /// Error [`RiccatiError::InvalidInput`] (matrix `"Q"`) if no weights were set.
    pub fn closed_form_warm(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        f: &DMatrix<f64>,
        tau: f64,
    ) -> Result<&DMatrix<f64>, RiccatiError> {
        self.warm_from(a, b, f, tau, None)
    }

    /// As [`FiniteHorizonCare::closed_form_warm`], the CARE warm-started from `x0` (n x n, e.g.
    /// a prediction from the last two solutions, see [`FiniteHorizonCare::kss`]) instead of the
    /// previous solution. Only the start changes: the warm CARE checks `x0` like any start (a
    /// non-stabilizing or non-finite one costs iterations or falls back to the cold path), so
    /// the result has the same guarantee. Without a previous successful solution (first call,
    /// after a failure or [`FiniteHorizonCare::reset_warm_start`]) the CARE is solved cold and
    /// `x0` is ignored.
    pub fn closed_form_warm_from(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        f: &DMatrix<f64>,
        tau: f64,
        x0: &DMatrix<f64>,
    ) -> Result<&DMatrix<f64>, RiccatiError> {
        self.warm_from(a, b, f, tau, Some(x0))
    }

    /// The stabilizing CARE solution `Kss` of the last successful closed-form call (`None`
    /// after a failure, before the first call and after [`FiniteHorizonCare::reset_warm_start`]).
    pub fn kss(&self) -> Option<&DMatrix<f64>> {
        self.kss_valid.then_some(&self.kss)
    }

    /// Body of the warm entry points: start `x0`, or the previous `Kss` when `None`.
    fn warm_from(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        f: &DMatrix<f64>,
        tau: f64,
        x0: Option<&DMatrix<f64>>,
    ) -> Result<&DMatrix<f64>, RiccatiError> {
        check_tau(tau)?;
        self.check_terminal_once(f)?;
        let warm = std::mem::replace(&mut self.kss_valid, false);
        self.last_warm = false;
        self.basis_ready = false;
        let sol = if warm {
            self.care.solve_warm_ab(a, b, x0.unwrap_or(&self.kss))?
        } else {
            self.care.solve_ab(a, b)?
        };
        self.kss.copy_from(&sol.x);
        self.kss_valid = true;
        self.last_warm = warm && self.care.last_solve_warm();
        // One Schur form of this solution's closed loop serves twice: W∞ (through its
        // transposed view) and the next update's warm CARE (its anchor, one update old instead
        // of kept until the contraction slows: 2.0 instead of 3.5 Newton steps per update on
        // the paper arm's run with the predicted start)
        let factored = match self.care.anchor_at_solution() {
            Some(ws) => {
                self.lw.transpose_of(ws);
                true
            }
            None => false,
        };
        self.basis_ready = factored;
        self.prepare_rest(f, factored)?;
        self.eval(tau)?;
        Ok(&self.k)
    }

    /// [`check_terminal`], skipped when `f` equals the last `F` that passed it (entry by entry;
    /// a NaN never compares equal, so a non-finite `F` is always checked and refused).
    fn check_terminal_once(&mut self, f: &DMatrix<f64>) -> Result<(), RiccatiError> {
        let n = self.n;
        if self.f_checked_valid && f.shape() == (n, n) && f.as_slice() == &self.f_checked[..] {
            return Ok(());
        }
        self.f_checked_valid = false;
        check_terminal(n, f)?;
        self.f_checked.copy_from_slice(f.as_slice());
        self.f_checked_valid = true;
        Ok(())
    }

    /// The orthogonal real Schur vectors `U` (column-major n × n) of the closed loop
    /// `Acl = A − B R⁻¹(BᵀKss + Sᵀ)` of the last warm closed-form call (`Acl = U T Uᵀ`, `T` quasi
    /// upper triangular), or `None` when that call did not factor it (cold fallback, failure,
    /// another entry point). Near the closed loop of the finite-horizon gain, `U` makes its
    /// eigenvalue problem nearly triangular (`ballast_linalg::Eigenvalues::compute_similar`).
    pub fn closed_loop_schur_vectors(&self) -> Option<&[f64]> {
        if self.kss_valid && self.basis_ready {
            self.care.anchor_vectors()
        } else {
            None
        }
    }

    /// Forget the warm start: the next [`FiniteHorizonCare::closed_form_warm`] solves cold
    /// (e.g. when a controller is reset for a new run).
    pub fn reset_warm_start(&mut self) {
        self.kss_valid = false;
        self.last_warm = false;
    }

    /// Whether the last [`FiniteHorizonCare::closed_form_warm`] took its CARE solution from
    /// the warm path (false after a cold solve, including the fallbacks inside the warm solve,
    /// and after the other entry points).
    pub fn last_solve_warm(&self) -> bool {
        self.last_warm
    }

    /// The same K by adaptive backward integration (route b, frozen A, B) to relative
    /// tolerance `rtol` (normwise).
    #[allow(clippy::too_many_arguments)]
    pub fn integrate(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
        tau: f64,
        rtol: f64,
    ) -> Result<&DMatrix<f64>, RiccatiError> {
        check_tau(tau)?;
        check_rtol(rtol)?;
        let n = self.n;
        check_terminal(n, f)?;
        self.last_warm = false;
        self.basis_ready = false;
        self.care.load_only(a, b, q, r, s)?;
        let (ar, qr) = self.care.folded();
        let g = self.care.g_slice();
        let k = self.k.as_mut_slice();
        k.copy_from_slice(f.as_slice());
        symmetrize(n, k);
        let (t1, t2) = (&mut self.t1, &mut self.t2);
        self.ode
            .set_options(DopriOptions::mixed_max(rtol, MAX_STEPS));
        self.ode.reset_step();
        self.ode
            .integrate(k, 0.0, tau, 0.0, |_, k, dk| {
                riccati_rhs(n, ar, g, qr, k, dk, t1, t2);
                Ok(())
            })
            .map_err(ode_error)?;
        symmetrize(n, k);
        Ok(&self.k)
    }
}

/// `dK = ArᵀK + KAr − KGK + Qr` (K symmetric).
#[allow(clippy::too_many_arguments)]
fn riccati_rhs(
    n: usize,
    ar: &[f64],
    g: &[f64],
    qr: &[f64],
    k: &[f64],
    dk: &mut [f64],
    t1: &mut [f64],
    t2: &mut [f64],
) {
    mm(n, 1.0, k, ar, 0.0, t1); // K Ar
    mm(n, 1.0, k, g, 0.0, t2); // K G
    for j in 0..n {
        for i in 0..n {
            dk[i + j * n] = t1[i + j * n] + t1[j + i * n] + qr[i + j * n];
        }
    }
    mm(n, -1.0, t2, k, 1.0, dk);
    symmetrize(n, dk);
}

fn check_tau(tau: f64) -> Result<(), RiccatiError> {
    if !tau.is_finite() || tau < 0.0 {
        return Err(RiccatiError::InvalidInput {
            matrix: "tau",
            reason: format!("time-to-go must be finite and ≥ 0, got {tau}"),
        });
    }
    Ok(())
}

fn check_rtol(rtol: f64) -> Result<(), RiccatiError> {
    if !(rtol > 0.0 && rtol < 1.0) {
        return Err(RiccatiError::InvalidInput {
            matrix: "rtol",
            reason: format!("relative tolerance must be in (0, 1), got {rtol}"),
        });
    }
    Ok(())
}

fn check_terminal(n: usize, f: &DMatrix<f64>) -> Result<(), RiccatiError> {
    check_shape("F", f, n, n)?;
    check_finite("F", f)?;
    check_symmetric("F", f)
}

/// Validated time-to-go values for `times` in ascending order within [0, tf].
fn check_times(tf: f64, times: &[f64]) -> Result<(), RiccatiError> {
    if !tf.is_finite() || tf < 0.0 {
        return Err(RiccatiError::InvalidInput {
            matrix: "tf",
            reason: format!("final time must be finite and ≥ 0, got {tf}"),
        });
    }
    for w in times.windows(2) {
        if !(w[1] >= w[0]) {
            return Err(RiccatiError::InvalidInput {
                matrix: "times",
                reason: "times must be ascending".into(),
            });
        }
    }
    for &t in times {
        if !t.is_finite() || t > tf || t < f64::NEG_INFINITY {
            return Err(RiccatiError::InvalidInput {
                matrix: "times",
                reason: format!("time {t} is not finite or lies after tf = {tf}"),
            });
        }
    }
    Ok(())
}

/// K(t) at each of `times` (ascending, ≤ tf) for frozen A, B, by the chosen route
/// (integration at rtol `DRE_DEFAULT_RTOL` (1e-12)). Allocates the result.
#[allow(clippy::too_many_arguments)]
pub fn dre_c(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    f: &DMatrix<f64>,
    tf: f64,
    times: &[f64],
    route: DreRoute,
) -> Result<Vec<DMatrix<f64>>, RiccatiError> {
    check_times(tf, times)?;
    let n = a.nrows();
    let mut fh = FiniteHorizonCare::new(n, b.ncols());
    match route {
        DreRoute::ClosedForm => {
            fh.prepare(a, b, q, r, s, f)?;
            let mut out = Vec::with_capacity(times.len());
            for &t in times {
                fh.eval(tf - t)?;
                out.push(fh.k.clone());
            }
            Ok(out)
        }
        DreRoute::Integration => {
            let bb = b.clone();
            let aa = a.clone();
            dre_c_time_varying(
                move |_, am, bm| {
                    am.copy_from(&aa);
                    bm.copy_from(&bb);
                },
                q,
                r,
                s,
                f,
                tf,
                times,
                DRE_DEFAULT_RTOL,
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_closed_form_matches_analytic() {
        // dk/dτ = 2 a k − k² + q with a = 0, q = 1: k(τ) = (f + tanh τ)/(1 + f tanh τ)
        let a = DMatrix::from_element(1, 1, 0.0);
        let b = DMatrix::from_element(1, 1, 1.0);
        let q = DMatrix::from_element(1, 1, 1.0);
        let r = DMatrix::from_element(1, 1, 1.0);
        let f = DMatrix::from_element(1, 1, 3.0);
        let mut fh = FiniteHorizonCare::new(1, 1);
        for &tau in &[0.0, 0.1, 1.0, 5.0, 40.0] {
            let th: f64 = f64::tanh(tau);
            let want = (3.0 + th) / (1.0 + 3.0 * th);
            let k = fh.closed_form(&a, &b, &q, &r, None, &f, tau).unwrap()[(0, 0)];
            assert!((k - want).abs() < 1e-14, "tau {tau}: {k} vs {want}");
            let k = fh.integrate(&a, &b, &q, &r, None, &f, tau, 1e-12).unwrap()[(0, 0)];
            assert!((k - want).abs() < 1e-10, "tau {tau}: {k} vs {want}");
        }
    }
}

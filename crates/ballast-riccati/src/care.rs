//! Continuous-time algebraic Riccati equation (CARE)
//!
//! `AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q = 0`, `R = Rᵀ ≻ 0`, `Q = Qᵀ` (may be indefinite).
//!
//! The stabilizing solution (all eigenvalues of `A − B R⁻¹(BᵀX + Sᵀ)` in the open left half
//! plane) exists and is unique iff the Hamiltonian
//! `H = [[Ar, −G], [−Qr, −Arᵀ]]` (`G = B R⁻¹ Bᵀ`, `Ar = A − B R⁻¹ Sᵀ`, `Qr = Q − S R⁻¹ Sᵀ`)
//! has no eigenvalue on the imaginary axis and its stable invariant subspace is complementary
//! to `[0; I]` (e.g. `(A, B)` stabilizable and `Qr ⪰ 0` with no unobservable mode on the axis).
//!
//! Method: the cross term is folded into `(Ar, G, Qr)`; the problem is scaled (`X = αY`,
//! `α = √(‖Qr‖/‖G‖)`), the Hamiltonian is Cayley transformed with a shift `γ > 0` chosen from
//! the data and the structure-preserving doubling algorithm (SDA; Chu, Fan & Lin 2005; Huang,
//! Li & Lin 2018, ch. 3) is run to quadratic convergence; then Newton–Kleinman steps
//! (Kleinman 1968) in correction form `Aclᵀ Δ + Δ Acl = −Res(X)` with a Bartels–Stewart solver
//! polish the solution until the residual stops decreasing. The result is accepted only if the
//! closed loop is stable with margin `√eps ‖H‖` and the relative residual is at most
//! [`CARE_RESIDUAL_THRESHOLD`].
use crate::fold::fold_cross_term;
use crate::lyap::SchurLyap;
use crate::rescale::{
    improve_suspicious, newton_from_reflected_zero, retry_rescaled, Rescalable, SUSPICIOUS_RESIDUAL,
};
use crate::validate::{check_finite, check_riccati_inputs, check_shape, check_weights};
use crate::RiccatiError;
use ballast_linalg::{
    add_symmetric, balance_scaling, cholesky, dd_fma, dd_product, dd_refined_gain, fro, gemm,
    lu_factor, lu_solve, lu_solve_t, mm, set_identity, symmetrize, transpose,
};
use nalgebra::DMatrix;

/// A solution with a relative residual above this value is an error
/// ([`RiccatiError::ResidualTooLarge`]). The relative residual is a backward-error measure
/// (independent of the conditioning of X); every reference case, including the hardest
/// CAREX/DAREX examples, is solved to ≤ 1e-12 by a correct double-precision method.
pub const CARE_RESIDUAL_THRESHOLD: f64 = 1e-8;

const MAX_SDA: usize = 60;
/// ‖E_k‖_F below which a stalled doubling step counts as converged (see [`doubling`]).
const SDA_E_SMALL: f64 = 1e-6;
/// ‖E_k‖_F below which doubling is past its slow phase, and the number of steps without a new
/// minimum of ‖E_k‖ after which it counts as stalled at the rounding floor (see [`doubling`]).
const SDA_E_STALL: f64 = 1e-4;
const SDA_STALL: usize = 8;
const MAX_NEWTON: usize = 10;
/// Step limit of the warm iteration before falling back to a cold solve.
const MAX_WARM: usize = 8;
/// Newton stops once the relative residual is at the rounding level of its evaluation.
const NEWTON_STOP: f64 = 8.0 * f64::EPSILON;
/// Relative residual below which a stalled contraction counts as converged (the cold Newton
/// rule: `ratio > 0.5` there); the warm iteration does not refactor its anchor below it.
const WARM_FLOOR: f64 = 1e-13;
/// Accuracy a warm result must certify when its closed loop has an eigenvalue within
/// `1e-4 ‖Acl‖_F` of the imaginary axis (where the cold path would polish in double-double):
/// the next simplified Newton correction `Acl₀ᵀδ + δAcl₀ = −Res(X)`, a forward-error estimate,
/// must satisfy `‖δ‖_F ≤ WARM_ACCURACY ‖X‖_F`; otherwise the cold path decides.
const WARM_ACCURACY: f64 = 1e-12;

/// Result of a CARE solve.
#[derive(Debug, Clone)]
pub struct CareSolution {
    /// The symmetric solution `X` (n x n).
    pub x: DMatrix<f64>,
    /// The gain `R⁻¹ (Bᵀ X + Sᵀ)` (m x n); the control is `u = −gain · x`.
    pub gain: DMatrix<f64>,
    /// Relative residual (README formula, Frobenius norms).
    pub rel_residual: f64,
    /// Iterations (doubling steps + Newton steps).
    pub iterations: usize,
    /// max Re λ(A − B gain); on a solve certified by a Lyapunov function (see
    /// [`Care::solve_warm`]; cold solves use it too when the last Newton step's closed loop is
    /// clear of the axis) it is that of the last factored closed loop, one correction earlier.
    pub closed_loop_max_real_part: f64,
}

/// CARE solver for a fixed shape (n states, m inputs) that keeps its buffers: repeated solves
/// make no heap allocation (unless an error message is built).
pub struct Care {
    n: usize,
    m: usize,
    // data (copies, possibly sign-flipped for the anti-stabilizing solution)
    a: Vec<f64>,
    at: Vec<f64>,
    b: Vec<f64>,
    q: Vec<f64>,
    s: Vec<f64>,
    rl: Vec<f64>,
    rlu: Vec<f64>,
    r_copy: Vec<f64>,
    pivr: Vec<usize>,
    // folded
    ar: Vec<f64>,
    g: Vec<f64>,
    qr: Vec<f64>,
    mn: Vec<f64>,
    mn2: Vec<f64>,
    // SDA
    e: Vec<f64>,
    gk: Vec<f64>,
    hk: Vec<f64>,
    w: Vec<f64>,
    rhs: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    t3: Vec<f64>,
    piv: Vec<usize>,
    // Newton
    res: Vec<f64>,
    acl: Vec<f64>,
    xbs: Vec<f64>,
    xbs_lo: Vec<f64>,
    gain_lo: Vec<f64>,
    dx: Vec<f64>,
    xprev: Vec<f64>,
    acl0: Vec<f64>,
    pcert: Vec<f64>,
    /// `ws` holds the Schur form of `acl0`, the closed loop of the last Newton step
    anchored: bool,
    /// whether the last `solve_warm` returned the warm iterate (no cold solve behind it)
    warm_taken: bool,
    /// the warm anchor has an eigenvalue within `1e-4 ‖Acl‖_F` of the axis
    anchor_near_axis: bool,
    ws: SchurLyap,
    hnorm: f64,
    sol: CareSolution,
    /// `pcert` holds a verified `P ≻ 0` of an earlier certificate (reused: any `P ≻ 0` that
    /// satisfies the certificate's inequality proves it, whichever closed loop it came from)
    pcert_valid: bool,
    /// the weights of [`Care::set_weights`], as given and in the working buffers' form
    weights: Option<StoredWeights>,
}

/// Weights fixed by [`Care::set_weights`]: the matrices as given (for the rescaled retries of
/// the cold path) and their loaded form (symmetrized Q, S, R's Cholesky and LU factors), copied
/// into the working buffers by each [`Care::solve_ab`] / [`Care::solve_warm_ab`].
struct StoredWeights {
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    s: Option<DMatrix<f64>>,
    q_sym: Vec<f64>,
    s_buf: Vec<f64>,
    rl: Vec<f64>,
    rlu: Vec<f64>,
    r_copy: Vec<f64>,
    pivr: Vec<usize>,
}

struct ResidualInfo {
    rel: f64,
}

impl Care {
    /// Solver for `n` states and `m` inputs.
    pub fn new(n: usize, m: usize) -> Care {
        let z = |k: usize| vec![0.0; k];
        Care {
            n,
            m,
            a: z(n * n),
            at: z(n * n),
            b: z(n * m),
            q: z(n * n),
            s: z(n * m),
            rl: z(m * m),
            rlu: z(m * m),
            r_copy: z(m * m),
            pivr: vec![0; m],
            ar: z(n * n),
            g: z(n * n),
            qr: z(n * n),
            mn: z(m * n),
            mn2: z(m * n),
            e: z(n * n),
            gk: z(n * n),
            hk: z(n * n),
            w: z(n * n),
            rhs: z(2 * n * n),
            t1: z(n * n),
            t2: z(n * n),
            t3: z(n * n),
            piv: vec![0; n],
            res: z(n * n),
            acl: z(n * n),
            xbs: z(n * m),
            xbs_lo: z(n * m),
            gain_lo: z(m * n),
            dx: z(n * n),
            xprev: z(n * n),
            acl0: z(n * n),
            pcert: z(n * n),
            anchored: false,
            warm_taken: false,
            anchor_near_axis: false,
            ws: SchurLyap::new(n),
            hnorm: 0.0,
            sol: CareSolution {
                x: DMatrix::zeros(n, n),
                gain: DMatrix::zeros(m, n),
                rel_residual: 0.0,
                iterations: 0,
                closed_loop_max_real_part: 0.0,
            },
            pcert_valid: false,
            weights: None,
        }
    }

    /// Fix the weights `Q` (n x n, symmetric), `R` (m x m, symmetric positive definite) and the
    /// optional cross weight `S` (n x m) for [`Care::solve_ab`] and [`Care::solve_warm_ab`]:
    /// validated and factored once (R's Cholesky and LU), instead of on every solve. Allocates
    /// (copies of the weights); call it at setup.
    pub fn set_weights(
        &mut self,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<(), RiccatiError> {
        let (n, m) = (self.n, self.m);
        check_weights(n, m, q, r, s)?;
        self.load_weights(q, r, s, 1.0)?;
        self.weights = Some(StoredWeights {
            q: q.clone(),
            r: r.clone(),
            s: s.cloned(),
            q_sym: self.q.clone(),
            s_buf: self.s.clone(),
            rl: self.rl.clone(),
            rlu: self.rlu.clone(),
            r_copy: self.r_copy.clone(),
            pivr: self.pivr.clone(),
        });
        Ok(())
    }

    /// As [`Care::solve`] with the weights of [`Care::set_weights`] (only `A` and `B` are
    /// checked per call). Error [`RiccatiError::InvalidInput`] (matrix `"Q"`) if no weights
    /// were set.
    pub fn solve_ab(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
    ) -> Result<&CareSolution, RiccatiError> {
        let w = self.weights.take().ok_or_else(no_weights)?;
        self.warm_taken = false;
        let out = self
            .load_ab(a, b, &w)
            .and_then(|_| self.cold_checked(a, b, &w.q, &w.r, w.s.as_ref()));
        self.weights = Some(w);
        out.map(|_| &self.sol)
    }

    /// As [`Care::solve_warm`] with the weights of [`Care::set_weights`] (only `A` and `B` are
    /// checked per call). Error [`RiccatiError::InvalidInput`] (matrix `"Q"`) if no weights
    /// were set.
    pub fn solve_warm_ab(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        x0: &DMatrix<f64>,
    ) -> Result<&CareSolution, RiccatiError> {
        let w = self.weights.take().ok_or_else(no_weights)?;
        let out = self.warm_loaded(a, b, &w.q, &w.r, w.s.as_ref(), x0, Some(&w));
        self.weights = Some(w);
        out.map(|_| &self.sol)
    }

    /// Eigenvalues (real parts, imaginary parts) of the closed loop behind the last successful
    /// solve: of the final `A − B gain`, or, on a path certified by a Lyapunov function (see
    /// [`Care::solve_warm`]), of the last factored closed loop `Acl₀` (the same matrix as
    /// [`CareSolution::closed_loop_max_real_part`]): on a cold solve the last Newton step's,
    /// one rounding-level correction earlier; on a warm solve usually that of the start `x0`,
    /// so they differ from the final closed loop's by about `‖G‖ ‖X − x0‖` times their
    /// condition numbers (tiny for an SDRE warm-started along a trajectory). Unspecified after
    /// a failed solve.
    pub fn closed_loop_eigenvalues(&self) -> (&[f64], &[f64]) {
        (&self.ws.wr, &self.ws.wi)
    }

    /// `G = B R⁻¹ Bᵀ` of the last loaded data (column-major n x n).
    pub(crate) fn g_slice(&self) -> &[f64] {
        &self.g
    }

    /// `Ar = A − B R⁻¹ Sᵀ` and `Qr = Q − S R⁻¹ Sᵀ` of the last loaded data.
    pub(crate) fn folded(&self) -> (&[f64], &[f64]) {
        (&self.ar, &self.qr)
    }

    /// Closed loop `A − B gain` at the last solution (column-major n x n).
    pub(crate) fn acl_slice(&self) -> &[f64] {
        &self.acl
    }

    /// Validate and fold data without solving (for the Riccati differential equation).
    pub(crate) fn load_only(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<(), RiccatiError> {
        self.load(a, b, q, r, s, 1.0)
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of inputs.
    pub fn m(&self) -> usize {
        self.m
    }

    /// Whether the last [`Care::solve_warm`] returned its warm iterate (true) or a cold solve,
    /// including its internal fallbacks (false); false after [`Care::solve`].
    pub fn last_solve_warm(&self) -> bool {
        self.warm_taken
    }

    /// Stabilizing solution of `AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<&CareSolution, RiccatiError> {
        self.warm_taken = false;
        self.load(a, b, q, r, s, 1.0)?;
        self.cold_checked(a, b, q, r, s)?;
        Ok(&self.sol)
    }

    /// Cold solve of the loaded data with the final checks; on failure, retries on the
    /// diagonally rescaled problem ([`crate::rescale`]).
    fn cold_checked(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<(), RiccatiError> {
        let err = match self.cold().and_then(|_| self.finish(false)) {
            Ok(()) => {
                improve_suspicious(self, a, b, q, r, s);
                return Ok(());
            }
            Err(e) => e,
        };
        if retry_rescaled(self, a, b, q, r, s) || newton_from_reflected_zero(self) {
            Ok(())
        } else {
            Err(err)
        }
    }

    /// As [`Care::solve`], starting from `x0` (e.g. the previous solution of an SDRE loop).
    ///
    /// Warm path (no Hamiltonian eigenproblem): the closed loop `Acl(x0) = A − B R⁻¹(Bᵀx0 + Sᵀ)`
    /// is put in real Schur form; its eigenvalues (free with the form) must all satisfy the
    /// cold-solve stability margin. Then simplified Newton–Kleinman steps
    /// `Acl₀ᵀ Δ + Δ Acl₀ = −Res(X)` reuse that Schur form; the form is recomputed at the current
    /// iterate (a full Newton step, again with the eigenvalue test) only when the residual
    /// contracts by less than 100x per step. The iteration stops under the cold-solve rule
    /// (relative residual at rounding level). Stability of the final closed loop is certified
    /// by a Lyapunov function of the last factored closed loop `Acl₀`:
    /// `Acl₀ᵀ P + P Acl₀ = −I`, `P ≻ 0`, `2‖P‖_F ‖Acl − Acl₀‖_F < 1`, with the decay-rate bound
    /// `(1 − 2‖P‖‖Acl − Acl₀‖)/(2‖P‖)` above the cold-solve margin. Falls back to a cold solve
    /// when `x0` is not finite or not stabilizing, a closed-loop eigenvalue is near the
    /// imaginary axis (the cold path's double-double polish applies), the iteration stops
    /// making progress above the residual threshold or does not converge in a few steps; if
    /// only the certificate fails, the closed-loop eigenvalues are computed as in a cold solve.
    /// Same guarantee as a cold solve: relative residual ≤ [`CARE_RESIDUAL_THRESHOLD`] and a
    /// closed loop stable with margin. On the certified warm path `closed_loop_max_real_part`
    /// is that of `Acl₀` (it differs from the final closed loop's by at most
    /// `‖Acl − Acl₀‖₂`-scaled eigenvalue sensitivity; `Acl − Acl₀` is a last correction step).
    pub fn solve_warm(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        x0: &DMatrix<f64>,
    ) -> Result<&CareSolution, RiccatiError> {
        self.warm_loaded(a, b, q, r, s, x0, None)?;
        Ok(&self.sol)
    }

    /// Body of [`Care::solve_warm`]; with `stored`, the weights come from
    /// [`Care::set_weights`] (`q`, `r`, `s` are their copies) and only A, B are loaded.
    #[allow(clippy::too_many_arguments)]
    fn warm_loaded(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        x0: &DMatrix<f64>,
        stored: Option<&StoredWeights>,
    ) -> Result<(), RiccatiError> {
        self.warm_taken = false;
        match stored {
            Some(w) => self.load_ab(a, b, w)?,
            None => self.load(a, b, q, r, s, 1.0)?,
        }
        let n = self.n;
        if x0.nrows() == n && x0.ncols() == n && x0.iter().all(|v| v.is_finite()) {
            self.sol.x.copy_from(x0);
            symmetrize(n, self.sol.x.as_mut_slice());
            self.residual();
            match self.warm_iterate() {
                Some(true) => {
                    self.warm_taken = true;
                    return Ok(());
                }
                Some(false) => {
                    // converged (and, near the axis, certified accurate) but the Lyapunov
                    // certificate failed: the cold-solve eigenvalue test decides on the final
                    // closed loop (no polish needed: `warm_accurate` passed)
                    if self.ws.eigenvalues(&self.acl).is_ok()
                        && self.stability_violation(false).is_none()
                    {
                        self.sol.closed_loop_max_real_part = self.ws.max_real();
                        self.warm_taken = true;
                        return Ok(());
                    }
                    match stored {
                        Some(w) => self.load_ab(a, b, w)?,
                        None => self.load(a, b, q, r, s, 1.0)?,
                    }
                }
                None => self.sol.iterations = 0,
            }
        }
        self.cold_checked(a, b, q, r, s)
    }

    /// Factor the current closed loop `acl` into `ws` as the new anchor `acl0` and test its
    /// eigenvalues against the cold-solve margin (without the controllability relaxation) and
    /// the near-axis polish condition; false if the warm path must not continue.
    fn warm_anchor(&mut self) -> bool {
        if self.ws.factor(&self.acl).is_err() {
            return false;
        }
        self.acl0.copy_from_slice(&self.acl);
        let near = 1e-4 * fro(&self.acl);
        self.anchor_near_axis = self.ws.wr.iter().any(|re| !(re.abs() >= near));
        self.anchor_stable()
    }

    /// The eigenvalues of the factored anchor `acl0` (in `ws`) pass the cold-solve margin
    /// `Re λ < −(8√eps |λ| + eps ‖H‖)` (relative to each eigenvalue's own magnitude, so a
    /// multi-scale spectrum — slow position modes, fast wrist modes — passes).
    fn anchor_stable(&self) -> bool {
        let floor = f64::EPSILON * self.hnorm;
        let tol = 8.0 * f64::EPSILON.sqrt();
        self.ws
            .wr
            .iter()
            .zip(&self.ws.wi)
            .all(|(&re, &im)| re < -(tol * re.hypot(im) + floor))
    }

    /// Forward-error test of a converged warm iterate whose anchor has a near-axis eigenvalue
    /// (where the cold path would add its double-double polish): the next simplified Newton
    /// correction `δ = −Ω₀⁻¹(Res(X))` (a Lyapunov solve on the factored anchor, whose norm
    /// estimates the error of X left by the rounding of the residual, amplified by the Lyapunov
    /// operator's conditioning) must be below [`WARM_ACCURACY`] `‖X‖_F`. `res` holds the
    /// residual of the current X. Scale aware: a closed loop with eigenvalues 1e4 apart whose
    /// slow modes carry proportionally small residual entries passes; a genuinely
    /// ill-conditioned one (CAREX 2.8-like, `‖Ω⁻¹‖‖Acl‖ ~ 1e12`) fails.
    fn warm_accurate(&mut self) -> bool {
        if !self.anchor_near_axis {
            return true;
        }
        let nx = fro(self.sol.x.as_slice());
        if self.sol.iterations > 0 && fro(&self.dx) <= WARM_ACCURACY * nx {
            // the last accepted correction already is that small: it bounds the error before
            // it, and the error after it is smaller still (the iteration contracts)
            return true;
        }
        for (t, r) in self.t3.iter_mut().zip(&self.res) {
            *t = -*r;
        }
        if self
            .ws
            .solve_continuous_sym(&self.t3, &mut self.dx)
            .is_err()
        {
            return false;
        }
        fro(&self.dx) <= WARM_ACCURACY * nx
    }

    /// The eigenvalues of the factored anchor `acl0` (in `ws`) pass the cold-solve margin and lie
    /// at least `1e-4 ‖Acl‖_F` from the imaginary axis (where the near-axis polish would apply).
    fn anchor_eigenvalues_clear(&self) -> bool {
        let floor = f64::EPSILON * self.hnorm;
        let tol = 8.0 * f64::EPSILON.sqrt();
        let near = 1e-4 * fro(&self.acl);
        self.ws
            .wr
            .iter()
            .zip(&self.ws.wi)
            .all(|(&re, &im)| re < -(tol * re.hypot(im) + floor) && re.abs() >= near)
    }

    /// Warm iteration from `sol.x` (residual evaluated). `None`: fall back to a cold solve;
    /// `Some(true)`: converged and certified stable (solution complete); `Some(false)`:
    /// converged, stability not certified.
    fn warm_iterate(&mut self) -> Option<bool> {
        let n = self.n;
        let mut rel = self.sol.rel_residual;
        if !rel.is_finite() || !self.warm_anchor() {
            return None;
        }
        self.sol.iterations = 0;
        let mut fresh = true; // the anchor is the closed loop of the current iterate
        let mut converged = false;
        for _ in 0..MAX_WARM {
            if rel <= NEWTON_STOP {
                converged = true;
                break;
            }
            for v in self.res.iter_mut() {
                *v = -*v;
            }
            if self
                .ws
                .solve_continuous_sym(&self.res, &mut self.dx)
                .is_err()
            {
                return None;
            }
            self.xprev.copy_from_slice(self.sol.x.as_slice());
            add_symmetric(n, self.sol.x.as_mut_slice(), &self.dx);
            self.sol.iterations += 1;
            let new = self.residual().rel;
            if !(new < rel) {
                // no progress: restore the previous iterate
                self.sol.x.as_mut_slice().copy_from_slice(&self.xprev);
                self.residual();
                if fresh || rel < WARM_FLOOR {
                    // a full Newton step did not help, or a simplified one stalled at the
                    // rounding level of the residual: converged (cold rule)
                    converged = true;
                    break;
                }
                if !self.warm_anchor() {
                    return None;
                }
                fresh = true;
                continue;
            }
            let ratio = new / rel;
            rel = new;
            if ratio > 0.5 && rel < WARM_FLOOR {
                // contraction stopped at the rounding level (the cold rule, here also after a
                // simplified step: a refactorization would not lower the residual further)
                converged = true;
                break;
            }
            fresh = false;
            if ratio > 0.01 && rel > WARM_FLOOR {
                // slow contraction of the simplified step: refactor (full Newton step)
                if !self.warm_anchor() {
                    return None;
                }
                fresh = true;
            }
        }
        converged |= rel <= NEWTON_STOP;
        if !converged
            || !(self.sol.rel_residual <= SUSPICIOUS_RESIDUAL)
            || !self.sol.x.iter().all(|v| v.is_finite())
            || !self.warm_accurate()
        {
            return None;
        }
        Some(self.warm_certify())
    }

    /// Lyapunov certificate that the final closed loop `acl` is stable with the cold margin,
    /// from the factored anchor `acl0` (see [`Care::solve_warm`]).
    fn warm_certify(&mut self) -> bool {
        let margin = 8.0 * f64::EPSILON.sqrt() * fro(&self.acl) + f64::EPSILON * self.hnorm;
        if !self.shifted_lyapunov_certificate(margin) {
            return false;
        }
        self.sol.closed_loop_max_real_part = self.ws.max_real();
        true
    }

    /// Proof that every eigenvalue of the current closed loop `acl` has `Re λ < −margin`,
    /// without computing them: `P` from the factored anchor (`Acl₀ᵀP + PAcl₀ = −I`, `ws` holds
    /// the Schur form of `acl0`) is a Lyapunov function of `Acl + margin·I` if `P ≻ 0` and
    /// `W = −(AclᵀP + PAcl) − 2·margin·P ≻ 0` (then `V = xᵀPx` decays along `ẋ = (Acl + margin I)x`).
    /// Both are tested by Cholesky; `W`'s diagonal is first lowered by a bound on the rounding
    /// of its evaluation (`4 n eps ‖Acl‖_F ‖P‖_F`), so the test is rigorous for the computed `P`
    /// whatever its own accuracy (any `P ≻ 0` satisfying the inequality proves it). Sharper than
    /// a norm bound on `Acl − Acl₀`: a multi-scale closed loop (slow position modes, fast wrist
    /// modes, `‖P‖` set by the slow ones, `Acl − Acl₀` by the fast ones) passes.
    fn shifted_lyapunov_certificate(&mut self, margin: f64) -> bool {
        // a P of an earlier certificate first (the SDRE's closed loop moves little between
        // steps): a failure only costs the test, then P is solved for from the anchor
        if self.pcert_valid && self.lyapunov_decrease(margin) {
            return true;
        }
        let n = self.n;
        self.pcert_valid = false;
        set_identity(n, &mut self.t3);
        for v in self.t3.iter_mut() {
            *v = -*v;
        }
        if self
            .ws
            .solve_continuous_sym(&self.t3, &mut self.pcert)
            .is_err()
        {
            return false;
        }
        symmetrize(n, &mut self.pcert);
        let np = fro(&self.pcert);
        self.t3.copy_from_slice(&self.pcert);
        if !np.is_finite() || !cholesky(n, &mut self.t3, 0.0) {
            return false;
        }
        self.pcert_valid = true;
        self.lyapunov_decrease(margin)
    }

    /// `W = −(AclᵀP + PAcl) − 2·margin·P − rounding·I ≻ 0` (Cholesky) for `P = pcert` (already
    /// known positive definite) and the current closed loop `acl`; see
    /// [`Care::shifted_lyapunov_certificate`].
    fn lyapunov_decrease(&mut self, margin: f64) -> bool {
        let n = self.n;
        let np = fro(&self.pcert);
        // t3 = P Acl; W = −(t3 + t3ᵀ) − 2 margin P − rounding·I
        mm(n, 1.0, &self.pcert, &self.acl, 0.0, &mut self.t3);
        let round = 4.0 * n as f64 * f64::EPSILON * fro(&self.acl) * np;
        for j in 0..n {
            for i in 0..n {
                self.t2[i + j * n] = -(self.t3[i + j * n] + self.t3[j + i * n])
                    - 2.0 * margin * self.pcert[i + j * n];
            }
            self.t2[j + j * n] -= round;
        }
        self.t2.iter().all(|v| v.is_finite()) && cholesky(n, &mut self.t2, 0.0)
    }

    /// Anti-stabilizing solution (all eigenvalues of the closed loop `A − B gain` in the open
    /// right half plane), computed as `X = −Y` with `Y` the stabilizing solution of the CARE with
    /// data `(−A, B, Q, R, −S)`.
    pub fn solve_anti_stabilizing(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<&CareSolution, RiccatiError> {
        self.load(a, b, q, r, s, -1.0)?;
        self.cold()?;
        self.finish(true)?;
        Ok(&self.sol)
    }

    /// Validate and copy data; `sign = −1` flips A and S.
    fn load(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        sign: f64,
    ) -> Result<(), RiccatiError> {
        let (n, m) = (self.n, self.m);
        check_riccati_inputs(n, m, a, b, q, r, s)?;
        self.load_weights(q, r, s, sign)?;
        self.load_system(a, b, sign);
        Ok(())
    }

    /// Validate A and B only and copy them; the weights from `w` (see [`Care::set_weights`]).
    fn load_ab(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        w: &StoredWeights,
    ) -> Result<(), RiccatiError> {
        let (n, m) = (self.n, self.m);
        check_shape("A", a, n, n)?;
        check_shape("B", b, n, m)?;
        check_finite("A", a)?;
        check_finite("B", b)?;
        self.q.copy_from_slice(&w.q_sym);
        self.s.copy_from_slice(&w.s_buf);
        self.rl.copy_from_slice(&w.rl);
        self.rlu.copy_from_slice(&w.rlu);
        self.r_copy.copy_from_slice(&w.r_copy);
        self.pivr.copy_from_slice(&w.pivr);
        self.load_system(a, b, 1.0);
        Ok(())
    }

    /// Copy the (validated) weights into the working buffers and factor R.
    fn load_weights(
        &mut self,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        sign: f64,
    ) -> Result<(), RiccatiError> {
        let m = self.m;
        self.q.copy_from_slice(q.as_slice());
        symmetrize(self.n, &mut self.q);
        match s {
            Some(s) => {
                for (d, v) in self.s.iter_mut().zip(s.as_slice()) {
                    *d = sign * v;
                }
            }
            None => self.s.fill(0.0),
        }
        self.rl.copy_from_slice(r.as_slice());
        symmetrize(m, &mut self.rl);
        // LU of R for the residual / gain (more accurate than the Cholesky factors when R is
        // ill conditioned, e.g. CAREX 2.2); Cholesky for the definiteness test and the folding
        self.rlu.copy_from_slice(&self.rl);
        self.r_copy.copy_from_slice(&self.rl);
        lu_factor(m, &mut self.rlu, &mut self.pivr);
        if !cholesky(m, &mut self.rl, 1e-14) {
            return Err(RiccatiError::InvalidR {
                reason: "R is not (numerically) positive definite; the CARE needs R = Rᵀ ≻ 0"
                    .into(),
            });
        }
        Ok(())
    }

    /// Copy the (validated) A, B (`sign = −1` flips A) and fold the cross term with the loaded
    /// weights.
    fn load_system(&mut self, a: &DMatrix<f64>, b: &DMatrix<f64>, sign: f64) {
        let (n, m) = (self.n, self.m);
        for (d, v) in self.a.iter_mut().zip(a.as_slice()) {
            *d = sign * v;
        }
        transpose(n, n, &self.a, &mut self.at);
        self.b.copy_from_slice(b.as_slice());
        fold_cross_term(
            n,
            m,
            &self.rl,
            &self.a,
            &self.b,
            &self.s,
            &self.q,
            &mut self.mn,
            &mut self.mn2,
            &mut self.ar,
            &mut self.g,
            &mut self.qr,
        );
        let (na, ng, nq) = (fro(&self.ar), fro(&self.g), fro(&self.qr));
        self.hnorm = na + (ng * nq).sqrt();
        self.sol.iterations = 0;
    }

    /// SDA initial solution + Newton refinement.
    fn cold(&mut self) -> Result<(), RiccatiError> {
        self.anchored = false;
        self.sda()?;
        self.residual();
        self.newton()
    }

    /// Extra Newton steps with the residual evaluated in double-double arithmetic, for
    /// ill-conditioned problems (closed-loop eigenvalue within 1e-4 ‖Acl‖ of the imaginary axis),
    /// where the double-precision residual is too noisy to drive Newton to full accuracy. Kept
    /// only if the double-precision residual does not grow by more than 10x.
    /// `ws` holds the eigenvalues of `acl` on entry; returns whether X changed.
    fn polish(&mut self) -> bool {
        let n = self.n;
        let minre = self
            .ws
            .wr
            .iter()
            .map(|v| v.abs())
            .fold(f64::INFINITY, f64::min);
        let scale = fro(&self.acl);
        if !(minre < 1e-4 * scale) || !(minre > 0.0) {
            return false;
        }
        let rel0 = self.sol.rel_residual;
        self.xprev.copy_from_slice(self.sol.x.as_slice());
        for _ in 0..8 {
            self.residual_dd();
            for v in self.res.iter_mut() {
                *v = -*v;
            }
            if self.ws.factor(&self.acl).is_err()
                || self.ws.solve_continuous(&self.res, &mut self.dx).is_err()
            {
                break;
            }
            add_symmetric(n, self.sol.x.as_mut_slice(), &self.dx);
            self.sol.iterations += 1;
            self.residual();
            if fro(&self.dx) <= 1e-15 * fro(self.sol.x.as_slice()) {
                break;
            }
        }
        if !(self.sol.rel_residual <= 10.0 * rel0.max(f64::EPSILON)) {
            self.sol.x.as_mut_slice().copy_from_slice(&self.xprev);
            self.residual();
        }
        true
    }

    /// Residual into `res` with compensated (double-double) dot products; `acl`/`gain` are left
    /// as computed by [`Care::residual`] at the same X.
    fn residual_dd(&mut self) {
        let (n, m) = (self.n, self.m);
        self.residual();
        let x = self.sol.x.as_slice();
        // XBS = X B + S in double-double (hi in xbs, lo in xbs_lo)
        dd_product(
            n,
            m,
            n,
            x,
            false,
            &self.b,
            None,
            Some(&self.s),
            &mut self.xbs,
            &mut self.xbs_lo,
        );
        // gain = R⁻¹ XBSᵀ with one step of refinement: g0 (gain), g1 (gain_lo)
        let gain = self.sol.gain.as_mut_slice();
        let (f, lu) = (
            (&self.xbs[..], &self.xbs_lo[..]),
            (&self.rlu[..], &self.pivr[..]),
        );
        dd_refined_gain(
            n,
            m,
            f.0,
            f.1,
            &self.r_copy,
            None,
            lu,
            gain,
            &mut self.gain_lo,
        );
        // Res = AᵀX + XA − XBS gain + Q
        for j in 0..n {
            for i in 0..n {
                let (mut hi, mut lo) = (self.q[i + j * n], 0.0);
                for k in 0..n {
                    dd_fma(&mut hi, &mut lo, self.a[k + i * n], x[k + j * n]);
                    dd_fma(&mut hi, &mut lo, x[i + k * n], self.a[k + j * n]);
                }
                for k in 0..m {
                    let h = self.xbs[i + k * n];
                    let l = self.xbs_lo[i + k * n];
                    let g0 = gain[k + j * m];
                    let g1 = self.gain_lo[k + j * m];
                    dd_fma(&mut hi, &mut lo, -h, g0);
                    lo -= h * g1 + l * g0;
                }
                self.res[i + j * n] = hi + lo;
            }
        }
        symmetrize(n, &mut self.res);
    }

    /// Structure-preserving doubling on the Cayley-transformed, scaled Hamiltonian.
    fn sda(&mut self) -> Result<(), RiccatiError> {
        let n = self.n;
        let ng = fro(&self.g);
        let nq = fro(&self.qr);
        if nq == 0.0 {
            // Q_r = 0: SDA keeps H = 0; X = 0 (closed-loop stability checked later)
            self.sol.x.fill(0.0);
            return Ok(());
        }
        let alpha = if ng > 0.0 { (nq / ng).sqrt() } else { 1.0 };
        // scaled G, H in gk (=αG), hk (=Qr/α)
        for i in 0..n * n {
            self.gk[i] = alpha * self.g[i];
            self.hk[i] = self.qr[i] / alpha;
        }
        // shift γ
        let scale = fro(&self.ar) + (ng * nq).sqrt();
        let mut gamma = (scale / (n as f64).sqrt()).max(f64::MIN_POSITIVE.sqrt());
        let mut ok = false;
        for _ in 0..12 {
            if self.sda_init(gamma) {
                ok = true;
                break;
            }
            // restore scaled G, H and retry with a larger shift
            for i in 0..n * n {
                self.gk[i] = alpha * self.g[i];
                self.hk[i] = self.qr[i] / alpha;
            }
            gamma *= 1.7;
        }
        if !ok {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "Cayley transform of the Hamiltonian is singular for every tried shift"
                    .into(),
            });
        }
        let iters = self.doubling()?;
        self.sol.iterations += iters;
        for (x, h) in self.sol.x.as_mut_slice().iter_mut().zip(&self.hk) {
            *x = alpha * h;
        }
        symmetrize(n, self.sol.x.as_mut_slice());
        Ok(())
    }

    /// Initial E0, G0, H0 from the shift γ; gk/hk hold the scaled G/H on entry.
    fn sda_init(&mut self, gamma: f64) -> bool {
        let n = self.n;
        const RCOND: f64 = 1e-12;
        // t1 = Aγ = Ar − γI, LU in t1
        self.t1.copy_from_slice(&self.ar);
        for i in 0..n {
            self.t1[i + i * n] -= gamma;
        }
        if !(lu_factor(n, &mut self.t1, &mut self.piv) > RCOND) {
            return false;
        }
        // Y = Aγ⁻¹ G  (t2)
        self.t2.copy_from_slice(&self.gk);
        lu_solve(n, &self.t1, &self.piv, &mut self.t2, n);
        // Z1 = Aγ⁻ᵀ H  (t3), its transpose is H Aγ⁻¹
        self.t3.copy_from_slice(&self.hk);
        lu_solve_t(n, &self.t1, &self.piv, &mut self.t3, n);
        // W = Aγᵀ + H Y  (w); Aγᵀ = Arᵀ − γ I
        transpose(n, n, &self.ar, &mut self.w);
        for i in 0..n {
            self.w[i + i * n] -= gamma;
        }
        mm(n, 1.0, &self.hk, &self.t2, 1.0, &mut self.w);
        if !(lu_factor(n, &mut self.w, &mut self.piv) > RCOND) {
            return false;
        }
        // E0 = I + 2γ W⁻ᵀ
        set_identity(n, &mut self.e);
        lu_solve_t(n, &self.w, &self.piv, &mut self.e, n);
        for v in self.e.iter_mut() {
            *v *= 2.0 * gamma;
        }
        for i in 0..n {
            self.e[i + i * n] += 1.0;
        }
        // H0 = 2γ W⁻¹ (H Aγ⁻¹) = 2γ W⁻¹ t3ᵀ
        transpose(n, n, &self.t3, &mut self.hk);
        lu_solve(n, &self.w, &self.piv, &mut self.hk, n);
        // G0 = 2γ Y W⁻¹ = 2γ (W⁻ᵀ Yᵀ)ᵀ
        transpose(n, n, &self.t2, &mut self.t3);
        lu_solve_t(n, &self.w, &self.piv, &mut self.t3, n);
        transpose(n, n, &self.t3, &mut self.gk);
        for i in 0..n * n {
            self.hk[i] *= 2.0 * gamma;
            self.gk[i] *= 2.0 * gamma;
        }
        symmetrize(n, &mut self.hk);
        symmetrize(n, &mut self.gk);
        self.e
            .iter()
            .chain(&self.hk)
            .chain(&self.gk)
            .all(|v| v.is_finite())
    }

    /// The doubling iteration on (e, gk, hk); returns the number of steps.
    fn doubling(&mut self) -> Result<usize, RiccatiError> {
        doubling(
            self.n,
            &mut self.e,
            &mut self.gk,
            &mut self.hk,
            &mut self.w,
            &mut self.rhs,
            &mut self.t1,
            &mut self.t2,
            &mut self.t3,
            &mut self.piv,
        )
    }

    /// Residual of the current `sol.x` with the loaded data into `res`; gain and Acl updated.
    fn residual(&mut self) -> ResidualInfo {
        let (n, m) = (self.n, self.m);
        let x = self.sol.x.as_slice();
        // t1 = Aᵀ X
        mm(n, 1.0, &self.at, x, 0.0, &mut self.t1);
        let nax = fro(&self.t1);
        // xbs = X B + S
        self.xbs.copy_from_slice(&self.s);
        gemm(n, m, n, 1.0, x, n, &self.b, n, 1.0, &mut self.xbs, n);
        // gain = R⁻¹ xbsᵀ
        let gain = self.sol.gain.as_mut_slice();
        transpose(n, m, &self.xbs, gain);
        lu_solve(m, &self.rlu, &self.pivr, gain, n);
        // quad = xbs gain (t2)
        gemm(n, n, m, 1.0, &self.xbs, n, gain, m, 0.0, &mut self.t2, n);
        symmetrize(n, &mut self.t2);
        let nquad = fro(&self.t2);
        let nq = fro(&self.q);
        for j in 0..n {
            for i in 0..n {
                self.res[i + j * n] = self.t1[i + j * n] + self.t1[j + i * n] - self.t2[i + j * n]
                    + self.q[i + j * n];
            }
        }
        symmetrize(n, &mut self.res);
        let den = 2.0 * nax + nquad + nq;
        let rel = if den > 0.0 { fro(&self.res) / den } else { 0.0 };
        // Acl = A − B gain
        self.acl.copy_from_slice(&self.a);
        gemm(n, n, m, -1.0, &self.b, n, gain, m, 1.0, &mut self.acl, n);
        self.sol.rel_residual = if rel.is_finite() { rel } else { f64::INFINITY };
        ResidualInfo {
            rel: self.sol.rel_residual,
        }
    }

    /// Newton–Kleinman refinement from `sol.x` (residual already evaluated).
    fn newton(&mut self) -> Result<(), RiccatiError> {
        let n = self.n;
        self.anchored = false; // set again only by a factorization below
        let mut rel = self.sol.rel_residual;
        if !rel.is_finite() {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "initial solution is not finite".into(),
            });
        }
        for _ in 0..MAX_NEWTON {
            if rel <= NEWTON_STOP {
                break;
            }
            for v in self.res.iter_mut() {
                *v = -*v;
            }
            self.anchored = false;
            self.ws.factor(&self.acl)?;
            self.acl0.copy_from_slice(&self.acl);
            self.anchored = true;
            let ws = &mut self.ws;
            if ws.solve_continuous(&self.res, &mut self.dx).is_err() {
                // closed-loop Lyapunov operator (numerically) singular: keep the current iterate,
                // the final eigenvalue test decides whether it is stabilizing
                for v in self.res.iter_mut() {
                    *v = -*v;
                }
                break;
            }
            self.xprev.copy_from_slice(self.sol.x.as_slice());
            add_symmetric(n, self.sol.x.as_mut_slice(), &self.dx);
            self.sol.iterations += 1;
            let new = self.residual().rel;
            if !(new < rel) {
                // no progress: restore the previous iterate
                self.sol.x.as_mut_slice().copy_from_slice(&self.xprev);
                self.residual();
                break;
            }
            let ratio = new / rel;
            rel = new;
            if ratio > 0.5 && rel < 1e-13 {
                break;
            }
        }
        Ok(())
    }

    /// Final checks; `anti` selects the anti-stabilizing variant (data were loaded flipped).
    fn finish(&mut self, anti: bool) -> Result<(), RiccatiError> {
        let n = self.n;
        if anti {
            // X = −Y; undo the flip of A and S for the reported residual / gain / closed loop
            for v in self.sol.x.as_mut_slice().iter_mut() {
                *v = -*v;
            }
            for v in self.a.iter_mut() {
                *v = -*v;
            }
            transpose(n, n, &self.a, &mut self.at);
            for v in self.s.iter_mut() {
                *v = -*v;
            }
            self.residual();
        }
        if !self.sol.x.iter().all(|v| v.is_finite()) {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "iteration diverged (non-finite solution)".into(),
            });
        }
        // Certified without a further eigenvalue computation, as on the warm path, when the
        // closed loop of the last Newton step (`acl0`, its Schur form in `ws`) has eigenvalues
        // clear of the axis (no near-axis polish needed) and its Lyapunov function proves the
        // final closed loop stable with the cold margin; otherwise the eigenvalues decide.
        let anchored = std::mem::replace(&mut self.anchored, false);
        if !anti && anchored && self.anchor_eigenvalues_clear() && self.warm_certify() {
            return self.residual_check();
        }
        self.ws.eigenvalues(&self.acl)?;
        if self.polish() {
            self.ws.eigenvalues(&self.acl)?;
        }
        let mut worst = self.stability_violation(anti);
        if worst.is_some() && !anti && self.reflect_unstable() {
            // a non-stabilizing solution was found (doubling inaccurate on a badly scaled or
            // nearly axis-bound problem): its unstable closed-loop modes have been reflected
            // (Bernoulli correction) and Newton re-run from the stabilizing iterate
            self.ws.eigenvalues(&self.acl)?;
            if self.polish() {
                self.ws.eigenvalues(&self.acl)?;
            }
            worst = self.stability_violation(anti);
        }
        self.sol.closed_loop_max_real_part = self.ws.max_real();
        if let Some((re, margin)) = worst {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: format!(
                    "closed-loop eigenvalue with real part {re:e} is within {margin:e} of the \
                     imaginary axis or on the wrong side ({} solution requested): Hamiltonian \
                     eigenvalues on or near the imaginary axis, or an unstabilizable mode",
                    if anti {
                        "anti-stabilizing"
                    } else {
                        "stabilizing"
                    }
                ),
            });
        }
        self.residual_check()
    }

    /// [`RiccatiError::ResidualTooLarge`] above [`CARE_RESIDUAL_THRESHOLD`].
    fn residual_check(&self) -> Result<(), RiccatiError> {
        if !(self.sol.rel_residual <= CARE_RESIDUAL_THRESHOLD) {
            return Err(RiccatiError::ResidualTooLarge {
                rel_residual: self.sol.rel_residual,
                threshold: CARE_RESIDUAL_THRESHOLD,
            });
        }
        Ok(())
    }

    /// The closed-loop eigenvalue (real part, margin) on the wrong side of, or too close to, the
    /// imaginary axis, if any (`ws` holds the eigenvalues of `acl`).
    fn stability_violation(&self, anti: bool) -> Option<(f64, f64)> {
        // each closed-loop eigenvalue must lie off the imaginary axis by more than its
        // numerical uncertainty: 8 √eps |λ| (a defective pair on the axis is perturbed by
        // O(√eps |λ|)) plus eps ‖H‖ (absolute rounding level)
        let floor = f64::EPSILON * self.hnorm;
        let tol = 8.0 * f64::EPSILON.sqrt();
        let mut worst: Option<(f64, f64)> = None;
        for k in 0..self.n {
            let (re, im) = (self.ws.wr[k], self.ws.wi[k]);
            let mut margin = tol * re.hypot(im) + floor;
            let mut ok = if anti { re > margin } else { re < -margin };
            if !ok && re.abs() <= margin {
                // A near-axis pair created by feedback (a defective Hamiltonian pair) needs
                // control authority on the mode; a nearly uncontrollable mode keeps an
                // eigenvalue determined by A to O(eps). Weight the margin by the mode's
                // controllability c = |zᵀB| / (‖z‖ ‖B‖), z the eigenvector of Aclᵀ (CAREX 2.8:
                // c = 3.5e-7 at Re λ = −5e-13; CAREX 2.5 with ε = 0: c = 0.71).
                let c = mode_controllability(self.n, self.m, &self.acl, &self.b, re, im);
                margin = tol * re.hypot(im) * c + floor;
                ok = if anti { re > margin } else { re < -margin };
            }
            if !ok {
                worst = Some((re, margin));
            }
        }
        worst
    }

    /// Bernoulli correction of a non-stabilizing solution `X₁` (closed loop `Acl₁` with
    /// eigenvalues in the right half plane): with `W` an orthonormal basis of the left invariant
    /// subspace of `Acl₁` for those eigenvalues (`Wᵀ Acl₁ = L Wᵀ`, from the spectral projector
    /// `(I + sign(Acl₁))/2`, the sign by the scaled Newton iteration), `D = W P⁻¹ Wᵀ` with
    /// `L P + P Lᵀ = Wᵀ G W` solves `Acl₁ᵀ D + D Acl₁ − D G D = 0`, and `X₁ + D` is the
    /// stabilizing solution (the unstable modes are reflected, `λ → −λ̄`). Applied to the
    /// computed X, then Newton is re-run. Returns false (X unchanged) when the correction is
    /// not defined (`P` not positive definite: an unstable mode is not controllable) — the
    /// eigenvalue test then reports the failure. Allocates (a fallback path only).
    fn reflect_unstable(&mut self) -> bool {
        let n = self.n;
        let acl = DMatrix::from_column_slice(n, n, &self.acl);
        let g = DMatrix::from_column_slice(n, n, &self.g);
        // the spectral projector of the sign function, else (closed-loop eigenvalues too close
        // to the axis for it: a tiny-Q CARE with a pair at +1.5e-6 ± i‖Acl‖/30) eigenvectors
        let d = reflection_correction(&acl, &acl, &g, false).or_else(|| {
            let w = unstable_left_subspace(&acl, &self.ws.wr, &self.ws.wi)?;
            reflection_from_subspace(&w, &acl, &g, false)
        });
        let Some(d) = d else {
            return false;
        };
        add_symmetric(n, self.sol.x.as_mut_slice(), d.as_slice());
        self.residual();
        self.newton().is_ok()
    }
}

impl Rescalable for Care {
    fn rel_residual_mut(&mut self) -> &mut f64 {
        &mut self.sol.rel_residual
    }
    fn x_mut(&mut self) -> &mut DMatrix<f64> {
        &mut self.sol.x
    }
    fn data_balance(&self) -> Option<Vec<f64>> {
        balance_scaling(self.n, &self.a, &self.g, &self.qr)
    }
    fn load_data(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<(), RiccatiError> {
        self.load(a, b, q, r, s, 1.0)
    }
    fn cold_and_checks(&mut self) -> Result<(), RiccatiError> {
        self.cold()?;
        self.finish(false)
    }
    fn residual_only(&mut self) {
        self.residual();
    }
    fn newton_ok(&mut self) -> bool {
        self.newton().is_ok()
    }
    fn checks_ok(&mut self) -> bool {
        self.finish(false).is_ok()
    }
    fn reflect_unstable_modes(&mut self) -> bool {
        self.reflect_unstable()
    }
    fn residual_acceptable(&mut self) -> bool {
        self.residual().rel <= CARE_RESIDUAL_THRESHOLD
    }
    fn iterations_mut(&mut self) -> &mut usize {
        &mut self.sol.iterations
    }
    fn closed_loop_mut(&mut self) -> &mut f64 {
        &mut self.sol.closed_loop_max_real_part
    }
}

/// The error of [`Care::solve_ab`] / [`Care::solve_warm_ab`] before [`Care::set_weights`].
fn no_weights() -> RiccatiError {
    RiccatiError::InvalidInput {
        matrix: "Q",
        reason: "no weights: call Care::set_weights before solve_ab / solve_warm_ab".into(),
    }
}

/// Bernoulli correction `D = W P⁻¹ Wᵀ` that reflects the unstable modes of a closed loop `acl`
/// (see [`Care::reflect_unstable`] and `Dare::reflect_unstable`). `W` spans the left invariant
/// subspace of `acl` for the eigenvalues with `Re μ > 0` of `sel` (`sel = acl` for the CARE, the
/// Cayley transform `(acl − I)⁻¹(acl + I)` for the DARE: `|λ| > 1 ⇔ Re μ > 0`), from the
/// spectral projector `(I + sign(sel))/2`; with `L = Wᵀ acl W`, `Gw = Wᵀ g W`, `P` solves
/// `L P + P Lᵀ = Gw` (continuous) or `L P Lᵀ − P = Gw` (discrete). `None` when the sign
/// iteration fails or `P` is not safely positive definite (an uncontrollable unstable mode).
pub(crate) fn reflection_correction(
    sel: &DMatrix<f64>,
    acl: &DMatrix<f64>,
    g: &DMatrix<f64>,
    discrete: bool,
) -> Option<DMatrix<f64>> {
    let n = acl.nrows();
    let sign = matrix_sign(sel)?;
    let proj_t = (DMatrix::identity(n, n) + sign).transpose() * 0.5;
    let svd = proj_t.svd(true, false);
    let u = svd.u?;
    // nonzero singular values of a projector are >= 1
    let idx: Vec<usize> = (0..n).filter(|&i| svd.singular_values[i] > 0.5).collect();
    if idx.is_empty() {
        return None;
    }
    let w = DMatrix::from_fn(n, idx.len(), |i, j| u[(i, idx[j])]);
    reflection_from_subspace(&w, acl, g, discrete)
}

/// The correction `D = W P⁻¹ Wᵀ` of [`reflection_correction`] for a given orthonormal basis `W`
/// (`n x k`) of the left invariant subspace of the modes to reflect.
pub(crate) fn reflection_from_subspace(
    w: &DMatrix<f64>,
    acl: &DMatrix<f64>,
    g: &DMatrix<f64>,
    discrete: bool,
) -> Option<DMatrix<f64>> {
    let k = w.ncols();
    let l = w.transpose() * acl * w;
    let mut gw = w.transpose() * g * w;
    gw = (&gw + gw.transpose()) * 0.5;
    let p = if discrete {
        crate::lyap::dlyap(&l, &(-gw))
    } else {
        crate::lyap::lyap(&l, &(-gw))
    }
    .ok()?;
    let p = (&p.x + p.x.transpose()) * 0.5;
    let pn = p.norm();
    let ch = p.cholesky()?;
    // P must be safely positive definite (an uncontrollable unstable mode gives P ≈ 0)
    let dmin = (0..k).map(|i| ch.l()[(i, i)]).fold(f64::INFINITY, f64::min);
    if !(dmin * dmin > 1e-12 * pn) {
        return None;
    }
    let d = w * ch.inverse() * w.transpose();
    d.iter().all(|v| v.is_finite()).then_some(d)
}

/// Orthonormal basis of the left invariant subspace of `acl` for the eigenvalues `(wr, wi)` with
/// `wr > 0`, from their left eigenvectors by inverse iteration (real and imaginary parts of one
/// vector per complex pair), orthonormalized by QR. Accurate where the spectral projector of the
/// sign function is not: eigenvalues very close to the imaginary axis relative to `‖acl‖`.
pub(crate) fn unstable_left_subspace(
    acl: &DMatrix<f64>,
    wr: &[f64],
    wi: &[f64],
) -> Option<DMatrix<f64>> {
    let n = acl.nrows();
    let mut cols: Vec<nalgebra::DVector<f64>> = Vec::new();
    for (&re, &im) in wr.iter().zip(wi) {
        if !(re > 0.0) || im < 0.0 {
            continue; // stable, or the conjugate of a pair already taken
        }
        let (u, v) = left_eigenvector(n, acl.as_slice(), re, im);
        cols.push(u);
        if im > 0.0 {
            cols.push(v);
        }
    }
    if cols.is_empty() {
        return None;
    }
    let qr = DMatrix::from_columns(&cols).qr();
    let r = qr.r();
    let rmax = (0..cols.len()).map(|i| r[(i, i)].abs()).fold(0.0, f64::max);
    if (0..cols.len()).any(|i| !(r[(i, i)].abs() > 1e-10 * rmax)) {
        return None; // eigenvectors (numerically) dependent: a defective mode
    }
    Some(qr.q())
}

fn matrix_sign(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let mut z = a.clone();
    let mut scale = true;
    for _ in 0..100 {
        let lu = z.clone().lu();
        let zi = lu.try_inverse()?;
        let c = if scale {
            (zi.norm() / z.norm()).sqrt()
        } else {
            1.0
        };
        let zn = (&z * c + zi / c) * 0.5;
        let change = (&zn - &z).norm() / zn.norm();
        z = zn;
        if !change.is_finite() {
            return None;
        }
        if change < 1e-2 {
            scale = false;
        }
        if change < 1e-13 {
            return Some(z);
        }
    }
    None
}

/// `|zᵀB| / (‖z‖ ‖B‖)` for `z` an eigenvector of `Aclᵀ` at `λ = re + i im` (allocates, used only
/// for eigenvalues near the imaginary axis).
fn mode_controllability(n: usize, m: usize, acl: &[f64], b: &[f64], re: f64, im: f64) -> f64 {
    let (u, v) = left_eigenvector(n, acl, re, im);
    let bm = DMatrix::from_column_slice(n, m, b);
    let ub = bm.transpose() * &u;
    let vb = bm.transpose() * &v;
    let num = (ub.norm_squared() + vb.norm_squared()).sqrt();
    let den = (u.norm_squared() + v.norm_squared()).sqrt() * bm.norm();
    if den > 0.0 {
        (num / den).min(1.0)
    } else {
        1.0
    }
}

/// Eigenvector `z = u + i v` of `Aclᵀ` (a left eigenvector of `Acl`) at `λ = re + i im`, by
/// inverse iteration on the real `2n x 2n` form with a slightly perturbed shift. Allocates.
fn left_eigenvector(
    n: usize,
    acl: &[f64],
    re: f64,
    im: f64,
) -> (nalgebra::DVector<f64>, nalgebra::DVector<f64>) {
    let k = 2 * n;
    let shift = re - 1e-10 * (1.0 + re.abs() + im.abs());
    let mut mat = DMatrix::<f64>::zeros(k, k);
    for i in 0..n {
        for j in 0..n {
            // Aclᵀ(i, j) = acl(j, i)
            let v = acl[j + i * n];
            mat[(i, j)] = v;
            mat[(n + i, n + j)] = v;
        }
        mat[(i, i)] -= shift;
        mat[(n + i, n + i)] -= shift;
        mat[(i, n + i)] = im;
        mat[(n + i, i)] = -im;
    }
    let lu = mat.lu();
    let mut y = nalgebra::DVector::<f64>::from_fn(k, |i, _| 1.0 + 0.1 * (i as f64).sin());
    for _ in 0..4 {
        match lu.solve(&y) {
            Some(z) if z.iter().all(|v| v.is_finite()) && z.norm() > 0.0 => y = &z / z.norm(),
            _ => break, // exactly singular shift: y is already an eigenvector to working accuracy
        }
    }
    (y.rows(0, n).clone_owned(), y.rows(n, n).clone_owned())
}

/// Doubling iteration (SSF-1 form): with `W = I + G H`,
/// `E ← E W⁻¹ E`, `G ← G + E W⁻¹ G Eᵀ`, `H ← H + Eᵀ H W⁻¹ E`; `H → X`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn doubling(
    n: usize,
    e: &mut [f64],
    gk: &mut [f64],
    hk: &mut [f64],
    w: &mut [f64],
    rhs: &mut [f64],
    t1: &mut [f64],
    t2: &mut [f64],
    et: &mut [f64],
    piv: &mut [usize],
) -> Result<usize, RiccatiError> {
    let nn = n * n;
    let mut prev_delta = f64::INFINITY;
    let (mut min_e, mut since_min) = (f64::INFINITY, 0usize);
    for it in 1..=MAX_SDA {
        // W = I + G H
        mm(n, 1.0, gk, hk, 0.0, w);
        for i in 0..n {
            w[i + i * n] += 1.0;
        }
        if !(lu_factor(n, w, piv) > 0.0) {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "doubling: I + G H became singular".into(),
            });
        }
        // [Y1 Y2] = W⁻¹ [E G]
        rhs[..nn].copy_from_slice(e);
        rhs[nn..2 * nn].copy_from_slice(gk);
        lu_solve(n, w, piv, rhs, 2 * n);
        let (y1, y2) = rhs.split_at(nn);
        transpose(n, n, e, et);
        // G += E Y2 Eᵀ
        mm(n, 1.0, e, &y2[..nn], 0.0, t1);
        mm(n, 1.0, t1, et, 1.0, gk);
        // H += Eᵀ H Y1
        mm(n, 1.0, hk, y1, 0.0, t1);
        mm(n, 1.0, et, t1, 0.0, t2);
        let delta = fro(t2);
        for i in 0..nn {
            hk[i] += t2[i];
        }
        // E = E Y1
        mm(n, 1.0, e, y1, 0.0, t1);
        e.copy_from_slice(&t1[..nn]);
        symmetrize(n, gk);
        symmetrize(n, hk);
        let hn = fro(hk);
        if !hn.is_finite() || !fro(gk).is_finite() {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "doubling diverged (no stabilizing solution: unstabilizable or \
                         undetectable mode)"
                    .into(),
            });
        }
        // Converged when H stops changing at rounding level. A stalled change (delta no longer
        // halving) counts only once E is small too: ρ(E_k) = ρ₀^(2^k) ≤ ‖E_k‖, so ‖E_k‖ ≤ 1e-6
        // says the slow phase is over. Near-axis eigenvalues (CAREX 2.8: ρ₀ = 1 − 4e-13) give a
        // long plateau where H barely moves but is still far from X (about 45 steps there).
        if delta <= 1e-15 * hn
            || (delta <= 1e-9 * hn && delta >= 0.5 * prev_delta && fro(e) <= SDA_E_SMALL)
        {
            return Ok(it);
        }
        // Rounding floor: E has decayed (past any plateau) but stopped decreasing for
        // SDA_STALL steps, so H changes only by noise (CAREX 2.5 with ε = 1e-7: nearly
        // defective pairs −ε ± i, E stalls at 2e-6). H is then as accurate as doubling can make
        // it; Newton and the final checks take over.
        let ne = fro(e);
        if ne < min_e {
            min_e = ne;
            since_min = 0;
        } else {
            since_min += 1;
        }
        if min_e <= SDA_E_STALL && since_min >= SDA_STALL && delta <= 1e-5 * hn {
            return Ok(it);
        }
        prev_delta = delta;
    }
    Err(RiccatiError::NoConvergence {
        iterations: MAX_SDA,
        reason: "doubling did not converge (eigenvalues on or near the stability boundary)".into(),
    })
}

/// Allocating convenience wrapper around [`Care`].
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<CareSolution, RiccatiError> {
    let mut c = Care::new(a.nrows(), b.ncols());
    c.solve(a, b, q, r, s).cloned()
}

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
//! polish the solution until the residual stops decreasing (at large n, a step after a strongly
//! contracting one reuses its Schur form: a chord step with `Acl₀` of the step before). The result is accepted only if the
//! closed loop is stable with margin `√eps ‖H‖` and the relative residual is at most
//! [`CARE_RESIDUAL_THRESHOLD`].
mod cayley;
mod load;
mod newton;
mod warm;

use crate::fold::fold_cross_term;
use crate::lyap::SchurLyap;
use crate::reflect::{
    mode_controllability, reflection_correction, reflection_from_subspace, unstable_left_subspace,
};
use crate::rescale::{
    improve_suspicious, newton_from_reflected_zero, retry_rescaled, Rescalable, SUSPICIOUS_RESIDUAL,
};
use crate::sda::doubling;
use crate::validate::{check_finite, check_riccati_inputs, check_shape, check_weights};
use crate::RiccatiError;
use ballast_linalg::{
    add_symmetric, balance_scaling, cholesky, dd_fma, dd_product, dd_refined_gain, fro, fro_fast,
    gemm, lu_factor, lu_solve, lu_solve_t, mm, set_identity, symmetrize, transpose,
};
use nalgebra::DMatrix;

/// A solution with a relative residual above this value is an error
/// ([`RiccatiError::ResidualTooLarge`]). The relative residual is a backward-error measure
/// (independent of the conditioning of X); every reference case, including the hardest
/// CAREX/DAREX examples, is solved to ≤ 1e-12 by a correct double-precision method.
pub const CARE_RESIDUAL_THRESHOLD: f64 = 1e-8;

const MAX_NEWTON: usize = 10;
/// Largest n for the double-double polish of a near-axis closed loop ([`Care::polish`]): its
/// compensated residual is O(n³) scalar double-double operations per step (≈ 230 s of 255 s
/// of a cold solve at n = 500, where `1e-4 ‖Acl‖_F` grows with √n and catches well-separated
/// spectra); beyond it the double-precision Newton result stands (every reference case has
/// n ≤ 100).
const POLISH_MAX_N: usize = 200;
/// Step limit of the warm iteration before falling back to a cold solve.
const MAX_WARM: usize = 8;
/// Newton stops once the relative residual is at the rounding level of its evaluation.
const NEWTON_STOP: f64 = 8.0 * f64::EPSILON;
/// A Newton step that lowers the relative residual by at least this factor (`new ≤ CHORD_RATIO
/// · old`) is followed by a chord step on its factored closed loop (see `Care::newton`).
const CHORD_RATIO: f64 = 1e-2;
/// Smallest n with chord steps. Below it a real Schur form costs about as much as the
/// Lyapunov solve, and every reference case (n ≤ 100) keeps its full Newton steps: its result
/// is bit for bit the one before the chord steps.
const CHORD_MIN_N: usize = 128;
/// Relative residual below which a stalled contraction counts as converged (the cold Newton
/// rule: `ratio > 0.5` there); the warm iteration does not refactor its anchor below it.
const WARM_FLOOR: f64 = 1e-13;
/// The warm iteration refactors its anchor (a full Newton step) when a simplified step lowers
/// the relative residual by less than this factor (and the residual is above [`WARM_FLOOR`]).
const WARM_CONTRACTION: f64 = 0.01;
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
    /// `‖Q‖_F` ([`fro_fast`]) of the loaded `q`
    q_fro: f64,
    s: Vec<f64>,
    rl: Vec<f64>,
    rlu: Vec<f64>,
    r_copy: Vec<f64>,
    pivr: Vec<usize>,
    /// R is diagonal (`r_copy`): the gain is `R⁻¹` applied by divisions
    r_diag: bool,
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
    /// `ws` holds the Schur form of `acl0`, a closed loop of this problem's data factored by
    /// an earlier successful warm solve: the next warm solve starts from it instead of
    /// refactoring (see [`Care::solve_warm`])
    anchor_kept: bool,
    /// the warm path computes the eigenvalues of its final closed loop (the stability test and
    /// [`Care::closed_loop_eigenvalues`]); off: certified by a Lyapunov function only
    want_eigenvalues: bool,
    ws: SchurLyap,
    hnorm: f64,
    sol: CareSolution,
    /// `pcert` holds a verified `P ≻ 0` of an earlier certificate (reused: any `P ≻ 0` that
    /// satisfies the certificate's inequality proves it, whichever closed loop it came from)
    pcert_valid: bool,
    /// `‖pcert‖_F` ([`fro_fast`]) while `pcert_valid`
    pcert_fro: f64,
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
    q_fro: f64,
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
            q_fro: 0.0,
            s: z(n * m),
            rl: z(m * m),
            rlu: z(m * m),
            r_copy: z(m * m),
            pivr: vec![0; m],
            r_diag: false,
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
            anchor_kept: false,
            want_eigenvalues: true,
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
            pcert_fro: 0.0,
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
        self.anchor_kept = false;
        self.weights = Some(StoredWeights {
            q: q.clone(),
            r: r.clone(),
            s: s.cloned(),
            q_sym: self.q.clone(),
            q_fro: self.q_fro,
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

    /// Whether the warm path computes the eigenvalues of its final closed loop (default on):
    /// they are its stability test (the cold-solve margin) and what
    /// [`Care::closed_loop_eigenvalues`] returns. Off (a caller that does not report poles):
    /// the warm result is certified stable by a Lyapunov function of its anchor only (cheaper),
    /// and the eigenvalues reported are the anchor's, possibly several solves old.
    pub fn set_closed_loop_eigenvalues(&mut self, on: bool) {
        self.want_eigenvalues = on;
    }

    /// Eigenvalues (real parts, imaginary parts) of the closed loop behind the last successful
    /// solve: on a warm solve (with [`Care::set_closed_loop_eigenvalues`] on, the default) of
    /// the final `A − B gain`; on a path certified by a Lyapunov function (cold solves, and
    /// warm solves with the eigenvalues off) of the last factored closed loop `Acl₀` (the same
    /// matrix as [`CareSolution::closed_loop_max_real_part`]): on a cold solve the last Newton
    /// step's, one rounding-level correction earlier; on a warm solve without eigenvalues the
    /// anchor's, possibly several solves old. Unspecified after a failed solve.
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

    /// Refactor the warm path's anchor at the closed loop of the last solution
    /// ([`Care::acl_slice`]) and keep it for the next warm solve, whose simplified Newton steps
    /// then start from a one-solve-old preconditioner (consecutive problems close together, as
    /// in the SDDRE's closed form); returns that Schur form (`Acl = U T Uᵀ`, the operator
    /// `Aclᵀ X + X Acl`), or `None` (nothing kept) if the QR iteration failed. Only after a
    /// successful solve.
    pub(crate) fn anchor_at_solution(&mut self) -> Option<&SchurLyap> {
        self.anchor_kept = self.factor_anchor().is_some();
        self.anchor_kept.then_some(&self.ws)
    }

    /// The Schur vectors `U` of the anchor kept by [`Care::anchor_at_solution`] (`Acl = U T Uᵀ`
    /// at the last solution), or `None` when no anchor is kept.
    pub(crate) fn anchor_vectors(&self) -> Option<&[f64]> {
        self.anchor_kept.then(|| self.ws.vectors())
    }

    /// The real Schur form `(T, U)` of the anchor kept by [`Care::anchor_at_solution`]
    /// (`Acl = U T Uᵀ` at the last solution), or `None` when no anchor is kept.
    pub(crate) fn anchor_schur(&self) -> Option<(&[f64], &[f64])> {
        self.anchor_kept
            .then(|| (&self.ws.t[..], self.ws.vectors()))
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
}

impl Care {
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
}

/// The error of [`Care::solve_ab`] / [`Care::solve_warm_ab`] before [`Care::set_weights`].
fn no_weights() -> RiccatiError {
    RiccatiError::InvalidInput {
        matrix: "Q",
        reason: "no weights: call Care::set_weights before solve_ab / solve_warm_ab".into(),
    }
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

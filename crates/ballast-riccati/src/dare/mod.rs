//! Discrete-time algebraic Riccati equation (DARE)
//!
//! `AᵀXA − X − (AᵀXB + S)(BᵀXB + R)⁻¹(BᵀXA + Sᵀ) + Q = 0`, `R = Rᵀ ⪰ 0` with `BᵀXB + R`
//! nonsingular at the solution, `Q = Qᵀ` (may be indefinite).
//!
//! The stabilizing solution (spectral radius of `A − B(BᵀXB + R)⁻¹(BᵀXA + Sᵀ)` below one)
//! exists iff the symplectic pencil has no eigenvalue on the unit circle and its stable deflating
//! subspace is complementary to `[0; I]` (e.g. `(A, B)` stabilizable and the folded `Q ⪰ 0`
//! with no unobservable mode on the circle).
//!
//! Method: with `R` positive definite, the cross term is folded (`Ar = A − B R⁻¹ Sᵀ`,
//! `G = B R⁻¹ Bᵀ`, `Qr = Q − S R⁻¹ Sᵀ`) and the doubling algorithm (SDA, Chu, Fan, Lin & Wang
//! 2004) runs on `E₀ = Ar`, `G₀ = αG`, `H₀ = Qr/α`. With `R` singular or ill conditioned
//! (DAREX 1.1, 1.2), the equivalent DARE for `Y = X − cI` is solved instead: its data are
//! `R̃ = R + c BᵀB ≻ 0`, `S̃ = S + c AᵀB`, `Q̃ = Q + c AᵀA − cI` (same closed loop, same gain),
//! so `R` is never inverted. Newton (Hewer 1971) steps `Aclᵀ Δ Acl − Δ = −Res(X)` with a
//! Bartels–Stewart Stein solver polish the result on the original data; the closed loop is
//! then certified stable by a Stein function of the last Newton step's closed loop (or its
//! eigenvalues decide). The warm path ([`Dare::solve_warm`]) skips the doubling and reuses one
//! Schur form of the closed loop across its Newton steps and across solves.
mod newton;
mod warm;

use crate::fold::fold_cross_term;
use crate::lyap::SchurLyap;
use crate::reflect::reflection_correction;
use crate::rescale::{improve_suspicious, newton_from_reflected_zero, retry_rescaled, Rescalable};
use crate::sda::doubling;
use crate::validate::check_riccati_inputs;
use crate::RiccatiError;
use ballast_linalg::{
    add_symmetric, balance_scaling, cholesky, dd_fma, dd_product, dd_refined_gain, fro, fro_fast,
    gemm, lu_factor, lu_solve, mm, set_identity, symmetrize, transpose, two_sum,
};
use nalgebra::DMatrix;

/// A DARE solution with a relative residual above this value is an error
/// ([`RiccatiError::ResidualTooLarge`]); see [`crate::CARE_RESIDUAL_THRESHOLD`].
pub const DARE_RESIDUAL_THRESHOLD: f64 = 1e-8;

const MAX_NEWTON: usize = 10;
/// Newton stops once the relative residual is at the rounding level of its evaluation.
const NEWTON_STOP: f64 = 8.0 * f64::EPSILON;

/// Result of a DARE solve.
#[derive(Debug, Clone)]
pub struct DareSolution {
    /// The symmetric solution `X` (n x n).
    pub x: DMatrix<f64>,
    /// The gain `(BᵀXB + R)⁻¹ (BᵀXA + Sᵀ)` (m x n); the control is `u_k = −gain · x_k`.
    pub gain: DMatrix<f64>,
    /// Relative residual (README formula, Frobenius norms).
    pub rel_residual: f64,
    /// Iterations (doubling + Newton).
    pub iterations: usize,
    /// max |λ(A − B gain)|.
    pub closed_loop_spectral_radius: f64,
}

/// DARE solver for a fixed shape that keeps its buffers (no allocation per solve when `R` is
/// positive definite; the singular-`R` path computes the eigenvalues of `R` and allocates).
pub struct Dare {
    n: usize,
    m: usize,
    a: Vec<f64>,
    at: Vec<f64>,
    b: Vec<f64>,
    q: Vec<f64>,
    r: Vec<f64>,
    s: Vec<f64>,
    rl: Vec<f64>,
    /// `[A | B]` (n x (n + m)), `Bᵀ`, `‖Q‖_F` of the loaded data, and the residual's products
    /// `[X A | X B]`, `[Aᵀ X A | Aᵀ X B]`
    ab: Vec<f64>,
    bt: Vec<f64>,
    q_fro: f64,
    xab: Vec<f64>,
    axab: Vec<f64>,
    // modified data (shift path)
    sm: Vec<f64>,
    qm: Vec<f64>,
    shift: f64,
    mn: Vec<f64>,
    mn2: Vec<f64>,
    ar: Vec<f64>,
    g: Vec<f64>,
    qr: Vec<f64>,
    e: Vec<f64>,
    gk: Vec<f64>,
    hk: Vec<f64>,
    w: Vec<f64>,
    rhs: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    t3: Vec<f64>,
    piv: Vec<usize>,
    res: Vec<f64>,
    acl: Vec<f64>,
    xb: Vec<f64>,
    axbs: Vec<f64>,
    wm: Vec<f64>,
    pivm: Vec<usize>,
    wm_rcond: f64,
    dx: Vec<f64>,
    xprev: Vec<f64>,
    // double-double residual (low parts); size of a rejected Newton correction
    xa_lo: Vec<f64>,
    xb_lo: Vec<f64>,
    axbs_lo: Vec<f64>,
    wdd: Vec<f64>,
    wdd_lo: Vec<f64>,
    gain_lo: Vec<f64>,
    stalled_dx_rel: f64,
    newton_err_est: f64,
    res_den: f64,
    ws: SchurLyap,
    sol: DareSolution,
    /// a verified `P ≻ 0` of an earlier Stein certificate ([`Dare::stein_certificate`])
    pcert: Vec<f64>,
    pcert_valid: bool,
    /// `ws` holds the Schur form (and `ws.wr`, `ws.wi` its eigenvalues) of a closed loop of
    /// the loaded data, factored by the last Newton step (cold) or anchor (warm)
    anchored: bool,
    /// `ws` holds the anchor of the last successful warm solve (the next one's first correction
    /// uses it; see [`Dare::set_closed_loop_eigenvalues`])
    anchor_kept: bool,
    /// whether the last `solve_warm` returned the warm iterate
    warm_taken: bool,
    /// every warm solve factors a closed loop of its own (the reported spectral radius)
    want_eigenvalues: bool,
    /// `ar`, `g`, `qr` hold the folded data of the loaded problem ([`Dare::fold`])
    folded: bool,
}

impl Dare {
    /// Solver for `n` states and `m` inputs.
    pub fn new(n: usize, m: usize) -> Dare {
        let z = |k: usize| vec![0.0; k];
        Dare {
            n,
            m,
            a: z(n * n),
            at: z(n * n),
            b: z(n * m),
            q: z(n * n),
            r: z(m * m),
            s: z(n * m),
            rl: z(m * m),
            ab: z(n * (n + m)),
            bt: z(m * n),
            q_fro: 0.0,
            xab: z(n * (n + m)),
            axab: z(n * (n + m)),
            sm: z(n * m),
            qm: z(n * n),
            shift: 0.0,
            mn: z(m * n),
            mn2: z(m * n),
            ar: z(n * n),
            g: z(n * n),
            qr: z(n * n),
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
            xb: z(n * m),
            axbs: z(n * m),
            wm: z(m * m),
            pivm: vec![0; m],
            wm_rcond: 0.0,
            dx: z(n * n),
            xprev: z(n * n),
            xa_lo: z(n * n),
            xb_lo: z(n * m),
            axbs_lo: z(n * m),
            wdd: z(m * m),
            wdd_lo: z(m * m),
            gain_lo: z(m * n),
            stalled_dx_rel: 0.0,
            newton_err_est: 0.0,
            res_den: f64::INFINITY,
            ws: SchurLyap::new(n),
            sol: DareSolution {
                x: DMatrix::zeros(n, n),
                gain: DMatrix::zeros(m, n),
                rel_residual: 0.0,
                iterations: 0,
                closed_loop_spectral_radius: 0.0,
            },
            pcert: z(n * n),
            pcert_valid: false,
            anchored: false,
            anchor_kept: false,
            warm_taken: false,
            want_eigenvalues: true,
            folded: false,
        }
    }

    /// Stabilizing solution of `AᵀXA − X − (AᵀXB + S)(BᵀXB + R)⁻¹(BᵀXA + Sᵀ) + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<&DareSolution, RiccatiError> {
        self.warm_taken = false;
        self.load(a, b, q, r, s)?;
        self.cold_checked(a, b, q, r, s)?;
        Ok(&self.sol)
    }

    /// Cold solve with the final checks; on failure (other than an invalid R), retries on the
    /// diagonally rescaled problem ([`crate::rescale`]).
    fn cold_checked(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<(), RiccatiError> {
        let err = match self.cold().and_then(|_| self.finish()) {
            Ok(()) => {
                improve_suspicious(self, a, b, q, r, s);
                return Ok(());
            }
            Err(e) => e,
        };
        if matches!(err, RiccatiError::InvalidR { .. }) {
            return Err(err);
        }
        if retry_rescaled(self, a, b, q, r, s) || newton_from_reflected_zero(self) {
            Ok(())
        } else {
            Err(err)
        }
    }

    fn load(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<(), RiccatiError> {
        let (n, m) = (self.n, self.m);
        check_riccati_inputs(n, m, a, b, q, r, s)?;
        self.a.copy_from_slice(a.as_slice());
        transpose(n, n, &self.a, &mut self.at);
        self.b.copy_from_slice(b.as_slice());
        self.ab[..n * n].copy_from_slice(&self.a);
        self.ab[n * n..].copy_from_slice(&self.b);
        transpose(n, m, &self.b, &mut self.bt);
        self.q.copy_from_slice(q.as_slice());
        symmetrize(n, &mut self.q);
        self.q_fro = fro_fast(&self.q);
        self.r.copy_from_slice(r.as_slice());
        symmetrize(m, &mut self.r);
        match s {
            Some(s) => self.s.copy_from_slice(s.as_slice()),
            None => self.s.fill(0.0),
        }
        self.sol.iterations = 0;
        self.rl.copy_from_slice(&self.r);
        self.shift = 0.0;
        self.sm.copy_from_slice(&self.s);
        self.qm.copy_from_slice(&self.q);
        if !cholesky(m, &mut self.rl, 1e-10) {
            // R singular / ill conditioned / indefinite
            let rm = DMatrix::from_column_slice(m, m, &self.r);
            let eig = rm.symmetric_eigenvalues();
            let rnorm = fro(&self.r);
            let minev = eig.iter().copied().fold(f64::INFINITY, f64::min);
            if minev < -1e-12 * rnorm.max(f64::MIN_POSITIVE) {
                return Err(RiccatiError::InvalidR {
                    reason: format!(
                        "R is indefinite (eigenvalue {minev:e}); the DARE needs R = Rᵀ ⪰ 0"
                    ),
                });
            }
            // Y = X − cI: R̃ = R + c BᵀB, S̃ = S + c AᵀB, Q̃ = Q + c AᵀA − cI
            let btb_norm = {
                let bt = &mut self.mn;
                transpose(n, m, &self.b, bt);
                gemm(m, m, n, 1.0, bt, m, &self.b, n, 0.0, &mut self.wm, m);
                fro(&self.wm)
            };
            if btb_norm == 0.0 {
                return Err(RiccatiError::InvalidR {
                    reason: "R is singular and B = 0".into(),
                });
            }
            let c = (rnorm + fro(&self.q)).max(1.0) / btb_norm;
            self.shift = c;
            for i in 0..m * m {
                self.rl[i] = self.r[i] + c * self.wm[i];
            }
            // S̃ = S + c Aᵀ B
            gemm(n, m, n, c, &self.at, n, &self.b, n, 1.0, &mut self.sm, n);
            // Q̃ = Q + c AᵀA − cI
            gemm(n, n, n, c, &self.at, n, &self.a, n, 1.0, &mut self.qm, n);
            for i in 0..n {
                self.qm[i + i * n] -= c;
            }
            symmetrize(n, &mut self.qm);
            symmetrize(m, &mut self.rl);
            if !cholesky(m, &mut self.rl, 1e-12) {
                return Err(RiccatiError::InvalidR {
                    reason: "R is singular and BᵀB does not make R + BᵀXB nonsingular (B has \
                             dependent columns in the null space of R)"
                        .into(),
                });
            }
        }
        // the folded data (`ar`, `g`, `qr`) only when a cold solve needs them ([`Dare::fold`])
        self.folded = false;
        Ok(())
    }

    /// The folded data of the loaded problem, `Ar = A − B R̃⁻¹ S̃ᵀ`, `G = B R̃⁻¹ Bᵀ`,
    /// `Qr = Q̃ − S̃ R̃⁻¹ S̃ᵀ` (`R̃ = rl rlᵀ`), for the doubling and the data balancing; the warm
    /// path does not read them.
    fn fold(&mut self) {
        if std::mem::replace(&mut self.folded, true) {
            return;
        }
        fold_cross_term(
            self.n,
            self.m,
            &self.rl,
            &self.a,
            &self.b,
            &self.sm,
            &self.qm,
            &mut self.mn,
            &mut self.mn2,
            &mut self.ar,
            &mut self.g,
            &mut self.qr,
        );
    }
}

impl Rescalable for Dare {
    fn rel_residual_mut(&mut self) -> &mut f64 {
        &mut self.sol.rel_residual
    }
    fn x_mut(&mut self) -> &mut DMatrix<f64> {
        &mut self.sol.x
    }
    fn data_balance(&self) -> Option<Vec<f64>> {
        // called after a failed cold solve of the loaded data, which folded them
        debug_assert!(self.folded);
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
        self.load(a, b, q, r, s)
    }
    fn cold_and_checks(&mut self) -> Result<(), RiccatiError> {
        self.cold()?;
        self.finish()
    }
    fn residual_only(&mut self) {
        self.residual();
    }
    fn newton_ok(&mut self) -> bool {
        self.newton().is_ok()
    }
    fn checks_ok(&mut self) -> bool {
        self.finish().is_ok()
    }
    fn reflect_unstable_modes(&mut self) -> bool {
        self.reflect_unstable()
    }
    fn residual_acceptable(&mut self) -> bool {
        self.residual() <= self.residual_threshold() && self.wm_rcond > 1e-14
    }
    fn iterations_mut(&mut self) -> &mut usize {
        &mut self.sol.iterations
    }
    fn closed_loop_mut(&mut self) -> &mut f64 {
        &mut self.sol.closed_loop_spectral_radius
    }
}

fn margin() -> f64 {
    f64::EPSILON.sqrt()
}

/// Allocating convenience wrapper around [`Dare`].
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<DareSolution, RiccatiError> {
    let mut d = Dare::new(a.nrows(), b.ncols());
    d.solve(a, b, q, r, s).cloned()
}

//! The DARE's warm path: from a start `x0` (the previous solution of a sequence of slowly
//! varying problems), simplified Newton–Hewer steps `Acl₀ᵀ Δ Acl₀ − Δ = −Res(X)` on the real
//! Schur form of an anchor closed loop `Acl₀` (at first the previous solve's anchor), refactored
//! when the contraction is slow (and once per solve when the closed-loop eigenvalues are
//! reported); the result is certified stable with the cold margin by the eigenvalues of its own
//! closed loop (anchor factored at the result) or by a Stein (discrete Lyapunov) function `P` of
//! the anchor (`r² P − Aclᵀ P Acl ≻ 0`, `r = 1 − margin`), and accurate by the size of its last
//! correction. Any failure falls back to the cold path ([`Dare::solve_warm`]).
//!
//! Why a simplified step converges: `Res(X + Δ) = Res(X) + Aclᵀ Δ Acl − Δ + O(‖Δ‖²)` with
//! `Acl = Acl(X)`, so solving with `Acl₀` instead of `Acl` leaves `Aclᵀ Δ Acl − Acl₀ᵀ Δ Acl₀`,
//! of order `‖Acl − Acl₀‖ ‖Δ‖`: the residual contracts by about `‖Ω₀⁻¹‖ ‖Acl − Acl₀‖` per step
//! (`Ω₀ Δ = Acl₀ᵀ Δ Acl₀ − Δ`), fast while the closed loop moves little between updates.
use super::*;

/// Step limit of the warm iteration before falling back to a cold solve.
const MAX_WARM: usize = 8;
/// Relative residual below which a stalled contraction counts as converged (the cold Newton
/// rule `ratio > 0.5 && rel < 1e-13`); the warm iteration does not refactor below it.
const WARM_FLOOR: f64 = 1e-13;
/// A simplified step that lowers the relative residual by less than this factor (above
/// [`WARM_FLOOR`]) makes the iteration refactor its anchor at the current iterate.
const WARM_CONTRACTION: f64 = 0.01;
/// Forward-error bound a warm result must meet: the last accepted correction, or else the
/// next simplified correction `Ω₀⁻¹(−Res(X))`, at most `WARM_ACCURACY ‖X‖_F`; otherwise the cold
/// path (with its double-double polish for ill-conditioned problems) decides.
const WARM_ACCURACY: f64 = 1e-12;
/// Error estimate (`‖Δ‖_F ρ_after/ρ_before` of the last correction, relative to `‖X‖_F`) a warm
/// result may have without the further correction of [`Dare::warm_accurate`]: the cold path's
/// threshold for its double-double polish ([`Dare::polish`]).
const WARM_ERROR_ESTIMATE: f64 = 1e-13;
/// Relative residual at which the warm iteration stops when its error estimate is small
/// ([`Dare::error_estimate_small`]): 4x the cold Newton's stop ([`NEWTON_STOP`]), half the
/// residual up to which a cold result is accepted without its double-double polish
/// ([`WARM_RESIDUAL`]).
const WARM_STOP: f64 = 32.0 * f64::EPSILON;
/// A warm result's relative residual must be at most this (the cold path polishes above it).
const WARM_RESIDUAL: f64 = 64.0 * f64::EPSILON;

impl Dare {
    /// As [`Dare::solve`], starting from `x0` (e.g. the previous solution of a sequence of
    /// slowly varying `(A, B)`: a discrete SDRE, a linearisation along a trajectory).
    ///
    /// Warm path (no doubling): simplified Newton–Hewer steps `Acl₀ᵀ Δ Acl₀ − Δ = −Res(X)` on
    /// the real Schur form of an anchor closed loop `Acl₀`. The first step uses the anchor of
    /// the previous successful warm solve (near `Acl(x0)` along a slowly varying sequence, so
    /// the step is about as good as a full Newton step), or, without one, the factored
    /// `Acl(x0)`; a factored anchor's eigenvalues, free with the form, must have modulus below
    /// `1 − margin`. The Schur form is recomputed at the current iterate (a full Newton step,
    /// again with the eigenvalue test) after the first step on the previous anchor, and when
    /// a step contracts the residual by less than 100x; with the closed-loop eigenvalues on
    /// ([`Dare::set_closed_loop_eigenvalues`]) a solve that converged on the previous anchor
    /// factors its result. The iteration stops under the cold rule (relative
    /// residual at rounding level, `8 eps`), or at `32 eps` once the forward-error test below
    /// passes without a further correction; the result must have relative residual ≤ `64 eps` and pass
    /// a forward-error test (last correction ≤ `1e-12 ‖X‖_F`, or the cold Newton's error
    /// estimate ≤ `1e-13 ‖X‖_F`, or the next correction ≤ `1e-12 ‖X‖_F`), and its closed loop is
    /// certified stable with the cold margin: by the eigenvalues of its own Schur form when the
    /// anchor was factored at the final iterate, otherwise by a Stein function of the anchor,
    /// `Acl₀ᵀ P Acl₀ − P = −I`, `P ≻ 0`, `r² P − Aclᵀ P Acl ≻ 0` (Cholesky, with a bound on the
    /// rounding of its evaluation), `r = 1 − margin` (the cold margin); if only that fails, the
    /// eigenvalues of the final closed loop decide as in a cold solve. Any other failure (start
    /// not finite or not stabilizing, no convergence in 8 steps, an ill-conditioned problem) falls
    /// back to a cold solve. Same guarantee as a cold solve: relative residual ≤
    /// [`DARE_RESIDUAL_THRESHOLD`] and spectral radius below `1 − margin`.
    ///
    /// A stale anchor costs iterations, never accuracy: the iteration is driven by the true
    /// residual and the result is certified on its own closed loop. On the certified warm path
    /// [`DareSolution::closed_loop_spectral_radius`] is that of the last anchor: with the
    /// eigenvalues on, the closed loop at an iterate of this solve (after its first step, or
    /// later); off, possibly several solves old.
    /// [`Dare::last_solve_warm`] tells which path produced the result.
    pub fn solve_warm(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        x0: &DMatrix<f64>,
    ) -> Result<&DareSolution, RiccatiError> {
        self.warm_taken = false;
        self.load(a, b, q, r, s)?;
        let n = self.n;
        if x0.nrows() == n && x0.ncols() == n && x0.iter().all(|v| v.is_finite()) {
            self.sol.x.copy_from(x0);
            symmetrize(n, self.sol.x.as_mut_slice());
            self.residual();
            if self.warm_accepted() {
                self.warm_taken = true;
                return Ok(&self.sol);
            }
        }
        self.anchor_kept = false;
        self.sol.iterations = 0;
        self.cold_checked(a, b, q, r, s)?;
        Ok(&self.sol)
    }

    /// The warm iteration's verdict: its result is complete (certified), or it converged and
    /// only the certificate failed and the cold-solve eigenvalue test on the final closed loop
    /// passes.
    fn warm_accepted(&mut self) -> bool {
        match self.warm_iterate() {
            Some(true) => true,
            Some(false) => {
                if self.ws.eigenvalues(&self.acl).is_err() {
                    return false;
                }
                let rho = self.ws.spectral_radius();
                self.sol.closed_loop_spectral_radius = rho;
                rho < 1.0 - self.stability_margin()
            }
            None => false,
        }
    }

    /// Whether every [`Dare::solve_warm`] factors a closed loop of its own (default on; the
    /// reported spectral radius is then that of the closed loop at an iterate of this solve:
    /// after its first correction, or later). Either way the first correction of a solve uses
    /// the previous solve's anchor and the solve refactors after it unless it has converged.
    /// Off (a caller that does not report the closed loop), a solve that converges on the
    /// previous anchor keeps it (certified by its Stein function instead of a factorization),
    /// and the spectral radius reported is the anchor's, possibly several solves old.
    pub fn set_closed_loop_eigenvalues(&mut self, on: bool) {
        self.want_eigenvalues = on;
    }

    /// Whether the last [`Dare::solve_warm`] returned its warm iterate (true) or a cold solve,
    /// including its internal fallbacks (false); false after [`Dare::solve`].
    pub fn last_solve_warm(&self) -> bool {
        self.warm_taken
    }

    /// Factor the current closed loop `acl` into `ws` as the anchor and test its eigenvalues
    /// against the cold-solve margin; false if the warm path must not continue.
    fn warm_anchor(&mut self) -> bool {
        self.anchored = false;
        if self.ws.factor(&self.acl).is_err() {
            return false;
        }
        self.anchored = true;
        self.ws.spectral_radius() < 1.0 - self.stability_margin()
    }

    /// Warm iteration from `sol.x` (residual evaluated). `None`: fall back to a cold solve;
    /// `Some(true)`: converged, accurate and certified stable (solution complete);
    /// `Some(false)`: converged and accurate, stability not certified.
    fn warm_iterate(&mut self) -> Option<bool> {
        let n = self.n;
        let mut rel = self.sol.rel_residual;
        if !rel.is_finite() || !(self.wm_rcond > 1e-14) {
            return None;
        }
        // the first correction reuses the anchor of the previous warm solve when there is one
        // (its closed loop is near `Acl(x0)`: the step is about as good as a full Newton step);
        // a factorization of this solve is then owed: at the iterate after that first step
        // (the next step is a full Newton step, quadratic from there), or, with the eigenvalues
        // on, at the result if the first steps already converged
        let mut fresh = !std::mem::replace(&mut self.anchor_kept, false);
        let mut owed = true;
        if fresh {
            if !self.warm_anchor() {
                return None;
            }
            owed = false;
        }
        self.sol.iterations = 0;
        // converged (cold rule), and whether the forward-error test has been passed
        let (mut converged, mut accurate) = (false, false);
        let (mut last_dx, mut last_ratio) = (f64::INFINITY, 1.0);
        let mut steps = 0;
        while steps < MAX_WARM {
            if rel <= WARM_STOP && self.error_estimate_small(last_dx, last_ratio) {
                // at the rounding level of the residual and accurate: a further (confirming)
                // correction would change X by about the error estimate only
                (converged, accurate) = (true, true);
                break;
            }
            for (t, r) in self.t3.iter_mut().zip(&self.res) {
                *t = -*r;
            }
            if self.ws.solve_discrete(&self.t3, &mut self.dx).is_err() {
                if fresh || !self.warm_anchor() {
                    return None;
                }
                (fresh, owed) = (true, false);
                continue;
            }
            steps += 1;
            let ndx = fro_fast(&self.dx);
            let small_dx = ndx <= WARM_ACCURACY * fro_fast(self.sol.x.as_slice());
            if rel <= NEWTON_STOP && small_dx {
                // at the stop, the next correction only confirms the accuracy (not applied)
                (converged, accurate) = (true, true);
                break;
            }
            self.xprev.copy_from_slice(self.sol.x.as_slice());
            add_symmetric(n, self.sol.x.as_mut_slice(), &self.dx);
            self.sol.iterations += 1;
            let new = self.residual();
            if !(new < rel) {
                // no progress: restore the previous iterate
                self.sol.x.as_mut_slice().copy_from_slice(&self.xprev);
                self.residual();
                if fresh || rel < WARM_FLOOR {
                    // a full Newton step did not help, or a simplified one stalled at the
                    // rounding level of the residual: converged (cold rule), accurate if the
                    // rejected correction (what the residual cannot resolve) is small
                    (converged, accurate) = (true, small_dx);
                    break;
                }
                if !self.warm_anchor() {
                    return None;
                }
                (fresh, owed) = (true, false);
                continue;
            }
            let ratio = new / rel;
            (last_dx, last_ratio, rel) = (ndx, ratio, new);
            if ratio > 0.5 && rel < WARM_FLOOR {
                converged = true;
                break;
            }
            fresh = false;
            if owed && rel > NEWTON_STOP || ratio > WARM_CONTRACTION && rel > WARM_FLOOR {
                // slow contraction of the simplified step, or the owed factorization: refactor
                // at the current iterate (a full Newton step next)
                if !self.warm_anchor() {
                    return None;
                }
                (fresh, owed) = (true, false);
            }
        }
        converged |= rel <= NEWTON_STOP;
        if !converged
            || !(self.sol.rel_residual <= WARM_RESIDUAL)
            || !(self.wm_rcond > 1e-14)
            || !self.sol.x.iter().all(|v| v.is_finite())
            || !(accurate || self.warm_accurate(last_dx, last_ratio))
        {
            return None;
        }
        if owed && self.want_eigenvalues {
            // converged on the previous solve's anchor: the factorization owed is that of the
            // final closed loop itself, whose eigenvalues decide as in a cold solve
            if !self.warm_anchor() {
                return None;
            }
            self.anchor_kept = true;
            self.sol.closed_loop_spectral_radius = self.ws.spectral_radius();
            return Some(true);
        }
        self.anchor_kept = true;
        if !self.stein_certificate() {
            return Some(false);
        }
        self.sol.closed_loop_spectral_radius = self.ws.spectral_radius();
        Some(true)
    }

    /// The cheap forward-error tests of a converged warm iterate: the last accepted correction
    /// `‖Δ‖_F ≤` [`WARM_ACCURACY`] `‖X‖_F` (it bounds the error before it; the iteration
    /// contracts, so the error after it is smaller), or the cold Newton's error estimate
    /// `‖Δ‖_F ρ_after/ρ_before ≤` [`WARM_ERROR_ESTIMATE`] `‖X‖_F` (the sensitivity of X to the
    /// residual that step saw, times the residual left; the cold path polishes above it).
    fn error_estimate_small(&self, last_dx: f64, last_ratio: f64) -> bool {
        let nx = fro_fast(self.sol.x.as_slice());
        last_dx <= WARM_ACCURACY * nx || last_dx * last_ratio <= WARM_ERROR_ESTIMATE * nx
    }

    /// Forward-error test of a converged warm iterate: [`Dare::error_estimate_small`], or else
    /// the next simplified correction `δ = Ω₀⁻¹(−Res(X))` (the error left by the rounding of the
    /// residual, amplified by the Stein operator's conditioning) is at most [`WARM_ACCURACY`]
    /// `‖X‖_F`. An ill-conditioned problem (the cold path's double-double polish territory)
    /// fails it.
    fn warm_accurate(&mut self, last_dx: f64, last_ratio: f64) -> bool {
        if self.error_estimate_small(last_dx, last_ratio) {
            return true;
        }
        let nx = fro_fast(self.sol.x.as_slice());
        for (t, r) in self.t3.iter_mut().zip(&self.res) {
            *t = -*r;
        }
        self.ws.solve_discrete(&self.t3, &mut self.dx).is_ok()
            && fro_fast(&self.dx) <= WARM_ACCURACY * nx
    }

    /// Proof that every eigenvalue of the current closed loop `acl` has modulus below
    /// `r = 1 −` [`Dare::stability_margin`], without computing them: `P` from the factored
    /// anchor (`Acl₀ᵀ P Acl₀ − P = −I`, `ws` holds the Schur form of `Acl₀`) proves it if
    /// `P ≻ 0` and `W = r² P − Aclᵀ P Acl ≻ 0` (for `Acl v = λ v`:
    /// `v*Wv = (r² − |λ|²) v*Pv > 0`). Both are tested by Cholesky; `W`'s diagonal is first
    /// lowered by a bound on the rounding of its evaluation (`4 n eps (‖Acl‖_F² + 1) ‖P‖_F`),
    /// so the test holds for the computed `P` whatever its own accuracy (any `P ≻ 0` satisfying
    /// the inequality proves it): a `P` of an earlier certificate is tried first.
    /// `ws.wr`/`ws.wi` (the anchor's eigenvalues) are left intact.
    pub(super) fn stein_certificate(&mut self) -> bool {
        if self.pcert_valid && self.stein_decrease() {
            return true;
        }
        let n = self.n;
        self.pcert_valid = false;
        set_identity(n, &mut self.t3);
        for v in self.t3.iter_mut() {
            *v = -*v;
        }
        if self.ws.solve_discrete(&self.t3, &mut self.pcert).is_err() {
            return false;
        }
        symmetrize(n, &mut self.pcert);
        self.t3.copy_from_slice(&self.pcert);
        if !fro_fast(&self.pcert).is_finite() || !cholesky(n, &mut self.t3, 0.0) {
            return false;
        }
        self.pcert_valid = true;
        self.stein_decrease()
    }

    /// `W = r² P − Aclᵀ P Acl − rounding·I ≻ 0` (Cholesky) for `P = pcert` (known positive
    /// definite) and the current closed loop; see [`Dare::stein_certificate`].
    fn stein_decrease(&mut self) -> bool {
        let n = self.n;
        let rr = 1.0 - self.stability_margin();
        let np = fro_fast(&self.pcert);
        let nacl = fro_fast(&self.acl);
        // t3 = P Acl, t1 = Aclᵀ, t2 = Aclᵀ P Acl
        mm(n, 1.0, &self.pcert, &self.acl, 0.0, &mut self.t3);
        transpose(n, n, &self.acl, &mut self.t1);
        mm(n, 1.0, &self.t1, &self.t3, 0.0, &mut self.t2);
        let round = 4.0 * n as f64 * f64::EPSILON * (nacl * nacl + 1.0) * np;
        // lower triangle only (all that the Cholesky reads); the upper one is read, not written
        for j in 0..n {
            for i in j..n {
                self.t2[i + j * n] = rr * rr * self.pcert[i + j * n]
                    - 0.5 * (self.t2[i + j * n] + self.t2[j + i * n]);
            }
            self.t2[j + j * n] -= round;
        }
        self.t2.iter().all(|v| v.is_finite()) && cholesky(n, &mut self.t2, 0.0)
    }
}

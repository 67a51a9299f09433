//! The CARE's warm path: from a start `x0` (the previous SDRE solution), simplified
//! Newton–Kleinman steps `Acl₀ᵀ Δ + Δ Acl₀ = −Res(X)` on the Schur form of an anchor closed loop
//! `Acl₀`, refactored only when the contraction is slow; the result is certified stable with the
//! cold margin by a Lyapunov function `P` of the anchor (`W = −(AclᵀP + PAcl) − 2·margin·P ≻ 0`),
//! and, near the imaginary axis, accurate by a forward-error estimate. Any failure falls back to
//! the cold path ([`Care::solve_warm`]).
use super::*;

/// The warm iteration's full Newton steps take the exact line search
/// ([`Care::newton_step_length`]) while the relative residual is above this value (below it the
/// full step is within rounding of optimal and the search would cost two products for nothing).
const LINE_SEARCH_ABOVE: f64 = 1e-6;

impl Care {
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
    pub(super) fn warm_loaded(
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
        if x0.nrows() == n && x0.ncols() == n && x0.as_slice().iter().all(|v| v.is_finite()) {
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
    pub(super) fn warm_anchor(&mut self) -> bool {
        self.factor_anchor() == Some(true)
    }

    /// As [`Care::warm_anchor`]: `None` if the Schur form failed, else whether the anchor's
    /// eigenvalues pass the cold-solve margin.
    pub(super) fn factor_anchor(&mut self) -> Option<bool> {
        self.ws.factor(&self.acl).ok()?;
        self.acl0.copy_from_slice(&self.acl);
        let near = 1e-4 * fro_fast(&self.acl);
        self.anchor_near_axis = self.ws.wr.iter().any(|re| !(re.abs() >= near));
        Some(self.anchor_stable())
    }

    /// The eigenvalues of the factored anchor `acl0` (in `ws`) pass the cold-solve margin
    /// `Re λ < −(8√eps |λ| + eps ‖H‖)` (relative to each eigenvalue's own magnitude, so a
    /// multi-scale spectrum — slow position modes, fast wrist modes — passes).
    pub(super) fn anchor_stable(&self) -> bool {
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
    pub(super) fn warm_accurate(&mut self) -> bool {
        if !self.anchor_near_axis {
            return true;
        }
        let nx = fro_fast(self.sol.x.as_slice());
        if self.sol.iterations > 0 && fro_fast(&self.dx) <= WARM_ACCURACY * nx {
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
        fro_fast(&self.dx) <= WARM_ACCURACY * nx
    }

    /// The eigenvalues of the factored anchor `acl0` (in `ws`) pass the cold-solve margin and lie
    /// at least `1e-4 ‖Acl‖_F` from the imaginary axis (where the near-axis polish would apply).
    pub(super) fn anchor_eigenvalues_clear(&self) -> bool {
        let floor = f64::EPSILON * self.hnorm;
        let tol = 8.0 * f64::EPSILON.sqrt();
        let near = 1e-4 * fro_fast(&self.acl);
        self.ws
            .wr
            .iter()
            .zip(&self.ws.wi)
            .all(|(&re, &im)| re < -(tol * re.hypot(im) + floor) && re.abs() >= near)
    }

    /// Warm iteration from `sol.x` (residual evaluated). `None`: fall back to a cold solve;
    /// `Some(true)`: converged and certified stable (solution complete); `Some(false)`:
    /// converged, stability not certified.
    ///
    /// With the closed-loop eigenvalues off ([`Care::set_closed_loop_eigenvalues`]), the
    /// anchor (the Schur form of `acl0` in `ws`) of the previous successful warm solve is kept
    /// and only refactored when a simplified step contracts by less than [`WARM_CONTRACTION`]
    /// or makes no progress: it is a preconditioner only (the iteration is driven by the true
    /// residual, the result is certified on its own closed loop by a Lyapunov function, which
    /// accepts any `P ≻ 0`), so a stale anchor costs iterations, never accuracy. With them on,
    /// the anchor is refactored at the start `x0` (its eigenvalues are the ones reported).
    pub(super) fn warm_iterate(&mut self) -> Option<bool> {
        let n = self.n;
        let mut rel = self.sol.rel_residual;
        if !rel.is_finite() {
            return None;
        }
        // whether the anchor is the closed loop of the current iterate; an earlier solve's
        // anchor is reused only when no eigenvalues are wanted (the anchor's are reported)
        let kept = std::mem::replace(&mut self.anchor_kept, false) && !self.want_eigenvalues;
        let mut fresh = !kept;
        // a start that does not stabilize the new closed loop (a fast move changes A(x) enough
        // between updates) still gets Newton steps from its own closed loop: the next iterate
        // is usually stabilizing, and every later anchor must be (a certificate needs one)
        if fresh && self.factor_anchor().is_none() {
            return None;
        }
        self.sol.iterations = 0;
        let floor = warm_floor(n);
        let mut converged = false;
        let mut steps = 0;
        while steps < MAX_WARM {
            if rel <= NEWTON_STOP {
                converged = true;
                break;
            }
            for (t, r) in self.t3.iter_mut().zip(&self.res) {
                *t = -*r;
            }
            if self
                .ws
                .solve_continuous_sym(&self.t3, &mut self.dx)
                .is_err()
            {
                if fresh || !self.warm_anchor() {
                    return None;
                }
                fresh = true;
                continue;
            }
            steps += 1;
            if fresh && rel > LINE_SEARCH_ABOVE {
                // a true Newton step (the anchor is the current closed loop): damped by the
                // exact line search when far from the solution
                let t = self.newton_step_length();
                if t != 1.0 {
                    for v in self.dx.iter_mut() {
                        *v *= t;
                    }
                }
            }
            self.xprev.copy_from_slice(self.sol.x.as_slice());
            add_symmetric(n, self.sol.x.as_mut_slice(), &self.dx);
            self.sol.iterations += 1;
            let new = self.residual().rel;
            if !(new < rel) {
                // no progress: restore the previous iterate
                self.sol.x.as_mut_slice().copy_from_slice(&self.xprev);
                self.residual();
                if fresh || rel < floor {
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
            if ratio > 0.5 && rel < floor {
                // contraction stopped at the rounding level (the cold rule, here also after a
                // simplified step: a refactorization would not lower the residual further)
                converged = true;
                break;
            }
            fresh = false;
            if ratio > WARM_CONTRACTION && rel > floor {
                // slow contraction of the simplified step: refactor (full Newton step)
                if !self.warm_anchor() {
                    return None;
                }
                fresh = true;
            }
        }
        // at the step limit, a residual at the rounding level of its evaluation is converged
        converged |= rel <= floor;
        if !converged
            || !(self.sol.rel_residual <= SUSPICIOUS_RESIDUAL)
            || !self.sol.x.as_slice().iter().all(|v| v.is_finite())
        {
            return None;
        }
        if !self.warm_accurate() {
            return None;
        }
        self.anchor_kept = true;
        Some(self.warm_certify())
    }

    /// Lyapunov certificate that the final closed loop `acl` is stable with the cold margin,
    /// from the factored anchor `acl0` (see [`Care::solve_warm`]).
    pub(super) fn warm_certify(&mut self) -> bool {
        let margin = 8.0 * f64::EPSILON.sqrt() * fro_fast(&self.acl) + f64::EPSILON * self.hnorm;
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
    pub(super) fn shifted_lyapunov_certificate(&mut self, margin: f64) -> bool {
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
        let np = fro_fast(&self.pcert);
        self.pcert_fro = np;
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
    pub(super) fn lyapunov_decrease(&mut self, margin: f64) -> bool {
        let n = self.n;
        let np = self.pcert_fro;
        // t3 = P Acl; W = −(t3 + t3ᵀ) − 2 margin P − rounding·I, exactly symmetric (P is): its
        // lower triangle only, all the Cholesky factorization reads
        mm(n, 1.0, &self.pcert, &self.acl, 0.0, &mut self.t3);
        let round = 4.0 * n as f64 * f64::EPSILON * fro_fast(&self.acl) * np;
        let (t3, p, w) = (
            &self.t3[..n * n],
            &self.pcert[..n * n],
            &mut self.t2[..n * n],
        );
        let mut finite = true;
        for j in 0..n {
            for i in j..n {
                let v = -(t3[i + j * n] + t3[j + i * n]) - 2.0 * margin * p[i + j * n];
                let v = if i == j { v - round } else { v };
                finite &= v.is_finite();
                w[i + j * n] = v;
            }
        }
        finite && cholesky(n, w, 0.0)
    }
}

/// Relative residual below which the warm iteration counts a stalled contraction as converged:
/// [`WARM_FLOOR`], or the rounding level of the residual's evaluation when that is higher
/// (`32 n eps`: each entry of `AᵀX + XA − XGX` sums O(n) products; a 60-state closed loop
/// stalls at 1.3–4e-13 relative, where a refactorization only repeats the rounding).
fn warm_floor(n: usize) -> f64 {
    WARM_FLOOR.max(32.0 * n as f64 * f64::EPSILON)
}

//! Newton–Kleinman refinement of the CARE and its acceptance: the residual
//! `Res(X) = AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q` (and in double-double for the near-axis
//! polish), the correction `Aclᵀ Δ + Δ Acl = −Res(X)` by Bartels–Stewart, stop at the rounding
//! level; then the final checks: closed loop stable with margin `8√eps |λ| + eps ‖H‖`, relative
//! residual ≤ [`CARE_RESIDUAL_THRESHOLD`], and the reflection of unstable modes.
use super::*;

impl Care {
    /// SDA initial solution + Newton refinement.
    pub(super) fn cold(&mut self) -> Result<(), RiccatiError> {
        self.anchored = false;
        self.anchor_kept = false;
        self.sda()?;
        self.residual();
        self.newton()
    }

    /// Extra Newton steps with the residual evaluated in double-double arithmetic, for
    /// ill-conditioned problems (closed-loop eigenvalue within 1e-4 ‖Acl‖ of the imaginary axis),
    /// where the double-precision residual is too noisy to drive Newton to full accuracy. Kept
    /// only if the double-precision residual does not grow by more than 10x.
    /// `ws` holds the eigenvalues of `acl` on entry; returns whether X changed.
    pub(super) fn polish(&mut self) -> bool {
        let n = self.n;
        let minre = self
            .ws
            .wr
            .iter()
            .map(|v| v.abs())
            .fold(f64::INFINITY, f64::min);
        let scale = fro(&self.acl);
        if !(minre < 1e-4 * scale) || !(minre > 0.0) || n > POLISH_MAX_N {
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
    pub(super) fn residual_dd(&mut self) {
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

    /// Residual of the current `sol.x` with the loaded data into `res`; gain and Acl updated.
    pub(super) fn residual(&mut self) -> ResidualInfo {
        let (n, m) = (self.n, self.m);
        let x = self.sol.x.as_slice();
        // t1 = Aᵀ X
        mm(n, 1.0, &self.at, x, 0.0, &mut self.t1);
        let nax = fro_fast(&self.t1);
        // xbs = X B + S
        self.xbs.copy_from_slice(&self.s);
        gemm(n, m, n, 1.0, x, n, &self.b, n, 1.0, &mut self.xbs, n);
        // gain = R⁻¹ xbsᵀ
        let gain = self.sol.gain.as_mut_slice();
        if self.r_diag {
            // the LU solve of a diagonal R, without its zero multipliers (bit for bit the same)
            for j in 0..n {
                for k in 0..m {
                    gain[k + j * m] = self.xbs[j + k * n] / self.r_copy[k + k * m];
                }
            }
        } else {
            transpose(n, m, &self.xbs, gain);
            lu_solve(m, &self.rlu, &self.pivr, gain, n);
        }
        // quad = xbs gain (t2)
        gemm(n, n, m, 1.0, &self.xbs, n, gain, m, 0.0, &mut self.t2, n);
        symmetrize(n, &mut self.t2);
        let nquad = fro_fast(&self.t2);
        let nq = self.q_fro;
        // Res = t1 + t1ᵀ − t2 + Q is exactly symmetric (t2 and Q are, and the sum of the two
        // t1 entries commutes): the lower triangle, then both entries set to `0.5 (v + v)`, what
        // `symmetrize` makes of them (bit for bit the full evaluation and `symmetrize`)
        let (t1, t2, q, res) = (
            &self.t1[..n * n],
            &self.t2[..n * n],
            &self.q[..n * n],
            &mut self.res[..n * n],
        );
        for j in 0..n {
            res[j + j * n] = t1[j + j * n] + t1[j + j * n] - t2[j + j * n] + q[j + j * n];
            for i in (j + 1)..n {
                let v = t1[i + j * n] + t1[j + i * n] - t2[i + j * n] + q[i + j * n];
                let v = 0.5 * (v + v);
                res[i + j * n] = v;
                res[j + i * n] = v;
            }
        }
        let den = 2.0 * nax + nquad + nq;
        let rel = if den > 0.0 {
            fro_fast(&self.res) / den
        } else {
            0.0
        };
        // Acl = A − B gain
        self.acl.copy_from_slice(&self.a);
        gemm(n, n, m, -1.0, &self.b, n, gain, m, 1.0, &mut self.acl, n);
        self.sol.rel_residual = if rel.is_finite() { rel } else { f64::INFINITY };
        ResidualInfo {
            rel: self.sol.rel_residual,
        }
    }

    /// Newton–Kleinman refinement from `sol.x` (residual already evaluated).
    ///
    /// From n = [`CHORD_MIN_N`], after a full step that contracted the residual by
    /// [`CHORD_RATIO`] or more, the next step is a chord step: the correction
    /// `Acl₀ᵀ Δ + Δ Acl₀ = −Res(X)` on the closed loop `Acl₀` of the step before, whose Schur
    /// form is already in `ws` (the real Schur form is most of a step's cost at large n).
    /// `Acl − Acl₀ = −B R⁻¹ Bᵀ Δ_prev` is as small as the last correction, so the chord step
    /// contracts about as a Newton step would; one that does not help is undone and, above the
    /// residual floor [`newton_floor`], replaced by a full step. From that size the correction
    /// is solved by the symmetric Bartels–Stewart kernel (`Res(X)` is symmetric; column access
    /// only, half the work).
    pub(super) fn newton(&mut self) -> Result<(), RiccatiError> {
        let n = self.n;
        self.anchored = false; // set again only by a factorization below
        let mut rel = self.sol.rel_residual;
        if !rel.is_finite() {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "initial solution is not finite".into(),
            });
        }
        let floor = newton_floor(n);
        let mut chord = false;
        for _ in 0..MAX_NEWTON {
            if rel <= NEWTON_STOP {
                break;
            }
            for v in self.res.iter_mut() {
                *v = -*v;
            }
            if !chord {
                self.anchored = false;
                self.ws.factor(&self.acl)?;
                self.acl0.copy_from_slice(&self.acl);
                self.anchored = true;
            }
            let ws = &mut self.ws;
            let solved = if n >= CHORD_MIN_N {
                ws.solve_continuous_sym(&self.res, &mut self.dx)
            } else {
                ws.solve_continuous(&self.res, &mut self.dx)
            };
            if solved.is_err() {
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
                // no progress: restore the previous iterate; a chord step above the floor is
                // retried as a full step from the same iterate
                self.sol.x.as_mut_slice().copy_from_slice(&self.xprev);
                self.residual();
                if chord && !(rel < floor) {
                    chord = false;
                    continue;
                }
                break;
            }
            let ratio = new / rel;
            rel = new;
            if ratio > 0.5 && rel < floor {
                break;
            }
            chord = n >= CHORD_MIN_N && ratio <= CHORD_RATIO;
        }
        Ok(())
    }

    /// Final checks; `anti` selects the anti-stabilizing variant (data were loaded flipped).
    pub(super) fn finish(&mut self, anti: bool) -> Result<(), RiccatiError> {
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
        if !self.sol.x.as_slice().iter().all(|v| v.is_finite()) {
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
    pub(super) fn residual_check(&self) -> Result<(), RiccatiError> {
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
    pub(super) fn stability_violation(&self, anti: bool) -> Option<(f64, f64)> {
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
    pub(super) fn reflect_unstable(&mut self) -> bool {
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

    /// Exact line search on a Newton–Kleinman step (Benner & Byers 1998): `dx` solves
    /// `Aclᵀ N + N Acl = −Res(X)` with `Acl` the closed loop of the current `X` (residual in
    /// `res`), so `Res(X + tN) = (1 − t) Res(X) − t² N G N` exactly, and the step length
    /// `t ∈ (0, 2]` minimizing `f(t) = ‖(1 − t)R − t²V‖_F²` (`V = N G N`) is a root of the cubic
    /// `f′(t)/2 = 2γt³ + 3βt² + (α − 2β)t − α` (`α = ⟨R, R⟩`, `β = ⟨R, V⟩`, `γ = ⟨V, V⟩`).
    /// From a start far from the solution a full step overshoots (`‖N G N‖ ≈ ‖R‖`) and the
    /// residual barely drops; the damped step keeps the decrease monotone. Returns 1 when the
    /// data are not finite. Uses `t1`, `t2`.
    pub(super) fn newton_step_length(&mut self) -> f64 {
        let n = self.n;
        // V = N G N (G = B R⁻¹ Bᵀ symmetric), into t2
        mm(n, 1.0, &self.dx, &self.g, 0.0, &mut self.t1);
        mm(n, 1.0, &self.t1, &self.dx, 0.0, &mut self.t2);
        let (mut al, mut be, mut ga) = (0.0, 0.0, 0.0);
        for (r, v) in self.res.iter().zip(&self.t2) {
            al += r * r;
            be += r * v;
            ga += v * v;
        }
        step_length(al, be, ga)
    }
}

/// Relative residual below which a Newton step that lowers it by less than half ends the
/// refinement: `1e-13`, or `8 n eps` from n = 57 on. The residual's products sum n terms each,
/// and on dense data its computed value settles at a few `n eps` (the generated CARE of the
/// large-n bench: 4.5e-13 at n = 500, 8.9e-13 at n = 1000, where three more full steps moved it
/// by 0.5 %), so a fixed `1e-13` is never reached there.
pub(super) fn newton_floor(n: usize) -> f64 {
    (8.0 * n as f64 * f64::EPSILON).max(1e-13)
}

/// The minimizer over `t ∈ (0, 2]` of `f(t) = α(1 − t)² − 2β(1 − t)t² + γt⁴` (see
/// [`Care::newton_step_length`]): the candidates are the roots of `f′` in `(0, 2)` (bisection on
/// the monotone pieces of the cubic `f′/2`, split at the roots of its derivative) and `t = 2`.
pub(super) fn step_length(al: f64, be: f64, ga: f64) -> f64 {
    if !(al > 0.0) || !al.is_finite() || !be.is_finite() || !ga.is_finite() {
        return 1.0;
    }
    let f = |t: f64| al * (1.0 - t) * (1.0 - t) - 2.0 * be * (1.0 - t) * t * t + ga * t.powi(4);
    let c = |t: f64| ((2.0 * ga * t + 3.0 * be) * t + (al - 2.0 * be)) * t - al;
    // split points: roots of c′(t) = 6γt² + 6βt + (α − 2β) in (0, 2)
    let mut cuts = [0.0, 2.0, 2.0, 2.0];
    let (qa, qb, qc) = (6.0 * ga, 6.0 * be, al - 2.0 * be);
    if qa > 0.0 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let sq = disc.sqrt();
            cuts[1] = ((-qb - sq) / (2.0 * qa)).clamp(0.0, 2.0);
            cuts[2] = ((-qb + sq) / (2.0 * qa)).clamp(0.0, 2.0);
        }
    } else if qb != 0.0 {
        cuts[1] = (-qc / qb).clamp(0.0, 2.0);
    }
    cuts.sort_by(|a, b| a.total_cmp(b));
    let (mut best_t, mut best_f) = (2.0, f(2.0));
    for w in cuts.windows(2) {
        let (mut lo, mut hi) = (w[0], w[1]);
        let (clo, chi) = (c(lo), c(hi));
        if !(hi > lo && clo < 0.0 && chi >= 0.0) {
            continue; // a minimum of f lies where f′ changes sign from − to +
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if c(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let t = 0.5 * (lo + hi);
        if f(t) < best_f {
            best_t = t;
            best_f = f(t);
        }
    }
    best_t
}

#[cfg(test)]
mod tests {
    use super::step_length;

    /// `step_length` finds the global minimizer of the quartic on (0, 2] (checked against a
    /// grid of 20001 points, to the grid's resolution in f), for coefficients of both signs of
    /// β and magnitudes 1e-6 – 1e6 (a fixed-seed LCG).
    #[test]
    fn step_length_minimizes_the_quartic_on_0_2() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut unif = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let al = 10f64.powf(12.0 * unif() - 6.0);
            let ga = 10f64.powf(12.0 * unif() - 6.0);
            // |β| ≤ √(αγ) (Cauchy–Schwarz for ⟨R, V⟩)
            let be = (2.0 * unif() - 1.0) * (al * ga).sqrt();
            let f = |t: f64| al * (1.0 - t).powi(2) - 2.0 * be * (1.0 - t) * t * t + ga * t.powi(4);
            let t = step_length(al, be, ga);
            assert!(t > 0.0 && t <= 2.0, "t = {t}");
            let grid = (1..=20000)
                .map(|i| f(i as f64 * 1e-4))
                .fold(f64::INFINITY, f64::min);
            let scale = al.max(ga);
            assert!(
                f(t) <= grid + 1e-9 * scale,
                "α {al:e} β {be:e} γ {ga:e}: f({t}) = {:e} > grid min {grid:e}",
                f(t)
            );
            assert!(f(t) < al, "no decrease: α {al:e} β {be:e} γ {ga:e}");
        }
        // V = 0: the full Newton step is exact
        assert!((step_length(1.0, 0.0, 0.0) - 1.0).abs() < 1e-12);
    }
}

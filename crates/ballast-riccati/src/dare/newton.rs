//! Newton–Hewer refinement of the DARE and its acceptance: the residual
//! `Res(X) = AᵀXA − X − (AᵀXB + S)(BᵀXB + R)⁻¹(BᵀXA + Sᵀ) + Q` (in double-double for the
//! polish), the correction `Aclᵀ Δ Acl − Δ = −Res(X)` by a Bartels–Stewart Stein solver; the
//! final checks (spectral radius of the closed loop below `1 − margin`, relative residual ≤
//! [`DARE_RESIDUAL_THRESHOLD`]) and the reflection of unstable modes.
use super::*;

impl Dare {
    pub(super) fn cold(&mut self) -> Result<(), RiccatiError> {
        let n = self.n;
        self.anchored = false;
        self.anchor_kept = false;
        self.fold();
        let ng = fro(&self.g);
        let nq = fro(&self.qr);
        if nq == 0.0 {
            self.sol.x.fill(0.0);
        } else {
            let alpha = if ng > 0.0 { (nq / ng).sqrt() } else { 1.0 };
            self.e.copy_from_slice(&self.ar);
            for i in 0..n * n {
                self.gk[i] = alpha * self.g[i];
                self.hk[i] = self.qr[i] / alpha;
            }
            let it = doubling(
                n,
                &mut self.e,
                &mut self.gk,
                &mut self.hk,
                &mut self.w,
                &mut self.rhs,
                &mut self.t1,
                &mut self.t2,
                &mut self.t3,
                &mut self.piv,
            )?;
            self.sol.iterations += it;
            for (x, h) in self.sol.x.as_mut_slice().iter_mut().zip(&self.hk) {
                *x = alpha * h;
            }
        }
        if self.shift != 0.0 {
            for i in 0..n {
                self.sol.x[(i, i)] += self.shift;
            }
        }
        symmetrize(n, self.sol.x.as_mut_slice());
        self.residual();
        self.newton()
    }

    /// Residual of `sol.x` on the original data into `res`; gain and Acl updated.
    pub(super) fn residual(&mut self) -> f64 {
        let (n, m) = (self.n, self.m);
        let nn = n * n;
        let x = self.sol.x.as_slice();
        // [X A | X B] = X [A | B]; [Aᵀ X A | Aᵀ X B] = Aᵀ [X A | X B] (one product each)
        gemm(n, n + m, n, 1.0, x, n, &self.ab, n, 0.0, &mut self.xab, n);
        gemm(
            n,
            n + m,
            n,
            1.0,
            &self.at,
            n,
            &self.xab,
            n,
            0.0,
            &mut self.axab,
            n,
        );
        let (axa, axb) = self.axab.split_at_mut(nn);
        symmetrize(n, axa);
        let naxa = fro_fast(axa);
        // wm = Bᵀ X B + R; axbs = Aᵀ X B + S
        let xb = &self.xab[nn..];
        self.wm.copy_from_slice(&self.r);
        gemm(m, m, n, 1.0, &self.bt, m, xb, n, 1.0, &mut self.wm, m);
        symmetrize(m, &mut self.wm);
        for ((d, p), s) in self.axbs.iter_mut().zip(axb.iter()).zip(&self.s) {
            *d = p + s;
        }
        self.wm_rcond = lu_factor(m, &mut self.wm, &mut self.pivm);
        let gain = self.sol.gain.as_mut_slice();
        transpose(n, m, &self.axbs, gain);
        if !(self.wm_rcond > 0.0) {
            gain.fill(f64::NAN);
        } else if m == 1 {
            // the 1 x 1 LU solve: a division by its pivot
            let w = self.wm[0];
            for g in gain.iter_mut() {
                *g /= w;
            }
        } else {
            lu_solve(m, &self.wm, &self.pivm, gain, n);
        }
        // quad = axbs gain (t3)
        gemm(n, n, m, 1.0, &self.axbs, n, gain, m, 0.0, &mut self.t3, n);
        symmetrize(n, &mut self.t3);
        let nquad = fro_fast(&self.t3);
        let nx = fro_fast(x);
        let axa = &self.axab[..nn];
        for i in 0..nn {
            self.res[i] = axa[i] - x[i] - self.t3[i] + self.q[i];
        }
        let den = naxa + nx + nquad + self.q_fro;
        self.res_den = if den > 0.0 { den } else { f64::INFINITY };
        let rel = if den > 0.0 {
            fro_fast(&self.res) / den
        } else {
            0.0
        };
        self.acl.copy_from_slice(&self.a);
        gemm(n, n, m, -1.0, &self.b, n, gain, m, 1.0, &mut self.acl, n);
        self.sol.rel_residual = if rel.is_finite() { rel } else { f64::INFINITY };
        self.sol.rel_residual
    }

    pub(super) fn newton(&mut self) -> Result<(), RiccatiError> {
        let n = self.n;
        // an anchor for the final certificate only from a factorization of this run
        self.anchored = false;
        let mut rel = self.sol.rel_residual;
        if !rel.is_finite() {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "initial solution is not finite (BᵀXB + R singular?)".into(),
            });
        }
        self.stalled_dx_rel = 0.0;
        self.newton_err_est = 0.0;
        for _ in 0..MAX_NEWTON {
            if rel <= NEWTON_STOP {
                break;
            }
            for v in self.res.iter_mut() {
                *v = -*v;
            }
            self.anchored = false;
            self.ws.factor(&self.acl)?;
            self.anchored = true;
            if self.ws.solve_discrete(&self.res, &mut self.dx).is_err() {
                return Err(RiccatiError::NoStabilizingSolution {
                    reason: "closed-loop Stein operator is singular (eigenvalues on the unit \
                             circle)"
                        .into(),
                });
            }
            let dx_rel =
                fro_fast(&self.dx) / fro_fast(self.sol.x.as_slice()).max(f64::MIN_POSITIVE);
            self.xprev.copy_from_slice(self.sol.x.as_slice());
            add_symmetric(n, self.sol.x.as_mut_slice(), &self.dx);
            self.sol.iterations += 1;
            let new = self.residual();
            if !(new < rel) {
                // a rejected step: its size measures what the double residual cannot resolve
                self.stalled_dx_rel = dx_rel;
                self.sol.x.as_mut_slice().copy_from_slice(&self.xprev);
                self.residual();
                break;
            }
            // sensitivity of X to the residual seen by this step: error estimate of the result
            self.newton_err_est = dx_rel / rel * new;
            let ratio = new / rel;
            rel = new;
            if ratio > 0.5 && rel < 1e-13 {
                break;
            }
        }
        Ok(())
    }

    pub(super) fn finish(&mut self) -> Result<(), RiccatiError> {
        if !self.sol.x.iter().all(|v| v.is_finite()) {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "iteration diverged (non-finite solution)".into(),
            });
        }
        if !(self.wm_rcond > 1e-14) {
            return Err(RiccatiError::InvalidR {
                reason: "BᵀXB + R is singular at the solution".into(),
            });
        }
        self.polish();
        // Certified without a further eigenvalue computation when the last factored closed loop
        // (a Newton step's, one correction earlier; its eigenvalues come with its Schur form) is
        // stable with the margin and its Stein function proves the final closed loop stable with
        // it ([`Dare::stein_certificate`]); otherwise the eigenvalues decide.
        if std::mem::replace(&mut self.anchored, false) {
            let rho0 = self.ws.spectral_radius();
            if rho0 < 1.0 - self.stability_margin() && self.stein_certificate() {
                self.sol.closed_loop_spectral_radius = rho0;
                return self.residual_check();
            }
        }
        self.ws.eigenvalues(&self.acl)?;
        let mut rho = self.ws.spectral_radius();
        if !(rho < 1.0 - margin()) && rho > 1.0 + margin() && self.reflect_unstable() {
            // a non-stabilizing solution was found: its modes outside the unit circle were
            // reflected and Newton re-run (see `Dare::reflect_unstable`)
            self.ws.eigenvalues(&self.acl)?;
            rho = self.ws.spectral_radius();
        }
        self.sol.closed_loop_spectral_radius = rho;
        let margin = self.stability_margin();
        if !(rho < 1.0 - margin) {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: format!(
                    "closed-loop spectral radius {rho} is not below 1 − {margin:e} (symplectic \
                     eigenvalues on or near the unit circle, or an unstabilizable mode)"
                ),
            });
        }
        self.residual_check()
    }

    /// [`RiccatiError::ResidualTooLarge`] above [`Dare::residual_threshold`].
    fn residual_check(&self) -> Result<(), RiccatiError> {
        let threshold = self.residual_threshold();
        if !(self.sol.rel_residual <= threshold) {
            return Err(RiccatiError::ResidualTooLarge {
                rel_residual: self.sol.rel_residual,
                threshold,
            });
        }
        Ok(())
    }

    /// Acceptance threshold for the relative residual: [`DARE_RESIDUAL_THRESHOLD`], or, if
    /// larger, 10x the residual that rounding the solution to double precision alone can cause.
    /// Near the solution `Res(X + E) ≈ AclᵀEAcl − E`, so a componentwise rounding `‖E‖ ≤ eps‖X‖`
    /// gives up to `eps (‖Acl‖² + 1)‖X‖ / den` (`den` the residual's denominator). With a large,
    /// strongly non-normal closed loop this exceeds 1e-8 (a nearly uncontrollable unstable mode
    /// with `‖Acl‖_F = 1.2e5`: the correctly rounded solution has relative residual 1.5e-8).
    pub(super) fn residual_threshold(&self) -> f64 {
        let nacl = fro_fast(&self.acl);
        let floor =
            f64::EPSILON * (nacl * nacl + 1.0) * fro_fast(self.sol.x.as_slice()) / self.res_den;
        if floor.is_finite() {
            DARE_RESIDUAL_THRESHOLD.max(10.0 * floor)
        } else {
            DARE_RESIDUAL_THRESHOLD
        }
    }

    /// Newton steps with the residual in double-double arithmetic ([`Dare::residual_dd`]) and the
    /// Stein correction `AclᵀΔAcl − Δ = −Res(X)` in double: mixed-precision iterative refinement,
    /// which contracts the error by about `‖Ω⁻¹‖ ‖Acl‖² eps` per step, so it reaches the
    /// accuracy of the rounded solution whenever that is below one. Runs only when the
    /// double-precision Newton left a relative residual above `64 eps`, stopped on a rejected
    /// correction above `1e-12 ‖X‖`, or its last step's sensitivity `(‖Δ‖/‖X‖)/ρ_before` times the
    /// final residual `ρ_after` (an error estimate) is above 1e-13 — an ill-conditioned problem
    /// whose double residual is too noisy (a 23-state DARE with tiny Q: residual 5e-16, error
    /// 4e-7, estimate 5e-9; well-conditioned random cases estimate ~1e-15);
    /// reports the double-double residual, which is the residual of the returned X to working
    /// accuracy. Kept only if that residual does not grow.
    pub(super) fn polish(&mut self) {
        let n = self.n;
        if !(self.sol.rel_residual > 64.0 * f64::EPSILON
            || self.stalled_dx_rel > 1e-12
            || self.newton_err_est > 1e-13)
            || !(self.wm_rcond > 1e-14)
        {
            return;
        }
        let rel0 = self.residual_dd();
        if !rel0.is_finite() {
            self.residual();
            return;
        }
        // Newton may raise the residual while it removes the error (an ill-conditioned problem:
        // residual 1e-14 with error 5e-6 on a 23-state DARE with tiny Q, where the first step
        // gives 2e-13 and the second 3e-17), so steps continue while the correction contracts;
        // the result is kept only if it ends with a residual no larger than the start's.
        let mut rel = rel0;
        let mut prev_dx = f64::INFINITY;
        self.xprev.copy_from_slice(self.sol.x.as_slice());
        for _ in 0..8 {
            for v in self.res.iter_mut() {
                *v = -*v;
            }
            self.anchored = false;
            if self.ws.factor(&self.acl).is_err() {
                break;
            }
            self.anchored = true;
            if self.ws.solve_discrete(&self.res, &mut self.dx).is_err() {
                break;
            }
            let ndx = fro(&self.dx);
            if !(ndx < 0.5 * prev_dx) {
                break; // at the noise floor of the correction
            }
            prev_dx = ndx;
            add_symmetric(n, self.sol.x.as_mut_slice(), &self.dx);
            self.sol.iterations += 1;
            rel = self.residual_dd();
            if !rel.is_finite() || ndx <= 1e-15 * fro(self.sol.x.as_slice()) {
                break;
            }
        }
        if !(rel <= rel0) {
            self.sol.x.as_mut_slice().copy_from_slice(&self.xprev);
            rel = self.residual_dd();
        }
        // gain, closed loop and the factorization of BᵀXB + R in double at the final X; the
        // reported residual is the double-double one
        self.residual();
        self.sol.rel_residual = rel;
    }

    /// Relative residual of `sol.x` with the products and sums in double-double arithmetic,
    /// into `res` (rounded to double); `gain`/`acl` are those of [`Dare::residual`] at the same
    /// X, the gain refined by one step against the double-double `BᵀXB + R` and `AᵀXB + S`.
    pub(super) fn residual_dd(&mut self) -> f64 {
        let (n, m) = (self.n, self.m);
        self.residual();
        if !(self.wm_rcond > 0.0) {
            return f64::INFINITY;
        }
        let x = self.sol.x.as_slice();
        // T = X A (hi t1, lo xa_lo); XB (xb, xb_lo); W = R + Bᵀ XB; AXBS = S + Aᵀ XB
        dd_product(
            n,
            n,
            n,
            x,
            false,
            &self.a,
            None,
            None,
            &mut self.t1,
            &mut self.xa_lo,
        );
        dd_product(
            n,
            m,
            n,
            x,
            false,
            &self.b,
            None,
            None,
            &mut self.xb,
            &mut self.xb_lo,
        );
        let xb_lo = Some(&self.xb_lo[..]);
        dd_product(
            m,
            m,
            n,
            &self.b,
            true,
            &self.xb,
            xb_lo,
            Some(&self.r),
            &mut self.wdd,
            &mut self.wdd_lo,
        );
        dd_product(
            n,
            m,
            n,
            &self.a,
            true,
            &self.xb,
            xb_lo,
            Some(&self.s),
            &mut self.axbs,
            &mut self.axbs_lo,
        );
        // gain g0 = W⁻¹ AXBSᵀ (LU of the double W from `residual`), refined: g1 = W⁻¹(AXBSᵀ − W g0)
        let gain = self.sol.gain.as_mut_slice();
        let w = (&self.wdd[..], Some(&self.wdd_lo[..]));
        let f = (&self.axbs[..], &self.axbs_lo[..]);
        dd_refined_gain(
            n,
            m,
            f.0,
            f.1,
            w.0,
            w.1,
            (&self.wm, &self.pivm),
            gain,
            &mut self.gain_lo,
        );
        // Res = Aᵀ T − X − AXBS gain + Q
        for j in 0..n {
            for i in 0..n {
                let (mut hi, mut lo) = (self.q[i + j * n], 0.0);
                let (h, l) = two_sum(hi, -x[i + j * n]);
                hi = h;
                lo += l;
                for k in 0..n {
                    let aki = self.a[k + i * n];
                    dd_fma(&mut hi, &mut lo, aki, self.t1[k + j * n]);
                    lo += aki * self.xa_lo[k + j * n];
                }
                for k in 0..m {
                    let (h, l) = (self.axbs[i + k * n], self.axbs_lo[i + k * n]);
                    let (g0, g1) = (gain[k + j * m], self.gain_lo[k + j * m]);
                    dd_fma(&mut hi, &mut lo, -h, g0);
                    lo -= h * g1 + l * g0;
                }
                self.res[i + j * n] = hi + lo;
            }
        }
        symmetrize(n, &mut self.res);
        let rel = fro(&self.res) / self.res_den;
        if rel.is_finite() {
            rel
        } else {
            f64::INFINITY
        }
    }
    /// Margin below 1 that the closed-loop spectral radius must keep: `√eps` (a defective
    /// symplectic pair on the unit circle is perturbed by `O(√eps)` in floating point), weighted
    /// by how much the feedback can move eigenvalues at all, `φ = ‖B‖_F‖K‖_F/‖Acl‖_F` (at most
    /// 1), plus the rounding floor `64 eps (1 + ‖Acl‖_F)`. A mode that the data put close to the
    /// circle and a tiny feedback leaves there is accepted (DAREX 2.5 with τ = 1e9: `B = 1e-9`,
    /// `φ ≈ 6e-10`, spectral radius `1 − 2.2e-9`); with an O(1) feedback the margin is `√eps`.
    pub(super) fn stability_margin(&self) -> f64 {
        let nacl = fro_fast(&self.acl);
        let phi = if nacl > 0.0 {
            (fro_fast(&self.b) * fro_fast(self.sol.gain.as_slice()) / nacl).min(1.0)
        } else {
            1.0
        };
        let phi = if phi.is_finite() { phi } else { 1.0 };
        margin() * phi + 64.0 * f64::EPSILON * (1.0 + nacl)
    }

    /// Discrete Bernoulli correction of a non-stabilizing solution `X₁` (closed loop `Acl₁` with
    /// eigenvalues outside the unit circle): `D = X₊ − X₁` solves the DARE with `A = Acl₁`,
    /// `Q = 0`, `R̂ = R + BᵀX₁B`; on the left invariant subspace `W` of the outside eigenvalues
    /// (`Wᵀ Acl₁ = L Wᵀ`) it is `D = W P⁻¹ Wᵀ` with `L P Lᵀ − P = Wᵀ B R̂⁻¹ Bᵀ W` (from
    /// `M = Lᵀ(M⁻¹ + Gw)⁻¹L`, `P = M⁻¹`), which reflects those eigenvalues to `1/λ̄`. `W` from the
    /// Cayley transform `(Acl₁ − I)⁻¹(Acl₁ + I)` (see [`crate::reflect::reflection_correction`]).
    /// Then Newton is re-run. Allocates (a fallback path only); false if not applicable.
    pub(super) fn reflect_unstable(&mut self) -> bool {
        let (n, m) = (self.n, self.m);
        let acl = DMatrix::from_column_slice(n, n, &self.acl);
        let b = DMatrix::from_column_slice(n, m, &self.b);
        let r = DMatrix::from_column_slice(m, m, &self.r);
        let rhat = &r + b.transpose() * &self.sol.x * &b;
        let Some(rhat_inv) = rhat.try_inverse() else {
            return false;
        };
        let g = &b * rhat_inv * b.transpose();
        let eye = DMatrix::<f64>::identity(n, n);
        let Some(cayley) = (&acl - &eye)
            .lu()
            .solve(&(&acl + &eye))
            .filter(|c| c.iter().all(|v| v.is_finite()))
        else {
            return false;
        };
        let Some(d) = reflection_correction(&cayley, &acl, &g, true) else {
            return false;
        };

        add_symmetric(n, self.sol.x.as_mut_slice(), d.as_slice());
        self.residual();
        self.newton().is_ok()
    }
}

//! Loading a CARE: validation of (A, B, Q, R, S), R's LU and Cholesky factors, the folding of
//! the cross term `Ar = A − B R⁻¹ Sᵀ`, `G = B R⁻¹ Bᵀ`, `Qr = Q − S R⁻¹ Sᵀ` and the Hamiltonian
//! norm `‖Ar‖ + √(‖G‖ ‖Qr‖)`; the weights once ([`Care::set_weights`]) or per solve; and the
//! rescaled-retry hooks ([`crate::rescale::Rescalable`]).
use super::*;

impl Care {
    /// Validate and copy data; `sign = −1` flips A and S.
    pub(super) fn load(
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
    pub(super) fn load_ab(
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
        self.q_fro = w.q_fro;
        self.s.copy_from_slice(&w.s_buf);
        self.rl.copy_from_slice(&w.rl);
        self.rlu.copy_from_slice(&w.rlu);
        self.r_copy.copy_from_slice(&w.r_copy);
        self.pivr.copy_from_slice(&w.pivr);
        self.r_diag = is_diagonal(self.m, &self.r_copy);
        self.load_system(a, b, 1.0);
        Ok(())
    }

    /// Copy the (validated) weights into the working buffers and factor R.
    pub(super) fn load_weights(
        &mut self,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        sign: f64,
    ) -> Result<(), RiccatiError> {
        let m = self.m;
        self.q.copy_from_slice(q.as_slice());
        symmetrize(self.n, &mut self.q);
        self.q_fro = fro_fast(&self.q);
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
        self.r_diag = is_diagonal(m, &self.r_copy);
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
    pub(super) fn load_system(&mut self, a: &DMatrix<f64>, b: &DMatrix<f64>, sign: f64) {
        let (n, m) = (self.n, self.m);
        for (d, v) in self.a.iter_mut().zip(a.as_slice()) {
            *d = sign * v;
        }
        transpose(n, n, &self.a, &mut self.at);
        self.b.copy_from_slice(b.as_slice());
        let nq = if self.r_diag && self.s.iter().all(|v| *v == 0.0) {
            // diagonal R, no cross term (the SDRE's usual weights): `R⁻¹Bᵀ` by divisions and
            // `Ar = A`, `Qr = Q` directly, without the Cholesky solves of the general folding
            for j in 0..n {
                for k in 0..m {
                    self.mn[k + j * m] = self.b[j + k * n] / self.r_copy[k + k * m];
                }
            }
            gemm(n, n, m, 1.0, &self.b, n, &self.mn, m, 0.0, &mut self.g, n);
            symmetrize(n, &mut self.g);
            self.mn2.fill(0.0);
            self.ar.copy_from_slice(&self.a);
            self.qr.copy_from_slice(&self.q);
            // ‖Qr‖ = ‖Q‖ (the same entries)
            self.q_fro
        } else {
            self.fold();
            fro_fast(&self.qr)
        };
        let (na, ng) = (fro_fast(&self.ar), fro_fast(&self.g));
        self.hnorm = na + (ng * nq).sqrt();
        self.sol.iterations = 0;
    }

    /// The cross-term folding of the loaded data ([`fold_cross_term`]).
    fn fold(&mut self) {
        let (n, m) = (self.n, self.m);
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
    }
}

/// Whether the m x m `r` (column-major) is diagonal: then `R⁻¹` applies as divisions by its
/// diagonal, exactly what the LU solve computes (no pivoting, zero multipliers).
fn is_diagonal(m: usize, r: &[f64]) -> bool {
    (0..m).all(|j| (0..m).all(|i| i == j || r[i + j * m] == 0.0))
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

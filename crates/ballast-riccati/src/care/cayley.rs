//! The CARE's cold start: the scaled (`X = αY`, `α = √(‖Qr‖/‖G‖)`) Hamiltonian, Cayley
//! transformed with a shift `γ > 0`, `(E, G, H)` of the structure-preserving doubling algorithm,
//! then [`crate::sda::doubling`] to `H → Y`.
use super::*;

impl Care {
    /// Structure-preserving doubling on the Cayley-transformed, scaled Hamiltonian.
    pub(super) fn sda(&mut self) -> Result<(), RiccatiError> {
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
    pub(super) fn sda_init(&mut self, gamma: f64) -> bool {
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
    pub(super) fn doubling(&mut self) -> Result<usize, RiccatiError> {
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
}

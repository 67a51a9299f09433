//! Bartels–Stewart kernels on a real Schur form `M = U T Uᵀ`: `Mᵀ X + X M = C` (general and
//! symmetric `C`) and `Mᵀ X M − X = C`, solved block by block on the quasi-triangular `T`
//! (1x1 and 2x2 diagonal blocks; Kronecker systems of size ≤ 4 with complete pivoting), then
//! `X = U Y Uᵀ`. A (numerically) singular operator (`λi + λj ≈ 0`, `λi λj ≈ 1`) is an error.
use super::small::{block_kron, block_size, small_solve};
use super::stein::{quasi_stein_sym, stein_scratch};
use super::sym::{lyap_sym_scratch, quasi_lyap_sym};
use crate::RiccatiError;
use ballast_linalg::{fro, hessenberg, hessenberg_scratch, mm, schur_hqr, transpose};

/// Workspace of the Schur-based solvers for `Mᵀ X + X M = C` and `Mᵀ X M − X = C`.
pub(crate) struct SchurLyap {
    n: usize,
    pub(crate) t: Vec<f64>,
    /// work array of [`SchurLyap::eigenvalues`], so that an eigenvalue computation leaves the
    /// factorization (`t`, `u`) of the last [`SchurLyap::factor`] intact
    te: Vec<f64>,
    u: Vec<f64>,
    ut: Vec<f64>,
    c: Vec<f64>,
    tmp: Vec<f64>,
    wrow: Vec<f64>,
    v: Vec<f64>,
    w: Vec<f64>,
    pub(crate) wr: Vec<f64>,
    pub(crate) wi: Vec<f64>,
    tnorm: f64,
    /// largest magnitude inside the diagonal blocks of `t` (the entries of the small Kronecker
    /// systems of the Stein solve)
    tdiag: f64,
}

impl SchurLyap {
    pub(crate) fn new(n: usize) -> Self {
        SchurLyap {
            n,
            t: vec![0.0; n * n],
            te: vec![0.0; n * n],
            u: vec![0.0; n * n],
            ut: vec![0.0; n * n],
            c: vec![0.0; n * n],
            tmp: vec![0.0; n * n],
            wrow: vec![0.0; (n * n).max(stein_scratch(n)).max(lyap_sym_scratch(n))],
            // the blocked Hessenberg reduction's scratch from n = 128 (n below)
            v: vec![0.0; hessenberg_scratch(n)],
            w: vec![0.0; hessenberg_scratch(n)],
            wr: vec![0.0; n],
            wi: vec![0.0; n],
            tnorm: 0.0,
            tdiag: 0.0,
        }
    }

    /// Real Schur form of `m` (n x n, column-major): `m = U T Uᵀ`.
    pub(crate) fn factor(&mut self, m: &[f64]) -> Result<(), RiccatiError> {
        let n = self.n;
        self.t.copy_from_slice(&m[..n * n]);
        hessenberg(n, &mut self.t, Some(&mut self.u), &mut self.v, &mut self.w);
        if !schur_hqr(
            n,
            &mut self.t,
            Some(&mut self.u),
            &mut self.wr,
            &mut self.wi,
        ) {
            return Err(RiccatiError::NoConvergence {
                iterations: 30 * n.max(10),
                reason: "real Schur QR iteration did not converge".into(),
            });
        }
        transpose(n, n, &self.u, &mut self.ut);
        self.tnorm = fro(&self.t);
        let mut tdiag = 0.0f64;
        let mut i = 0;
        while i < n {
            let p = block_size(n, &self.t, i);
            for c in i..i + p {
                for r in i..i + p {
                    tdiag = tdiag.max(self.t[r + c * n].abs());
                }
            }
            i += p;
        }
        self.tdiag = tdiag;
        Ok(())
    }

    /// The real Schur form of `Mᵀ` from `other`'s of `M` (`M = U T Uᵀ`), without a new
    /// factorization: `Mᵀ = (U J)(J Tᵀ J)(U J)ᵀ` with `J` the reversal permutation, and
    /// `J Tᵀ J` is again upper quasi-triangular (the diagonal blocks in reverse order, each
    /// transposed and reversed). O(n²) copies; then `solve_continuous_sym` solves
    /// `M X + X Mᵀ = C` with `other`'s factorization. Only the quasi-triangle of `other.t`
    /// is read (the entries below it are written as zeros).
    pub(crate) fn transpose_of(&mut self, other: &SchurLyap) {
        let n = self.n;
        debug_assert_eq!(other.n, n);
        let t = &other.t;
        for c in 0..n {
            for r in 0..n {
                // T'(r, c) = T(n−1−c, n−1−r); inside the quasi-triangle of T' iff r ≤ c + 1
                self.t[r + c * n] = if r <= c + 1 {
                    t[(n - 1 - c) + (n - 1 - r) * n]
                } else {
                    0.0
                };
            }
        }
        for c in 0..n {
            let src = &other.u[(n - 1 - c) * n..(n - c) * n];
            self.u[c * n..(c + 1) * n].copy_from_slice(src);
        }
        transpose(n, n, &self.u, &mut self.ut);
        for i in 0..n {
            self.wr[i] = other.wr[n - 1 - i];
            self.wi[i] = other.wi[n - 1 - i];
        }
        self.tnorm = other.tnorm;
        self.tdiag = other.tdiag;
    }

    /// Eigenvalues only (no Schur vectors) of `m`; results in `wr`, `wi`. The factorization of
    /// the last [`SchurLyap::factor`] stays usable by the solvers.
    pub(crate) fn eigenvalues(&mut self, m: &[f64]) -> Result<(), RiccatiError> {
        let n = self.n;
        self.te.copy_from_slice(&m[..n * n]);
        hessenberg(n, &mut self.te, None, &mut self.v, &mut self.w);
        if !schur_hqr(n, &mut self.te, None, &mut self.wr, &mut self.wi) {
            return Err(RiccatiError::NoConvergence {
                iterations: 30 * n.max(10),
                reason: "eigenvalue QR iteration did not converge".into(),
            });
        }
        Ok(())
    }

    /// The orthogonal Schur vectors `U` (column-major n × n) of the last [`SchurLyap::factor`].
    pub(crate) fn vectors(&self) -> &[f64] {
        &self.u
    }

    /// max Re λ of the last factored / eigenvalue matrix.
    pub(crate) fn max_real(&self) -> f64 {
        self.wr.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// max |λ| of the last factored / eigenvalue matrix.
    pub(crate) fn spectral_radius(&self) -> f64 {
        self.wr
            .iter()
            .zip(&self.wi)
            .map(|(a, b)| a.hypot(*b))
            .fold(0.0, f64::max)
    }

    fn load_schur_coords(&mut self, cin: &[f64]) {
        let n = self.n;
        mm(n, 1.0, cin, &self.u, 0.0, &mut self.tmp);
        mm(n, 1.0, &self.ut, &self.tmp, 0.0, &mut self.c);
    }

    fn back_from_schur_coords(&mut self, out: &mut [f64]) {
        let n = self.n;
        mm(n, 1.0, &self.u, &self.c, 0.0, &mut self.tmp);
        mm(n, 1.0, &self.tmp, &self.ut, 0.0, out);
    }

    /// Solve `Mᵀ X + X M = C` with the factored `M`; `out` receives X.
    pub(crate) fn solve_continuous(
        &mut self,
        cin: &[f64],
        out: &mut [f64],
    ) -> Result<(), RiccatiError> {
        self.load_schur_coords(cin);
        let n = self.n;
        let tol = 8.0 * f64::EPSILON * self.tnorm.max(f64::MIN_POSITIVE);
        quasi_sylvester(n, &self.t, &mut self.c, false, tol, &mut self.wrow)?;
        self.back_from_schur_coords(out);
        Ok(())
    }

    /// As [`SchurLyap::solve_continuous`] for a symmetric `C` (only its lower triangle is read
    /// through the Schur coordinates): computes the upper block triangle of `Y` and mirrors it,
    /// about half the work of the general solver. `out` receives the symmetric X.
    pub(crate) fn solve_continuous_sym(
        &mut self,
        cin: &[f64],
        out: &mut [f64],
    ) -> Result<(), RiccatiError> {
        self.load_schur_coords(cin);
        let n = self.n;
        let tol = 8.0 * f64::EPSILON * self.tnorm.max(f64::MIN_POSITIVE);
        quasi_lyap_sym(n, &self.t, &mut self.c, tol, &mut self.wrow)?;
        self.back_from_schur_coords(out);
        Ok(())
    }

    /// Solve `Mᵀ X M − X = C` for symmetric `C` with the factored `M` (the symmetric Stein
    /// kernel [`quasi_stein_sym`] in Schur coordinates; only the lower triangle of `Uᵀ C U` is
    /// read); `out` receives the symmetric X.
    pub(crate) fn solve_discrete(
        &mut self,
        cin: &[f64],
        out: &mut [f64],
    ) -> Result<(), RiccatiError> {
        self.load_schur_coords(cin);
        let n = self.n;
        let tol = self.stein_tol();
        quasi_stein_sym(n, &self.t, &mut self.c, tol, &mut self.wrow)?;
        self.back_from_schur_coords(out);
        Ok(())
    }

    /// Pivot threshold of the Stein kernels: the pivots of the small Kronecker systems are
    /// `tᵢᵢ tⱼⱼ − 1`-like, so their rounding is relative to the diagonal blocks, not to ‖T‖ (a
    /// strongly non-normal closed loop, e.g. a nearly uncontrollable mode, has ‖T‖ ≫ its
    /// eigenvalues).
    fn stein_tol(&self) -> f64 {
        8.0 * f64::EPSILON * (1.0 + self.tdiag * self.tdiag)
    }

    /// The general (non-symmetric `C`) recurrence for `Mᵀ X M − X = C`, kept as the reference
    /// of the symmetric kernel's test.
    #[cfg(test)]
    pub(crate) fn solve_discrete_general(
        &mut self,
        cin: &[f64],
        out: &mut [f64],
    ) -> Result<(), RiccatiError> {
        self.load_schur_coords(cin);
        let n = self.n;
        let tol = self.stein_tol();
        quasi_sylvester(n, &self.t, &mut self.c, true, tol, &mut self.wrow)?;
        self.back_from_schur_coords(out);
        Ok(())
    }
}

/// Solve in place `Tᵀ Y + Y T = C` (`discrete = false`) or `Tᵀ Y T − Y = C` (`discrete = true`)
/// for upper quasi-triangular `T`. `c` is overwritten with `Y`. `wrow` is n x n scratch
/// (rows of `Y T`).
fn quasi_sylvester(
    n: usize,
    t: &[f64],
    c: &mut [f64],
    discrete: bool,
    tol: f64,
    wrow: &mut [f64],
) -> Result<(), RiccatiError> {
    let tt = |i: usize, j: usize| t[i + j * n];
    let mut i0 = 0;
    while i0 < n {
        let p = block_size(n, t, i0);
        let mut j0 = 0;
        while j0 < n {
            let q = block_size(n, t, j0);
            // right-hand side of block (I, J)
            let mut rhs = [0.0f64; 4];
            for cc in 0..q {
                for rr in 0..p {
                    let (r, col) = (i0 + rr, j0 + cc);
                    let mut v = c[r + col * n];
                    if !discrete {
                        // Σ_{k<i0} T(k,r) Y(k,c)
                        let mut s = 0.0;
                        for k in 0..i0 {
                            s += tt(k, r) * c[k + col * n];
                        }
                        // Σ_{l<j0} Y(r,l) T(l,c)
                        for l in 0..j0 {
                            s += c[r + l * n] * tt(l, col);
                        }
                        v -= s;
                    } else {
                        // Σ_{k<i0} T(k,r) W(k,c), W = Y T (rows done)
                        let mut s = 0.0;
                        for k in 0..i0 {
                            s += tt(k, r) * wrow[k + col * n];
                        }
                        // Σ_{k∈I} T(k,r) Σ_{l<j0} Y(k,l) T(l,c)
                        for kk in 0..p {
                            let k = i0 + kk;
                            let tkr = tt(k, r);
                            if tkr != 0.0 {
                                let mut vv = 0.0;
                                let lmax = j0.min(col + 2);
                                for l in 0..lmax {
                                    vv += c[k + l * n] * tt(l, col);
                                }
                                s += tkr * vv;
                            }
                        }
                        v -= s;
                    }
                    rhs[rr + cc * p] = v;
                }
            }
            // small Kronecker system
            let dim = p * q;
            let mut kmat = block_kron(n, t, (i0, p), (j0, q), discrete);
            let sol = small_solve(dim, &mut kmat, &mut rhs, tol).ok_or_else(|| {
                RiccatiError::SingularOperator {
                    operator: if discrete { "stein" } else { "lyapunov" },
                    reason: format!(
                        "eigenvalues at blocks {i0} and {j0} give a (numerically) singular operator \
                         ({} )",
                        if discrete { "λi λj ≈ 1" } else { "λi + λj ≈ 0" }
                    ),
                }
            })?;
            for cc in 0..q {
                for rr in 0..p {
                    c[i0 + rr + (j0 + cc) * n] = sol[rr + cc * p];
                }
            }
            j0 += q;
        }
        if discrete {
            // rows of W = Y T for rows of block I
            for rr in 0..p {
                let r = i0 + rr;
                for col in 0..n {
                    let lmax = (col + 2).min(n);
                    let mut s = 0.0;
                    for l in 0..lmax {
                        s += c[r + l * n] * tt(l, col);
                    }
                    wrow[r + col * n] = s;
                }
            }
        }
        i0 += p;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// Through the Schur form of a general matrix (complex pairs, non-normal): the symmetric
    /// kernel and the general recurrence solve the same equation, so they agree to rounding
    /// (1e-13 relative), and the result solves `Mᵀ X M − X = C` to 1e-13.
    #[test]
    fn symmetric_stein_kernel_matches_general_recurrence() {
        for n in [4usize, 9, 17] {
            let m = DMatrix::from_fn(n, n, |i, j| {
                0.9 * ((3 * i + 5 * j) as f64 * 0.71).sin() / (n as f64).sqrt()
                    + if j == i + 1 { 0.5 } else { 0.0 }
            });
            let c = DMatrix::from_fn(n, n, |i, j| ((i + j) as f64 * 0.3).cos());
            let mut ws = SchurLyap::new(n);
            ws.factor(m.as_slice()).unwrap();
            assert!(
                ws.wi.iter().any(|v| *v != 0.0),
                "n={n}: test needs a complex pair"
            );
            let mut x1 = DMatrix::zeros(n, n);
            let mut x2 = DMatrix::zeros(n, n);
            ws.solve_discrete(c.as_slice(), x1.as_mut_slice()).unwrap();
            ws.solve_discrete_general(c.as_slice(), x2.as_mut_slice())
                .unwrap();
            let d = (&x1 - &x2).norm() / x2.norm();
            assert!(d < 1e-13, "n={n}: {d:e}");
            let r = m.transpose() * &x1 * &m - &x1 - &c;
            assert!(r.norm() < 1e-13 * x1.norm(), "n={n}: {:e}", r.norm());
        }
    }

    /// The transposed view of a Schur form (complex pairs, non-normal `M`) solves
    /// `M X + X Mᵀ = C` to 1e-13 relative, as a factorization of `Mᵀ` itself does.
    #[test]
    fn transposed_view_solves_the_adjoint_equation() {
        for n in [1usize, 2, 5, 6, 9] {
            let m = DMatrix::from_fn(n, n, |i, j| {
                ((3 * i + 5 * j) as f64 * 0.71).sin()
                    + if i == j { -2.5 } else { 0.0 }
                    + if j == i + 1 { 1.5 } else { 0.0 }
            });
            let c = DMatrix::from_fn(n, n, |i, j| ((i + j) as f64 * 0.3).cos() - 2.0);
            let (mut ws, mut wt) = (SchurLyap::new(n), SchurLyap::new(n));
            ws.factor(m.as_slice()).unwrap();
            assert!(
                n < 5 || ws.wi.iter().any(|v| *v != 0.0),
                "n={n}: test needs a complex pair"
            );
            wt.transpose_of(&ws);
            let mut x = DMatrix::zeros(n, n);
            wt.solve_continuous_sym(c.as_slice(), x.as_mut_slice())
                .unwrap();
            let r = &m * &x + &x * m.transpose() - &c;
            let scale = 2.0 * m.norm() * x.norm() + c.norm();
            assert!(r.norm() < 1e-13 * scale, "n={n}: {:e}", r.norm() / scale);
        }
    }
}

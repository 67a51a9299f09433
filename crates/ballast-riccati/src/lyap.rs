//! Lyapunov `A X + X Aᵀ + Q = 0` and Stein `A X Aᵀ − X + Q = 0` equations.
//!
//! Method: Bartels–Stewart (Bartels & Stewart 1972; Kitagawa 1977 / Barraud 1977 for the Stein
//! form): a real Schur form `M = U T Uᵀ` (own Householder–Hessenberg + Francis QR), the
//! quasi-triangular equation solved block by block (1x1 and 2x2 diagonal blocks), and the
//! back transformation `X = U Y Uᵀ`. A solution is unique iff `λi + λj ≠ 0` (continuous) or
//! `λi λj ≠ 1` (discrete) for all eigenvalues of `A`; otherwise the operator is singular and
//! [`RiccatiError::SingularOperator`] is returned.
use crate::validate::{check_finite, check_shape, check_symmetric};
use crate::RiccatiError;
use ballast_linalg::{fro, gemm, hessenberg, mm, schur_hqr, transpose};
use nalgebra::DMatrix;

/// Workspace of the Schur-based solvers for `Mᵀ X + X M = C` and `Mᵀ X M − X = C`.
pub(crate) struct SchurLyap {
    n: usize,
    pub(crate) t: Vec<f64>,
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
            u: vec![0.0; n * n],
            ut: vec![0.0; n * n],
            c: vec![0.0; n * n],
            tmp: vec![0.0; n * n],
            wrow: vec![0.0; n * n],
            v: vec![0.0; n],
            w: vec![0.0; n],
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

    /// Eigenvalues only (no Schur vectors) of `m`; results in `wr`, `wi`.
    pub(crate) fn eigenvalues(&mut self, m: &[f64]) -> Result<(), RiccatiError> {
        let n = self.n;
        self.t.copy_from_slice(&m[..n * n]);
        hessenberg(n, &mut self.t, None, &mut self.v, &mut self.w);
        if !schur_hqr(n, &mut self.t, None, &mut self.wr, &mut self.wi) {
            return Err(RiccatiError::NoConvergence {
                iterations: 30 * n.max(10),
                reason: "eigenvalue QR iteration did not converge".into(),
            });
        }
        Ok(())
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
        quasi_lyap_sym(n, &self.t, &mut self.c, tol)?;
        self.back_from_schur_coords(out);
        Ok(())
    }

    /// Solve `Mᵀ X M − X = C` with the factored `M`; `out` receives X.
    pub(crate) fn solve_discrete(
        &mut self,
        cin: &[f64],
        out: &mut [f64],
    ) -> Result<(), RiccatiError> {
        self.load_schur_coords(cin);
        let n = self.n;
        // the pivots of the small Kronecker systems are `tᵢᵢ tⱼⱼ − 1`-like: their rounding is
        // relative to the diagonal blocks, not to ‖T‖ (a strongly non-normal closed loop, e.g.
        // a nearly uncontrollable mode, has ‖T‖ ≫ its eigenvalues)
        let tol = 8.0 * f64::EPSILON * (1.0 + self.tdiag * self.tdiag);
        quasi_sylvester(n, &self.t, &mut self.c, true, tol, &mut self.wrow)?;
        self.back_from_schur_coords(out);
        Ok(())
    }
}

/// Block starts of a quasi-triangular `t`: returns the size (1 or 2) of the block at `i`.
#[inline]
fn block_size(n: usize, t: &[f64], i: usize) -> usize {
    if i + 1 < n && t[i + 1 + i * n] != 0.0 {
        2
    } else {
        1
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
            let mut kmat = [[0.0f64; 4]; 4];
            for cc in 0..q {
                for rr in 0..p {
                    let row = rr + cc * p;
                    for c2 in 0..q {
                        for r2 in 0..p {
                            let colk = r2 + c2 * p;
                            let tii = tt(i0 + r2, i0 + rr);
                            let tjj = tt(j0 + c2, j0 + cc);
                            kmat[row][colk] = if discrete {
                                tii * tjj - if row == colk { 1.0 } else { 0.0 }
                            } else {
                                (if cc == c2 { tii } else { 0.0 })
                                    + if rr == r2 { tjj } else { 0.0 }
                            };
                        }
                    }
                }
            }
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

/// Solve in place `Tᵀ Y + Y T = C` for symmetric `C` and upper quasi-triangular `T`: the blocks
/// `(I, J)`, `J ≥ I`, are solved in the order of [`quasi_sylvester`] and mirrored at once, so
/// every entry `Y(k, l)` the recurrence reads is available in both triangles (column access
/// only).
fn quasi_lyap_sym(n: usize, t: &[f64], c: &mut [f64], tol: f64) -> Result<(), RiccatiError> {
    let mut i0 = 0;
    while i0 < n {
        let p = block_size(n, t, i0);
        let mut j0 = i0;
        while j0 < n {
            let q = block_size(n, t, j0);
            let mut rhs = [0.0f64; 4];
            for cc in 0..q {
                for rr in 0..p {
                    let (r, col) = (i0 + rr, j0 + cc);
                    // Σ_{k<i0} T(k,r) Y(k,col) + Σ_{l<j0} Y(l,r) T(l,col)  (Y symmetric)
                    let tr = &t[r * n..r * n + i0];
                    let yc = &c[col * n..col * n + i0];
                    let mut s: f64 = tr.iter().zip(yc).map(|(a, b)| a * b).sum();
                    let yr = &c[r * n..r * n + j0];
                    let tc = &t[col * n..col * n + j0];
                    s += yr.iter().zip(tc).map(|(a, b)| a * b).sum::<f64>();
                    rhs[rr + cc * p] = c[r + col * n] - s;
                }
            }
            if p == 1 && q == 1 {
                // 1x1 block: (T(i,i) + T(j,j)) y = rhs (as `small_solve` with dim 1)
                let d = t[i0 + i0 * n] + t[j0 + j0 * n];
                if !(d.abs() > tol) {
                    return Err(RiccatiError::SingularOperator {
                        operator: "lyapunov",
                        reason: format!(
                            "eigenvalues at blocks {i0} and {j0} give a (numerically) singular \
                             operator (λi + λj ≈ 0)"
                        ),
                    });
                }
                let v = rhs[0] / d;
                c[i0 + j0 * n] = v;
                c[j0 + i0 * n] = v;
                j0 += 1;
                continue;
            }
            let dim = p * q;
            let mut kmat = [[0.0f64; 4]; 4];
            for cc in 0..q {
                for rr in 0..p {
                    let row = rr + cc * p;
                    for c2 in 0..q {
                        for r2 in 0..p {
                            let colk = r2 + c2 * p;
                            let tii = t[i0 + r2 + (i0 + rr) * n];
                            let tjj = t[j0 + c2 + (j0 + cc) * n];
                            kmat[row][colk] = (if cc == c2 { tii } else { 0.0 })
                                + if rr == r2 { tjj } else { 0.0 };
                        }
                    }
                }
            }
            let sol = small_solve(dim, &mut kmat, &mut rhs, tol).ok_or_else(|| {
                RiccatiError::SingularOperator {
                    operator: "lyapunov",
                    reason: format!(
                        "eigenvalues at blocks {i0} and {j0} give a (numerically) singular operator \
                         (λi + λj ≈ 0)"
                    ),
                }
            })?;
            for cc in 0..q {
                for rr in 0..p {
                    let v = sol[rr + cc * p];
                    c[i0 + rr + (j0 + cc) * n] = v;
                    c[j0 + cc + (i0 + rr) * n] = v;
                }
            }
            j0 += q;
        }
        i0 += p;
    }
    Ok(())
}

/// Gaussian elimination with complete pivoting on a `dim x dim` system (dim ≤ 4).
fn small_solve(dim: usize, k: &mut [[f64; 4]; 4], b: &mut [f64; 4], tol: f64) -> Option<[f64; 4]> {
    let mut colperm = [0usize, 1, 2, 3];
    for s in 0..dim {
        let (mut pi, mut pj, mut best) = (s, s, -1.0);
        for (i, row) in k.iter().enumerate().take(dim).skip(s) {
            for (j, v) in row.iter().enumerate().take(dim).skip(s) {
                if v.abs() > best {
                    best = v.abs();
                    pi = i;
                    pj = j;
                }
            }
        }
        if !(best > tol) {
            return None;
        }
        k.swap(s, pi);
        b.swap(s, pi);
        if pj != s {
            for row in k.iter_mut() {
                row.swap(s, pj);
            }
            colperm.swap(s, pj);
        }
        for i in (s + 1)..dim {
            let f = k[i][s] / k[s][s];
            if f != 0.0 {
                for j in s..dim {
                    k[i][j] -= f * k[s][j];
                }
                b[i] -= f * b[s];
            }
        }
    }
    let mut y = [0.0f64; 4];
    for s in (0..dim).rev() {
        let mut v = b[s];
        for j in (s + 1)..dim {
            v -= k[s][j] * y[j];
        }
        y[s] = v / k[s][s];
    }
    let mut x = [0.0f64; 4];
    for s in 0..dim {
        x[colperm[s]] = y[s];
    }
    Some(x)
}

/// Result of a Lyapunov/Stein solve.
#[derive(Debug, Clone)]
pub struct LyapSolution {
    /// The solution `X` (symmetric when `Q` is).
    pub x: DMatrix<f64>,
    /// Relative residual `‖AX + XAᵀ + Q‖_F / (‖AX‖_F + ‖XAᵀ‖_F + ‖Q‖_F)` (continuous) or
    /// `‖AXAᵀ − X + Q‖_F / (‖AXAᵀ‖_F + ‖X‖_F + ‖Q‖_F)` (discrete).
    pub rel_residual: f64,
}

struct LyapCore {
    n: usize,
    ws: SchurLyap,
    mt: Vec<f64>,
    negq: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    /// X before the refinement step (restored when the step does not reduce the residual;
    /// `t2` cannot serve, the residual evaluation overwrites it)
    x0: Vec<f64>,
    sol: LyapSolution,
}

impl LyapCore {
    fn new(n: usize) -> Self {
        LyapCore {
            n,
            ws: SchurLyap::new(n),
            mt: vec![0.0; n * n],
            negq: vec![0.0; n * n],
            t1: vec![0.0; n * n],
            t2: vec![0.0; n * n],
            x0: vec![0.0; n * n],
            sol: LyapSolution {
                x: DMatrix::zeros(n, n),
                rel_residual: 0.0,
            },
        }
    }

    fn solve(
        &mut self,
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
        discrete: bool,
    ) -> Result<&LyapSolution, RiccatiError> {
        let n = self.n;
        check_shape("A", a, n, n)?;
        check_shape("Q", q, n, n)?;
        check_finite("A", a)?;
        check_finite("Q", q)?;
        // Q must be symmetric (as in every equation of the crate): a non-symmetric Q is an
        // input error, not a request for a non-symmetric X
        check_symmetric("Q", q)?;
        // M = Aᵀ so that Mᵀ X + X M = A X + X Aᵀ
        transpose(n, n, a.as_slice(), &mut self.mt);
        for (d, s) in self.negq.iter_mut().zip(q.as_slice()) {
            *d = -s;
        }
        self.ws.factor(&self.mt)?;
        let x = self.sol.x.as_mut_slice();
        if discrete {
            self.ws.solve_discrete(&self.negq, x)?;
        } else {
            self.ws.solve_continuous(&self.negq, x)?;
        }
        // one step of iterative refinement with the residual
        let res = self.residual(a.as_slice(), q.as_slice(), discrete).0;
        for v in self.t1.iter_mut() {
            *v = -*v;
        }
        if res > 0.0 {
            let (t1, t2) = (&self.t1, &mut self.t2);
            if discrete {
                self.ws.solve_discrete(t1, t2)?;
            } else {
                self.ws.solve_continuous(t1, t2)?;
            }
            let x = self.sol.x.as_mut_slice();
            self.x0.copy_from_slice(x);
            for (xi, d) in x.iter_mut().zip(self.t2.iter()) {
                *xi += d;
            }
            let res2 = self.residual(a.as_slice(), q.as_slice(), discrete).0;
            if !(res2 <= res) {
                // undo (restore the saved X: the residual evaluation overwrote t2)
                self.sol.x.as_mut_slice().copy_from_slice(&self.x0);
                self.sol.rel_residual = res;
            } else {
                self.sol.rel_residual = res2;
            }
        } else {
            self.sol.rel_residual = res;
        }
        if !self.sol.x.iter().all(|v| v.is_finite()) {
            return Err(RiccatiError::SingularOperator {
                operator: if discrete { "stein" } else { "lyapunov" },
                reason: "solution overflowed".into(),
            });
        }
        Ok(&self.sol)
    }

    /// Residual into `t1` (R = AXAᵀ − X + Q or AX + XAᵀ + Q); returns (relative residual).
    fn residual(&mut self, a: &[f64], q: &[f64], discrete: bool) -> (f64,) {
        let n = self.n;
        let x = self.sol.x.as_slice();
        if discrete {
            // t2 = A X ; t1 = t2 Aᵀ  (use mt = Aᵀ)
            mm(n, 1.0, a, x, 0.0, &mut self.t2);
            gemm(n, n, n, 1.0, &self.t2, n, &self.mt, n, 0.0, &mut self.t1, n);
            let naxa = fro(&self.t1);
            let nx = fro(x);
            let nq = fro(q);
            for i in 0..n * n {
                self.t1[i] += q[i] - x[i];
            }
            let den = naxa + nx + nq;
            (if den > 0.0 { fro(&self.t1) / den } else { 0.0 },)
        } else {
            mm(n, 1.0, a, x, 0.0, &mut self.t2);
            // X Aᵀ
            mm(n, 1.0, x, &self.mt, 0.0, &mut self.t1);
            let nax = fro(&self.t2);
            let nxa = fro(&self.t1);
            let nq = fro(q);
            for i in 0..n * n {
                self.t1[i] += self.t2[i] + q[i];
            }
            let den = nax + nxa + nq;
            (if den > 0.0 { fro(&self.t1) / den } else { 0.0 },)
        }
    }
}

/// Solver of `A X + X Aᵀ + Q = 0` for a fixed size (no allocation per solve).
pub struct Lyap {
    core: LyapCore,
}

impl Lyap {
    /// Solver for n x n.
    pub fn new(n: usize) -> Lyap {
        Lyap {
            core: LyapCore::new(n),
        }
    }
    /// Solve `A X + X Aᵀ + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
    ) -> Result<&LyapSolution, RiccatiError> {
        self.core.solve(a, q, false)
    }
}

/// Solver of `A X Aᵀ − X + Q = 0` for a fixed size (no allocation per solve).
pub struct Dlyap {
    core: LyapCore,
}

impl Dlyap {
    /// Solver for n x n.
    pub fn new(n: usize) -> Dlyap {
        Dlyap {
            core: LyapCore::new(n),
        }
    }
    /// Solve `A X Aᵀ − X + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
    ) -> Result<&LyapSolution, RiccatiError> {
        self.core.solve(a, q, true)
    }
}

/// Allocating `A X + X Aᵀ + Q = 0`.
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapSolution, RiccatiError> {
    Lyap::new(a.nrows()).solve(a, q).cloned()
}

/// Allocating `A X Aᵀ − X + Q = 0`.
pub fn dlyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapSolution, RiccatiError> {
    Dlyap::new(a.nrows()).solve(a, q).cloned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_lyap_and_stein() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.5, -3.0, -1.0, 0.2, 0.0, 0.3, -2.0]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.3, 0.0, 0.3, 1.5]);
        let s = lyap(&a, &q).unwrap();
        let r = &a * &s.x + &s.x * a.transpose() + &q;
        assert!(r.norm() < 1e-14, "{}", r.norm());
        let ad = &a * 0.3;
        let s = dlyap(&ad, &q).unwrap();
        let r = &ad * &s.x * ad.transpose() - &s.x + &q;
        assert!(r.norm() < 1e-14, "{}", r.norm());
    }

    #[test]
    fn symmetric_solver_matches_general() {
        // T with a 2x2 block and real eigenvalues; symmetric C. Both solvers solve the same
        // equation by the same recurrence, so they agree to rounding (1e-13 relative).
        let n = 5;
        let m = DMatrix::from_fn(n, n, |i, j| {
            ((3 * i + 5 * j) as f64 * 0.71).sin() - if i == j { 2.5 } else { 0.0 }
        });
        let c0 = DMatrix::from_fn(n, n, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let mut ws = SchurLyap::new(n);
        ws.factor(m.as_slice()).unwrap();
        assert!(ws.wi.iter().any(|v| *v != 0.0), "test needs a complex pair");
        let mut x1 = DMatrix::zeros(n, n);
        let mut x2 = DMatrix::zeros(n, n);
        ws.solve_continuous(c0.as_slice(), x1.as_mut_slice())
            .unwrap();
        ws.solve_continuous_sym(c0.as_slice(), x2.as_mut_slice())
            .unwrap();
        assert!(
            (&x1 - &x2).norm() < 1e-13 * x1.norm(),
            "{}",
            (&x1 - &x2).norm()
        );
        let r = m.transpose() * &x2 + &x2 * &m - &c0;
        assert!(r.norm() < 1e-13 * c0.norm(), "{}", r.norm());
    }

    #[test]
    fn singular_detected() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let q = DMatrix::identity(2, 2);
        assert_eq!(lyap(&a, &q).unwrap_err().category(), "singular_operator");
        let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.5]);
        assert_eq!(dlyap(&a, &q).unwrap_err().category(), "singular_operator");
    }
}

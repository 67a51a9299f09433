//! Small allocation-free dense kernels used by the diagnostics: eigenvalues of a real matrix
//! (balancing, Hessenberg reduction, Francis double-shift QR) and a controllability rank test.
//!
//! All buffers are allocated in `new`; the `compute`/`rank` calls never allocate.

use nalgebra::{DMatrix, DVector};

/// Eigenvalues of a real square matrix without allocation.
///
/// Method: diagonal balancing by powers of two (Parlett–Reinsch), reduction to upper Hessenberg
/// form by stabilized elementary similarity transformations, then the Francis double-shift QR
/// iteration with exceptional shifts (the EISPACK `balanc`/`elmhes`/`hqr` sequence, written here
/// from the textbook description). Cost ≈ 10 n³ flops; at most 30 iterations per eigenvalue.
#[derive(Clone, Debug)]
pub struct Eigenvalues {
    n: usize,
    h: Vec<f64>,
    wr: Vec<f64>,
    wi: Vec<f64>,
}

impl Eigenvalues {
    /// Workspace for n × n matrices.
    pub fn new(n: usize) -> Self {
        Eigenvalues {
            n,
            h: vec![0.0; n * n],
            wr: vec![0.0; n],
            wi: vec![0.0; n],
        }
    }

    /// Real parts of the last computed eigenvalues.
    pub fn real(&self) -> &[f64] {
        &self.wr
    }

    /// Imaginary parts of the last computed eigenvalues.
    pub fn imag(&self) -> &[f64] {
        &self.wi
    }

    /// Compute the eigenvalues of `a` (n × n). Returns false if `a` has the wrong shape, is not
    /// finite, or the QR iteration did not converge (the outputs are then unspecified).
    pub fn compute(&mut self, a: &DMatrix<f64>) -> bool {
        let n = self.n;
        if a.nrows() != n || a.ncols() != n {
            return false;
        }
        if n == 0 {
            return true;
        }
        if a.iter().any(|v| !v.is_finite()) {
            return false;
        }
        self.h.copy_from_slice(a.as_slice());
        balance(n, &mut self.h);
        hessenberg(n, &mut self.h);
        hqr(n, &mut self.h, &mut self.wr, &mut self.wi)
    }
}

// Column-major, 1-based access into the n × n buffer.
macro_rules! at {
    ($h:ident, $n:expr, $i:expr, $j:expr) => {
        $h[($i - 1) + ($j - 1) * $n]
    };
}

fn balance(n: usize, h: &mut [f64]) {
    const RADIX: f64 = 2.0;
    let sqrdx = RADIX * RADIX;
    for _sweep in 0..100 {
        let mut done = true;
        for i in 1..=n {
            let mut r = 0.0;
            let mut c = 0.0;
            for j in 1..=n {
                if j != i {
                    c += at!(h, n, j, i).abs();
                    r += at!(h, n, i, j).abs();
                }
            }
            if c != 0.0 && r != 0.0 {
                let mut g = r / RADIX;
                let mut f = 1.0;
                let s = c + r;
                while c < g {
                    f *= RADIX;
                    c *= sqrdx;
                }
                g = r * RADIX;
                while c > g {
                    f /= RADIX;
                    c /= sqrdx;
                }
                if (c + r) / f < 0.95 * s {
                    done = false;
                    let gi = 1.0 / f;
                    for j in 1..=n {
                        at!(h, n, i, j) *= gi;
                    }
                    for j in 1..=n {
                        at!(h, n, j, i) *= f;
                    }
                }
            }
        }
        if done {
            break;
        }
    }
}

fn hessenberg(n: usize, h: &mut [f64]) {
    if n < 3 {
        return;
    }
    for m in 2..n {
        let mut x: f64 = 0.0;
        let mut i = m;
        for j in m..=n {
            if at!(h, n, j, m - 1).abs() > x.abs() {
                x = at!(h, n, j, m - 1);
                i = j;
            }
        }
        if i != m {
            for j in (m - 1)..=n {
                let tmp = at!(h, n, i, j);
                at!(h, n, i, j) = at!(h, n, m, j);
                at!(h, n, m, j) = tmp;
            }
            for j in 1..=n {
                let tmp = at!(h, n, j, i);
                at!(h, n, j, i) = at!(h, n, j, m);
                at!(h, n, j, m) = tmp;
            }
        }
        if x != 0.0 {
            for i in (m + 1)..=n {
                let mut y = at!(h, n, i, m - 1);
                if y != 0.0 {
                    y /= x;
                    at!(h, n, i, m - 1) = y;
                    for j in m..=n {
                        at!(h, n, i, j) -= y * at!(h, n, m, j);
                    }
                    for j in 1..=n {
                        at!(h, n, j, m) += y * at!(h, n, j, i);
                    }
                }
            }
        }
    }
    // Clear the multipliers left below the subdiagonal.
    for j in 1..=n {
        for i in (j + 2)..=n {
            at!(h, n, i, j) = 0.0;
        }
    }
}

fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

#[allow(clippy::many_single_char_names, unused_assignments)]
fn hqr(n: usize, h: &mut [f64], wr: &mut [f64], wi: &mut [f64]) -> bool {
    let mut anorm = 0.0;
    for i in 1..=n {
        for j in i.saturating_sub(1).max(1)..=n {
            anorm += at!(h, n, i, j).abs();
        }
    }
    let mut nn = n;
    let mut t = 0.0;
    let (mut p, mut q, mut r) = (0.0f64, 0.0f64, 0.0f64);
    let (mut x, mut y, mut z, mut w);
    while nn >= 1 {
        let mut its = 0;
        loop {
            // Look for a single small subdiagonal element.
            let mut l = nn;
            while l >= 2 {
                let mut s = at!(h, n, l - 1, l - 1).abs() + at!(h, n, l, l).abs();
                if s == 0.0 {
                    s = anorm;
                }
                if at!(h, n, l, l - 1).abs() + s == s {
                    at!(h, n, l, l - 1) = 0.0;
                    break;
                }
                l -= 1;
            }
            x = at!(h, n, nn, nn);
            if l == nn {
                // One root found.
                wr[nn - 1] = x + t;
                wi[nn - 1] = 0.0;
                nn -= 1;
                break;
            }
            y = at!(h, n, nn - 1, nn - 1);
            w = at!(h, n, nn, nn - 1) * at!(h, n, nn - 1, nn);
            if l == nn - 1 {
                // Two roots found.
                p = 0.5 * (y - x);
                q = p * p + w;
                z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    z = p + sign(z, p);
                    wr[nn - 2] = x + z;
                    wr[nn - 1] = x + z;
                    if z != 0.0 {
                        wr[nn - 1] = x - w / z;
                    }
                    wi[nn - 2] = 0.0;
                    wi[nn - 1] = 0.0;
                } else {
                    wr[nn - 2] = x + p;
                    wr[nn - 1] = x + p;
                    wi[nn - 2] = -z;
                    wi[nn - 1] = z;
                }
                nn -= 2;
                break;
            }
            // No roots found yet: continue iterating.
            if its == 30 {
                return false;
            }
            if its == 10 || its == 20 {
                // Exceptional shift.
                t += x;
                for i in 1..=nn {
                    at!(h, n, i, i) -= x;
                }
                let s = at!(h, n, nn, nn - 1).abs() + at!(h, n, nn - 1, nn - 2).abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Form shift and look for two consecutive small subdiagonal elements.
            let mut m = nn - 2;
            loop {
                z = at!(h, n, m, m);
                r = x - z;
                let s0 = y - z;
                p = (r * s0 - w) / at!(h, n, m + 1, m) + at!(h, n, m, m + 1);
                q = at!(h, n, m + 1, m + 1) - z - r - s0;
                r = at!(h, n, m + 2, m + 1);
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = at!(h, n, m, m - 1).abs() * (q.abs() + r.abs());
                let v = p.abs()
                    * (at!(h, n, m - 1, m - 1).abs() + z.abs() + at!(h, n, m + 1, m + 1).abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in (m + 2)..=nn {
                at!(h, n, i, i - 2) = 0.0;
                if i != m + 2 {
                    at!(h, n, i, i - 3) = 0.0;
                }
            }
            // Double QR step on rows l..nn and columns m..nn.
            let mut k = m;
            while k < nn {
                if k != m {
                    p = at!(h, n, k, k - 1);
                    q = at!(h, n, k + 1, k - 1);
                    r = 0.0;
                    if k != nn - 1 {
                        r = at!(h, n, k + 2, k - 1);
                    }
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = sign((p * p + q * q + r * r).sqrt(), p);
                if s != 0.0 {
                    if k == m {
                        if l != m {
                            at!(h, n, k, k - 1) = -at!(h, n, k, k - 1);
                        }
                    } else {
                        at!(h, n, k, k - 1) = -s * x;
                    }
                    p += s;
                    x = p / s;
                    y = q / s;
                    z = r / s;
                    q /= p;
                    r /= p;
                    for j in k..=nn {
                        p = at!(h, n, k, j) + q * at!(h, n, k + 1, j);
                        if k != nn - 1 {
                            p += r * at!(h, n, k + 2, j);
                            at!(h, n, k + 2, j) -= p * z;
                        }
                        at!(h, n, k + 1, j) -= p * y;
                        at!(h, n, k, j) -= p * x;
                    }
                    let mmin = if nn < k + 3 { nn } else { k + 3 };
                    for i in l..=mmin {
                        p = x * at!(h, n, i, k) + y * at!(h, n, i, k + 1);
                        if k != nn - 1 {
                            p += z * at!(h, n, i, k + 2);
                            at!(h, n, i, k + 2) -= p * r;
                        }
                        at!(h, n, i, k + 1) -= p * q;
                        at!(h, n, i, k) -= p;
                    }
                }
                k += 1;
            }
            if l >= nn - 1 {
                break;
            }
        }
    }
    true
}

/// Controllability rank test of a pair (A, B) without allocation.
///
/// Builds an orthonormal basis of the controllable subspace span{B, AB, A²B, …} block by block
/// (the staircase idea): the first block is the columns of B, each next block is A applied to the
/// basis vectors added last, every candidate orthogonalized twice against the basis (classical
/// Gram–Schmidt with reorthogonalization). A candidate is accepted when its remaining norm exceeds
/// `tol · ‖B‖_F` (first block) or `tol · ‖A‖_F` (later blocks), `tol` = 1e-10 by default. The
/// pair is controllable when the basis reaches n vectors. Cost O(n³ + n² m).
#[derive(Clone, Debug)]
pub struct ControllabilityTest {
    n: usize,
    basis: DMatrix<f64>,
    v: DVector<f64>,
    /// Relative rank tolerance (default 1e-10).
    pub tol: f64,
}

impl ControllabilityTest {
    /// Workspace for n states.
    pub fn new(n: usize) -> Self {
        ControllabilityTest {
            n,
            basis: DMatrix::zeros(n, n),
            v: DVector::zeros(n),
            tol: 1e-10,
        }
    }

    /// Numerical dimension of the controllable subspace of (A, B), 0..=n.
    pub fn rank(&mut self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
        let n = self.n;
        if a.nrows() != n || a.ncols() != n || b.nrows() != n || n == 0 {
            return 0;
        }
        let anorm = a.norm();
        let bnorm = b.norm();
        if !(bnorm > 0.0) || !anorm.is_finite() || !bnorm.is_finite() {
            return 0;
        }
        let mut rank = 0;
        for j in 0..b.ncols() {
            self.v.copy_from(&b.column(j));
            if self.accept(rank, self.tol * bnorm) {
                rank += 1;
                if rank == n {
                    return n;
                }
            }
        }
        let mut start = 0;
        let thr = self.tol * anorm.max(f64::MIN_POSITIVE);
        while start < rank && rank < n {
            let end = rank;
            for i in start..end {
                self.v.gemv(1.0, a, &self.basis.column(i), 0.0);
                if self.accept(rank, thr) {
                    rank += 1;
                    if rank == n {
                        return n;
                    }
                }
            }
            start = end;
        }
        rank
    }

    /// Orthogonalize `v` against the first `rank` basis columns (twice); if its norm exceeds
    /// `thr`, store it normalized as column `rank` and return true.
    fn accept(&mut self, rank: usize, thr: f64) -> bool {
        for _ in 0..2 {
            for i in 0..rank {
                let c = self.basis.column(i).dot(&self.v);
                self.v.axpy(-c, &self.basis.column(i), 1.0);
            }
        }
        let nv = self.v.norm();
        if nv > thr && nv.is_finite() {
            self.v /= nv;
            self.basis.column_mut(rank).copy_from(&self.v);
            true
        } else {
            false
        }
    }
}

/// In-place Cholesky factorization and solve for small SPD systems (m × m), no allocation.
/// Returns false if `a` is not numerically positive definite.
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let m = a.nrows();
    for j in 0..m {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..m {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solve L Lᵀ X = B in place (B overwritten with X), L from [`cholesky_in_place`].
pub(crate) fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let m = l.nrows();
    for c in 0..b.ncols() {
        for i in 0..m {
            let mut s = b[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
        for i in (0..m).rev() {
            let mut s = b[(i, c)];
            for k in (i + 1)..m {
                s -= l[(k, i)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
    }
}

/// C ← α·op(A)·B + β·C with op(A) = A or Aᵀ, plain column-major loops.
///
/// nalgebra's `gemm` hands products with all dimensions ≥ 5 to `matrixmultiply`, which
/// allocates packing buffers per call; this kernel never allocates. Shapes are the caller's
/// responsibility (checked by debug assertions).
pub(crate) fn mul(
    c: &mut DMatrix<f64>,
    alpha: f64,
    a: &DMatrix<f64>,
    transpose_a: bool,
    b: &DMatrix<f64>,
    beta: f64,
) {
    let (rows, inner) = if transpose_a {
        (a.ncols(), a.nrows())
    } else {
        (a.nrows(), a.ncols())
    };
    let cols = b.ncols();
    debug_assert_eq!(b.nrows(), inner);
    debug_assert_eq!((c.nrows(), c.ncols()), (rows, cols));
    let av = a.as_slice();
    let bv = b.as_slice();
    let an = a.nrows();
    let cv = c.as_mut_slice();
    for j in 0..cols {
        let cj = &mut cv[j * rows..(j + 1) * rows];
        if beta == 0.0 {
            cj.fill(0.0);
        } else if beta != 1.0 {
            cj.iter_mut().for_each(|v| *v *= beta);
        }
        let bj = &bv[j * inner..(j + 1) * inner];
        if transpose_a {
            for (i, ci) in cj.iter_mut().enumerate() {
                let ai = &av[i * an..(i + 1) * an];
                let dot: f64 = ai.iter().zip(bj).map(|(x, y)| x * y).sum();
                *ci += alpha * dot;
            }
        } else {
            for (k, bkj) in bj.iter().enumerate() {
                let s = alpha * bkj;
                if s != 0.0 {
                    let ak = &av[k * an..(k + 1) * an];
                    for (ci, aik) in cj.iter_mut().zip(ak) {
                        *ci += s * aik;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded xorshift, deterministic.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
        v.sort_by(|a, b| {
            a.0.partial_cmp(&b.0)
                .unwrap()
                .then(a.1.partial_cmp(&b.1).unwrap())
        });
        v
    }

    #[test]
    fn eigenvalues_match_nalgebra_on_random_matrices() {
        // Reference: nalgebra's real Schur decomposition (independent implementation).
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for n in [1usize, 2, 3, 5, 6, 12, 14] {
            for _ in 0..20 {
                let a = DMatrix::from_fn(n, n, |_, _| rng.next() * 3.0);
                let mut e = Eigenvalues::new(n);
                assert!(e.compute(&a));
                let ours = sorted(
                    e.real()
                        .iter()
                        .copied()
                        .zip(e.imag().iter().copied())
                        .collect(),
                );
                let theirs = sorted(
                    a.clone()
                        .complex_eigenvalues()
                        .iter()
                        .map(|c| (c.re, c.im))
                        .collect(),
                );
                // Tolerance: well-separated random spectra of matrices with entries O(1); both
                // backward stable, so agreement to ~1e-8 (allowing for a mildly ill-conditioned pair).
                for (o, t) in ours.iter().zip(theirs.iter()) {
                    assert!(
                        (o.0 - t.0).abs() < 1e-8 && (o.1 - t.1).abs() < 1e-8,
                        "{o:?} vs {t:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn eigenvalues_of_badly_scaled_closed_loop() {
        // Companion-like block [[0, 1], [-1e8, -2e4]]: poles at -1e4 (double). Balancing needed.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e8, -2e4]);
        let mut e = Eigenvalues::new(2);
        assert!(e.compute(&a));
        for (r, i) in e.real().iter().zip(e.imag()) {
            // A double root is perturbed by sqrt(eps)·|λ| ≈ 1.5e-4 in exact arithmetic terms.
            assert!((r + 1e4).abs() < 1.0 && i.abs() < 1.0, "{r} {i}");
        }
    }

    #[test]
    fn rank_test_detects_uncontrollable_pairs() {
        // Double integrator: controllable.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let mut c = ControllabilityTest::new(2);
        assert_eq!(c.rank(&a, &b), 2);
        // Input on the position only with A = 0 except a velocity decoupled: rank 1.
        let a2 = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
        let b2 = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        assert_eq!(c.rank(&a2, &b2), 1);
        // Zero input matrix.
        assert_eq!(c.rank(&a, &DMatrix::zeros(2, 1)), 0);
        // Two identical decoupled integrators driven by one input: rank 1 (PBH fails at 0).
        let a3 = DMatrix::zeros(2, 2);
        let b3 = DMatrix::from_row_slice(2, 1, &[1.0, 1.0]);
        assert_eq!(c.rank(&a3, &b3), 1);
    }

    #[test]
    fn mul_matches_nalgebra_products() {
        let mut rng = Rng(42);
        for (r, k, c) in [(1, 1, 1), (6, 6, 6), (14, 7, 14), (3, 8, 5)] {
            let a = DMatrix::from_fn(r, k, |_, _| rng.next());
            let at = a.transpose();
            let b = DMatrix::from_fn(k, c, |_, _| rng.next());
            let c0 = DMatrix::from_fn(r, c, |_, _| rng.next());
            let mut out = c0.clone();
            mul(&mut out, -0.5, &a, false, &b, 2.0);
            assert!((&out - (&a * &b * -0.5 + &c0 * 2.0)).amax() < 1e-13);
            let mut out = c0.clone();
            mul(&mut out, 1.5, &at, true, &b, 0.0);
            assert!((&out - &a * &b * 1.5).amax() < 1e-13);
        }
    }

    #[test]
    fn small_cholesky_solves() {
        let a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
        let mut l = a.clone();
        assert!(cholesky_in_place(&mut l));
        let mut b = DMatrix::from_row_slice(2, 1, &[1.0, 2.0]);
        cholesky_solve_in_place(&l, &mut b);
        let r = &a * &b - DMatrix::from_row_slice(2, 1, &[1.0, 2.0]);
        assert!(r.norm() < 1e-14);
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(&mut bad));
    }
}

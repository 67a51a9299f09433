//! Cholesky factorization `A = L Lᵀ` (lower triangle, in place) and the triangular solves.
//! No workspace, no allocation.

/// A Cholesky factorization stopped at a pivot that was not safely positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotPositiveDefinite {
    /// Column (0-based) of the failed pivot.
    pub index: usize,
    /// The pivot `a_jj − Σ l_jk²` found there (≤ the tolerance, or not finite).
    pub pivot: f64,
}

/// Cholesky `A = L Lᵀ` in place (lower triangle; the strict upper triangle is not read or
/// written), n x n column-major. Fails at the first pivot `≤ tol · max_i |a_ii|` (or not
/// finite), naming it. Panics if `a.len() < n²`.
pub fn cholesky_checked(n: usize, a: &mut [f64], tol: f64) -> Result<(), NotPositiveDefinite> {
    assert!(a.len() >= n * n);
    let dmax = (0..n).map(|i| a[i + i * n].abs()).fold(0.0, f64::max);
    for j in 0..n {
        let mut d = a[j + j * n];
        for k in 0..j {
            d -= a[j + k * n] * a[j + k * n];
        }
        if !(d > tol * dmax) || !d.is_finite() {
            return Err(NotPositiveDefinite { index: j, pivot: d });
        }
        let l = d.sqrt();
        a[j + j * n] = l;
        for i in (j + 1)..n {
            let mut v = a[i + j * n];
            for k in 0..j {
                v -= a[i + k * n] * a[j + k * n];
            }
            a[i + j * n] = v / l;
        }
    }
    Ok(())
}

/// [`cholesky_checked`] as a yes/no: false if `A` is not positive definite at relative
/// tolerance `tol`.
pub fn cholesky(n: usize, a: &mut [f64], tol: f64) -> bool {
    cholesky_checked(n, a, tol).is_ok()
}

/// Solve `L Y = B` in place (forward substitution), `L` from [`cholesky`], `b` n x nrhs.
pub fn chol_lsolve(n: usize, l: &[f64], b: &mut [f64], nrhs: usize) {
    crate::small_n!(n, lsolve, (n, l, b, nrhs))
}

/// [`chol_lsolve`]; `N` > 0 is `n` known at compile time (the loops unroll), `N` = 0 any `n`.
fn lsolve<const N: usize>(n: usize, l: &[f64], b: &mut [f64], nrhs: usize) {
    let n = if N > 0 { N } else { n };
    if n == 0 {
        return;
    }
    let l = &l[..n * n];
    for x in b[..n * nrhs].chunks_exact_mut(n) {
        for (k, lk) in l.chunks_exact(n).enumerate() {
            let v = x[k] / lk[k];
            x[k] = v;
            for (xi, &li) in x[k + 1..].iter_mut().zip(&lk[k + 1..]) {
                *xi -= li * v;
            }
        }
    }
}

/// Solve `Lᵀ Y = B` in place (back substitution).
pub fn chol_ltsolve(n: usize, l: &[f64], b: &mut [f64], nrhs: usize) {
    crate::small_n!(n, ltsolve, (n, l, b, nrhs))
}

/// [`chol_ltsolve`]; `N` as in [`lsolve`].
fn ltsolve<const N: usize>(n: usize, l: &[f64], b: &mut [f64], nrhs: usize) {
    let n = if N > 0 { N } else { n };
    if n == 0 {
        return;
    }
    let l = &l[..n * n];
    for x in b[..n * nrhs].chunks_exact_mut(n) {
        for (k, lk) in l.chunks_exact(n).enumerate().rev() {
            let mut v = x[k];
            for (&li, &xi) in lk[k + 1..].iter().zip(&x[k + 1..]) {
                v -= li * xi;
            }
            x[k] = v / lk[k];
        }
    }
}

/// Solve `L Lᵀ X = B` in place (`b` n x nrhs), `L` from [`cholesky`].
pub fn chol_solve(n: usize, l: &[f64], b: &mut [f64], nrhs: usize) {
    chol_lsolve(n, l, b, nrhs);
    chol_ltsolve(n, l, b, nrhs);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_names_the_failed_pivot() {
        let a = [4.0, 2.0, 2.0, 3.0];
        let mut l = a;
        assert!(cholesky(2, &mut l, 0.0));
        let mut b = [1.0, 2.0];
        chol_solve(2, &l, &mut b, 1);
        // A b = (1, 2): 4 b0 + 2 b1 = 1, 2 b0 + 3 b1 = 2 -> b = (-1/8, 3/4)
        assert!((b[0] + 0.125).abs() < 1e-15 && (b[1] - 0.75).abs() < 1e-15);
        let mut bad = [1.0, 2.0, 2.0, 1.0];
        let e = cholesky_checked(2, &mut bad, 1e-13).unwrap_err();
        assert_eq!(e.index, 1);
        assert!((e.pivot + 3.0).abs() < 1e-15);
    }
}

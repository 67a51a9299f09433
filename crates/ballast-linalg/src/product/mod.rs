//! Matrix products and elementwise helpers on column-major slices (`a[i + j * ld]`).
//!
//! [`gemm`] is register blocked (8×4 micro-kernel; AVX2/FMA selected at run time, portable
//! fallback), with an unrolled kernel for `A` of at most 8 x 8 (`narrow.rs`, the 6 x 6 products
//! of the paper arm's Riccati work); no workspace, no allocation.

mod kernel;
mod narrow;

pub use kernel::FAER_MIN_FLOPS;
pub(crate) use kernel::{gemm_ptr, Op};
use nalgebra::DMatrix;

/// `C = beta C + alpha A B`, `A` m x k (ld `lda`), `B` k x n (ld `ldb`), `C` m x n (ld `ldc`).
#[allow(clippy::too_many_arguments)]
pub fn gemm(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: &[f64],
    lda: usize,
    b: &[f64],
    ldb: usize,
    beta: f64,
    c: &mut [f64],
    ldc: usize,
) {
    gemm_checked(m, n, k, alpha, a, lda, Op::N, b, ldb, beta, c, ldc);
}

/// `C = beta C + alpha Aᵀ B`: `a` holds the k x m matrix `A` (ld `lda ≥ k`), `B` k x n (ld
/// `ldb`), `C` m x n (ld `ldc`). Same kernels as [`gemm`] (the transpose is packed, no
/// workspace).
#[allow(clippy::too_many_arguments)]
pub fn gemm_tn(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: &[f64],
    lda: usize,
    b: &[f64],
    ldb: usize,
    beta: f64,
    c: &mut [f64],
    ldc: usize,
) {
    gemm_checked(m, n, k, alpha, a, lda, Op::T, b, ldb, beta, c, ldc);
}

/// [`gemm_ptr`] on slices, with the bounds checked.
#[allow(clippy::too_many_arguments)]
fn gemm_checked(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: &[f64],
    lda: usize,
    op: Op,
    b: &[f64],
    ldb: usize,
    beta: f64,
    c: &mut [f64],
    ldc: usize,
) {
    if m == 0 || n == 0 {
        return;
    }
    // op(A) is m x k: stored m x k (N) or k x m (T)
    let (rows, cols) = if op == Op::N { (m, k) } else { (k, m) };
    assert!(lda >= rows && ldc >= m && ldb >= k);
    assert!(k == 0 || a.len() >= lda * (cols - 1) + rows);
    assert!(k == 0 || b.len() >= ldb * (n - 1) + k);
    assert!(c.len() >= ldc * (n - 1) + m);
    // SAFETY: bounds asserted above; `c` is a unique borrow, so it overlaps neither `a` nor `b`.
    if op == Op::N
        && unsafe {
            narrow::narrow_ptr(
                m,
                n,
                k,
                alpha,
                a.as_ptr(),
                lda,
                b.as_ptr(),
                ldb,
                beta,
                c.as_mut_ptr(),
                ldc,
            )
        }
    {
        return;
    }
    // SAFETY: as above.
    unsafe {
        gemm_ptr(
            m,
            n,
            k,
            alpha,
            a.as_ptr(),
            lda,
            op,
            b.as_ptr(),
            ldb,
            beta,
            c.as_mut_ptr(),
            ldc,
        )
    };
}

/// Square `n x n` product `C = beta C + alpha A B` (all ld = n).
pub fn mm(n: usize, alpha: f64, a: &[f64], b: &[f64], beta: f64, c: &mut [f64]) {
    if (1..=8).contains(&n) {
        assert!(a.len() >= n * n && b.len() >= n * n && c.len() >= n * n);
        // SAFETY: bounds asserted above; `c` is a unique borrow (disjoint from `a` and `b`).
        if unsafe {
            narrow::narrow_ptr(
                n,
                n,
                n,
                alpha,
                a.as_ptr(),
                n,
                b.as_ptr(),
                n,
                beta,
                c.as_mut_ptr(),
                n,
            )
        } {
            return;
        }
    }
    gemm(n, n, n, alpha, a, n, b, n, beta, c, n);
}

/// `out = Aᵀ` for `a` of `rows x cols` (out is `cols x rows`).
pub fn transpose(rows: usize, cols: usize, a: &[f64], out: &mut [f64]) {
    for j in 0..cols {
        for i in 0..rows {
            out[j + i * cols] = a[i + j * rows];
        }
    }
}

/// `a = (a + aᵀ)/2` in place (n x n).
pub fn symmetrize(n: usize, a: &mut [f64]) {
    for j in 0..n {
        for i in (j + 1)..n {
            let v = 0.5 * (a[i + j * n] + a[j + i * n]);
            a[i + j * n] = v;
            a[j + i * n] = v;
        }
    }
}

/// Frobenius norm by the scaled sum of squares (LAPACK's `dnrm2` idea: no overflow or
/// underflow, a division per entry). [`fro_fast`] is the same norm at a few times the speed,
/// rounded differently.
pub fn fro(a: &[f64]) -> f64 {
    fro_scaled(a)
}

/// Frobenius norm: the plain sum of squares (four accumulators) when it is safely inside the
/// floating-point range (`1e-200 < Σ v² < ∞`; squares that underflow then change the sum by
/// less than `len · 1e-308`, relative `< 1e-100`), else the scaled sum of squares of [`fro`].
/// For hot paths whose decisions do not hinge on the last bits of a norm.
pub fn fro_fast(a: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut chunks = a.chunks_exact(4);
    for c in &mut chunks {
        acc[0] += c[0] * c[0];
        acc[1] += c[1] * c[1];
        acc[2] += c[2] * c[2];
        acc[3] += c[3] * c[3];
    }
    for (k, &v) in chunks.remainder().iter().enumerate() {
        acc[k] += v * v;
    }
    let ssq = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    if ssq > 1e-200 && ssq.is_finite() {
        return ssq.sqrt();
    }
    fro_scaled(a)
}

/// Frobenius norm by the scaled sum of squares (no overflow or underflow).
fn fro_scaled(a: &[f64]) -> f64 {
    let mut scale = 0.0f64;
    let mut ssq = 1.0f64;
    for &v in a {
        if v != 0.0 {
            let av = v.abs();
            if scale < av {
                ssq = 1.0 + ssq * (scale / av) * (scale / av);
                scale = av;
            } else {
                ssq += (av / scale) * (av / scale);
            }
        }
    }
    scale * ssq.sqrt()
}

/// Set `a` (n x n) to the identity.
pub fn set_identity(n: usize, a: &mut [f64]) {
    a[..n * n].fill(0.0);
    for i in 0..n {
        a[i + i * n] = 1.0;
    }
}

/// `X ← sym(X + D)` for n x n column-major `X`, `D` (a Newton correction).
pub fn add_symmetric(n: usize, x: &mut [f64], d: &[f64]) {
    for (x, d) in x.iter_mut().zip(d) {
        *x += d;
    }
    symmetrize(n, x);
}

/// `C ← α·op(A)·B + β·C` on `DMatrix` with `op(A) = A` ([`gemm`]) or `Aᵀ` (dot products of
/// columns), never allocating (nalgebra's own product allocates packing buffers from size 5).
/// Panics if the shapes do not match (a programming error, not user input).
pub fn mul(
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
    assert_eq!(b.nrows(), inner, "mul: inner dimensions");
    assert_eq!((c.nrows(), c.ncols()), (rows, cols), "mul: output shape");
    if !transpose_a {
        gemm(
            rows,
            cols,
            inner,
            alpha,
            a.as_slice(),
            rows.max(1),
            b.as_slice(),
            inner.max(1),
            beta,
            c.as_mut_slice(),
            rows.max(1),
        );
        return;
    }
    let (av, bv, an) = (a.as_slice(), b.as_slice(), a.nrows());
    let cv = c.as_mut_slice();
    for j in 0..cols {
        let cj = &mut cv[j * rows..(j + 1) * rows];
        if beta == 0.0 {
            cj.fill(0.0);
        } else if beta != 1.0 {
            cj.iter_mut().for_each(|v| *v *= beta);
        }
        let bj = &bv[j * inner..(j + 1) * inner];
        for (i, ci) in cj.iter_mut().enumerate() {
            let ai = &av[i * an..(i + 1) * an];
            let dot: f64 = ai.iter().zip(bj).map(|(x, y)| x * y).sum();
            *ci += alpha * dot;
        }
    }
}

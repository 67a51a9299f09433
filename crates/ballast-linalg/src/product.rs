//! Matrix products and elementwise helpers on column-major slices (`a[i + j * ld]`).
//!
//! [`gemm`] is register blocked (8×4 micro-kernel; AVX2/FMA selected at run time, portable
//! fallback); no workspace, no allocation.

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
    if m == 0 || n == 0 {
        return;
    }
    assert!(lda >= m && ldc >= m && ldb >= k);
    assert!(k == 0 || a.len() >= lda * (k - 1) + m);
    assert!(k == 0 || b.len() >= ldb * (n - 1) + k);
    assert!(c.len() >= ldc * (n - 1) + m);
    #[cfg(target_arch = "x86_64")]
    {
        if has_fma() {
            // SAFETY: the CPU supports avx2 and fma (checked at run time); bounds asserted above.
            unsafe { gemm_fma(m, n, k, alpha, a, lda, b, ldb, beta, c, ldc) };
            return;
        }
    }
    // SAFETY: bounds asserted above.
    unsafe { gemm_impl::<false>(m, n, k, alpha, a, lda, b, ldb, beta, c, ldc) };
}

#[cfg(target_arch = "x86_64")]
#[inline]
fn has_fma() -> bool {
    use std::sync::atomic::{AtomicU8, Ordering};
    static STATE: AtomicU8 = AtomicU8::new(0);
    match STATE.load(Ordering::Relaxed) {
        1 => true,
        2 => false,
        _ => {
            let yes = std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma");
            STATE.store(if yes { 1 } else { 2 }, Ordering::Relaxed);
            yes
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn gemm_fma(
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
    gemm_impl::<true>(m, n, k, alpha, a, lda, b, ldb, beta, c, ldc)
}

#[inline(always)]
fn fmadd<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn block<const R: usize, const C: usize, const F: bool>(
    i: usize,
    j: usize,
    k: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    b: *const f64,
    ldb: usize,
    c: *mut f64,
    ldc: usize,
) {
    let mut acc = [[0.0f64; R]; C];
    for p in 0..k {
        let ap = a.add(i + p * lda);
        let mut av = [0.0f64; R];
        for (ii, v) in av.iter_mut().enumerate() {
            *v = *ap.add(ii);
        }
        for (jj, accj) in acc.iter_mut().enumerate() {
            let bv = *b.add(p + (j + jj) * ldb);
            for ii in 0..R {
                accj[ii] = fmadd::<F>(av[ii], bv, accj[ii]);
            }
        }
    }
    for (jj, accj) in acc.iter().enumerate() {
        let cp = c.add(i + (j + jj) * ldc);
        for (ii, v) in accj.iter().enumerate() {
            *cp.add(ii) = fmadd::<F>(alpha, *v, *cp.add(ii));
        }
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn gemm_impl<const F: bool>(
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
    for j in 0..n {
        let col = &mut c[j * ldc..j * ldc + m];
        if beta == 0.0 {
            col.fill(0.0);
        } else if beta != 1.0 {
            col.iter_mut().for_each(|v| *v *= beta);
        }
    }
    if k == 0 || alpha == 0.0 {
        return;
    }
    let (ap, bp, cp) = (a.as_ptr(), b.as_ptr(), c.as_mut_ptr());
    let mut j = 0;
    while j + 4 <= n {
        let mut i = 0;
        while i + 8 <= m {
            block::<8, 4, F>(i, j, k, alpha, ap, lda, bp, ldb, cp, ldc);
            i += 8;
        }
        if i + 4 <= m {
            block::<4, 4, F>(i, j, k, alpha, ap, lda, bp, ldb, cp, ldc);
            i += 4;
        }
        while i < m {
            block::<1, 4, F>(i, j, k, alpha, ap, lda, bp, ldb, cp, ldc);
            i += 1;
        }
        j += 4;
    }
    while j < n {
        let mut i = 0;
        while i + 8 <= m {
            block::<8, 1, F>(i, j, k, alpha, ap, lda, bp, ldb, cp, ldc);
            i += 8;
        }
        if i + 4 <= m {
            block::<4, 1, F>(i, j, k, alpha, ap, lda, bp, ldb, cp, ldc);
            i += 4;
        }
        while i < m {
            block::<1, 1, F>(i, j, k, alpha, ap, lda, bp, ldb, cp, ldc);
            i += 1;
        }
        j += 1;
    }
}

/// Square `n x n` product `C = beta C + alpha A B` (all ld = n).
pub fn mm(n: usize, alpha: f64, a: &[f64], b: &[f64], beta: f64, c: &mut [f64]) {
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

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

/// Whether the left factor of [`gemm_ptr`] is used as stored or transposed.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Op {
    /// `op(A) = A`, stored m x k
    N,
    /// `op(A) = Aᵀ`, stored k x m
    T,
}

/// Rows of the packed block of `op(A)` (a multiple of the 8-row micro-kernel).
const MC: usize = 64;
/// Depth of the packed block of `op(A)` (and of one pass over `C`).
const KC: usize = 256;

/// `C = beta C + alpha op(A) B` on raw pointers (the LU kernels update one block of a matrix
/// from another block of the same matrix).
///
/// # Safety
/// The pointers are valid for the shapes and leading dimensions given (`op(A)` m x k, `B`
/// k x n, `C` m x n) and the `C` block overlaps neither the `A` nor the `B` block.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn gemm_ptr(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    op: Op,
    b: *const f64,
    ldb: usize,
    beta: f64,
    c: *mut f64,
    ldc: usize,
) {
    if m == 0 || n == 0 {
        return;
    }
    if k > 0 && alpha != 0.0 && m * n * k >= FAER_MIN_FLOPS {
        // SAFETY: the caller's contract (views of the same memory, C disjoint from A and B).
        unsafe { gemm_faer(m, n, k, alpha, a, lda, op, b, ldb, beta, c, ldc) };
        return;
    }
    #[cfg(target_arch = "x86_64")]
    {
        if has_fma() {
            // SAFETY: the CPU supports avx2 and fma (checked at run time); the caller's contract.
            unsafe { gemm_fma(m, n, k, alpha, a, lda, op, b, ldb, beta, c, ldc) };
            return;
        }
    }
    // SAFETY: the caller's contract.
    unsafe { gemm_impl::<false>(m, n, k, alpha, a, lda, op, b, ldb, beta, c, ldc) };
}

/// `m · n · k` from which the product kernels ([`gemm`] and the rest) hand the product to
/// faer's `matmul` (one thread): faer's packed kernels win from there on, ours (no packing of
/// `B`, 8 x 4 register tile) below
/// (measured, `benches/kernels.rs`; numbers in `docs/performance/riccati.md`).
pub const FAER_MIN_FLOPS: usize = 32 * 32 * 32;

/// [`gemm_ptr`] by faer (`C ← βC`, then `C += α op(A) B`, sequential).
///
/// # Safety
/// As [`gemm_ptr`].
#[allow(clippy::too_many_arguments)]
unsafe fn gemm_faer(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    op: Op,
    b: *const f64,
    ldb: usize,
    beta: f64,
    c: *mut f64,
    ldc: usize,
) {
    use faer::{Accum, MatMut, MatRef, Par};
    let lhs = match op {
        Op::N => MatRef::from_raw_parts(a, m, k, 1, lda as isize),
        Op::T => MatRef::from_raw_parts(a, m, k, lda as isize, 1),
    };
    let rhs = MatRef::from_raw_parts(b, k, n, 1, ldb as isize);
    let dst = MatMut::from_raw_parts_mut(c, m, n, 1, ldc as isize);
    let accum = if beta == 0.0 {
        Accum::Replace
    } else {
        if beta != 1.0 {
            for j in 0..n {
                let col = std::slice::from_raw_parts_mut(c.add(j * ldc), m);
                col.iter_mut().for_each(|v| *v *= beta);
            }
        }
        Accum::Add
    };
    faer::linalg::matmul::matmul(dst, accum, lhs, rhs, alpha, Par::Seq);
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
    a: *const f64,
    lda: usize,
    op: Op,
    b: *const f64,
    ldb: usize,
    beta: f64,
    c: *mut f64,
    ldc: usize,
) {
    gemm_impl::<true>(m, n, k, alpha, a, lda, op, b, ldb, beta, c, ldc)
}

#[inline(always)]
fn fmadd<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// Micro-kernel: `C[0..rows, 0..C] += alpha A[0..R, 0..k] B[0..k, 0..C]` (`rows ≤ R`; `a`,
/// `b`, `c` point at the block's first entry).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn block<const R: usize, const C: usize, const F: bool>(
    rows: usize,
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
        let ap = a.add(p * lda);
        let mut av = [0.0f64; R];
        for (ii, v) in av.iter_mut().enumerate() {
            *v = *ap.add(ii);
        }
        for (jj, accj) in acc.iter_mut().enumerate() {
            let bv = *b.add(p + jj * ldb);
            for ii in 0..R {
                accj[ii] = fmadd::<F>(av[ii], bv, accj[ii]);
            }
        }
    }
    for (jj, accj) in acc.iter().enumerate() {
        let cp = c.add(jj * ldc);
        for (ii, v) in accj.iter().enumerate().take(rows) {
            *cp.add(ii) = fmadd::<F>(alpha, *v, *cp.add(ii));
        }
    }
}

/// All micro-kernel calls of `C[0..m, 0..n] += alpha A B` for `A` with row stride 1 and
/// column stride `lda`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn sweep<const F: bool>(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    b: *const f64,
    ldb: usize,
    c: *mut f64,
    ldc: usize,
) {
    let mut j = 0;
    while j + 4 <= n {
        let (bj, cj) = (b.add(j * ldb), c.add(j * ldc));
        let mut i = 0;
        while i + 8 <= m {
            block::<8, 4, F>(8, k, alpha, a.add(i), lda, bj, ldb, cj.add(i), ldc);
            i += 8;
        }
        if i + 4 <= m {
            block::<4, 4, F>(4, k, alpha, a.add(i), lda, bj, ldb, cj.add(i), ldc);
            i += 4;
        }
        while i < m {
            block::<1, 4, F>(1, k, alpha, a.add(i), lda, bj, ldb, cj.add(i), ldc);
            i += 1;
        }
        j += 4;
    }
    while j < n {
        let (bj, cj) = (b.add(j * ldb), c.add(j * ldc));
        let mut i = 0;
        while i + 8 <= m {
            block::<8, 1, F>(8, k, alpha, a.add(i), lda, bj, ldb, cj.add(i), ldc);
            i += 8;
        }
        if i + 4 <= m {
            block::<4, 1, F>(4, k, alpha, a.add(i), lda, bj, ldb, cj.add(i), ldc);
            i += 4;
        }
        while i < m {
            block::<1, 1, F>(1, k, alpha, a.add(i), lda, bj, ldb, cj.add(i), ldc);
            i += 1;
        }
        j += 1;
    }
}

/// The packed path: `op(A)` in blocks of `MC x KC` copied to a stack buffer as 8-row panels
/// (`buf[panel · 8 KC + ii + 8 p]`, zero padded), each block swept against all of `B`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn packed<const F: bool>(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    op: Op,
    b: *const f64,
    ldb: usize,
    c: *mut f64,
    ldc: usize,
) {
    let mut store = std::mem::MaybeUninit::<[f64; MC * KC]>::uninit();
    let buf = store.as_mut_ptr() as *mut f64;
    let mut pc = 0;
    while pc < k {
        let kc = KC.min(k - pc);
        let mut ic = 0;
        while ic < m {
            let mc = MC.min(m - ic);
            let panels = mc.div_ceil(8);
            for pn in 0..panels {
                let dst = buf.add(pn * 8 * kc);
                let r0 = ic + pn * 8;
                let rows = 8.min(m - r0);
                for p in 0..kc {
                    for ii in 0..8 {
                        *dst.add(ii + 8 * p) = if ii < rows {
                            match op {
                                Op::N => *a.add(r0 + ii + (pc + p) * lda),
                                Op::T => *a.add(pc + p + (r0 + ii) * lda),
                            }
                        } else {
                            0.0
                        };
                    }
                }
            }
            let mut j = 0;
            while j < n {
                let cols = 4.min(n - j);
                let (bj, cj) = (b.add(pc + j * ldb), c.add(ic + j * ldc));
                for pn in 0..panels {
                    let ap = buf.add(pn * 8 * kc);
                    let rows = 8.min(mc - pn * 8);
                    let cp = cj.add(pn * 8);
                    match (rows, cols) {
                        (8, 4) => block::<8, 4, F>(8, kc, alpha, ap, 8, bj, ldb, cp, ldc),
                        (_, 4) => block::<8, 4, F>(rows, kc, alpha, ap, 8, bj, ldb, cp, ldc),
                        _ => {
                            for jj in 0..cols {
                                let (bjj, cjj) = (bj.add(jj * ldb), cp.add(jj * ldc));
                                block::<8, 1, F>(rows, kc, alpha, ap, 8, bjj, ldb, cjj, ldc);
                            }
                        }
                    }
                }
                j += 4;
            }
            ic += mc;
        }
        pc += kc;
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn gemm_impl<const F: bool>(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    op: Op,
    b: *const f64,
    ldb: usize,
    beta: f64,
    c: *mut f64,
    ldc: usize,
) {
    for j in 0..n {
        let col = std::slice::from_raw_parts_mut(c.add(j * ldc), m);
        if beta == 0.0 {
            col.fill(0.0);
        } else if beta != 1.0 {
            col.iter_mut().for_each(|v| *v *= beta);
        }
    }
    if k == 0 || alpha == 0.0 {
        return;
    }
    // small products (A within a few kB, `op = N`) run straight from the operands; larger
    // ones, and every transposed one, from packed blocks of op(A)
    if op == Op::N && m <= MC && k <= KC && m * k <= 2048 {
        sweep::<F>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
    } else {
        packed::<F>(m, n, k, alpha, a, lda, op, b, ldb, c, ldc);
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

//! The product kernels behind [`super::gemm`] and [`super::gemm_tn`]: `C = βC + α·op(A)·B` on
//! raw column-major pointers.
//!
//! Dispatch by size: from `m·n·k ≥ FAER_MIN_FLOPS` faer's `matmul` (one thread); below it
//! an 8 x 4 register-blocked micro-kernel (AVX2/FMA selected at run time, portable fallback),
//! run straight from the operands for small `op(A)` (`sweep`, `sweep_tn`) or from `MC x KC`
//! blocks of `op(A)` packed on the stack (`packed`, kept out of line so that only its callers
//! carry its 128 KB frame). Every entry of `C` is one fused multiply-add chain over the inner
//! index from zero, then `c ← α·acc + c`, whichever path computes it (for `k ≤ KC`).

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
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU supports avx2 and fma (checked at run time); the caller's contract.
            unsafe { gemm_fma(m, n, k, alpha, a, lda, op, b, ldb, beta, c, ldc) };
            return;
        }
    }
    // SAFETY: the caller's contract.
    unsafe { gemm_impl::<false>(m, n, k, alpha, a, lda, op, b, ldb, beta, c, ldc) };
}

/// `m · n · k` from which the product kernels ([`super::gemm`] and the rest) hand the product to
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
        rows::<4, F>(
            m,
            k,
            alpha,
            a,
            lda,
            b.add(j * ldb),
            ldb,
            c.add(j * ldc),
            ldc,
        );
        j += 4;
    }
    // the last 1..3 columns in one strip of exactly that width
    let (bj, cj) = (b.add(j * ldb), c.add(j * ldc));
    match n - j {
        0 => {}
        1 => rows::<1, F>(m, k, alpha, a, lda, bj, ldb, cj, ldc),
        2 => rows::<2, F>(m, k, alpha, a, lda, bj, ldb, cj, ldc),
        _ => rows::<3, F>(m, k, alpha, a, lda, bj, ldb, cj, ldc),
    }
}

/// The micro-kernel calls of one strip of `C` columns (`C` wide, starting at `c`, `b`): rows
/// by 8, then the last 1..7 rows in one tile of that height.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn rows<const C: usize, const F: bool>(
    m: usize,
    k: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    bj: *const f64,
    ldb: usize,
    cj: *mut f64,
    ldc: usize,
) {
    let mut i = 0;
    while i + 8 <= m {
        block::<8, C, F>(8, k, alpha, a.add(i), lda, bj, ldb, cj.add(i), ldc);
        i += 8;
    }
    // the last 1..7 rows in one tile of exactly that height (each entry's arithmetic is the
    // same whatever the tile: one multiply-add chain over p, then c ← α·acc + c)
    let (a, cj) = (a.add(i), cj.add(i));
    match m - i {
        0 => {}
        1 => block::<1, C, F>(1, k, alpha, a, lda, bj, ldb, cj, ldc),
        2 => block::<2, C, F>(2, k, alpha, a, lda, bj, ldb, cj, ldc),
        3 => block::<3, C, F>(3, k, alpha, a, lda, bj, ldb, cj, ldc),
        4 => block::<4, C, F>(4, k, alpha, a, lda, bj, ldb, cj, ldc),
        5 => block::<5, C, F>(5, k, alpha, a, lda, bj, ldb, cj, ldc),
        6 => block::<6, C, F>(6, k, alpha, a, lda, bj, ldb, cj, ldc),
        _ => block::<7, C, F>(7, k, alpha, a, lda, bj, ldb, cj, ldc),
    }
}

/// Signature of the out-of-line packed kernels.
type PackedFn =
    unsafe fn(usize, usize, usize, f64, *const f64, usize, Op, *const f64, usize, *mut f64, usize);

/// [`packed`] with AVX2/FMA, out of line (see [`packed_outlined`]).
///
/// # Safety
/// As [`packed`], on a CPU with avx2 and fma.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn packed_fma(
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
    packed::<true>(m, n, k, alpha, a, lda, op, b, ldb, c, ldc)
}

/// [`packed`] without FMA, out of line: its 128 KB stack buffer must not sit in the frame of
/// every product. Inlined, it did, and the stack probe touched each of its pages on every
/// call, small products included (a 6 x 6 product took 1.2 µs instead of ≈ 0.1 µs).
///
/// # Safety
/// As [`packed`].
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn packed_outlined(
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
    packed::<false>(m, n, k, alpha, a, lda, op, b, ldb, c, ldc)
}

/// All of `C[0..m, 0..n] += alpha Aᵀ B` for a small `A` stored k x m (column stride `lda`),
/// straight from the operands: each entry a dot product of two contiguous columns, four
/// entries of a column of `C` at a time. Same arithmetic as [`packed`] for `k ≤ KC` (one
/// fused multiply-add chain over `p` from zero, then `c ← α·acc + c`), so bit for bit the same.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn sweep_tn<const F: bool>(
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
    for j in 0..n {
        let (bj, cj) = (b.add(j * ldb), c.add(j * ldc));
        let mut i = 0;
        while i + 4 <= m {
            let ai = [
                a.add(i * lda),
                a.add((i + 1) * lda),
                a.add((i + 2) * lda),
                a.add((i + 3) * lda),
            ];
            let mut acc = [0.0f64; 4];
            for p in 0..k {
                let bv = *bj.add(p);
                for (s, ap) in acc.iter_mut().zip(&ai) {
                    *s = fmadd::<F>(*ap.add(p), bv, *s);
                }
            }
            for (t, s) in acc.iter().enumerate() {
                *cj.add(i + t) = fmadd::<F>(alpha, *s, *cj.add(i + t));
            }
            i += 4;
        }
        while i < m {
            let ap = a.add(i * lda);
            let mut acc = 0.0f64;
            for p in 0..k {
                acc = fmadd::<F>(*ap.add(p), *bj.add(p), acc);
            }
            *cj.add(i) = fmadd::<F>(alpha, acc, *cj.add(i));
            i += 1;
        }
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
pub(super) unsafe fn gemm_impl<const F: bool>(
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
    if beta == 0.0 && ldc == m {
        // contiguous C: one fill (one memset call instead of one per column)
        std::slice::from_raw_parts_mut(c, m * n).fill(0.0);
    } else {
        for j in 0..n {
            let col = std::slice::from_raw_parts_mut(c.add(j * ldc), m);
            if beta == 0.0 {
                col.fill(0.0);
            } else if beta != 1.0 {
                col.iter_mut().for_each(|v| *v *= beta);
            }
        }
    }
    if k == 0 || alpha == 0.0 {
        return;
    }
    // small products (A within a few kB, `op = N`) run straight from the operands; larger
    // ones, and every transposed one, from packed blocks of op(A)
    if op == Op::N && m <= MC && k <= KC && m * k <= 2048 {
        sweep::<F>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
    } else if op == Op::T && k <= KC && m * k <= 2048 {
        sweep_tn::<F>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
    } else {
        // out of line (see `packed_outlined`): only this path pays for the packing buffer
        #[cfg(target_arch = "x86_64")]
        if F {
            // through an opaque pointer: LLVM inlines the `#[target_feature]` function into
            // this one (same features) despite `#[inline(never)]`, buffer and probe included
            let f: PackedFn = std::hint::black_box(packed_fma);
            f(m, n, k, alpha, a, lda, op, b, ldb, c, ldc);
            return;
        }
        let f: PackedFn = std::hint::black_box(packed_outlined);
        f(m, n, k, alpha, a, lda, op, b, ldb, c, ldc);
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// Deterministic entries in [−0.5, 0.5) (a 64-bit LCG), shared by the product tests.
    pub(crate) fn data(len: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..len)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            })
            .collect()
    }

    /// The direct small paths and the packed path agree bit for bit (the contract in the module
    /// doc), with and without FMA, for `op(A) = A` and `Aᵀ`, around the 8 x 4 tile edges.
    #[test]
    fn small_paths_equal_the_packed_path_bit_for_bit() {
        for &(m, n, k) in &[
            (1, 1, 1),
            (6, 6, 6),
            (7, 3, 5),
            (14, 14, 14),
            (9, 13, 24),
            (32, 5, 64),
        ] {
            let (lda_n, lda_t) = (m + 1, k + 2);
            let a_n = data(lda_n * k, 1);
            let a_t = data(lda_t * m, 2);
            let b = data((k + 3) * n, 3);
            let c0 = data((m + 4) * n, 4);
            let (ldb, ldc) = (k + 3, m + 4);
            let run = |path: u8, op: Op, fma: bool| {
                let (a, lda) = if op == Op::N {
                    (&a_n, lda_n)
                } else {
                    (&a_t, lda_t)
                };
                let mut c = c0.clone();
                let (a, b, cp) = (a.as_ptr(), b.as_ptr(), c.as_mut_ptr());
                // SAFETY: the buffers hold the shapes and leading dimensions given.
                unsafe {
                    match (path, op, fma) {
                        (0, Op::N, false) => sweep::<false>(m, n, k, -1.5, a, lda, b, ldb, cp, ldc),
                        (0, Op::N, true) => sweep::<true>(m, n, k, -1.5, a, lda, b, ldb, cp, ldc),
                        (0, Op::T, false) => {
                            sweep_tn::<false>(m, n, k, -1.5, a, lda, b, ldb, cp, ldc)
                        }
                        (0, Op::T, true) => {
                            sweep_tn::<true>(m, n, k, -1.5, a, lda, b, ldb, cp, ldc)
                        }
                        (_, op, false) => {
                            packed::<false>(m, n, k, -1.5, a, lda, op, b, ldb, cp, ldc)
                        }
                        (_, op, true) => packed::<true>(m, n, k, -1.5, a, lda, op, b, ldb, cp, ldc),
                    }
                }
                c
            };
            for op in [Op::N, Op::T] {
                for fma in [false, true] {
                    let (direct, packed) = (run(0, op, fma), run(1, op, fma));
                    let same = direct
                        .iter()
                        .zip(&packed)
                        .all(|(x, y)| x.to_bits() == y.to_bits());
                    assert!(same, "{m}x{n}x{k} {op:?} fma={fma}");
                }
            }
        }
    }
}

//! The small-product kernel: `C = βC + α A B` for `A` of at most 8 rows and 8 columns
//! (`op(A) = A`, any number of columns of `B`), the depth loop unrolled at compile time and each
//! column of `C` held in one or two AVX2 vectors (the last one masked). At n = 6 a square product
//! costs ≈ 340 instructions instead of ≈ 820 through the general 8 x 4 tiles (`kernel.rs`),
//! with the same arithmetic bit for bit: each entry one fused multiply-add chain over the depth
//! from zero, then `c ← fma(α, acc, βc)`.

/// `C = beta C + alpha A B` (`op(A) = A`) by the unrolled [`narrow_fma`] when it applies
/// (`1 ≤ m ≤ 8`, `1 ≤ k ≤ 8`, `α ≠ 0`, a CPU with AVX2 and FMA); false (nothing done)
/// otherwise. Same arithmetic as the general kernels, bit for bit.
///
/// # Safety
/// As [`super::kernel::gemm_ptr`] with `op = N`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) unsafe fn narrow_ptr(
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    b: *const f64,
    ldb: usize,
    beta: f64,
    c: *mut f64,
    ldc: usize,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if (1..=8).contains(&m) && (1..=8).contains(&k) && alpha != 0.0 && crate::cpu::has_avx2_fma() {
        macro_rules! go {
            ($two:literal, $k:literal) => {
                narrow_fma::<$two, $k>(m, n, alpha, a, lda, b, ldb, beta, c, ldc)
            };
        }
        // SAFETY: the CPU supports avx2 and fma (checked just above); the caller's contract
        // (the kernel reads and writes exactly the blocks of the shapes given, masked lanes
        // untouched).
        unsafe {
            match (m > 4, k) {
                (false, 1) => go!(false, 1),
                (false, 2) => go!(false, 2),
                (false, 3) => go!(false, 3),
                (false, 4) => go!(false, 4),
                (false, 5) => go!(false, 5),
                (false, 6) => go!(false, 6),
                (false, 7) => go!(false, 7),
                (false, _) => go!(false, 8),
                (true, 1) => go!(true, 1),
                (true, 2) => go!(true, 2),
                (true, 3) => go!(true, 3),
                (true, 4) => go!(true, 4),
                (true, 5) => go!(true, 5),
                (true, 6) => go!(true, 6),
                (true, 7) => go!(true, 7),
                (true, _) => go!(true, 8),
            }
        }
        return true;
    }
    let _ = (m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
    false
}

/// `C = beta C + alpha A B` for `A` of `m ≤ 8` rows (`TWO`: `m > 4`) and `K` columns, on AVX2
/// registers with the `K` loop unrolled: each column of `C` is one or two vectors (the last one
/// masked), each entry one fused multiply-add chain over `p` from zero, then
/// `c ← fma(α, acc, βc)` with `βc` formed as in [`gemm_impl`] (zero for `β = 0`, `c` for
/// `β = 1`, else `β·c` rounded): bit for bit the arithmetic of the general kernel's micro-tile (the lanes are
/// independent; masked lanes are neither read nor written).
///
/// # Safety
/// As [`super::kernel::gemm_ptr`] (`op = N`, `k = K`), on a CPU with avx2 and fma.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn narrow_fma<const TWO: bool, const K: usize>(
    m: usize,
    n: usize,
    alpha: f64,
    a: *const f64,
    lda: usize,
    b: *const f64,
    ldb: usize,
    beta: f64,
    c: *mut f64,
    ldc: usize,
) {
    use std::arch::x86_64::*;
    // lanes of the last vector of a column (1..=4) and its mask
    let tail = m - 4 * ((m - 1) / 4);
    let mask = _mm256_setr_epi64x(
        -1,
        if tail > 1 { -1 } else { 0 },
        if tail > 2 { -1 } else { 0 },
        if tail > 3 { -1 } else { 0 },
    );
    let load = |p: *const f64| -> (__m256d, __m256d) {
        if TWO {
            (_mm256_loadu_pd(p), _mm256_maskload_pd(p.add(4), mask))
        } else {
            (_mm256_maskload_pd(p, mask), _mm256_setzero_pd())
        }
    };
    let va = _mm256_set1_pd(alpha);
    let vb = _mm256_set1_pd(beta);
    for j in 0..n {
        let (mut lo, mut hi) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        let bj = b.add(j * ldb);
        for p in 0..K {
            let (alo, ahi) = load(a.add(p * lda));
            let bv = _mm256_set1_pd(*bj.add(p));
            lo = _mm256_fmadd_pd(alo, bv, lo);
            if TWO {
                hi = _mm256_fmadd_pd(ahi, bv, hi);
            }
        }
        let cj = c.add(j * ldc);
        let (clo, chi) = if beta == 0.0 {
            (_mm256_setzero_pd(), _mm256_setzero_pd())
        } else {
            let (x, y) = load(cj);
            if beta == 1.0 {
                (x, y)
            } else {
                (_mm256_mul_pd(x, vb), _mm256_mul_pd(y, vb))
            }
        };
        let rlo = _mm256_fmadd_pd(va, lo, clo);
        if TWO {
            _mm256_storeu_pd(cj, rlo);
            _mm256_maskstore_pd(cj.add(4), mask, _mm256_fmadd_pd(va, hi, chi));
        } else {
            _mm256_maskstore_pd(cj, mask, rlo);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::kernel::tests::data;
    use super::super::kernel::{gemm_impl, Op};
    use super::*;

    /// The unrolled narrow kernel equals the general one bit for bit for every row count and
    /// depth it takes (and a few column counts), every kind of `β` (0 over a NaN, 1, other) and
    /// leading dimensions above the shapes, and writes nothing outside the m x n block of `C`.
    #[test]
    fn narrow_kernel_equals_the_general_kernel_bit_for_bit() {
        if !crate::cpu::has_avx2_fma() {
            return;
        }
        for (m, k, n) in
            (1..=8).flat_map(|m| (1..=8).flat_map(move |k| [1, 3, 6, 9].map(|n| (m, k, n))))
        {
            let (lda, ldb, ldc) = (m + 1, k + 2, m + 3);
            let a = data(lda * k, 5);
            let b = data(ldb * n, 6);
            for (beta, alpha) in [(0.0, -1.5), (1.0, 1.0), (-0.75, 0.3), (1.0, -1.0)] {
                let mut c0 = data(ldc * n, 7);
                if beta == 0.0 {
                    c0[1] = f64::NAN;
                }
                let (mut c1, mut c2) = (c0.clone(), c0.clone());
                // SAFETY: the buffers hold the shapes and leading dimensions given; the CPU has
                // avx2 and fma (checked above).
                unsafe {
                    assert!(narrow_ptr(
                        m,
                        n,
                        k,
                        alpha,
                        a.as_ptr(),
                        lda,
                        b.as_ptr(),
                        ldb,
                        beta,
                        c1.as_mut_ptr(),
                        ldc
                    ));
                    gemm_impl::<true>(
                        m,
                        n,
                        k,
                        alpha,
                        a.as_ptr(),
                        lda,
                        Op::N,
                        b.as_ptr(),
                        ldb,
                        beta,
                        c2.as_mut_ptr(),
                        ldc,
                    );
                }
                let same = c1.iter().zip(&c2).all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same, "{m} x {n} x {k}, beta = {beta}");
                for j in 0..n {
                    for i in m..ldc {
                        assert_eq!(c1[i + j * ldc].to_bits(), c0[i + j * ldc].to_bits());
                    }
                }
            }
        }
    }
}

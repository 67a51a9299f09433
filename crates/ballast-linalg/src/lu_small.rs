//! LU with partial pivoting for small matrices (n ≤ [`SMALL_LU_MAX`]): `P A = L U` and the
//! solve `A X = B`, bit for bit the factors and solutions of [`lu_factor`] and [`lu_solve`]
//! (the same pivots and, entry by entry, the same operations in the same order), in fixed-size
//! code: the matrix in a stack array of the exact size, loops the compiler unrolls (and, where
//! the CPU has AVX2, the factorization's column updates four rows per instruction). For the
//! closed form of the finite-horizon Riccati equation and the Padé step of `expm`, two 6 x 6
//! factorizations and solves with six right-hand sides per control update, where the general
//! kernels spend most of their time on loop and bounds overhead. Larger `n` go to the general
//! kernels.
//!
//! The operations reproduced: the factorization is [`lu_factor`]'s unblocked right-looking
//! elimination for `n ≤ 2 NB` (first largest `|a_ik|` as pivot, whole-row swaps, the column
//! scaled by `1 / a_kk`, rank-one update `a_ij −= a_ik a_kj` skipped for `a_kj = 0`); the solve
//! is [`lu_solve`]'s single-block forward and back substitution, whose right-hand sides in
//! groups of four never skip a zero multiplier and whose remaining ones (the last `nrhs mod 4`)
//! do (which can change the sign of a zero).

use crate::lu::{lu_factor, lu_solve};

/// Largest `n` handled by the fixed-size code of [`lu_factor_small`] and [`lu_solve_small`].
pub const SMALL_LU_MAX: usize = 8;

/// [`lu_factor`] (same factors, pivots and return value, bit for bit), with fixed-size code
/// for `n ≤ SMALL_LU_MAX`.
pub fn lu_factor_small(n: usize, a: &mut [f64], piv: &mut [usize]) -> f64 {
    match n {
        1 => factor::<1>(a, piv),
        2 => factor::<2>(a, piv),
        3 => factor::<3>(a, piv),
        4 => factor::<4>(a, piv),
        5 => factor::<5>(a, piv),
        6 => factor::<6>(a, piv),
        7 => factor::<7>(a, piv),
        8 => factor::<8>(a, piv),
        _ => lu_factor(n, a, piv),
    }
}

/// [`lu_solve`] (same solution bit for bit) with fixed-size code for `n ≤ SMALL_LU_MAX`.
pub fn lu_solve_small(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
    match n {
        1 => solve::<1>(lu, piv, b, nrhs),
        2 => solve::<2>(lu, piv, b, nrhs),
        3 => solve::<3>(lu, piv, b, nrhs),
        4 => solve::<4>(lu, piv, b, nrhs),
        5 => solve::<5>(lu, piv, b, nrhs),
        6 => solve::<6>(lu, piv, b, nrhs),
        7 => solve::<7>(lu, piv, b, nrhs),
        8 => solve::<8>(lu, piv, b, nrhs),
        _ => lu_solve(n, lu, piv, b, nrhs),
    }
}

/// Partial pivoting at step `k` on the columns `m` (rows `0..N` of each): the first row of
/// largest `|m_ik|`, `i ≥ k`, swapped with row `k` in every column; returns its index.
#[inline(always)]
fn pivot_swap<const N: usize>(m: &mut [impl AsMut<[f64]> + AsRef<[f64]>], k: usize) -> usize {
    let colk = m[k].as_ref();
    let mut p = k;
    let mut best = colk[k].abs();
    for (i, v) in colk.iter().enumerate().take(N).skip(k + 1) {
        if v.abs() > best {
            best = v.abs();
            p = i;
        }
    }
    if p != k {
        for col in m.iter_mut() {
            col.as_mut().swap(k, p);
        }
    }
    p
}

fn factor<const N: usize>(a: &mut [f64], piv: &mut [usize]) -> f64 {
    assert!(a.len() >= N * N && piv.len() >= N);
    #[cfg(target_arch = "x86_64")]
    if N >= 2 && crate::cpu::has_avx2_fma() {
        // SAFETY: the CPU supports avx2 (checked just above); sizes asserted above.
        return unsafe { factor_avx::<N>(a, piv) };
    }
    factor_scalar::<N>(a, piv)
}

/// The portable [`factor`] (any CPU).
fn factor_scalar<const N: usize>(a: &mut [f64], piv: &mut [usize]) -> f64 {
    assert!(a.len() >= N * N && piv.len() >= N);
    // columns of the matrix
    let mut m = [[0.0f64; N]; N];
    for (j, col) in m.iter_mut().enumerate() {
        col.copy_from_slice(&a[j * N..j * N + N]);
    }
    for k in 0..N {
        piv[k] = pivot_swap::<N>(&mut m, k);
        let d = m[k][k];
        if d == 0.0 {
            continue;
        }
        let inv = 1.0 / d;
        for i in (k + 1)..N {
            m[k][i] *= inv;
        }
        let colk = m[k];
        for col in m.iter_mut().skip(k + 1) {
            let f = col[k];
            if f != 0.0 {
                for i in (k + 1)..N {
                    col[i] -= colk[i] * f;
                }
            }
        }
    }
    for (j, col) in m.iter().enumerate() {
        a[j * N..j * N + N].copy_from_slice(col);
    }
    // smallest |u_kk| over the largest, as lu_factor
    let (umax, umin) = (0..N).fold((0.0f64, f64::INFINITY), |(hi, lo), k| {
        (hi.max(m[k][k].abs()), lo.min(m[k][k].abs()))
    });
    if umax == 0.0 || !umin.is_finite() {
        0.0
    } else {
        umin / umax
    }
}

/// [`factor`] with the column updates (the scaling of column k below the pivot and the
/// rank-one update of each later column) on AVX2 vectors over the rows: the same products and
/// differences entry by entry (multiply, then subtract: no fused multiply-add), the rows at
/// or above the pivot kept by a blend, so the factors are the same bit for bit; the pivot
/// search and the row swaps stay scalar.
///
/// # Safety
/// The CPU supports avx2; `a` holds N x N entries and `piv` N.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn factor_avx<const N: usize>(a: &mut [f64], piv: &mut [usize]) -> f64 {
    use std::arch::x86_64::*;
    // columns padded to two vectors of four rows (the padding rows stay zero)
    let mut m = [[0.0f64; 8]; N];
    for (j, col) in m.iter_mut().enumerate() {
        col[..N].copy_from_slice(&a[j * N..j * N + N]);
    }
    let two = N > 4;
    let rows_lo = _mm256_setr_pd(0.0, 1.0, 2.0, 3.0);
    let rows_hi = _mm256_setr_pd(4.0, 5.0, 6.0, 7.0);
    for k in 0..N {
        piv[k] = pivot_swap::<N>(&mut m, k);
        let d = m[k][k];
        if d == 0.0 {
            continue;
        }
        let kk = _mm256_set1_pd(k as f64);
        // lanes of the rows below the pivot
        let below = [
            _mm256_cmp_pd::<_CMP_GT_OQ>(rows_lo, kk),
            _mm256_cmp_pd::<_CMP_GT_OQ>(rows_hi, kk),
        ];
        let inv = _mm256_set1_pd(1.0 / d);
        let vecs = if two { 2 } else { 1 };
        let mut colk = [_mm256_setzero_pd(); 2];
        for (h, ck) in colk.iter_mut().enumerate().take(vecs) {
            let ptr = m[k].as_mut_ptr().add(4 * h);
            let c = _mm256_loadu_pd(ptr);
            *ck = _mm256_blendv_pd(c, _mm256_mul_pd(c, inv), below[h]);
            _mm256_storeu_pd(ptr, *ck);
        }
        for col in m.iter_mut().skip(k + 1) {
            let f = col[k];
            if f != 0.0 {
                let vf = _mm256_set1_pd(f);
                for (h, ck) in colk.iter().enumerate().take(vecs) {
                    let ptr = col.as_mut_ptr().add(4 * h);
                    let c = _mm256_loadu_pd(ptr);
                    let upd = _mm256_sub_pd(c, _mm256_mul_pd(*ck, vf));
                    _mm256_storeu_pd(ptr, _mm256_blendv_pd(c, upd, below[h]));
                }
            }
        }
    }
    for (j, col) in m.iter().enumerate() {
        a[j * N..j * N + N].copy_from_slice(&col[..N]);
    }
    // smallest |u_kk| over the largest, as lu_factor (same max/min sequence)
    let (mut umax, mut umin) = (0.0f64, f64::INFINITY);
    for (k, col) in m.iter().enumerate() {
        umax = umax.max(col[k].abs());
        umin = umin.min(col[k].abs());
    }
    if umax == 0.0 || !umin.is_finite() {
        0.0
    } else {
        umin / umax
    }
}

fn solve<const N: usize>(lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
    assert!(lu.len() >= N * N && piv.len() >= N && b.len() >= N * nrhs);

    let mut f = [[0.0f64; N]; N];
    for (j, col) in f.iter_mut().enumerate() {
        col.copy_from_slice(&lu[j * N..j * N + N]);
    }
    // lu_solve's columns in groups of four do not skip zero multipliers, the rest do
    let grouped = nrhs / 4 * 4;
    for (c, x) in b.chunks_exact_mut(N).take(nrhs).enumerate() {
        let skip = c >= grouped;
        let mut v = [0.0f64; N];
        v.copy_from_slice(x);
        for k in 0..N {
            if piv[k] != k {
                v.swap(k, piv[k]);
            }
        }
        // L z = P b (unit lower)
        for k in 0..N {
            let vk = v[k];
            if skip && vk == 0.0 {
                continue;
            }
            for i in (k + 1)..N {
                v[i] -= f[k][i] * vk;
            }
        }
        // U x = z
        for k in (0..N).rev() {
            let vk = v[k] / f[k][k];
            v[k] = vk;
            if skip && vk == 0.0 {
                continue;
            }
            for i in 0..k {
                v[i] -= f[k][i] * vk;
            }
        }
        x.copy_from_slice(&v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic entries in (−1, 1) (a golden-ratio sequence through a sine).
    fn data(len: usize, seed: u64) -> Vec<f64> {
        let phase = 0.618_033_988_749_895 * (seed as f64 + 1.0);
        (0..len)
            .map(|i| (7.3 * (i as f64 + phase)).sin() * (1.0 + (i % 5) as f64) / 5.0)
            .collect()
    }

    /// Factors, pivots, return value and solutions equal the general kernels' bit for bit,
    /// including zero entries (skipped multipliers, signed zeros) and a singular matrix.
    #[test]
    fn small_lu_equals_the_general_kernels_bit_for_bit() {
        let same = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(a, b)| a.to_bits() == b.to_bits());
        for n in 1..=9 {
            for seed in 0..6u64 {
                let mut a = data(n * n, 10 + seed);
                if seed >= 3 {
                    // zeros (and a negative zero) in the matrix; seed 5 also a zero column
                    for (i, v) in a.iter_mut().enumerate() {
                        if i % 3 == 1 {
                            *v = 0.0;
                        }
                        if i % 7 == 2 {
                            *v = -0.0;
                        }
                    }
                    if seed == 5 {
                        a[..n].fill(0.0);
                    }
                }
                let (mut a1, mut a2) = (a.clone(), a.clone());
                let (mut p1, mut p2) = (vec![0; n], vec![0; n]);
                let (mut a3, mut p3) = (a.clone(), vec![0; n]);
                let r1 = lu_factor(n, &mut a1, &mut p1);
                let r2 = lu_factor_small(n, &mut a2, &mut p2);
                assert!(
                    same(&a1, &a2) && p1 == p2 && r1.to_bits() == r2.to_bits(),
                    "n {n}"
                );
                // the portable path too (lu_factor_small takes AVX2 where the CPU has it)
                let r3 = match n {
                    1 => factor_scalar::<1>(&mut a3, &mut p3),
                    2 => factor_scalar::<2>(&mut a3, &mut p3),
                    3 => factor_scalar::<3>(&mut a3, &mut p3),
                    4 => factor_scalar::<4>(&mut a3, &mut p3),
                    5 => factor_scalar::<5>(&mut a3, &mut p3),
                    6 => factor_scalar::<6>(&mut a3, &mut p3),
                    7 => factor_scalar::<7>(&mut a3, &mut p3),
                    8 => factor_scalar::<8>(&mut a3, &mut p3),
                    _ => lu_factor(n, &mut a3, &mut p3),
                };
                assert!(
                    same(&a1, &a3) && p1 == p3 && r1.to_bits() == r3.to_bits(),
                    "n {n} (portable)"
                );
                for nrhs in [1, 3, 4, 6, 9] {
                    let mut b = data(n * nrhs, 100 + seed);
                    for (i, v) in b.iter_mut().enumerate() {
                        if (i + seed as usize).is_multiple_of(4) {
                            *v = if i.is_multiple_of(2) { 0.0 } else { -0.0 };
                        }
                    }
                    let (mut b1, mut b2) = (b.clone(), b);
                    lu_solve(n, &a1, &p1, &mut b1, nrhs);
                    lu_solve_small(n, &a1, &p1, &mut b2, nrhs);
                    assert!(same(&b1, &b2), "n {n} nrhs {nrhs} seed {seed}");
                }
            }
        }
    }
}

//! Solves from the right with a small symmetric positive definite matrix: `X ← X W⁻¹` for
//! `W = C Cᵀ` (C lower, from [`crate::cholesky`]) and `X` r x m, by the two triangular
//! systems `Y Cᵀ = X`, then `X C = Y`, column by column:
//! `y_j = (x_j − Σ_{i<j} c_ji y_i) / c_jj` (j = 0, …, m−1), then
//! `x_j = (y_j − Σ_{i>j} c_ij x_i) / c_jj` (j = m−1, …, 0).
//! The rows of `X` are independent and are taken four at a time (one SIMD lane each);
//! `m² r` multiply-adds and `2 m r` divisions, no workspace, no allocation.
//! (The finite-horizon discrete Riccati sweep's gain `Lᵀ = G W⁻¹`, `W = BᵀKB + R`, is the use:
//! r = n rows, m = inputs; [`crate::chol_solve`] goes one right-hand side at a time, down the
//! strided rows of `X` here.)

/// `X ← X (C Cᵀ)⁻¹` in place: `c` the m x m lower Cholesky factor (ld m; the strict upper
/// triangle is not read), `x` r x m with leading dimension `ldx ≥ r`. Rows are independent
/// (each row `ξ` of `X` becomes `ξ W⁻¹`): they are taken four at a time, one lane each (AVX2/FMA
/// selected at run time, portable fallback). Panics if the slices are shorter than the shapes
/// (a caller's programming error).
pub fn chol_right_solve(r: usize, m: usize, c: &[f64], x: &mut [f64], ldx: usize) {
    if r == 0 || m == 0 {
        return;
    }
    assert!(ldx >= r && c.len() >= m * m && x.len() >= ldx * (m - 1) + r);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has avx2 and fma (checked); the bounds are asserted above.
            unsafe { solve_fma(r, m, c.as_ptr(), x.as_mut_ptr(), ldx) };
            return;
        }
    }
    // SAFETY: the bounds are asserted above.
    unsafe { solve::<false>(r, m, c.as_ptr(), x.as_mut_ptr(), ldx) };
}

/// [`solve`] with AVX2/FMA.
///
/// # Safety
/// As [`solve`], on a CPU with avx2 and fma.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn solve_fma(r: usize, m: usize, c: *const f64, x: *mut f64, ldx: usize) {
    solve::<true>(r, m, c, x, ldx)
}

/// `v − a b`, fused with `F`.
#[inline(always)]
fn nmadd<const F: bool>(a: f64, b: f64, v: f64) -> f64 {
    if F {
        (-a).mul_add(b, v)
    } else {
        v - a * b
    }
}

/// The two triangular solves on rows `0..r` of `X`, `L` rows at a time.
///
/// # Safety
/// `c` valid for m x m (ld m), `x` for r x m with leading dimension `ldx ≥ r`.
#[inline(always)]
unsafe fn solve<const F: bool>(r: usize, m: usize, c: *const f64, x: *mut f64, ldx: usize) {
    let mut i0 = 0;
    while i0 + 4 <= r {
        rows::<4, F>(m, c, x.add(i0), ldx);
        i0 += 4;
    }
    while i0 < r {
        rows::<1, F>(m, c, x.add(i0), ldx);
        i0 += 1;
    }
}

/// Rows `0..L` of `X` (`x` at the first of them): `Y Cᵀ = X` forward, then `X C = Y` backward,
/// in place.
///
/// # Safety
/// As [`solve`], with `L` rows from `x`.
#[inline(always)]
unsafe fn rows<const L: usize, const F: bool>(m: usize, c: *const f64, x: *mut f64, ldx: usize) {
    let load = |j: usize| {
        let mut v = [0.0f64; L];
        for (t, vt) in v.iter_mut().enumerate() {
            *vt = *x.add(t + j * ldx);
        }
        v
    };
    for j in 0..m {
        let mut v = load(j);
        for i in 0..j {
            let cji = *c.add(j + i * m);
            let y = load(i);
            for t in 0..L {
                v[t] = nmadd::<F>(cji, y[t], v[t]);
            }
        }
        let d = *c.add(j + j * m);
        for (t, vt) in v.iter().enumerate() {
            *x.add(t + j * ldx) = vt / d;
        }
    }
    for j in (0..m).rev() {
        let mut v = load(j);
        for i in (j + 1)..m {
            let cij = *c.add(i + j * m);
            let y = load(i);
            for t in 0..L {
                v[t] = nmadd::<F>(cij, y[t], v[t]);
            }
        }
        let d = *c.add(j + j * m);
        for (t, vt) in v.iter().enumerate() {
            *x.add(t + j * ldx) = vt / d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{cholesky, gemm};

    /// `X W⁻¹ W = X` to rounding for SPD `W` (m = 1, 2, 6, 7), with a leading dimension
    /// larger than the rows.
    #[test]
    fn right_solve_inverts_w() {
        let mut s = 11u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for &(r, m) in &[(1, 1), (5, 2), (12, 6), (13, 7)] {
            let g: Vec<f64> = (0..m * m).map(|_| rnd()).collect();
            // W = G Gᵀ + m I
            let mut w = vec![0.0; m * m];
            for j in 0..m {
                for i in 0..m {
                    let mut v = if i == j { m as f64 } else { 0.0 };
                    for k in 0..m {
                        v += g[i + k * m] * g[j + k * m];
                    }
                    w[i + j * m] = v;
                }
            }
            let ldx = r + 3;
            let x0: Vec<f64> = (0..ldx * m).map(|_| rnd()).collect();
            let mut c = w.clone();
            assert!(cholesky(m, &mut c, 0.0));
            let mut x = x0.clone();
            chol_right_solve(r, m, &c, &mut x, ldx);
            let mut back = vec![0.0; ldx * m];
            gemm(r, m, m, 1.0, &x, ldx, &w, m, 0.0, &mut back, ldx);
            for j in 0..m {
                for i in 0..r {
                    let (a, b) = (back[i + j * ldx], x0[i + j * ldx]);
                    assert!((a - b).abs() < 1e-13, "r={r} m={m} ({i},{j}): {a} vs {b}");
                }
                // rows past r untouched
                for i in r..ldx {
                    assert_eq!(x[i + j * ldx], x0[i + j * ldx]);
                }
            }
        }
    }
}

//! Solves from the right with a small symmetric positive definite matrix: `X ← X W⁻¹` for
//! `W = C Cᵀ` (C lower, from [`crate::cholesky()`] or [`spd_right_solve`], which factors first) and `X` r x m, by the two triangular
//! systems `Y Cᵀ = X`, then `X C = Y`, column by column:
//! `y_j = (x_j − Σ_{i<j} c_ji y_i) / c_jj` (j = 0, …, m−1), then
//! `x_j = (y_j − Σ_{i>j} c_ij x_i) / c_jj` (j = m−1, …, 0).
//! The rows of `X` are independent and are taken eight or four at a time (one SIMD lane each);
//! `m² r` multiply-adds and `2 m r` divisions, no workspace, no allocation.
//! (The finite-horizon discrete Riccati sweep's gain `Lᵀ = G W⁻¹`, `W = BᵀKB + R`, is the use:
//! r = n rows, m = inputs; [`crate::chol_solve`] goes one right-hand side at a time, down the
//! strided rows of `X` here.)

/// `X ← X (C Cᵀ)⁻¹` in place: `c` the m x m lower Cholesky factor (ld m; the strict upper
/// triangle is not read), `x` r x m with leading dimension `ldx ≥ r`. Rows are independent
/// (each row `ξ` of `X` becomes `ξ W⁻¹`): they are taken eight or four at a time, one SIMD lane
/// each (AVX2/FMA selected at run time, portable fallback). Panics if the slices are shorter
/// than the shapes (a caller's programming error).
pub fn chol_right_solve(r: usize, m: usize, c: &[f64], x: &mut [f64], ldx: usize) {
    if r == 0 || m == 0 {
        return;
    }
    assert!(ldx >= r && c.len() >= m * m && x.len() >= ldx * (m - 1) + r);
    // SAFETY: the bounds are asserted above; `c` is only read (factor = false).
    unsafe {
        dispatch(
            false,
            r,
            m,
            c.as_ptr() as *mut f64,
            x.as_mut_ptr(),
            ldx,
            0.0,
        )
    };
}

/// `W = C Cᵀ` in place (m x m, ld m, lower triangle read and written, the strict upper
/// triangle not touched), then `X ← X W⁻¹` as [`chol_right_solve`]; false (and `X` untouched)
/// if a pivot `w_jj − Σ c_jk²` is not above `tol · max_i w_ii` or not finite. The factorization
/// is [`crate::cholesky()`]'s, operation for operation (the same factor, bit for bit), without its
/// bounds checks; for m ≤ 8 factor and solve are compiled for the fixed m (fully unrolled:
/// the loop overhead dominated at m = 6).
pub fn spd_right_solve(
    r: usize,
    m: usize,
    w: &mut [f64],
    x: &mut [f64],
    ldx: usize,
    tol: f64,
) -> bool {
    assert!(w.len() >= m * m);
    if r == 0 || m == 0 {
        // SAFETY: `w` holds m x m entries (asserted).
        return unsafe { factor(m, w.as_mut_ptr(), tol) };
    }
    assert!(ldx >= r && x.len() >= ldx * (m - 1) + r);
    // SAFETY: the bounds are asserted above; `w` is a unique borrow.
    unsafe { dispatch(true, r, m, w.as_mut_ptr(), x.as_mut_ptr(), ldx, tol) }
}

/// [`run`] with the FMA choice made and m fixed for m ≤ 8.
///
/// # Safety
/// As [`run`].
unsafe fn dispatch(
    fac: bool,
    r: usize,
    m: usize,
    c: *mut f64,
    x: *mut f64,
    ldx: usize,
    tol: f64,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU has avx2 and fma (checked); the caller's contract.
            return unsafe { dispatch_fma(fac, r, m, c, x, ldx, tol) };
        }
    }
    // SAFETY: the caller's contract.
    unsafe { dispatch_m::<false>(fac, r, m, c, x, ldx, tol) }
}

/// [`dispatch_m`] with AVX2/FMA.
///
/// # Safety
/// As [`run`], on a CPU with avx2 and fma.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn dispatch_fma(
    fac: bool,
    r: usize,
    m: usize,
    c: *mut f64,
    x: *mut f64,
    ldx: usize,
    tol: f64,
) -> bool {
    dispatch_m::<true>(fac, r, m, c, x, ldx, tol)
}

/// [`run`] instantiated with a literal m for m ≤ 8 (constant-folded, unrolled), else generic.
///
/// # Safety
/// As [`run`].
#[inline(always)]
unsafe fn dispatch_m<const F: bool>(
    fac: bool,
    r: usize,
    m: usize,
    c: *mut f64,
    x: *mut f64,
    ldx: usize,
    tol: f64,
) -> bool {
    match m {
        1 => run::<F>(fac, r, 1, c, x, ldx, tol),
        2 => run::<F>(fac, r, 2, c, x, ldx, tol),
        3 => run::<F>(fac, r, 3, c, x, ldx, tol),
        4 => run::<F>(fac, r, 4, c, x, ldx, tol),
        5 => run::<F>(fac, r, 5, c, x, ldx, tol),
        6 => run::<F>(fac, r, 6, c, x, ldx, tol),
        7 => run::<F>(fac, r, 7, c, x, ldx, tol),
        8 => run::<F>(fac, r, 8, c, x, ldx, tol),
        _ => run::<F>(fac, r, m, c, x, ldx, tol),
    }
}

/// Factor `c` in place if `fac` (false if not positive definite), then solve.
///
/// # Safety
/// `c` valid for m x m (ld m; written only if `fac`), `x` for r x m with leading dimension
/// `ldx ≥ r`, not overlapping `c`.
#[inline(always)]
unsafe fn run<const F: bool>(
    fac: bool,
    r: usize,
    m: usize,
    c: *mut f64,
    x: *mut f64,
    ldx: usize,
    tol: f64,
) -> bool {
    if fac && !factor(m, c, tol) {
        return false;
    }
    let mut i0 = 0;
    while i0 + 8 <= r {
        rows::<8, F>(m, c, x.add(i0), ldx);
        i0 += 8;
    }
    if i0 + 4 <= r {
        rows::<4, F>(m, c, x.add(i0), ldx);
        i0 += 4;
    }
    while i0 < r {
        rows::<1, F>(m, c, x.add(i0), ldx);
        i0 += 1;
    }
    true
}

/// Cholesky of the m x m `a` in place ([`crate::cholesky_checked`]'s operations).
///
/// # Safety
/// `a` valid for m x m entries (every index is `i + j m`, i, j < m).
#[inline(always)]
unsafe fn factor(m: usize, a: *mut f64, tol: f64) -> bool {
    unsafe {
        let mut dmax = 0.0f64;
        for i in 0..m {
            dmax = dmax.max((*a.add(i + i * m)).abs());
        }
        for j in 0..m {
            let mut d = *a.add(j + j * m);
            for k in 0..j {
                let l = *a.add(j + k * m);
                d -= l * l;
            }
            if !(d > tol * dmax) || !d.is_finite() {
                return false;
            }
            let l = d.sqrt();
            *a.add(j + j * m) = l;
            for i in (j + 1)..m {
                let mut v = *a.add(i + j * m);
                for k in 0..j {
                    v -= *a.add(i + k * m) * *a.add(j + k * m);
                }
                *a.add(i + j * m) = v / l;
            }
        }
    }
    true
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

/// Rows `0..L` of `X` (`x` at the first of them): `Y Cᵀ = X` forward, then `X C = Y` backward,
/// in place.
///
/// # Safety
/// As [`run`], with `L` rows from `x`.
#[inline(always)]
unsafe fn rows<const L: usize, const F: bool>(m: usize, c: *const f64, x: *mut f64, ldx: usize) {
    // one (vector) load of the L rows of column j
    let load = |j: usize| (x.add(j * ldx) as *const [f64; L]).read_unaligned();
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
        for vt in v.iter_mut() {
            *vt /= d;
        }
        (x.add(j * ldx) as *mut [f64; L]).write_unaligned(v);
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
        for vt in v.iter_mut() {
            *vt /= d;
        }
        (x.add(j * ldx) as *mut [f64; L]).write_unaligned(v);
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
            let (mut c2, mut x2) = (w.clone(), x0.clone());
            assert!(spd_right_solve(r, m, &mut c2, &mut x2, ldx, 0.0));
            assert!(c2.iter().zip(&c).all(|(p, q)| p.to_bits() == q.to_bits()));
            assert!(x2.iter().zip(&x).all(|(p, q)| p.to_bits() == q.to_bits()));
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
        // not positive definite: false, X untouched
        let (mut w, mut x) = ([1.0, 2.0, 2.0, 1.0], [3.0, 4.0]);
        assert!(!spd_right_solve(1, 2, &mut w, &mut x, 1, 0.0));
        assert_eq!(x, [3.0, 4.0]);
    }
}

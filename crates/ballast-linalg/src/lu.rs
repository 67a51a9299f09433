//! LU factorization with partial pivoting, `P A = L U` (unit lower `L`, stored below the
//! diagonal; `U` on and above), and solves with `A` or `Aᵀ` for any number of right-hand sides.
//! Workspace: the pivot vector (`n` entries, [`lu_scratch`]); no allocation.
//!
//! Blocked (LAPACK's `dgetrf`/`dgetrs` structure): from `n > NB` the factorization works on
//! panels of [`NB`] columns (unblocked panel, then a triangular solve for the block row of `U`
//! and a [`gemm`](crate::gemm) update of the trailing matrix), and every triangular solve
//! handles `NB` rows at a time, the rest of the right-hand sides updated by one product, so the
//! O(n² · nrhs) work runs in the register-blocked product kernel. Inside a diagonal block the
//! right-hand sides go four at a time (independent recurrences in flight; each column's
//! arithmetic is the column-at-a-time order).

use crate::product::{gemm_ptr, Op};

/// Panel width and triangular-solve block of the blocked factorization and solves.
pub const NB: usize = 32;

/// Entries of the pivot vector that [`lu_factor`] needs for an `n x n` matrix.
pub const fn lu_scratch(n: usize) -> usize {
    n
}

/// LU factorization with partial pivoting in place (n x n). Returns the smallest |u_kk|
/// divided by the largest (0 when exactly singular).
pub fn lu_factor(n: usize, a: &mut [f64], piv: &mut [usize]) -> f64 {
    assert!(a.len() >= n * n && piv.len() >= n);
    if n > 2 * NB {
        let mut k0 = 0;
        while k0 < n {
            let nb = NB.min(n - k0);
            // panel: columns k0..k0+nb, rows k0..n (row swaps applied to whole rows)
            panel(n, a, piv, k0, nb);
            let rest = n - k0 - nb;
            if rest > 0 {
                // U12 = L11⁻¹ A12 (unit lower, rows k0..k0+nb, columns k0+nb..n)
                let base = a.as_mut_ptr();
                // SAFETY: a is n x n (asserted); L11 (columns k0..k0+nb) and A12 (columns
                // k0+nb..) are disjoint column ranges; the product reads L21 (columns
                // k0..k0+nb, rows below) and U12 and writes A22, again disjoint.
                unsafe {
                    unit_lower_block(
                        nb,
                        base.add(k0 + k0 * n),
                        n,
                        base.add(k0 + (k0 + nb) * n),
                        n,
                        rest,
                    );
                    gemm_ptr(
                        rest,
                        rest,
                        nb,
                        -1.0,
                        base.add(k0 + nb + k0 * n),
                        n,
                        Op::N,
                        base.add(k0 + (k0 + nb) * n),
                        n,
                        1.0,
                        base.add(k0 + nb + (k0 + nb) * n),
                        n,
                    );
                }
            }
            k0 += nb;
        }
    } else {
        panel(n, a, piv, 0, n);
    }
    if n == 0 {
        return 1.0;
    }
    let (mut umax, mut umin) = (0.0f64, f64::INFINITY);
    for k in 0..n {
        let d = a[k + k * n].abs();
        umax = umax.max(d);
        umin = umin.min(d);
    }
    if umax == 0.0 || !umin.is_finite() {
        0.0
    } else {
        umin / umax
    }
}

/// Unblocked right-looking LU of the panel `a[k0.., k0..k0+nb]`; pivots are global row
/// indices, row swaps act on all `n` columns.
fn panel(n: usize, a: &mut [f64], piv: &mut [usize], k0: usize, nb: usize) {
    for k in k0..k0 + nb {
        let mut p = k;
        let mut best = a[k + k * n].abs();
        for i in (k + 1)..n {
            let v = a[i + k * n].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k + j * n, p + j * n);
            }
        }
        let d = a[k + k * n];
        if d == 0.0 {
            continue;
        }
        let inv = 1.0 / d;
        for i in (k + 1)..n {
            a[i + k * n] *= inv;
        }
        for j in (k + 1)..(k0 + nb) {
            let f = a[k + j * n];
            if f != 0.0 {
                let (left, right) = a.split_at_mut(j * n);
                let colk = &left[k * n..k * n + n];
                let colj = &mut right[..n];
                for i in (k + 1)..n {
                    colj[i] -= colk[i] * f;
                }
            }
        }
    }
}

/// Apply the row interchanges `piv` (forward) to the n x nrhs `b`.
fn apply_pivots(n: usize, piv: &[usize], b: &mut [f64], nrhs: usize) {
    for c in 0..nrhs {
        let x = &mut b[c * n..c * n + n];
        for k in 0..n {
            let p = piv[k];
            if p != k {
                x.swap(k, p);
            }
        }
    }
}

/// Solve `A X = B` in place with the factors of [`lu_factor`]; `b` is n x nrhs.
pub fn lu_solve(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
    assert!(lu.len() >= n * n && piv.len() >= n && b.len() >= n * nrhs);
    if n == 0 || nrhs == 0 {
        return;
    }
    apply_pivots(n, piv, b, nrhs);
    // SAFETY: bounds asserted above.
    unsafe {
        // L Z = P B, then U X = Z
        down(
            n,
            lu.as_ptr(),
            b.as_mut_ptr(),
            nrhs,
            unit_lower_block,
            Op::N,
        );
        up(n, lu.as_ptr(), b.as_mut_ptr(), nrhs, upper_block, Op::N);
    }
}

/// Solve `Aᵀ X = B` in place with the factors of [`lu_factor`] (`P A = L U`).
pub fn lu_solve_t(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
    assert!(lu.len() >= n * n && piv.len() >= n && b.len() >= n * nrhs);
    if n == 0 || nrhs == 0 {
        return;
    }
    // SAFETY: bounds asserted above.
    unsafe {
        // Uᵀ Z = B, then Lᵀ W = Z
        down(n, lu.as_ptr(), b.as_mut_ptr(), nrhs, upper_t_block, Op::T);
        up(
            n,
            lu.as_ptr(),
            b.as_mut_ptr(),
            nrhs,
            unit_lower_t_block,
            Op::T,
        );
    }
    // X = Pᵀ W
    for c in 0..nrhs {
        let x = &mut b[c * n..c * n + n];
        for k in (0..n).rev() {
            let p = piv[k];
            if p != k {
                x.swap(k, p);
            }
        }
    }
}

/// A diagonal-block triangular solve (`nb`, factor block and its ld, `X` block, its ld, nrhs).
type DiagSolve = unsafe fn(usize, *const f64, usize, *mut f64, usize, usize);

/// Forward substitution by blocks of [`NB`] rows with the lower triangle of `op(LU)` (`Op::N`:
/// `L`; `Op::T`: `Uᵀ`): the block's rows by `diag`, the rows below updated by one product with
/// the block column of `op(LU)` under the diagonal block.
///
/// # Safety
/// `lu` is n x n, `x` n x nrhs (ld n), not overlapping.
unsafe fn down(n: usize, lu: *const f64, x: *mut f64, nrhs: usize, diag: DiagSolve, op: Op) {
    let mut k0 = 0;
    while k0 < n {
        let nb = NB.min(n - k0);
        diag(nb, lu.add(k0 + k0 * n), n, x.add(k0), n, nrhs);
        let below = n - k0 - nb;
        if below > 0 {
            let a = match op {
                Op::N => lu.add(k0 + nb + k0 * n),
                Op::T => lu.add(k0 + (k0 + nb) * n),
            };
            // rows below ← rows below − op(LU)[below, block] X[block] (disjoint rows of x)
            gemm_ptr(
                below,
                nrhs,
                nb,
                -1.0,
                a,
                n,
                op,
                x.add(k0),
                n,
                1.0,
                x.add(k0 + nb),
                n,
            );
        }
        k0 += nb;
    }
}

/// Back substitution by blocks of [`NB`] rows with the upper triangle of `op(LU)` (`Op::N`:
/// `U`; `Op::T`: `Lᵀ`), bottom up; the rows above updated by one product.
///
/// # Safety
/// As [`down`].
unsafe fn up(n: usize, lu: *const f64, x: *mut f64, nrhs: usize, diag: DiagSolve, op: Op) {
    let mut k1 = n;
    while k1 > 0 {
        let nb = NB.min(k1);
        let k0 = k1 - nb;
        diag(nb, lu.add(k0 + k0 * n), n, x.add(k0), n, nrhs);
        if k0 > 0 {
            let a = match op {
                Op::N => lu.add(k0 * n),
                Op::T => lu.add(k0),
            };
            gemm_ptr(k0, nrhs, nb, -1.0, a, n, op, x.add(k0), n, 1.0, x, n);
        }
        k1 = k0;
    }
}

/// Four right-hand-side columns at a time (`C` columns, `C ≤ 4`), then the rest one by one:
/// calls `f(first column, number of columns)`.
#[inline(always)]
fn by_fours(nrhs: usize, mut f: impl FnMut(usize, usize)) {
    let mut c = 0;
    while c + 4 <= nrhs {
        f(c, 4);
        c += 4;
    }
    while c < nrhs {
        f(c, 1);
        c += 1;
    }
}

/// `X ← L⁻¹ X` for the unit lower `nb x nb` block `l` (ld `ldl`) and `X` nb x nrhs (ld `ldx`).
///
/// # Safety
/// `l` and `x` valid for the given shapes and leading dimensions, not overlapping.
unsafe fn unit_lower_block(
    nb: usize,
    l: *const f64,
    ldl: usize,
    x: *mut f64,
    ldx: usize,
    nrhs: usize,
) {
    by_fours(nrhs, |c, w| {
        let xc = x.add(c * ldx);
        for k in 0..nb {
            let lk = l.add(k * ldl);
            if w == 4 {
                let v = [
                    *xc.add(k),
                    *xc.add(k + ldx),
                    *xc.add(k + 2 * ldx),
                    *xc.add(k + 3 * ldx),
                ];
                for i in (k + 1)..nb {
                    let li = *lk.add(i);
                    for (jj, vj) in v.iter().enumerate() {
                        *xc.add(i + jj * ldx) -= li * vj;
                    }
                }
            } else {
                let v = *xc.add(k);
                if v != 0.0 {
                    for i in (k + 1)..nb {
                        *xc.add(i) -= *lk.add(i) * v;
                    }
                }
            }
        }
    });
}

/// `X ← U⁻¹ X` for the upper `nb x nb` block `u` (non-unit diagonal).
///
/// # Safety
/// As [`unit_lower_block`].
unsafe fn upper_block(nb: usize, u: *const f64, ldu: usize, x: *mut f64, ldx: usize, nrhs: usize) {
    by_fours(nrhs, |c, w| {
        let xc = x.add(c * ldx);
        for k in (0..nb).rev() {
            let uk = u.add(k * ldu);
            let d = *uk.add(k);
            if w == 4 {
                let mut v = [0.0f64; 4];
                for (jj, vj) in v.iter_mut().enumerate() {
                    *vj = *xc.add(k + jj * ldx) / d;
                    *xc.add(k + jj * ldx) = *vj;
                }
                for i in 0..k {
                    let ui = *uk.add(i);
                    for (jj, vj) in v.iter().enumerate() {
                        *xc.add(i + jj * ldx) -= ui * vj;
                    }
                }
            } else {
                let v = *xc.add(k) / d;
                *xc.add(k) = v;
                if v != 0.0 {
                    for i in 0..k {
                        *xc.add(i) -= *uk.add(i) * v;
                    }
                }
            }
        }
    });
}

/// `X ← U⁻ᵀ X` for the upper `nb x nb` block `u` (forward substitution with `Uᵀ`).
///
/// # Safety
/// As [`unit_lower_block`].
unsafe fn upper_t_block(
    nb: usize,
    u: *const f64,
    ldu: usize,
    x: *mut f64,
    ldx: usize,
    nrhs: usize,
) {
    by_fours(nrhs, |c, w| {
        let xc = x.add(c * ldx);
        for k in 0..nb {
            let uk = u.add(k * ldu);
            if w == 4 {
                let mut s = [0.0f64; 4];
                for (jj, sj) in s.iter_mut().enumerate() {
                    *sj = *xc.add(k + jj * ldx);
                }
                for i in 0..k {
                    let ui = *uk.add(i);
                    for (jj, sj) in s.iter_mut().enumerate() {
                        *sj -= ui * *xc.add(i + jj * ldx);
                    }
                }
                let d = *uk.add(k);
                for (jj, sj) in s.iter().enumerate() {
                    *xc.add(k + jj * ldx) = sj / d;
                }
            } else {
                let mut s = *xc.add(k);
                for i in 0..k {
                    s -= *uk.add(i) * *xc.add(i);
                }
                *xc.add(k) = s / *uk.add(k);
            }
        }
    });
}

/// `X ← L⁻ᵀ X` for the unit lower `nb x nb` block `l` (back substitution with `Lᵀ`).
///
/// # Safety
/// As [`unit_lower_block`].
unsafe fn unit_lower_t_block(
    nb: usize,
    l: *const f64,
    ldl: usize,
    x: *mut f64,
    ldx: usize,
    nrhs: usize,
) {
    by_fours(nrhs, |c, w| {
        let xc = x.add(c * ldx);
        for k in (0..nb).rev() {
            let lk = l.add(k * ldl);
            if w == 4 {
                let mut s = [0.0f64; 4];
                for (jj, sj) in s.iter_mut().enumerate() {
                    *sj = *xc.add(k + jj * ldx);
                }
                for i in (k + 1)..nb {
                    let li = *lk.add(i);
                    for (jj, sj) in s.iter_mut().enumerate() {
                        *sj -= li * *xc.add(i + jj * ldx);
                    }
                }
                for (jj, sj) in s.iter().enumerate() {
                    *xc.add(k + jj * ldx) = *sj;
                }
            } else {
                let mut s = *xc.add(k);
                for i in (k + 1)..nb {
                    s -= *lk.add(i) * *xc.add(i);
                }
                *xc.add(k) = s;
            }
        }
    });
}

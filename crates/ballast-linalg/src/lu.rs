//! LU factorization with partial pivoting, `P A = L U` (unit lower `L`, stored below the
//! diagonal; `U` on and above), and solves with `A` or `Aᵀ`. Workspace: the pivot vector
//! (`n` entries, [`lu_scratch`]); no allocation.

/// Entries of the pivot vector that [`lu_factor`] needs for an `n x n` matrix.
pub const fn lu_scratch(n: usize) -> usize {
    n
}
/// LU factorization with partial pivoting in place (n x n). Returns the smallest |u_kk|
/// divided by the largest (0 when exactly singular).
pub fn lu_factor(n: usize, a: &mut [f64], piv: &mut [usize]) -> f64 {
    let mut umax = 0.0f64;
    let mut umin = f64::INFINITY;
    for k in 0..n {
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
        umax = umax.max(d.abs());
        umin = umin.min(d.abs());
        if d == 0.0 {
            continue;
        }
        let inv = 1.0 / d;
        for i in (k + 1)..n {
            a[i + k * n] *= inv;
        }
        for j in (k + 1)..n {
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
    if n == 0 {
        return 1.0;
    }
    if umax == 0.0 || !umin.is_finite() {
        0.0
    } else {
        umin / umax
    }
}

/// Solve `A X = B` in place with the factors of [`lu_factor`]; `b` is n x nrhs.
pub fn lu_solve(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
    for c in 0..nrhs {
        let x = &mut b[c * n..c * n + n];
        for k in 0..n {
            let p = piv[k];
            if p != k {
                x.swap(k, p);
            }
        }
        for k in 0..n {
            let v = x[k];
            if v != 0.0 {
                let col = &lu[k * n..k * n + n];
                for i in (k + 1)..n {
                    x[i] -= col[i] * v;
                }
            }
        }
        for k in (0..n).rev() {
            let v = x[k] / lu[k + k * n];
            x[k] = v;
            if v != 0.0 {
                let col = &lu[k * n..k * n + n];
                for i in 0..k {
                    x[i] -= col[i] * v;
                }
            }
        }
    }
}

/// Solve `Aᵀ X = B` in place with the factors of [`lu_factor`] (`P A = L U`).
pub fn lu_solve_t(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
    for c in 0..nrhs {
        let x = &mut b[c * n..c * n + n];
        // Uᵀ z = b
        for k in 0..n {
            let col = &lu[k * n..k * n + n];
            let mut v = x[k];
            for i in 0..k {
                v -= col[i] * x[i];
            }
            x[k] = v / col[k];
        }
        // Lᵀ w = z
        for k in (0..n).rev() {
            let col = &lu[k * n..k * n + n];
            let mut v = x[k];
            for i in (k + 1)..n {
                v -= col[i] * x[i];
            }
            x[k] = v;
        }
        for k in (0..n).rev() {
            let p = piv[k];
            if p != k {
                x.swap(k, p);
            }
        }
    }
}

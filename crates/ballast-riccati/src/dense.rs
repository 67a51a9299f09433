//! Small dense kernels on column-major slices (`a[i + j * ld]`), written to make no heap
//! allocation: matrix product with a register-blocked micro-kernel (AVX2/FMA when the CPU has
//! it, detected at run time), LU with partial pivoting, Cholesky, Householder–Hessenberg
//! reduction and the Francis double-shift QR iteration to a real Schur form.

/// `C = beta C + alpha A B`, `A` m x k (ld `lda`), `B` k x n (ld `ldb`), `C` m x n (ld `ldc`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn gemm(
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
pub(crate) fn mm(n: usize, alpha: f64, a: &[f64], b: &[f64], beta: f64, c: &mut [f64]) {
    gemm(n, n, n, alpha, a, n, b, n, beta, c, n);
}

/// `out = Aᵀ` for `a` of `rows x cols` (out is `cols x rows`).
pub(crate) fn transpose(rows: usize, cols: usize, a: &[f64], out: &mut [f64]) {
    for j in 0..cols {
        for i in 0..rows {
            out[j + i * cols] = a[i + j * rows];
        }
    }
}

/// `a = (a + aᵀ)/2` in place (n x n).
pub(crate) fn symmetrize(n: usize, a: &mut [f64]) {
    for j in 0..n {
        for i in (j + 1)..n {
            let v = 0.5 * (a[i + j * n] + a[j + i * n]);
            a[i + j * n] = v;
            a[j + i * n] = v;
        }
    }
}

/// Frobenius norm.
pub(crate) fn fro(a: &[f64]) -> f64 {
    // scaled sum of squares to avoid overflow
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
pub(crate) fn set_identity(n: usize, a: &mut [f64]) {
    a[..n * n].fill(0.0);
    for i in 0..n {
        a[i + i * n] = 1.0;
    }
}

/// LU factorization with partial pivoting in place (n x n). Returns the smallest |u_kk|
/// divided by the largest (0 when exactly singular).
pub(crate) fn lu_factor(n: usize, a: &mut [f64], piv: &mut [usize]) -> f64 {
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
pub(crate) fn lu_solve(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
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

/// Cholesky `A = L Lᵀ` in place (lower triangle), n x n. Returns false if not positive
/// definite (a pivot ≤ `tol` times the largest diagonal entry).
pub(crate) fn cholesky(n: usize, a: &mut [f64], tol: f64) -> bool {
    let dmax = (0..n).map(|i| a[i + i * n].abs()).fold(0.0, f64::max);
    for j in 0..n {
        let mut d = a[j + j * n];
        for k in 0..j {
            d -= a[j + k * n] * a[j + k * n];
        }
        if !(d > tol * dmax) || !d.is_finite() {
            return false;
        }
        let l = d.sqrt();
        a[j + j * n] = l;
        for i in (j + 1)..n {
            let mut v = a[i + j * n];
            for k in 0..j {
                v -= a[i + k * n] * a[j + k * n];
            }
            a[i + j * n] = v / l;
        }
    }
    true
}

/// Solve `L Y = B` in place (forward substitution), `L` from [`cholesky`], `b` n x nrhs.
pub(crate) fn chol_lsolve(n: usize, l: &[f64], b: &mut [f64], nrhs: usize) {
    for c in 0..nrhs {
        let x = &mut b[c * n..c * n + n];
        for k in 0..n {
            let v = x[k] / l[k + k * n];
            x[k] = v;
            for i in (k + 1)..n {
                x[i] -= l[i + k * n] * v;
            }
        }
    }
}

/// Solve `Lᵀ Y = B` in place (back substitution).
pub(crate) fn chol_ltsolve(n: usize, l: &[f64], b: &mut [f64], nrhs: usize) {
    for c in 0..nrhs {
        let x = &mut b[c * n..c * n + n];
        for k in (0..n).rev() {
            let mut v = x[k];
            for i in (k + 1)..n {
                v -= l[i + k * n] * x[i];
            }
            x[k] = v / l[k + k * n];
        }
    }
}

/// Householder reduction of `a` (n x n) to upper Hessenberg form `H = Qᵀ A Q`; `q` (if given)
/// receives `Q`. `v` and `w` are scratch of length n.
pub(crate) fn hessenberg(
    n: usize,
    a: &mut [f64],
    mut q: Option<&mut [f64]>,
    v: &mut [f64],
    w: &mut [f64],
) {
    if let Some(q) = q.as_deref_mut() {
        set_identity(n, q);
    }
    if n < 3 {
        return;
    }
    for k in 0..n - 2 {
        // Householder vector for a[k+1.., k]
        let alpha = fro(&a[k + 1 + k * n..n + k * n]);
        if alpha == 0.0 {
            continue;
        }
        let x0 = a[k + 1 + k * n];
        let beta = if x0 >= 0.0 { -alpha } else { alpha };
        for i in (k + 1)..n {
            v[i] = a[i + k * n];
        }
        v[k + 1] -= beta;
        let vnorm2: f64 = v[k + 1..n].iter().map(|x| x * x).sum();
        if vnorm2 == 0.0 {
            continue;
        }
        let tau = 2.0 / vnorm2;
        // left: rows k+1.., columns k..n
        a[k + 1 + k * n] = beta;
        for i in (k + 2)..n {
            a[i + k * n] = 0.0;
        }
        for j in (k + 1)..n {
            let col = &mut a[j * n..j * n + n];
            let mut s = 0.0;
            for i in (k + 1)..n {
                s += v[i] * col[i];
            }
            let s = s * tau;
            for i in (k + 1)..n {
                col[i] -= s * v[i];
            }
        }
        // right: all rows, columns k+1..n:  A -= (A v) tau vᵀ
        w[..n].fill(0.0);
        for j in (k + 1)..n {
            let vj = v[j];
            let col = &a[j * n..j * n + n];
            for i in 0..n {
                w[i] += col[i] * vj;
            }
        }
        for j in (k + 1)..n {
            let f = tau * v[j];
            let col = &mut a[j * n..j * n + n];
            for i in 0..n {
                col[i] -= w[i] * f;
            }
        }
        if let Some(q) = q.as_deref_mut() {
            w[..n].fill(0.0);
            for j in (k + 1)..n {
                let vj = v[j];
                let col = &q[j * n..j * n + n];
                for i in 0..n {
                    w[i] += col[i] * vj;
                }
            }
            for j in (k + 1)..n {
                let f = tau * v[j];
                let col = &mut q[j * n..j * n + n];
                for i in 0..n {
                    col[i] -= w[i] * f;
                }
            }
        }
    }
}

/// Francis double-shift QR on an upper Hessenberg `h` (n x n), giving the real Schur form
/// `T = Zᵀ H Z` (quasi upper triangular, 1x1 and 2x2 diagonal blocks; every subdiagonal entry
/// outside a 2x2 block is exactly zero). `z` (if given) is updated `Z ← Z Z_qr` (pass the
/// Hessenberg `Q` to get the Schur vectors of the original matrix). Eigenvalues go to `wr`, `wi`.
/// Returns false if the iteration did not converge (30 n sweeps).
pub(crate) fn schur_hqr(
    n: usize,
    h: &mut [f64],
    mut z: Option<&mut [f64]>,
    wr: &mut [f64],
    wi: &mut [f64],
) -> bool {
    let idx = |i: usize, j: usize| i + j * n;
    if n == 0 {
        return true;
    }
    // clean below the subdiagonal
    for j in 0..n {
        for i in (j + 2)..n {
            h[idx(i, j)] = 0.0;
        }
    }
    let mut anorm = 0.0;
    for j in 0..n {
        for i in 0..=(j + 1).min(n - 1) {
            anorm += h[idx(i, j)].abs();
        }
    }
    let eps = f64::EPSILON;
    let mut nn = n as isize - 1;
    let mut its = 0usize;
    let mut total = 0usize;
    while nn >= 0 {
        let nu = nn as usize;
        // look for a single small subdiagonal element
        let mut l = nu;
        while l >= 1 {
            let mut s = h[idx(l - 1, l - 1)].abs() + h[idx(l, l)].abs();
            if s == 0.0 {
                s = anorm;
            }
            if h[idx(l, l - 1)].abs() <= eps * s {
                h[idx(l, l - 1)] = 0.0;
                break;
            }
            l -= 1;
        }
        let x = h[idx(nu, nu)];
        if l == nu {
            wr[nu] = x;
            wi[nu] = 0.0;
            nn -= 1;
            its = 0;
            continue;
        }
        let y = h[idx(nu - 1, nu - 1)];
        let w = h[idx(nu, nu - 1)] * h[idx(nu - 1, nu)];
        if l == nu - 1 {
            // 2x2 block: eigenvalues
            let p = 0.5 * (y - x);
            let qq = p * p + w;
            if qq >= 0.0 {
                let zz = qq.sqrt();
                let zz = if p >= 0.0 { p + zz } else { p - zz };
                let e1 = x + zz;
                let e2 = if zz != 0.0 { x - w / zz } else { e1 };
                wr[nu - 1] = e1;
                wr[nu] = e2;
                wi[nu - 1] = 0.0;
                wi[nu] = 0.0;
            } else {
                let zz = (-qq).sqrt();
                wr[nu - 1] = x + p;
                wr[nu] = x + p;
                wi[nu - 1] = zz;
                wi[nu] = -zz;
            }
            nn -= 2;
            its = 0;
            continue;
        }
        if total >= 30 * n.max(10) {
            return false;
        }
        let (mut x, mut y, mut w) = (x, y, w);
        if its == 10 || its == 20 {
            // exceptional shift (in original coordinates)
            let s = h[idx(nu, nu - 1)].abs() + h[idx(nu - 1, nu - 2)].abs();
            x = h[idx(nu, nu)] + 0.75 * s;
            y = x;
            w = -0.4375 * s * s;
        }
        its += 1;
        total += 1;
        // look for two consecutive small subdiagonal elements
        let mut m = nu - 2;
        let (mut p, mut q, mut r);
        loop {
            let zz = h[idx(m, m)];
            let rr = x - zz;
            let ss = y - zz;
            p = (rr * ss - w) / h[idx(m + 1, m)] + h[idx(m, m + 1)];
            q = h[idx(m + 1, m + 1)] - zz - rr - ss;
            r = h[idx(m + 2, m + 1)];
            let s = p.abs() + q.abs() + r.abs();
            p /= s;
            q /= s;
            r /= s;
            if m == l {
                break;
            }
            let u = h[idx(m, m - 1)].abs() * (q.abs() + r.abs());
            let v = p.abs() * (h[idx(m - 1, m - 1)].abs() + zz.abs() + h[idx(m + 1, m + 1)].abs());
            if u <= eps * v {
                break;
            }
            m -= 1;
        }
        for i in (m + 2)..=nu {
            h[idx(i, i - 2)] = 0.0;
            if i != m + 2 {
                h[idx(i, i - 3)] = 0.0;
            }
        }
        let mut k = m;
        while k < nu {
            let mut xk = 1.0;
            if k != m {
                p = h[idx(k, k - 1)];
                q = h[idx(k + 1, k - 1)];
                r = if k != nu - 1 {
                    h[idx(k + 2, k - 1)]
                } else {
                    0.0
                };
                xk = p.abs() + q.abs() + r.abs();
                if xk != 0.0 {
                    p /= xk;
                    q /= xk;
                    r /= xk;
                }
            }
            let s = (p * p + q * q + r * r).sqrt();
            let s = if p < 0.0 { -s } else { s };
            if s != 0.0 {
                if k == m {
                    if l != m {
                        h[idx(k, k - 1)] = -h[idx(k, k - 1)];
                    }
                } else {
                    h[idx(k, k - 1)] = -s * xk;
                }
                p += s;
                let xx = p / s;
                let yy = q / s;
                let zz = r / s;
                q /= p;
                r /= p;
                let last = k == nu - 1;
                // row modification (all columns to the right)
                for j in k..n {
                    let mut pp = h[idx(k, j)] + q * h[idx(k + 1, j)];
                    if !last {
                        pp += r * h[idx(k + 2, j)];
                        h[idx(k + 2, j)] -= pp * zz;
                    }
                    h[idx(k + 1, j)] -= pp * yy;
                    h[idx(k, j)] -= pp * xx;
                }
                // column modification (all rows above)
                let mmin = nu.min(k + 3);
                for i in 0..=mmin {
                    let mut pp = xx * h[idx(i, k)] + yy * h[idx(i, k + 1)];
                    if !last {
                        pp += zz * h[idx(i, k + 2)];
                        h[idx(i, k + 2)] -= pp * r;
                    }
                    h[idx(i, k + 1)] -= pp * q;
                    h[idx(i, k)] -= pp;
                }
                if let Some(z) = z.as_deref_mut() {
                    for i in 0..n {
                        let mut pp = xx * z[idx(i, k)] + yy * z[idx(i, k + 1)];
                        if !last {
                            pp += zz * z[idx(i, k + 2)];
                            z[idx(i, k + 2)] -= pp * r;
                        }
                        z[idx(i, k + 1)] -= pp * q;
                        z[idx(i, k)] -= pp;
                    }
                }
            }
            k += 1;
        }
    }
    // zero everything below the subdiagonal that the sweeps may have left
    for j in 0..n {
        for i in (j + 2)..n {
            h[idx(i, j)] = 0.0;
        }
    }
    true
}

/// Solve `Aᵀ X = B` in place with the factors of [`lu_factor`] (`P A = L U`).
pub(crate) fn lu_solve_t(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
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

/// Cross-term folding shared by the CARE and DARE drivers, given the Cholesky factor `rl` of
/// the (possibly shifted) input weight R (m × m):
/// `mn = R⁻¹Bᵀ`, `mn2 = R⁻¹Sᵀ`, `ar = A − B R⁻¹Sᵀ`, `g = B R⁻¹Bᵀ`, `qr = Q − S R⁻¹Sᵀ`
/// (column-major slices; `g` and `qr` are symmetrized). No allocation.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fold_cross_term(
    n: usize,
    m: usize,
    rl: &[f64],
    a: &[f64],
    b: &[f64],
    s: &[f64],
    q: &[f64],
    mn: &mut [f64],
    mn2: &mut [f64],
    ar: &mut [f64],
    g: &mut [f64],
    qr: &mut [f64],
) {
    transpose(n, m, b, mn);
    chol_lsolve(m, rl, mn, n);
    chol_ltsolve(m, rl, mn, n);
    transpose(n, m, s, mn2);
    chol_lsolve(m, rl, mn2, n);
    chol_ltsolve(m, rl, mn2, n);
    ar.copy_from_slice(a);
    gemm(n, n, m, -1.0, b, n, mn2, m, 1.0, ar, n);
    gemm(n, n, m, 1.0, b, n, mn, m, 0.0, g, n);
    symmetrize(n, g);
    qr.copy_from_slice(q);
    gemm(n, n, m, -1.0, s, n, mn2, m, 1.0, qr, n);
    symmetrize(n, qr);
}

/// State scaling `dᵢ` = the power of two nearest to `|Xᵢᵢ|^(−½)` (1 where `Xᵢᵢ = 0`) from an
/// approximate Riccati solution X, so that `DXD` has a diagonal near one; `None` if X is not
/// finite or already balanced (spread of `d` below 16). Powers of two keep the scaling exact.
pub(crate) fn solution_scaling(x: &nalgebra::DMatrix<f64>) -> Option<Vec<f64>> {
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let d: Vec<f64> = (0..x.nrows())
        .map(|i| {
            let xi = x[(i, i)].abs();
            if xi > 0.0 {
                (-0.5 * xi.log2()).round().clamp(-500.0, 500.0).exp2()
            } else {
                1.0
            }
        })
        .collect();
    let hi = d.iter().copied().fold(0.0, f64::max);
    let lo = d.iter().copied().fold(f64::INFINITY, f64::min);
    (hi / lo >= 16.0).then_some(d)
}

/// Data of the Riccati equation for the scaled state `D⁻¹x`, `D = diag(d)`:
/// `(D⁻¹AD, D⁻¹B, DQD, DS)`; its solution is `DXD` (CARE and DARE alike, R unchanged).
#[allow(clippy::type_complexity)]
pub(crate) fn scale_problem(
    d: &[f64],
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
    q: &nalgebra::DMatrix<f64>,
    s: Option<&nalgebra::DMatrix<f64>>,
) -> (
    nalgebra::DMatrix<f64>,
    nalgebra::DMatrix<f64>,
    nalgebra::DMatrix<f64>,
    Option<nalgebra::DMatrix<f64>>,
) {
    let n = d.len();
    (
        nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]),
        nalgebra::DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] / d[i]),
        nalgebra::DMatrix::from_fn(n, n, |i, j| q[(i, j)] * d[i] * d[j]),
        s.map(|s| nalgebra::DMatrix::from_fn(n, s.ncols(), |i, j| s[(i, j)] * d[i])),
    )
}

/// `X = D⁻¹ Xs D⁻¹`: the solution of the original problem from that of [`scale_problem`]'s.
pub(crate) fn unscale_solution(
    d: &[f64],
    xs: &nalgebra::DMatrix<f64>,
    x: &mut nalgebra::DMatrix<f64>,
) {
    let n = d.len();
    for j in 0..n {
        for i in 0..n {
            x[(i, j)] = xs[(i, j)] / (d[i] * d[j]);
        }
    }
}

/// Diagonal state scaling that balances the Hamiltonian-like matrix `[[A, −G], [−Q, −Aᵀ]]`
/// under the symplectic similarity `diag(D, D⁻¹)` (Benner 2001; as LAPACK's `gebal` with radix
/// 2 on the pairs `(i, n + i)`): `dᵢ` is multiplied by the power of two `f` nearest
/// `√(rᵢ/cᵢ)`, `cᵢ` = `Σₖ≠ᵢ |A'ₖᵢ| + Σₖ |Q'ₖᵢ|` and `rᵢ` = `Σₖ≠ᵢ |A'ᵢₖ| + Σₖ |G'ᵢₖ|` of the
/// scaled data, while that lowers `cᵢ + rᵢ` by 5 % (at most 20 sweeps). `a`, `g`, `q` are
/// column-major n x n. `None` when the data are already balanced (spread of `d` below 16).
pub(crate) fn balance_scaling(n: usize, a: &[f64], g: &[f64], q: &[f64]) -> Option<Vec<f64>> {
    let mut d = vec![1.0f64; n];
    for _ in 0..20 {
        let mut changed = false;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for k in 0..n {
                if k != i {
                    c += a[k + i * n].abs() * d[i] / d[k];
                    r += a[i + k * n].abs() * d[k] / d[i];
                }
                c += q[k + i * n].abs() * d[k] * d[i];
                r += g[i + k * n].abs() / (d[i] * d[k]);
            }
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            let f = (0.5 * (r / c).log2()).round().clamp(-60.0, 60.0).exp2();
            if f != 1.0 && c * f + r / f < 0.95 * (c + r) {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let hi = d.iter().copied().fold(0.0, f64::max);
    let lo = d.iter().copied().fold(f64::INFINITY, f64::min);
    (hi / lo >= 16.0 && hi.is_finite() && lo > 0.0).then_some(d)
}

/// `X ← sym(X + D)` for n x n column-major `X`, `D` (a Newton correction).
pub(crate) fn add_symmetric(n: usize, x: &mut [f64], d: &[f64]) {
    for (x, d) in x.iter_mut().zip(d) {
        *x += d;
    }
    symmetrize(n, x);
}

/// Error-free sum: `a + b = s + e` exactly (Knuth's TwoSum).
#[inline]
pub(crate) fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `(hi, lo) += a b` in double-double: an error-free product (FMA) and an error-free sum.
#[inline]
pub(crate) fn dd_fma(hi: &mut f64, lo: &mut f64, a: f64, b: f64) {
    let p = a * b;
    let ep = a.mul_add(b, -p);
    let (s, es) = two_sum(*hi, p);
    *hi = s;
    *lo += ep + es;
}

/// Double-double product `(hi, lo) = C₀ + op(A)(Bh + Bl)`, column-major: `op(A)` is `A`
/// (`rows x inner`) or, with `trans_a`, `Aᵀ` for `A` stored `inner x rows`; `B = Bh + Bl` is
/// `inner x cols` (`bl = None`: `Bl = 0`), `C₀` is `rows x cols` (`None`: zero).
#[allow(clippy::too_many_arguments)]
pub(crate) fn dd_product(
    rows: usize,
    cols: usize,
    inner: usize,
    a: &[f64],
    trans_a: bool,
    bh: &[f64],
    bl: Option<&[f64]>,
    c0: Option<&[f64]>,
    hi_out: &mut [f64],
    lo_out: &mut [f64],
) {
    for j in 0..cols {
        for i in 0..rows {
            let (mut hi, mut lo) = (c0.map_or(0.0, |c| c[i + j * rows]), 0.0);
            for p in 0..inner {
                let aip = if trans_a {
                    a[p + i * inner]
                } else {
                    a[i + p * rows]
                };
                dd_fma(&mut hi, &mut lo, aip, bh[p + j * inner]);
                if let Some(bl) = bl {
                    lo += aip * bl[p + j * inner];
                }
            }
            let (h, l) = two_sum(hi, lo);
            hi_out[i + j * rows] = h;
            lo_out[i + j * rows] = l;
        }
    }
}

/// Gain `g = W⁻¹ Fᵀ` with one step of refinement in double-double: `g0 = W⁻¹ Fhᵀ` from the LU
/// factors `(lu, piv)` of (an approximation of) `W`, then `g1 = W⁻¹(Fᵀ − W g0)` with the
/// residual in double-double (`F = Fh + Fl` is `n x m`, `W = Wh + Wl` is `m x m`, `wl = None`:
/// `Wl = 0`); `g ≈ g0 + g1` (`m x n` each).
#[allow(clippy::too_many_arguments)]
pub(crate) fn dd_refined_gain(
    n: usize,
    m: usize,
    fh: &[f64],
    fl: &[f64],
    wh: &[f64],
    wl: Option<&[f64]>,
    (lu, piv): (&[f64], &[usize]),
    g0: &mut [f64],
    g1: &mut [f64],
) {
    transpose(n, m, fh, g0);
    lu_solve(m, lu, piv, g0, n);
    for j in 0..n {
        for k in 0..m {
            let (mut hi, mut lo) = (fh[j + k * n], fl[j + k * n]);
            for l in 0..m {
                dd_fma(&mut hi, &mut lo, -wh[k + l * m], g0[l + j * m]);
                if let Some(wl) = wl {
                    lo -= wl[k + l * m] * g0[l + j * m];
                }
            }
            g1[k + j * m] = hi + lo;
        }
    }
    lu_solve(m, lu, piv, g1, n);
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn rnd(n: usize, m: usize, seed: &mut u64) -> DMatrix<f64> {
        DMatrix::from_fn(n, m, |_, _| {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
    }

    #[test]
    fn gemm_matches_nalgebra() {
        let mut seed = 7;
        for &(m, n, k) in &[(1, 1, 1), (6, 6, 6), (9, 5, 13), (17, 23, 4), (30, 30, 30)] {
            let a = rnd(m, k, &mut seed);
            let b = rnd(k, n, &mut seed);
            let mut c = rnd(m, n, &mut seed);
            let expect = &a * &b * 2.0 + &c * 0.5;
            gemm(
                m,
                n,
                k,
                2.0,
                a.as_slice(),
                m,
                b.as_slice(),
                k,
                0.5,
                c.as_mut_slice(),
                m,
            );
            assert!((c - expect).norm() < 1e-12 * (m * n * k) as f64);
        }
    }

    #[test]
    fn lu_solves() {
        let mut seed = 3;
        let n = 11;
        let a = rnd(n, n, &mut seed);
        let b = rnd(n, 3, &mut seed);
        let mut lu = a.clone();
        let mut piv = vec![0; n];
        assert!(lu_factor(n, lu.as_mut_slice(), &mut piv) > 0.0);
        let mut x = b.clone();
        lu_solve(n, lu.as_slice(), &piv, x.as_mut_slice(), 3);
        assert!((&a * &x - &b).norm() < 1e-12);
    }

    #[test]
    fn schur_decomposes() {
        let mut seed = 11;
        for &n in &[1usize, 2, 3, 6, 14, 40] {
            let a = rnd(n, n, &mut seed);
            let mut t = a.clone();
            let mut q = DMatrix::zeros(n, n);
            let (mut v, mut w) = (vec![0.0; n], vec![0.0; n]);
            hessenberg(n, t.as_mut_slice(), Some(q.as_mut_slice()), &mut v, &mut w);
            let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
            assert!(schur_hqr(
                n,
                t.as_mut_slice(),
                Some(q.as_mut_slice()),
                &mut wr,
                &mut wi
            ));
            let back = &q * &t * q.transpose();
            assert!((back - &a).norm() < 1e-13 * n as f64, "n={n}");
            assert!((q.transpose() * &q - DMatrix::identity(n, n)).norm() < 1e-13 * n as f64);
            for i in 1..n {
                if t[(i, i - 1)] != 0.0 {
                    assert!(i < 2 || t[(i - 1, i - 2)] == 0.0);
                }
            }
            // eigenvalue sum = trace
            let tr: f64 = wr.iter().sum();
            assert!((tr - a.trace()).abs() < 1e-12 * n as f64);
        }
    }
}

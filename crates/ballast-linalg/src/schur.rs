//! Householder reduction to upper Hessenberg form and the Francis double-shift QR iteration to
//! a real Schur form `A = Z T Zᵀ` (quasi upper triangular `T`, 1×1 and 2×2 diagonal blocks),
//! plus [`Eigenvalues`], a workspace for the eigenvalues of a real matrix (balancing +
//! Hessenberg + QR). Scratch: [`hessenberg_scratch`]; no allocation.

use crate::product::{fro, set_identity};
use nalgebra::DMatrix;

/// Length of each of the two scratch vectors `v`, `w` that [`hessenberg`] needs.
pub const fn hessenberg_scratch(n: usize) -> usize {
    n
}
/// Householder reduction of `a` (n x n) to upper Hessenberg form `H = Qᵀ A Q`; `q` (if given)
/// receives `Q`. `v` and `w` are scratch of length n.
pub fn hessenberg(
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
/// Without `z` only the eigenvalues are wanted: each sweep updates the active diagonal window
/// only (LAPACK's `wantt = false`), so `h` is left block-reduced, not a Schur form; the
/// eigenvalues are those of the full form (the window never reads outside itself).
/// Returns false if the iteration did not converge (30 n sweeps).
pub fn schur_hqr(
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
    let want_t = z.is_some();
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
                // row modification (all columns to the right; the window's only without T)
                let jend = if want_t { n } else { nu + 1 };
                let cols = h[k * n..jend * n].chunks_exact_mut(n);
                if last {
                    for col in cols {
                        let c = &mut col[k..k + 2];
                        let pp = c[0] + q * c[1];
                        c[1] -= pp * yy;
                        c[0] -= pp * xx;
                    }
                } else {
                    for col in cols {
                        let c = &mut col[k..k + 3];
                        let pp = c[0] + q * c[1] + r * c[2];
                        c[2] -= pp * zz;
                        c[1] -= pp * yy;
                        c[0] -= pp * xx;
                    }
                }
                // column modification (all rows above; the window's only without T)
                let mmin = nu.min(k + 3);
                let ibeg = if want_t { 0 } else { l };
                reflect_columns(h, n, k, ibeg, mmin + 1, last, [xx, yy, zz], [q, r]);
                if let Some(z) = z.as_deref_mut() {
                    reflect_columns(z, n, k, 0, n, last, [xx, yy, zz], [q, r]);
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

/// Apply the Francis step's 3x3 (2x2 when `last`) reflector from the right to columns
/// `k, k+1(, k+2)` of `a` (n x n), rows `i0..i1`:
/// `p = x·a_k + y·a_{k+1} (+ z·a_{k+2})`, `a_k −= p`, `a_{k+1} −= p·q`, `a_{k+2} −= p·r`.
/// The columns are split into disjoint slices so that the row loop vectorizes.
#[allow(clippy::too_many_arguments)]
#[inline]
fn reflect_columns(
    a: &mut [f64],
    n: usize,
    k: usize,
    i0: usize,
    i1: usize,
    last: bool,
    [xx, yy, zz]: [f64; 3],
    [q, r]: [f64; 2],
) {
    let (c0, rest) = a[k * n..].split_at_mut(n);
    let (c1, rest) = rest.split_at_mut(n);
    let (c0, c1) = (&mut c0[i0..i1], &mut c1[i0..i1]);
    if last {
        for (a0, a1) in c0.iter_mut().zip(c1.iter_mut()) {
            let pp = xx * *a0 + yy * *a1;
            *a1 -= pp * q;
            *a0 -= pp;
        }
    } else {
        let c2 = &mut rest[i0..i1];
        for ((a0, a1), a2) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
            let pp = xx * *a0 + yy * *a1 + zz * *a2;
            *a2 -= pp * r;
            *a1 -= pp * q;
            *a0 -= pp;
        }
    }
}

/// Eigenvalues of a real square matrix without allocation after [`Eigenvalues::new`].
///
/// Method: diagonal balancing by powers of two (Parlett–Reinsch, exact), Householder reduction
/// to upper Hessenberg form ([`hessenberg`]), then the Francis double-shift QR iteration with
/// exceptional shifts ([`schur_hqr`], no Schur vectors). Cost ≈ 10 n³ flops.
#[derive(Clone, Debug)]
pub struct Eigenvalues {
    n: usize,
    h: Vec<f64>,
    v: Vec<f64>,
    w: Vec<f64>,
    wr: Vec<f64>,
    wi: Vec<f64>,
}

impl Eigenvalues {
    /// Workspace for n × n matrices.
    pub fn new(n: usize) -> Self {
        Eigenvalues {
            n,
            h: vec![0.0; n * n],
            v: vec![0.0; hessenberg_scratch(n)],
            w: vec![0.0; hessenberg_scratch(n)],
            wr: vec![0.0; n],
            wi: vec![0.0; n],
        }
    }

    /// Size this workspace was made for.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Real parts of the last computed eigenvalues.
    pub fn real(&self) -> &[f64] {
        &self.wr
    }

    /// Imaginary parts of the last computed eigenvalues.
    pub fn imag(&self) -> &[f64] {
        &self.wi
    }

    /// Compute the eigenvalues of `a` (n × n). Returns false if `a` has the wrong shape, is not
    /// finite, or the QR iteration did not converge (the outputs are then unspecified).
    pub fn compute(&mut self, a: &DMatrix<f64>) -> bool {
        if a.nrows() != self.n || a.ncols() != self.n {
            return false;
        }
        self.compute_slice(a.as_slice())
    }

    /// [`Eigenvalues::compute`] on a column-major n × n slice.
    pub fn compute_slice(&mut self, a: &[f64]) -> bool {
        let n = self.n;
        if a.len() != n * n {
            return false;
        }
        if n == 0 {
            return true;
        }
        if a.iter().any(|v| !v.is_finite()) {
            return false;
        }
        self.h.copy_from_slice(a);
        balance(n, &mut self.h);
        hessenberg(n, &mut self.h, None, &mut self.v, &mut self.w);
        schur_hqr(n, &mut self.h, None, &mut self.wr, &mut self.wi)
    }

    /// Take eigenvalues computed elsewhere (e.g. from a real Schur form a solver already has),
    /// so that [`Eigenvalues::real`] / [`Eigenvalues::imag`] report them without recomputing.
    /// Returns false (and changes nothing) if the lengths are not n.
    pub fn set(&mut self, wr: &[f64], wi: &[f64]) -> bool {
        if wr.len() != self.n || wi.len() != self.n {
            return false;
        }
        self.wr.copy_from_slice(wr);
        self.wi.copy_from_slice(wi);
        true
    }
}

// Column-major, 1-based access into the n × n buffer.
macro_rules! at {
    ($h:ident, $n:expr, $i:expr, $j:expr) => {
        $h[($i - 1) + ($j - 1) * $n]
    };
}

/// Parlett–Reinsch balancing by powers of two, in place (a similarity, exact).
fn balance(n: usize, h: &mut [f64]) {
    const RADIX: f64 = 2.0;
    let sqrdx = RADIX * RADIX;
    for _sweep in 0..100 {
        let mut done = true;
        for i in 1..=n {
            let mut r = 0.0;
            let mut c = 0.0;
            for j in 1..=n {
                if j != i {
                    c += at!(h, n, j, i).abs();
                    r += at!(h, n, i, j).abs();
                }
            }
            if c != 0.0 && r != 0.0 {
                let mut g = r / RADIX;
                let mut f = 1.0;
                let s = c + r;
                while c < g {
                    f *= RADIX;
                    c *= sqrdx;
                }
                g = r * RADIX;
                while c > g {
                    f /= RADIX;
                    c /= sqrdx;
                }
                if (c + r) / f < 0.95 * s {
                    done = false;
                    let gi = 1.0 / f;
                    for j in 1..=n {
                        at!(h, n, i, j) *= gi;
                    }
                    for j in 1..=n {
                        at!(h, n, j, i) *= f;
                    }
                }
            }
        }
        if done {
            break;
        }
    }
}

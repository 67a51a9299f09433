//! Householder reduction to upper Hessenberg form `H = Qᵀ A Q`.
//!
//! Two kernels behind one entry point, [`hessenberg`]: below [`HESS_BLOCKED_MIN`] (or with
//! scratch shorter than [`hessenberg_scratch`] asks for) one reflector at a time, each applied
//! to the full rows and columns (the original kernel, unchanged bit for bit); from
//! [`HESS_BLOCKED_MIN`] on, LAPACK's `dgehrd`/`dlahr2` structure: panels of [`HESS_NB`] columns
//! reduced with the right-hand update deferred in `Y = A V T` (`I − V T Vᵀ` the panel's
//! reflectors in compact WY form), then the trailing matrix updated by three products (`A −= Y
//! Vᵀ` from the right, `A −= V Tᵀ (Vᵀ A)` from the left, through [`gemm`] / [`gemm_tn`], which
//! hand large products to faer) and `Q ← Q (I − V T Vᵀ)` by three more; the last
//! [`HESS_NX`] columns by the one-reflector kernel.

use crate::product::{fro, gemm, gemm_tn, set_identity};

/// Columns per panel of the blocked reduction.
pub const HESS_NB: usize = 32;
/// Smallest n that takes the blocked reduction (given [`hessenberg_scratch`] scratch).
pub const HESS_BLOCKED_MIN: usize = 128;
/// The blocked reduction stops when at most this many columns are left; they are reduced one
/// reflector at a time.
pub const HESS_NX: usize = 64;

/// Length of each of the two scratch vectors `v`, `w` that [`hessenberg`] needs: n below
/// [`HESS_BLOCKED_MIN`], else `3 n HESS_NB + HESS_NB²` (the blocked reduction's `V`, `Y`, `T`
/// and product buffers). Shorter scratch (but at least n) is accepted and selects the
/// one-reflector kernel.
pub const fn hessenberg_scratch(n: usize) -> usize {
    if n >= HESS_BLOCKED_MIN {
        blocked_len(n)
    } else {
        n
    }
}

const fn blocked_len(n: usize) -> usize {
    3 * n * HESS_NB + HESS_NB * HESS_NB
}

/// Householder reduction of `a` (n x n) to upper Hessenberg form `H = Qᵀ A Q` (the entries below
/// the subdiagonal set to zero); `q` (if given) receives `Q`. `v` and `w` are scratch of length
/// at least n; with [`hessenberg_scratch`]`(n)` each, large matrices take the blocked reduction.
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
    let mut k0 = 0;
    if n >= HESS_BLOCKED_MIN && v.len() >= blocked_len(n) && w.len() >= blocked_len(n) {
        k0 = blocked(n, a, q.as_deref_mut(), v, w);
    }
    unblocked(n, k0, a, q, v, w);
}

/// One reflector at a time from column `k0` on (the columns before it already reduced);
/// compiled for AVX2 when the CPU has it (no FMA contraction: the same result bit for bit).
fn unblocked(
    n: usize,
    k0: usize,
    a: &mut [f64],
    q: Option<&mut [f64]>,
    v: &mut [f64],
    w: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU supports avx2 and fma (checked at run time).
            unsafe { small_n!(n, unblocked_avx2, (n, k0, a, q, v, w)) };
            return;
        }
    }
    small_n!(n, unblocked_impl, (n, k0, a, q, v, w));
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn unblocked_avx2<const N: usize>(
    n: usize,
    k0: usize,
    a: &mut [f64],
    q: Option<&mut [f64]>,
    v: &mut [f64],
    w: &mut [f64],
) {
    unblocked_impl::<N>(n, k0, a, q, v, w);
}

/// `N` > 0: `n` known at compile time (the small sizes, `small_n!`), `N` = 0 any `n`.
#[inline(always)]
fn unblocked_impl<const N: usize>(
    n: usize,
    k0: usize,
    a: &mut [f64],
    mut q: Option<&mut [f64]>,
    v: &mut [f64],
    w: &mut [f64],
) {
    let n = if N > 0 { N } else { n };
    for k in k0..n - 2 {
        // Householder vector for a[k+1.., k]
        let alpha = fro(&a[k + 1 + k * n..n + k * n]);
        if alpha == 0.0 {
            continue;
        }
        let x0 = a[k + 1 + k * n];
        let beta = if x0 >= 0.0 { -alpha } else { alpha };
        let vk = &mut v[k + 1..n];
        vk.copy_from_slice(&a[k + 1 + k * n..n + k * n]);
        vk[0] -= beta;
        let vnorm2: f64 = vk.iter().map(|x| x * x).sum();
        if vnorm2 == 0.0 {
            continue;
        }
        let tau = 2.0 / vnorm2;
        // left: rows k+1.., columns k..n
        a[k + 1 + k * n] = beta;
        a[k + 2 + k * n..n + k * n].fill(0.0);
        if N > 0 {
            left_fixed::<N>(k, a, &v[..N], tau);
        } else {
            left(n, k, a, v, tau);
        }
        // right: all rows, columns k+1..n:  A -= (A v) tau vᵀ, and Q the same
        reflect_right(n, k, a, v, tau, w);
        if let Some(q) = q.as_deref_mut() {
            reflect_right(n, k, q, v, tau, w);
        }
    }
}

/// From the left, rows `k+1..`, columns `k+1..` of the n x n `a`: `A −= v τ (vᵀ A)`, `v` in
/// `v[k+1..n]`.
#[inline(always)]
fn left(n: usize, k: usize, a: &mut [f64], v: &[f64], tau: f64) {
    let vk = &v[k + 1..n];
    for col in a[(k + 1) * n..n * n].chunks_exact_mut(n) {
        let col = &mut col[k + 1..];
        let mut s = 0.0;
        for (vi, ci) in vk.iter().zip(col.iter()) {
            s += vi * ci;
        }
        let s = s * tau;
        for (ci, vi) in col.iter_mut().zip(vk) {
            *ci -= s * vi;
        }
    }
}

/// [`left`] for n = `N`: whole n-long columns, the rows `..=k` masked (the same operations on
/// rows `k+1..`, none on the others).
#[inline(always)]
fn left_fixed<const N: usize>(k: usize, a: &mut [f64], v: &[f64], tau: f64) {
    let v: &[f64; N] = v.try_into().expect("n");
    let cols = a[..N * N].as_chunks_mut::<N>().0;
    for col in &mut cols[k + 1..] {
        let mut s = 0.0;
        for i in 0..N {
            let t = v[i] * col[i];
            s += if i > k { t } else { 0.0 };
        }
        let s = s * tau;
        for i in 0..N {
            let u = col[i] - s * v[i];
            col[i] = if i > k { u } else { col[i] };
        }
    }
}

/// `M −= (M v) τ vᵀ` on columns `k+1..n` of the n × n column-major `m` (all rows); `w` (≥ n)
/// receives `M v`.
#[inline(always)]
fn reflect_right(n: usize, k: usize, m: &mut [f64], v: &[f64], tau: f64, w: &mut [f64]) {
    let w = &mut w[..n];
    w.fill(0.0);
    let vk = &v[k + 1..n];
    for (col, &vj) in m[(k + 1) * n..n * n].chunks_exact(n).zip(vk) {
        for (wi, ci) in w.iter_mut().zip(col) {
            *wi += ci * vj;
        }
    }
    for (col, &vj) in m[(k + 1) * n..n * n].chunks_exact_mut(n).zip(vk) {
        let f = tau * vj;
        for (ci, wi) in col.iter_mut().zip(w.iter()) {
            *ci -= wi * f;
        }
    }
}

/// Blocked reduction of the leading columns (panels of [`HESS_NB`] while more than [`HESS_NX`]
/// columns follow); returns the first column left for [`unblocked`]. `q` holds the identity or
/// the product of earlier reflectors.
fn blocked(
    n: usize,
    a: &mut [f64],
    mut q: Option<&mut [f64]>,
    v: &mut [f64],
    w: &mut [f64],
) -> usize {
    let nb = HESS_NB;
    let (vp, rest) = v.split_at_mut(n * nb);
    let (y, rest) = rest.split_at_mut(n * nb);
    let t = &mut rest[..nb * nb];
    let (vt, rest) = w.split_at_mut(nb * n);
    let (w1, rest) = rest.split_at_mut(n * nb);
    let w2 = &mut rest[..n * nb];
    let mut p = 0;
    while p + nb + HESS_NX < n {
        panel(n, p, a, vp, y, t);
        let k0 = p + 1;
        let m = n - k0;
        let c0 = p + nb;
        let nc = n - c0;
        // Vᵀ (nb x m) for the products with Vᵀ on the right
        for r in 0..m {
            for j in 0..nb {
                vt[j + r * nb] = vp[k0 + r + j * n];
            }
        }
        // from the right, columns c0..n: A −= Y V(c0.., :)ᵀ
        gemm(
            n,
            nc,
            nb,
            -1.0,
            y,
            n,
            &vt[(nb - 1) * nb..],
            nb,
            1.0,
            &mut a[c0 * n..],
            n,
        );
        // from the right, rows 0..k0 of the panel's columns p+1..p+nb−1 (its rows k0.. are done)
        for s in 0..nb - 1 {
            let col = &mut a[(p + 1 + s) * n..];
            for tt in 0..=s {
                let f = vp[k0 + s + tt * n];
                if f != 0.0 {
                    for (ai, yi) in col[..k0].iter_mut().zip(&y[tt * n..tt * n + k0]) {
                        *ai -= yi * f;
                    }
                }
            }
        }
        // from the left, rows k0.., columns c0..: A −= V Tᵀ (Vᵀ A)
        gemm_tn(
            nb,
            nc,
            m,
            1.0,
            &vp[k0..],
            n,
            &a[k0 + c0 * n..],
            n,
            0.0,
            w1,
            nb,
        );
        gemm_tn(nb, nc, nb, 1.0, t, nb, w1, nb, 0.0, w2, nb);
        gemm(
            m,
            nc,
            nb,
            -1.0,
            &vp[k0..],
            n,
            w2,
            nb,
            1.0,
            &mut a[k0 + c0 * n..],
            n,
        );
        if let Some(q) = q.as_deref_mut() {
            // Q(:, k0..) ← Q(:, k0..) (I − V T Vᵀ)
            gemm(n, nb, m, 1.0, &q[k0 * n..], n, &vp[k0..], n, 0.0, w1, n);
            gemm(n, nb, nb, 1.0, w1, n, t, nb, 0.0, w2, n);
            gemm(n, m, nb, -1.0, w2, n, vt, nb, 1.0, &mut q[k0 * n..], n);
        }
        p += nb;
    }
    p
}

/// LAPACK's `dlahr2` on the panel of columns `p..p+HESS_NB`: reduces its rows `p+1..` to
/// Hessenberg form (zeros written below the subdiagonal), with the reflectors `H_j = I − τ_j v_j
/// v_jᵀ` (`v_j` explicit in column j of `vp`, 1 at row p+1+j, zero above) collected as `I − V T
/// Vᵀ` (`t`: `T`, upper triangular, ld HESS_NB) and `y = A V T` (n x HESS_NB, ld n) of the
/// matrix as it was at the panel's start.
fn panel(n: usize, p: usize, a: &mut [f64], vp: &mut [f64], y: &mut [f64], t: &mut [f64]) {
    let nb = HESS_NB;
    let k0 = p + 1;
    t.fill(0.0);
    for j in 0..nb {
        let c = p + j;
        let r0 = k0 + j;
        if j > 0 {
            let col = &mut a[c * n..(c + 1) * n];
            // from the right: b −= Y(k0.., 0..j) V(c, 0..j)ᵀ
            for tt in 0..j {
                let f = vp[c + tt * n];
                if f != 0.0 {
                    for (bi, yi) in col[k0..].iter_mut().zip(&y[k0 + tt * n..(tt + 1) * n]) {
                        *bi -= yi * f;
                    }
                }
            }
            // from the left: b ← (I − V Tᵀ Vᵀ) b with the panel's first j reflectors
            let mut wv = [0.0f64; HESS_NB];
            for (tt, wt) in wv.iter_mut().enumerate().take(j) {
                let r = k0 + tt;
                *wt = dot(&vp[r + tt * n..(tt + 1) * n], &col[r..]);
            }
            for i in (0..j).rev() {
                let mut s = 0.0;
                for r in 0..=i {
                    s += t[r + i * nb] * wv[r];
                }
                wv[i] = s;
            }
            for (tt, &f) in wv.iter().enumerate().take(j) {
                let r = k0 + tt;
                for (bi, vi) in col[r..].iter_mut().zip(&vp[r + tt * n..(tt + 1) * n]) {
                    *bi -= vi * f;
                }
            }
        }
        // reflector annihilating a[r0+1.., c] (LAPACK's dlarfg)
        let vj = &mut vp[j * n..(j + 1) * n];
        vj.fill(0.0);
        vj[r0] = 1.0;
        let alpha = a[r0 + c * n];
        let xnorm = fro(&a[r0 + 1 + c * n..(c + 1) * n]);
        let tau = if xnorm == 0.0 {
            0.0
        } else {
            let beta = -alpha.hypot(xnorm).copysign(alpha);
            let scal = 1.0 / (alpha - beta);
            for i in r0 + 1..n {
                vj[i] = a[i + c * n] * scal;
                a[i + c * n] = 0.0;
            }
            a[r0 + c * n] = beta;
            (beta - alpha) / beta
        };
        // Y(k0.., j) = τ (A(k0.., r0..) v_j − Y(k0.., 0..j) (V(r0.., 0..j)ᵀ v_j))
        let (yprev, yrest) = y.split_at_mut(j * n);
        let yj = &mut yrest[..n];
        yj[k0..].fill(0.0);
        for cc in r0..n {
            let f = vp[cc + j * n];
            if f != 0.0 {
                for (yi, ai) in yj[k0..].iter_mut().zip(&a[k0 + cc * n..(cc + 1) * n]) {
                    *yi += ai * f;
                }
            }
        }
        let mut tc = [0.0f64; HESS_NB];
        for (tt, tv) in tc.iter_mut().enumerate().take(j) {
            *tv = dot(&vp[r0 + tt * n..(tt + 1) * n], &vp[r0 + j * n..(j + 1) * n]);
        }
        for (tt, &f) in tc.iter().enumerate().take(j) {
            for (yi, yt) in yj[k0..].iter_mut().zip(&yprev[k0 + tt * n..(tt + 1) * n]) {
                *yi -= yt * f;
            }
        }
        for yi in &mut yj[k0..] {
            *yi *= tau;
        }
        // T(0..j, j) = −τ T(0..j, 0..j) tc, T(j, j) = τ
        for i in 0..j {
            let mut s = 0.0;
            for r in i..j {
                s += t[i + r * nb] * tc[r];
            }
            t[i + j * nb] = -tau * s;
        }
        t[j + j * nb] = tau;
    }
    // rows 0..k0 of Y: A(0..k0, k0..) V(k0.., :) T (those rows of A untouched by the panel)
    gemm(
        k0,
        nb,
        n - k0,
        1.0,
        &a[k0 * n..],
        n,
        &vp[k0..],
        n,
        0.0,
        y,
        n,
    );
    for jj in (0..nb).rev() {
        let (left, right) = y.split_at_mut(jj * n);
        let yj = &mut right[..k0];
        let d = t[jj + jj * nb];
        for yi in yj.iter_mut() {
            *yi *= d;
        }
        for r in 0..jj {
            let f = t[r + jj * nb];
            if f != 0.0 {
                for (yi, yr) in yj.iter_mut().zip(&left[r * n..r * n + k0]) {
                    *yi += yr * f;
                }
            }
        }
    }
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn rnd(n: usize, seed: &mut u64) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |_, _| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
    }

    /// `H` Hessenberg with exact zeros below the subdiagonal, `Q` orthogonal, `Q H Qᵀ = A`.
    fn check(a: &DMatrix<f64>, h: &DMatrix<f64>, q: &DMatrix<f64>) {
        let n = a.nrows();
        let tol = 1e-14 * n as f64;
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(h[(i, j)], 0.0, "n={n} ({i},{j})");
            }
        }
        assert!(
            (q * h * q.transpose() - a).norm() <= tol * a.norm(),
            "n={n}"
        );
        assert!(
            (q.transpose() * q - DMatrix::identity(n, n)).norm() <= tol,
            "n={n}"
        );
    }

    #[test]
    fn blocked_reduction_is_a_similarity() {
        let mut seed = 29;
        for &n in &[HESS_BLOCKED_MIN, 161, 200, 301] {
            let a = rnd(n, &mut seed);
            let (mut v, mut w) = (
                vec![0.0; hessenberg_scratch(n)],
                vec![0.0; hessenberg_scratch(n)],
            );
            let (mut h, mut q) = (a.clone(), DMatrix::zeros(n, n));
            hessenberg(n, h.as_mut_slice(), Some(q.as_mut_slice()), &mut v, &mut w);
            check(&a, &h, &q);
            // without Q: the same H, bit for bit
            let mut h2 = a.clone();
            hessenberg(n, h2.as_mut_slice(), None, &mut v, &mut w);
            assert_eq!(h, h2, "n={n}");
            // the one-reflector kernel (scratch of length n) agrees up to the reflectors' signs
            let (mut h1, mut q1) = (a.clone(), DMatrix::zeros(n, n));
            let (mut v1, mut w1) = (vec![0.0; n], vec![0.0; n]);
            hessenberg(
                n,
                h1.as_mut_slice(),
                Some(q1.as_mut_slice()),
                &mut v1,
                &mut w1,
            );
            check(&a, &h1, &q1);
            for j in 0..n {
                for i in 0..=(j + 1).min(n - 1) {
                    let d = h[(i, j)].abs() - h1[(i, j)].abs();
                    assert!(d.abs() <= 1e-11 * a.norm(), "n={n} ({i},{j}) {d:e}");
                }
            }
        }
    }

    #[test]
    fn blocked_reduction_with_zero_columns() {
        // columns already reduced (x = 0: τ = 0) and a zero block inside a panel
        let n = 200;
        let mut seed = 31;
        let mut a = rnd(n, &mut seed);
        for j in 0..n {
            for i in j + 2..n {
                if j % 3 == 0 || (40..50).contains(&j) {
                    a[(i, j)] = 0.0;
                }
            }
        }
        let (mut v, mut w) = (
            vec![0.0; hessenberg_scratch(n)],
            vec![0.0; hessenberg_scratch(n)],
        );
        let (mut h, mut q) = (a.clone(), DMatrix::zeros(n, n));
        hessenberg(n, h.as_mut_slice(), Some(q.as_mut_slice()), &mut v, &mut w);
        check(&a, &h, &q);
    }
}

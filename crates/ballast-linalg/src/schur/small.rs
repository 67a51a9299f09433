//! The QR iteration's matrix for n = `N` known at compile time (`small_n!`: 3..=16): `H` and `Z`
//! as arrays of n-long columns, the reflector updates with constant n. The same operations in
//! the same order as the general `Dyn` (`qr.rs`), hence the same result bit for bit.

use super::sweep::Sweep;

/// `H` (and `Z`), n = `N`, column-major: `h[j][i] = h(i, j)`; `T`: Z given (T and Z wanted,
/// the full rows and columns updated), else the eigenvalues only (the active window).
pub(super) struct Fixed<'a, const N: usize, const T: bool> {
    h: &'a mut [[f64; N]; N],
    z: Option<&'a mut [[f64; N]; N]>,
}

/// The first n² entries of `a` as n columns of n.
fn columns<const N: usize>(a: &mut [f64]) -> &mut [[f64; N]; N] {
    let cols = a[..N * N].as_chunks_mut::<N>().0;
    cols.try_into().expect("n columns")
}

impl<'a, const N: usize, const T: bool> Fixed<'a, N, T> {
    /// `h`, `z`: n x n column-major (at least n² long).
    #[inline(always)]
    pub(super) fn new(h: &'a mut [f64], z: Option<&'a mut [f64]>) -> Self {
        Fixed {
            h: columns::<N>(h),
            z: z.map(columns::<N>),
        }
    }
}

impl<const N: usize, const T: bool> Sweep for Fixed<'_, N, T> {
    #[inline(always)]
    fn n(&self) -> usize {
        N
    }

    #[inline(always)]
    fn get(&self, i: usize, j: usize) -> f64 {
        self.h[j][i]
    }

    #[inline(always)]
    fn set(&mut self, i: usize, j: usize, v: f64) {
        self.h[j][i] = v;
    }

    /// From the left to rows `k..k+3` of columns `k..` (all of them with T, the window's
    /// `..=nu` without), from the right to rows `..=min(nu, k+3)` (from 0 with T, from `l`
    /// without) of columns `k..k+3`, and from the right to all of Z.
    #[inline(always)]
    fn reflect(&mut self, k: usize, l: usize, nu: usize, last: bool, v: [f64; 5]) {
        let (jend, i0) = if T { (N, 0) } else { (nu + 1, l) };
        let i1 = nu.min(k + 3) + 1;
        let a = &mut *self.h;
        if last {
            rows2(a, k, jend, v);
            cols2(a, k, i0, i1, v);
            if let Some(z) = self.z.as_deref_mut() {
                cols2(z, k, 0, N, v);
            }
        } else {
            rows3(a, k, jend, v);
            cols3(a, k, i0, i1, v);
            if let Some(z) = self.z.as_deref_mut() {
                cols3(z, k, 0, N, v);
            }
        }
    }
}

/// Rows `k..k+3` of columns `k..jend` from the left: `p = a_k + q a_{k+1} + r a_{k+2}`,
/// `a_{k+2} −= p z`, `a_{k+1} −= p y`, `a_k −= p x` (`[x, y, z, q, r]`).
#[inline(always)]
fn rows3<const N: usize>(a: &mut [[f64; N]; N], k: usize, jend: usize, v: [f64; 5]) {
    let [xx, yy, zz, q, r] = v;
    assert!(k + 3 <= N && jend <= N);
    for col in &mut a[k..jend] {
        let pp = col[k] + q * col[k + 1] + r * col[k + 2];
        col[k + 2] -= pp * zz;
        col[k + 1] -= pp * yy;
        col[k] -= pp * xx;
    }
}

/// [`rows3`] with two rows (`k + 1 = nu`).
#[inline(always)]
fn rows2<const N: usize>(a: &mut [[f64; N]; N], k: usize, jend: usize, v: [f64; 5]) {
    let [xx, yy, _, q, _] = v;
    assert!(k + 2 <= N && jend <= N);
    for col in &mut a[k..jend] {
        let pp = col[k] + q * col[k + 1];
        col[k + 1] -= pp * yy;
        col[k] -= pp * xx;
    }
}

/// Rows `i0..i1` of columns `k..k+3` from the right: `p = x a_k + y a_{k+1} + z a_{k+2}`,
/// `a_{k+2} −= p r`, `a_{k+1} −= p q`, `a_k −= p`.
#[inline(always)]
fn cols3<const N: usize>(a: &mut [[f64; N]; N], k: usize, i0: usize, i1: usize, v: [f64; 5]) {
    let [xx, yy, zz, q, r] = v;
    if let [c0, c1, c2, ..] = &mut a[k..] {
        for i in i0..i1 {
            let pp = xx * c0[i] + yy * c1[i] + zz * c2[i];
            c2[i] -= pp * r;
            c1[i] -= pp * q;
            c0[i] -= pp;
        }
    }
}

/// [`cols3`] with two columns.
#[inline(always)]
fn cols2<const N: usize>(a: &mut [[f64; N]; N], k: usize, i0: usize, i1: usize, v: [f64; 5]) {
    let [xx, yy, _, q, _] = v;
    if let [c0, c1, ..] = &mut a[k..] {
        for i in i0..i1 {
            let pp = xx * c0[i] + yy * c1[i];
            c1[i] -= pp * q;
            c0[i] -= pp;
        }
    }
}

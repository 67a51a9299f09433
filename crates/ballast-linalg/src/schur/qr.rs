//! The Francis double-shift QR iteration on an upper Hessenberg matrix: real Schur form
//! `T = Zᵀ H Z`, or the eigenvalues only. Each step applies `P = I − τ w wᵀ`, `w = (1, q, r)`
//! (3x3, 2x2 at the window's end) from both sides, `H ← P H P`, and `Z ← Z P`. The control flow
//! (deflation, shifts, reflectors) is written once, over the matrix's [`Sweep`]: `Dyn` for any
//! n, `small::Fixed` for n ≤ 16 (constant n).
//!
//! From [`QR_DELAY_MIN`] on, a sweep that computes `T` and `Z` works on chunks of
//! [`QR_DELAY_KB`] consecutive reflector positions `k0..k0+KB`: each 3x3 reflector is applied at
//! once only to the chunk's diagonal block (rows `k0..`, columns `..=kend`, `kend = min(nu, k0 +
//! KB + 1)`: all the sweep reads), and the rest, `H` right of the block (rows `k..k+3`, from the
//! left), `H` above it (rows `0..k0`, from the right) and `Z`, gets the chunk's reflectors later in
//! one pass each: column by column (four columns interleaved) and in blocks of rows (AVX2 when
//! the CPU has it), so the data stays in L1 across the reflectors instead of streaming all of `H`
//! and `Z` through the cache once per reflector (the small-bulge idea of LAPACK's `dlaqr5` with
//! one bulge and without its products). Every entry receives the same operations in the same
//! order as with the immediate updates (the parts are disjoint and each sees the reflectors in
//! their order): the result is the same bit for bit.

use super::sweep::Sweep;

/// Francis double-shift QR on an upper Hessenberg `h` (n x n), giving the real Schur form
/// `T = Zᵀ H Z` (quasi upper triangular, 1x1 and 2x2 diagonal blocks; every subdiagonal entry
/// outside a 2x2 block is exactly zero). `z` (if given) is updated `Z ← Z Z_qr` (pass the
/// Hessenberg `Q` to get the Schur vectors of the original matrix). Eigenvalues go to `wr`, `wi`.
/// Without `z` only the eigenvalues are wanted: each sweep updates the active diagonal window
/// only (LAPACK's `wantt = false`), so `h` is left block-reduced, not a Schur form; the
/// eigenvalues are those of the full form (the window never reads outside itself).
/// Shifts: the eigenvalues of the trailing 2x2 block when complex; when real, both at the one
/// closer to `h(nu, nu)` (LAPACK's `dlahqr`); exceptional shifts after 10 and 20 sweeps.
/// Returns false if the iteration did not converge (30 n sweeps).
pub fn schur_hqr(
    n: usize,
    h: &mut [f64],
    z: Option<&mut [f64]>,
    wr: &mut [f64],
    wi: &mut [f64],
) -> bool {
    hqr(n, h, z, wr, wi, n >= QR_DELAY_MIN)
}

/// Smallest n whose Schur sweeps delay the updates outside the active window.
pub const QR_DELAY_MIN: usize = 64;
// `hqr_impl::<N>` (n ≤ 16) relies on it: no delayed updates below 17
const _: () = assert!(QR_DELAY_MIN > 16);
/// Reflectors collected before the delayed updates are applied.
pub const QR_DELAY_KB: usize = 32;
/// Rows per block of the delayed right-hand updates (`H` above the window, `Z`).
const QR_DELAY_RB: usize = 64;

/// [`schur_hqr`] with the delayed updates on (`delay`, used only with `z`) or off; compiled for
/// AVX2 when the CPU has it (the row loops of the column updates four wide; no FMA contraction,
/// so the same result bit for bit).
fn hqr(
    n: usize,
    h: &mut [f64],
    z: Option<&mut [f64]>,
    wr: &mut [f64],
    wi: &mut [f64],
    delay: bool,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU supports avx2 and fma (checked at run time).
            return unsafe { small_n!(n, hqr_avx2, (n, h, z, wr, wi, delay)) };
        }
    }
    small_n!(n, hqr_impl, (n, h, z, wr, wi, delay))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn hqr_avx2<const N: usize>(
    n: usize,
    h: &mut [f64],
    z: Option<&mut [f64]>,
    wr: &mut [f64],
    wi: &mut [f64],
    delay: bool,
) -> bool {
    hqr_impl::<N>(n, h, z, wr, wi, delay)
}

/// `N` > 0: n known at compile time (the small sizes, see `small_n!`; [`super::small::Fixed`],
/// fewer index computations and bounds checks, no delayed updates), `N` = 0 any n ([`Dyn`]).
#[inline(always)]
fn hqr_impl<const N: usize>(
    n: usize,
    h: &mut [f64],
    z: Option<&mut [f64]>,
    wr: &mut [f64],
    wi: &mut [f64],
    delay: bool,
) -> bool {
    if N > 0 {
        let (wr, wi) = (&mut wr[..N], &mut wi[..N]);
        return if z.is_some() {
            iterate(&mut super::small::Fixed::<N, true>::new(h, z), wr, wi)
        } else {
            iterate(&mut super::small::Fixed::<N, false>::new(h, None), wr, wi)
        };
    }
    if n == 0 {
        return true;
    }
    let mut s = Dyn {
        n,
        delay: delay && z.is_some(),
        h,
        z,
        pend: Pending {
            k: [0; QR_DELAY_KB],
            c: [[0.0; 5]; QR_DELAY_KB],
            len: 0,
        },
        k0: 0,
    };
    iterate(&mut s, wr, wi)
}

/// The iteration (EISPACK's `hqr` with LAPACK `dlahqr`'s shifts) on `s`.
#[inline(always)]
fn iterate<S: Sweep>(s: &mut S, wr: &mut [f64], wi: &mut [f64]) -> bool {
    let n = s.n();
    // clean below the subdiagonal
    for j in 0..n {
        for i in (j + 2)..n {
            s.set(i, j, 0.0);
        }
    }
    let mut anorm = 0.0;
    for j in 0..n {
        for i in 0..=(j + 1).min(n - 1) {
            anorm += s.get(i, j).abs();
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
            let mut t = s.get(l - 1, l - 1).abs() + s.get(l, l).abs();
            if t == 0.0 {
                t = anorm;
            }
            if s.get(l, l - 1).abs() <= eps * t {
                s.set(l, l - 1, 0.0);
                break;
            }
            l -= 1;
        }
        let x = s.get(nu, nu);
        if l == nu {
            wr[nu] = x;
            wi[nu] = 0.0;
            nn -= 1;
            its = 0;
            continue;
        }
        let y = s.get(nu - 1, nu - 1);
        let w = s.get(nu, nu - 1) * s.get(nu - 1, nu);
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
            let t = s.get(nu, nu - 1).abs() + s.get(nu - 1, nu - 2).abs();
            x = s.get(nu, nu) + 0.75 * t;
            y = x;
            w = -0.4375 * t * t;
        } else {
            // real eigenvalues of the trailing 2x2: both shifts at the one closer to h(nu, nu)
            // (LAPACK's dlahqr), σ = x − w / (p ± √(p² + w))
            let p = 0.5 * (y - x);
            let qq = p * p + w;
            if qq >= 0.0 {
                let d = if p >= 0.0 {
                    p + qq.sqrt()
                } else {
                    p - qq.sqrt()
                };
                if d != 0.0 {
                    x -= w / d;
                    y = x;
                    w = 0.0;
                }
            }
        }
        its += 1;
        total += 1;
        // look for two consecutive small subdiagonal elements
        let mut m = nu - 2;
        let (mut p, mut q, mut r);
        loop {
            let zz = s.get(m, m);
            let rr = x - zz;
            let ss = y - zz;
            p = (rr * ss - w) / s.get(m + 1, m) + s.get(m, m + 1);
            q = s.get(m + 1, m + 1) - zz - rr - ss;
            r = s.get(m + 2, m + 1);
            let t = p.abs() + q.abs() + r.abs();
            p /= t;
            q /= t;
            r /= t;
            if m == l {
                break;
            }
            let u = s.get(m, m - 1).abs() * (q.abs() + r.abs());
            let v = p.abs() * (s.get(m - 1, m - 1).abs() + zz.abs() + s.get(m + 1, m + 1).abs());
            if u <= eps * v {
                break;
            }
            m -= 1;
        }
        for i in (m + 2)..=nu {
            s.set(i, i - 2, 0.0);
            if i != m + 2 {
                s.set(i, i - 3, 0.0);
            }
        }
        for k in m..nu {
            let mut xk = 1.0;
            let last = k == nu - 1;
            if k != m {
                p = s.get(k, k - 1);
                q = s.get(k + 1, k - 1);
                r = if !last { s.get(k + 2, k - 1) } else { 0.0 };
                xk = p.abs() + q.abs() + r.abs();
                if xk != 0.0 {
                    p /= xk;
                    q /= xk;
                    r /= xk;
                }
            }
            let t = (p * p + q * q + r * r).sqrt();
            let t = if p < 0.0 { -t } else { t };
            if t != 0.0 {
                if k == m {
                    if l != m {
                        s.set(k, k - 1, -s.get(k, k - 1));
                    }
                } else {
                    s.set(k, k - 1, -t * xk);
                }
                p += t;
                let xx = p / t;
                let yy = q / t;
                let zz = r / t;
                q /= p;
                r /= p;
                s.reflect(k, l, nu, last, [xx, yy, zz, q, r]);
            }
            s.done(k, nu);
        }
        s.end(nu);
    }
    // zero everything below the subdiagonal that the sweeps may have left
    for j in 0..n {
        for i in (j + 2)..n {
            s.set(i, j, 0.0);
        }
    }
    true
}

/// [`Sweep`] on an n x n column-major `h` (and `z`) of any n: the row and column updates of
/// each reflector at once, or with `delay` (and Z) collected in chunks of [`QR_DELAY_KB`]
/// reflector positions and applied outside the chunk's diagonal block by [`flush`].
struct Dyn<'a> {
    n: usize,
    h: &'a mut [f64],
    z: Option<&'a mut [f64]>,
    delay: bool,
    pend: Pending,
    /// first reflector position of the pending chunk
    k0: usize,
}

impl Sweep for Dyn<'_> {
    #[inline(always)]
    fn n(&self) -> usize {
        self.n
    }

    #[inline(always)]
    fn get(&self, i: usize, j: usize) -> f64 {
        self.h[i + j * self.n]
    }

    #[inline(always)]
    fn set(&mut self, i: usize, j: usize, v: f64) {
        self.h[i + j * self.n] = v;
    }

    #[inline(always)]
    fn reflect(&mut self, k: usize, l: usize, nu: usize, last: bool, v: [f64; 5]) {
        let [xx, yy, zz, q, r] = v;
        let (n, delay) = (self.n, self.delay);
        // immediate updates of the whole rows and columns
        let full = self.z.is_some() && !delay;
        // row modification (all columns to the right; the window's only without T)
        if delay && self.pend.len == 0 {
            self.k0 = k;
        }
        let k0 = self.k0;
        let jend = if full {
            n
        } else if delay {
            nu.min(k0 + QR_DELAY_KB + 1) + 1
        } else {
            nu + 1
        };
        let cols = self.h[k * n..jend * n].chunks_exact_mut(n);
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
        let ibeg = if full {
            0
        } else if delay {
            k0
        } else {
            l
        };
        reflect_columns(self.h, n, k, ibeg, mmin + 1, last, [xx, yy, zz], [q, r]);
        if delay {
            let p = &mut self.pend;
            p.k[p.len] = k;
            p.c[p.len] = v;
            p.len += 1;
        } else if let Some(z) = self.z.as_deref_mut() {
            reflect_columns(z, n, k, 0, n, last, [xx, yy, zz], [q, r]);
        }
    }

    #[inline(always)]
    fn done(&mut self, k: usize, nu: usize) {
        // the chunk's positions k0..k0+KB are done (some may have had no reflector)
        if self.pend.len > 0 && k + 1 - self.k0 >= QR_DELAY_KB {
            self.end(nu);
        }
    }

    #[inline(always)]
    fn end(&mut self, nu: usize) {
        if self.pend.len > 0 {
            flush(
                self.n,
                self.h,
                self.z.as_deref_mut(),
                self.k0,
                nu,
                &self.pend,
            );
            self.pend.len = 0;
        }
    }
}

/// Apply the Francis step's 3x3 (2x2 when `last`) reflector from the right to columns
/// `k, k+1(, k+2)` of `a` (n x n), rows `i0..i1`:
/// `p = x·a_k + y·a_{k+1} (+ z·a_{k+2})`, `a_k −= p`, `a_{k+1} −= p·q`, `a_{k+2} −= p·r`.
/// The columns are split into disjoint slices so that the row loop vectorizes.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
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

/// Reflectors of one chunk of a sweep waiting for the updates outside the chunk's diagonal
/// block: position `k` (the reflector acts on rows/columns `k, k+1(, k+2)`; two only at the
/// window's last row `nu − 1`) and `[xx, yy, zz, q, r]` as in the sweep.
struct Pending {
    k: [usize; QR_DELAY_KB],
    c: [[f64; 5]; QR_DELAY_KB],
    len: usize,
}

/// Apply the pending reflectors of the chunk starting at `k0` (window ending at `nu`) to `H`
/// right of the chunk's block (from the left), to `H` above it and to `Z` (from the right), in
/// their order.
fn flush(n: usize, h: &mut [f64], z: Option<&mut [f64]>, k0: usize, nu: usize, pend: &Pending) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU supports avx2 and fma (checked at run time).
            unsafe { flush_avx2(n, h, z, k0, nu, pend) };
            return;
        }
    }
    flush_impl(n, h, z, k0, nu, pend);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn flush_avx2(
    n: usize,
    h: &mut [f64],
    z: Option<&mut [f64]>,
    k0: usize,
    nu: usize,
    pend: &Pending,
) {
    flush_impl(n, h, z, k0, nu, pend);
}

#[inline(always)]
fn flush_impl(
    n: usize,
    h: &mut [f64],
    z: Option<&mut [f64]>,
    k0: usize,
    nu: usize,
    pend: &Pending,
) {
    let refl = &pend.c[..pend.len];
    let ks = &pend.k[..pend.len];
    // right of the chunk's block: each column gets all reflectors, four columns interleaved
    let mut j = nu.min(k0 + QR_DELAY_KB + 1) + 1;
    while j + 4 <= n {
        let base = [j * n, (j + 1) * n, (j + 2) * n, (j + 3) * n];
        for (&k, &[xx, yy, zz, q, r]) in ks.iter().zip(refl) {
            if k + 1 == nu {
                for b in base {
                    let (c0, c1) = (h[b + k], h[b + k + 1]);
                    let pp = c0 + q * c1;
                    h[b + k + 1] = c1 - pp * yy;
                    h[b + k] = c0 - pp * xx;
                }
            } else {
                for b in base {
                    let (c0, c1, c2) = (h[b + k], h[b + k + 1], h[b + k + 2]);
                    let pp = c0 + q * c1 + r * c2;
                    h[b + k + 2] = c2 - pp * zz;
                    h[b + k + 1] = c1 - pp * yy;
                    h[b + k] = c0 - pp * xx;
                }
            }
        }
        j += 4;
    }
    for j in j..n {
        let col = &mut h[j * n..(j + 1) * n];
        for (&k, &[xx, yy, zz, q, r]) in ks.iter().zip(refl) {
            if k + 1 == nu {
                let pp = col[k] + q * col[k + 1];
                col[k + 1] -= pp * yy;
                col[k] -= pp * xx;
            } else {
                let pp = col[k] + q * col[k + 1] + r * col[k + 2];
                col[k + 2] -= pp * zz;
                col[k + 1] -= pp * yy;
                col[k] -= pp * xx;
            }
        }
    }
    // above the chunk's block (rows 0..k0) and Z (all rows), in blocks of rows
    let blocks = |a: &mut [f64], rows: usize| {
        let mut i0 = 0;
        while i0 < rows {
            let i1 = (i0 + QR_DELAY_RB).min(rows);
            for (&k, &[xx, yy, zz, q, r]) in ks.iter().zip(refl) {
                reflect_columns(a, n, k, i0, i1, k + 1 == nu, [xx, yy, zz], [q, r]);
            }
            i0 = i1;
        }
    };
    blocks(h, k0);
    if let Some(z) = z {
        blocks(z, n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schur::hessenberg;

    #[test]
    fn delayed_updates_change_no_bit() {
        let mut seed = 41u64;
        for &n in &[QR_DELAY_MIN, 90, 150] {
            let a: Vec<f64> = (0..n * n)
                .map(|_| {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
                })
                .collect();
            let mut out = Vec::new();
            for delay in [false, true] {
                let (mut h, mut q) = (a.clone(), vec![0.0; n * n]);
                let (mut v, mut w) = (vec![0.0; n], vec![0.0; n]);
                hessenberg(n, &mut h, Some(&mut q), &mut v, &mut w);
                let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
                assert!(hqr(n, &mut h, Some(&mut q), &mut wr, &mut wi, delay));
                out.push((h, q, wr, wi));
            }
            assert!(out[0] == out[1], "n={n}");
        }
    }
}

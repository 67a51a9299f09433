//! Double-double (compensated) helpers: error-free sum and product, products with the result
//! as an unevaluated sum `hi + lo`, and a gain refined once against a double-double residual.
//! No allocation.

use crate::lu::lu_solve;
use crate::product::transpose;
/// Error-free sum: `a + b = s + e` exactly (Knuth's TwoSum).
#[inline]
pub fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `(hi, lo) += a b` in double-double: an error-free product (FMA) and an error-free sum.
#[inline]
pub fn dd_fma(hi: &mut f64, lo: &mut f64, a: f64, b: f64) {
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
pub fn dd_product(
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
pub fn dd_refined_gain(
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

//! Folding the cross term `S` into the data, shared by the CARE and DARE drivers.

use ballast_linalg::{chol_lsolve, chol_ltsolve, gemm, symmetrize, transpose};

/// Cross-term folding shared by the CARE and DARE drivers, given the Cholesky factor `rl` of
/// the (possibly shifted) input weight R (m × m):
/// `mn = R⁻¹Bᵀ`, `mn2 = R⁻¹Sᵀ`, `ar = A − B R⁻¹Sᵀ`, `g = B R⁻¹Bᵀ`, `qr = Q − S R⁻¹Sᵀ`
/// (column-major slices; `g` and `qr` are symmetrized). No allocation. Without a cross term
/// (`S = 0`, the common case) `mn2 = 0`, `ar = A` and `qr = Q` (symmetrized) are set directly,
/// exactly what the products would give.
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
    gemm(n, n, m, 1.0, b, n, mn, m, 0.0, g, n);
    symmetrize(n, g);
    if s.iter().all(|v| *v == 0.0) {
        mn2.fill(0.0);
        ar.copy_from_slice(a);
        qr.copy_from_slice(q);
        symmetrize(n, qr);
        return;
    }
    transpose(n, m, s, mn2);
    chol_lsolve(m, rl, mn2, n);
    chol_ltsolve(m, rl, mn2, n);
    ar.copy_from_slice(a);
    gemm(n, n, m, -1.0, b, n, mn2, m, 1.0, ar, n);
    qr.copy_from_slice(q);
    gemm(n, n, m, -1.0, s, n, mn2, m, 1.0, qr, n);
    symmetrize(n, qr);
}

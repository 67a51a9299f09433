//! Relative residuals (formulas of `tests/data/riccati/README.md`, Frobenius norms).
//!
//! These allocate; they are diagnostics. Shapes that do not agree give `f64::NAN`.
use nalgebra::DMatrix;

fn shapes_ok(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    x: &DMatrix<f64>,
) -> bool {
    let (n, m) = (a.nrows(), b.ncols());
    a.is_square()
        && b.nrows() == n
        && q.shape() == (n, n)
        && r.shape() == (m, m)
        && x.shape() == (n, n)
        && s.is_none_or(|s| s.shape() == (n, m))
}

/// CARE: `‖Res‖ / (‖AᵀX‖ + ‖XA‖ + ‖(XB + S)R⁻¹(BᵀX + Sᵀ)‖ + ‖Q‖)` with
/// `Res = AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q`. `NAN` if shapes disagree or R is singular.
pub fn care_rel_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    x: &DMatrix<f64>,
) -> f64 {
    if !shapes_ok(a, b, q, r, s, x) {
        return f64::NAN;
    }
    let mut xbs = x * b;
    if let Some(s) = s {
        xbs += s;
    }
    // R⁻¹ (BᵀX + Sᵀ) by an LU solve (not an explicit inverse: CAREX 2.2 has cond(R) = 4e8)
    let Some(gain) = r.clone().lu().solve(&xbs.transpose()) else {
        return f64::NAN;
    };
    let mut quad = &xbs * gain;
    quad = (&quad + quad.transpose()) * 0.5;
    let atx = a.transpose() * x;
    let xa = x * a;
    let res = &atx + &xa - &quad + q;
    let den = atx.norm() + xa.norm() + quad.norm() + q.norm();
    if den == 0.0 {
        res.norm()
    } else {
        res.norm() / den
    }
}

/// DARE: `‖Res‖ / (‖AᵀXA‖ + ‖X‖ + ‖(AᵀXB + S)(BᵀXB + R)⁻¹(BᵀXA + Sᵀ)‖ + ‖Q‖)` with
/// `Res = AᵀXA − X − (AᵀXB + S)(BᵀXB + R)⁻¹(BᵀXA + Sᵀ) + Q`. `NAN` if shapes disagree or
/// `BᵀXB + R` is singular.
pub fn dare_rel_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    x: &DMatrix<f64>,
) -> f64 {
    if !shapes_ok(a, b, q, r, s, x) {
        return f64::NAN;
    }
    let mut axbs = a.transpose() * x * b;
    if let Some(s) = s {
        axbs += s;
    }
    let w = b.transpose() * x * b + r;
    let Some(gain) = w.lu().solve(&axbs.transpose()) else {
        return f64::NAN;
    };
    let mut quad = &axbs * gain;
    quad = (&quad + quad.transpose()) * 0.5;
    let axa = a.transpose() * x * a;
    let res = &axa - x - &quad + q;
    let den = axa.norm() + x.norm() + quad.norm() + q.norm();
    if den == 0.0 {
        res.norm()
    } else {
        res.norm() / den
    }
}

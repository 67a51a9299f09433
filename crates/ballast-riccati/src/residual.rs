//! Relative residuals (formulas of `tests/data/riccati/README.md`).
use nalgebra::DMatrix;

/// CARE relative residual.
pub fn care_rel_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    x: &DMatrix<f64>,
) -> f64 {
    let _ = (a, b, q, r, s, x);
    f64::NAN
}

/// DARE relative residual.
pub fn dare_rel_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    x: &DMatrix<f64>,
) -> f64 {
    let _ = (a, b, q, r, s, x);
    f64::NAN
}

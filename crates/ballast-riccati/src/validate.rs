//! Input validation shared by the solvers.
use crate::RiccatiError;
use nalgebra::DMatrix;

pub(crate) fn check_shape(
    name: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), RiccatiError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(RiccatiError::DimensionMismatch {
            matrix: name,
            expected: (rows, cols),
            got: (m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

pub(crate) fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), RiccatiError> {
    // over the column-major slice (nalgebra's element iterator costs several times more)
    if m.as_slice().iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(RiccatiError::NonFinite { matrix: name })
    }
}

/// Symmetry within `100 eps ‖M‖_max` entrywise.
pub(crate) fn check_symmetric(name: &'static str, m: &DMatrix<f64>) -> Result<(), RiccatiError> {
    let n = m.nrows();
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let tol = 100.0 * f64::EPSILON * scale;
    for j in 0..n {
        for i in (j + 1)..n {
            let d = (m[(i, j)] - m[(j, i)]).abs();
            if d > tol {
                return Err(RiccatiError::InvalidInput {
                    matrix: name,
                    reason: format!(
                        "not symmetric: entry ({i},{j}) = {:e} but ({j},{i}) = {:e}",
                        m[(i, j)],
                        m[(j, i)]
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Common checks of (A, B, Q, R, S) for n states and m inputs: shapes first (naming the
/// matrix), then finiteness, then symmetry of Q and R.
pub(crate) fn check_riccati_inputs(
    n: usize,
    m: usize,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<(), RiccatiError> {
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, m)?;
    check_weight_shapes(n, m, q, r, s)?;
    check_finite("A", a)?;
    check_finite("B", b)?;
    check_weights(n, m, q, r, s)
}

fn check_weight_shapes(
    n: usize,
    m: usize,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<(), RiccatiError> {
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    if let Some(s) = s {
        check_shape("S", s, n, m)?;
    }
    Ok(())
}

/// The checks of [`check_riccati_inputs`] on the weights (Q, R, S) alone: shapes, finiteness,
/// symmetry of Q and R.
pub(crate) fn check_weights(
    n: usize,
    m: usize,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<(), RiccatiError> {
    check_weight_shapes(n, m, q, r, s)?;
    check_finite("Q", q)?;
    check_finite("R", r)?;
    if let Some(s) = s {
        check_finite("S", s)?;
    }
    check_symmetric("Q", q)?;
    check_symmetric("R", r)?;
    Ok(())
}

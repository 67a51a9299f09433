//! Route (b) for time-varying `A(t)`, `B(t)`: adaptive backward integration of the Riccati
//! differential equation (the frozen-data entry points are in the parent module).

use super::{check_rtol, check_terminal, check_times, ode_error, riccati_rhs, MAX_STEPS};
use crate::validate::{check_finite, check_shape, check_symmetric};
use crate::RiccatiError;
use ballast_linalg::ode::{Dopri, DopriOptions};
use ballast_linalg::{chol_lsolve, chol_ltsolve, cholesky, gemm, symmetrize, transpose};
use nalgebra::DMatrix;
use std::convert::Infallible;

/// K(t) at each of `times` (ascending, ≤ tf) for time-varying `A(t)`, `B(t)` written by
/// `ab(t, A, B)` into n x n and n x m buffers (n from `Q`, m from `R`), by adaptive backward
/// integration to relative tolerance `rtol`.
#[allow(clippy::too_many_arguments)]
pub fn dre_c_time_varying(
    mut ab: impl FnMut(f64, &mut DMatrix<f64>, &mut DMatrix<f64>),
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    f: &DMatrix<f64>,
    tf: f64,
    times: &[f64],
    rtol: f64,
) -> Result<Vec<DMatrix<f64>>, RiccatiError> {
    check_times(tf, times)?;
    check_rtol(rtol)?;
    let n = q.nrows();
    let m = r.nrows();
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    check_finite("Q", q)?;
    check_finite("R", r)?;
    check_symmetric("Q", q)?;
    check_symmetric("R", r)?;
    check_terminal(n, f)?;
    let zero_s = DMatrix::zeros(n, m);
    let s = s.unwrap_or(&zero_s);
    check_shape("S", s, n, m)?;
    check_finite("S", s)?;
    let mut rl = r.clone();
    symmetrize(m, rl.as_mut_slice());
    if !cholesky(m, rl.as_mut_slice(), 1e-14) {
        return Err(RiccatiError::InvalidR {
            reason: "R is not (numerically) positive definite".into(),
        });
    }
    // R⁻¹ Sᵀ (m x n) and Qr = Q − S R⁻¹ Sᵀ
    let mut rst = s.transpose();
    chol_lsolve(m, rl.as_slice(), rst.as_mut_slice(), n);
    chol_ltsolve(m, rl.as_slice(), rst.as_mut_slice(), n);
    let mut qr = q - s * &rst;
    symmetrize(n, qr.as_mut_slice());
    let mut amat = DMatrix::zeros(n, n);
    let mut bmat = DMatrix::zeros(n, m);
    let mut ar = vec![0.0; n * n];
    let mut g = vec![0.0; n * n];
    let mut rbt = DMatrix::zeros(m, n);
    let mut bad: Option<RiccatiError> = None;
    let mut ode = Dopri::new(n * n, DopriOptions::mixed_max(rtol, MAX_STEPS));
    let mut kk = f.as_slice().to_vec();
    symmetrize(n, &mut kk);
    let (mut t1, mut t2) = (vec![0.0; n * n], vec![0.0; n * n]);
    let mut out: Vec<DMatrix<f64>> = vec![DMatrix::zeros(n, n); times.len()];
    let mut tau_prev = 0.0;
    for (idx, &t) in times.iter().enumerate().rev() {
        let tau = tf - t;
        let res = {
            let rhs = |tt: f64, k: &[f64], dk: &mut [f64]| -> Result<(), Infallible> {
                ab(tf - tt, &mut amat, &mut bmat);
                if !(amat.iter().all(|v| v.is_finite()) && bmat.iter().all(|v| v.is_finite())) {
                    bad = Some(RiccatiError::NonFinite {
                        matrix: "A(t) or B(t)",
                    });
                }
                transpose(n, m, bmat.as_slice(), rbt.as_mut_slice());
                chol_lsolve(m, rl.as_slice(), rbt.as_mut_slice(), n);
                chol_ltsolve(m, rl.as_slice(), rbt.as_mut_slice(), n);
                gemm(
                    n,
                    n,
                    m,
                    1.0,
                    bmat.as_slice(),
                    n,
                    rbt.as_slice(),
                    m,
                    0.0,
                    &mut g,
                    n,
                );
                symmetrize(n, &mut g);
                ar.copy_from_slice(amat.as_slice());
                gemm(
                    n,
                    n,
                    m,
                    -1.0,
                    bmat.as_slice(),
                    n,
                    rst.as_slice(),
                    m,
                    1.0,
                    &mut ar,
                    n,
                );
                riccati_rhs(n, &ar, &g, qr.as_slice(), k, dk, &mut t1, &mut t2);
                Ok(())
            };
            ode.integrate(&mut kk, tau_prev, tau, 0.0, rhs)
        };
        // A non-finite A(t) or B(t) is named first (it is what made K non-finite).
        if let Some(e) = bad.take() {
            return Err(e);
        }
        res.map_err(ode_error)?;
        symmetrize(n, &mut kk);
        tau_prev = tau;
        out[idx].as_mut_slice().copy_from_slice(&kk);
    }
    Ok(out)
}

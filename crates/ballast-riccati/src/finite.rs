//! Continuous-time finite-horizon Riccati differential equation.
use crate::RiccatiError;
use nalgebra::DMatrix;

/// Which route [`dre_c`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DreRoute {
    /// Closed form for frozen A, B (stable arrangement).
    ClosedForm,
    /// Adaptive backward integration.
    Integration,
}

/// Finite-horizon CARE workspace for a fixed shape.
pub struct FiniteHorizonCare {
    k: DMatrix<f64>,
}

impl FiniteHorizonCare {
    /// Workspace for n states, m inputs.
    pub fn new(n: usize, m: usize) -> Self {
        let _ = m;
        FiniteHorizonCare {
            k: DMatrix::zeros(n, n),
        }
    }

    /// K at time-to-go `tau = tf − t ≥ 0`, closed form.
    #[allow(clippy::too_many_arguments)]
    pub fn closed_form(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
        tau: f64,
    ) -> Result<&DMatrix<f64>, RiccatiError> {
        let _ = (a, b, q, r, s, f, tau);
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })?;
        Ok(&self.k)
    }

    /// K at time-to-go `tau` by adaptive integration to relative tolerance `rtol`.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
        tau: f64,
        rtol: f64,
    ) -> Result<&DMatrix<f64>, RiccatiError> {
        let _ = (a, b, q, r, s, f, tau, rtol);
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })?;
        Ok(&self.k)
    }
}

/// K(t) at each of `times` (in [0, tf]) for frozen A, B.
#[allow(clippy::too_many_arguments)]
pub fn dre_c(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    f: &DMatrix<f64>,
    tf: f64,
    times: &[f64],
    route: DreRoute,
) -> Result<Vec<DMatrix<f64>>, RiccatiError> {
    let _ = (a, b, q, r, s, f, tf, times, route);
    Err(RiccatiError::NoConvergence {
        iterations: 0,
        reason: "not implemented yet".into(),
    })
}

/// K(t) at each of `times` for time-varying `A(t)`, `B(t)` given by `ab(t, A, B)`.
#[allow(clippy::too_many_arguments)]
pub fn dre_c_time_varying(
    ab: impl FnMut(f64, &mut DMatrix<f64>, &mut DMatrix<f64>),
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    f: &DMatrix<f64>,
    tf: f64,
    times: &[f64],
    rtol: f64,
) -> Result<Vec<DMatrix<f64>>, RiccatiError> {
    let _ = (ab, q, r, s, f, tf, times, rtol);
    Err(RiccatiError::NoConvergence {
        iterations: 0,
        reason: "not implemented yet".into(),
    })
}

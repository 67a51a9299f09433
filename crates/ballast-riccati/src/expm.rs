//! Matrix exponential and zero-order hold.
use crate::RiccatiError;
use nalgebra::DMatrix;

/// Matrix exponential for a fixed size.
pub struct Expm {
    out: DMatrix<f64>,
}

impl Expm {
    /// Workspace for n x n.
    pub fn new(n: usize) -> Expm {
        Expm {
            out: DMatrix::zeros(n, n),
        }
    }
    /// `exp(A)`.
    pub fn compute(&mut self, a: &DMatrix<f64>) -> Result<&DMatrix<f64>, RiccatiError> {
        let _ = a;
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })?;
        Ok(&self.out)
    }
}

/// Allocating `exp(A)`.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    Expm::new(a.nrows()).compute(a).cloned()
}

/// Zero-order-hold discretization for a fixed shape.
pub struct Zoh {
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
}

impl Zoh {
    /// Workspace for n states, m inputs.
    pub fn new(n: usize, m: usize) -> Zoh {
        Zoh {
            ad: DMatrix::zeros(n, n),
            bd: DMatrix::zeros(n, m),
        }
    }
    /// `(Ad, Bd) = (e^{A Ts}, ∫₀^Ts e^{A s} ds B)`.
    pub fn discretize(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        ts: f64,
    ) -> Result<(&DMatrix<f64>, &DMatrix<f64>), RiccatiError> {
        let _ = (a, b, ts);
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })?;
        Ok((&self.ad, &self.bd))
    }
}

/// Allocating zero-order-hold discretization.
pub fn zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    ts: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RiccatiError> {
    let mut z = Zoh::new(a.nrows(), b.ncols());
    let (ad, bd) = z.discretize(a, b, ts)?;
    Ok((ad.clone(), bd.clone()))
}

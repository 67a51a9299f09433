//! Discrete-time finite-horizon Riccati recursion (paper eqs. 32-33).
use crate::RiccatiError;
use nalgebra::DMatrix;

/// Preallocated backward sweep.
pub struct DiscreteRiccatiSweep {
    k: Vec<DMatrix<f64>>,
    l: Vec<DMatrix<f64>>,
}

impl DiscreteRiccatiSweep {
    /// Workspace for n states, m inputs, N steps.
    pub fn new(n: usize, m: usize, steps: usize) -> Self {
        DiscreteRiccatiSweep {
            k: (0..=steps).map(|_| DMatrix::zeros(n, n)).collect(),
            l: (0..steps).map(|_| DMatrix::zeros(m, n)).collect(),
        }
    }
    /// Sweep with per-step `(A_k, B_k)` written by `ab(k, A_k, B_k)`.
    pub fn sweep(
        &mut self,
        ab: impl FnMut(usize, &mut DMatrix<f64>, &mut DMatrix<f64>),
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        let _ = (ab, q, r, s, f);
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })
    }
    /// Sweep with constant `(A, B)`.
    pub fn sweep_constant(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        self.sweep(
            |_, ak, bk| {
                ak.copy_from(a);
                bk.copy_from(b);
            },
            q,
            r,
            s,
            f,
        )
    }
    /// `K_k`, k = 0..=N.
    pub fn k(&self, k: usize) -> &DMatrix<f64> {
        &self.k[k]
    }
    /// `L_k`, k = 0..N.
    pub fn l(&self, k: usize) -> &DMatrix<f64> {
        &self.l[k]
    }
}

/// Allocating discrete sweep: `(K_0..K_N, L_0..L_{N-1})`.
pub fn dre_d(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    f: &DMatrix<f64>,
    steps: usize,
) -> Result<(Vec<DMatrix<f64>>, Vec<DMatrix<f64>>), RiccatiError> {
    let mut sw = DiscreteRiccatiSweep::new(a.nrows(), b.ncols(), steps);
    sw.sweep_constant(a, b, q, r, s, f)?;
    Ok((sw.k, sw.l))
}

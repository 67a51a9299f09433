//! Lyapunov and Stein equations.
use crate::RiccatiError;
use nalgebra::DMatrix;

/// Result of a Lyapunov/Stein solve.
#[derive(Debug, Clone)]
pub struct LyapSolution {
    /// The solution `X`.
    pub x: DMatrix<f64>,
    /// Relative residual (README formula).
    pub rel_residual: f64,
}

/// Solver of `A X + X Aᵀ + Q = 0` for a fixed size.
pub struct Lyap {
    n: usize,
    sol: LyapSolution,
}

impl Lyap {
    /// Solver for n x n.
    pub fn new(n: usize) -> Lyap {
        Lyap {
            n,
            sol: LyapSolution {
                x: DMatrix::zeros(n, n),
                rel_residual: 0.0,
            },
        }
    }
    /// Solve `A X + X Aᵀ + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
    ) -> Result<&LyapSolution, RiccatiError> {
        let _ = (a, q, self.n);
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })
    }
}

/// Solver of `A X Aᵀ − X + Q = 0` for a fixed size.
pub struct Dlyap {
    n: usize,
    sol: LyapSolution,
}

impl Dlyap {
    /// Solver for n x n.
    pub fn new(n: usize) -> Dlyap {
        Dlyap {
            n,
            sol: LyapSolution {
                x: DMatrix::zeros(n, n),
                rel_residual: 0.0,
            },
        }
    }
    /// Solve `A X Aᵀ − X + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
    ) -> Result<&LyapSolution, RiccatiError> {
        let _ = (a, q, self.n);
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })
    }
}

/// Allocating `A X + X Aᵀ + Q = 0`.
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapSolution, RiccatiError> {
    Lyap::new(a.nrows()).solve(a, q).cloned()
}

/// Allocating `A X Aᵀ − X + Q = 0`.
pub fn dlyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapSolution, RiccatiError> {
    Dlyap::new(a.nrows()).solve(a, q).cloned()
}

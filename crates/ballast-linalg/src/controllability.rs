//! Controllability rank test of a pair `(A, B)` without allocation after setup.

use nalgebra::{DMatrix, DVector};

/// Controllability rank test of a pair (A, B) without allocation.
///
/// Builds an orthonormal basis of the controllable subspace span{B, AB, A²B, …} block by block
/// (the staircase idea): the first block is the columns of B, each next block is A applied to the
/// basis vectors added last, every candidate orthogonalized twice against the basis (classical
/// Gram–Schmidt with reorthogonalization). A candidate is accepted when its remaining norm exceeds
/// `tol · ‖B‖_F` (first block) or `tol · ‖A‖_F` (later blocks), `tol` = 1e-10 by default. The
/// pair is controllable when the basis reaches n vectors. Cost O(n³ + n² m).
#[derive(Clone, Debug)]
pub struct ControllabilityTest {
    n: usize,
    basis: DMatrix<f64>,
    v: DVector<f64>,
    /// Relative rank tolerance (default 1e-10).
    pub tol: f64,
}

impl ControllabilityTest {
    /// Workspace for n states.
    pub fn new(n: usize) -> Self {
        ControllabilityTest {
            n,
            basis: DMatrix::zeros(n, n),
            v: DVector::zeros(n),
            tol: 1e-10,
        }
    }

    /// Numerical dimension of the controllable subspace of (A, B), 0..=n.
    pub fn rank(&mut self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
        let n = self.n;
        if a.nrows() != n || a.ncols() != n || b.nrows() != n || n == 0 {
            return 0;
        }
        let anorm = a.norm();
        let bnorm = b.norm();
        if !(bnorm > 0.0) || !anorm.is_finite() || !bnorm.is_finite() {
            return 0;
        }
        let mut rank = 0;
        for j in 0..b.ncols() {
            self.v.copy_from(&b.column(j));
            if self.accept(rank, self.tol * bnorm) {
                rank += 1;
                if rank == n {
                    return n;
                }
            }
        }
        let mut start = 0;
        let thr = self.tol * anorm.max(f64::MIN_POSITIVE);
        while start < rank && rank < n {
            let end = rank;
            for i in start..end {
                self.v.gemv(1.0, a, &self.basis.column(i), 0.0);
                if self.accept(rank, thr) {
                    rank += 1;
                    if rank == n {
                        return n;
                    }
                }
            }
            start = end;
        }
        rank
    }

    /// Orthogonalize `v` against the first `rank` basis columns (twice); if its norm exceeds
    /// `thr`, store it normalized as column `rank` and return true.
    fn accept(&mut self, rank: usize, thr: f64) -> bool {
        for _ in 0..2 {
            for i in 0..rank {
                let c = self.basis.column(i).dot(&self.v);
                self.v.axpy(-c, &self.basis.column(i), 1.0);
            }
        }
        let nv = self.v.norm();
        if nv > thr && nv.is_finite() {
            self.v /= nv;
            self.basis.column_mut(rank).copy_from(&self.v);
            true
        } else {
            false
        }
    }
}

/// Whether `(A, B)` is controllable ([`ControllabilityTest`] at its default tolerance; allocates
/// the workspace). False for non-finite or inconsistent input.
pub fn is_controllable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
    let n = a.nrows();
    if !a.is_square() || b.nrows() != n {
        return false;
    }
    if n == 0 {
        return true;
    }
    ControllabilityTest::new(n).rank(a, b) == n
}

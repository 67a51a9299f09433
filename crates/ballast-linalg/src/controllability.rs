//! Controllability rank test of a pair `(A, B)` without allocation after setup.

use crate::product::fro_fast;
use nalgebra::DMatrix;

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
    /// orthonormal basis, column-major n x n (the first `rank` columns)
    basis: Vec<f64>,
    v: Vec<f64>,
    /// Relative rank tolerance (default 1e-10).
    pub tol: f64,
}

impl ControllabilityTest {
    /// Workspace for n states.
    pub fn new(n: usize) -> Self {
        ControllabilityTest {
            n,
            basis: vec![0.0; n * n],
            v: vec![0.0; n],
            tol: 1e-10,
        }
    }

    /// Numerical dimension of the controllable subspace of (A, B), 0..=n.
    pub fn rank(&mut self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
        let n = self.n;
        if a.nrows() != n || a.ncols() != n || b.nrows() != n || n == 0 {
            return 0;
        }
        let (a, bs) = (a.as_slice(), b.as_slice());
        let anorm = fro_fast(a);
        let bnorm = fro_fast(bs);
        if !(bnorm > 0.0) || !anorm.is_finite() || !bnorm.is_finite() {
            return 0;
        }
        let mut rank = 0;
        for j in 0..b.ncols() {
            self.v.copy_from_slice(&bs[j * n..j * n + n]);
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
                // v = A basis_i
                self.v.fill(0.0);
                let col = &self.basis[i * n..i * n + n];
                for (k, &c) in col.iter().enumerate() {
                    if c != 0.0 {
                        let ak = &a[k * n..k * n + n];
                        for (vi, &aik) in self.v.iter_mut().zip(ak) {
                            *vi += aik * c;
                        }
                    }
                }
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
        let n = self.n;
        for _ in 0..2 {
            for i in 0..rank {
                let q = &self.basis[i * n..i * n + n];
                let c: f64 = q.iter().zip(&self.v).map(|(x, y)| x * y).sum();
                for (vi, &qi) in self.v.iter_mut().zip(q) {
                    *vi -= c * qi;
                }
            }
        }
        let nv = fro_fast(&self.v);
        if nv > thr && nv.is_finite() {
            let inv = 1.0 / nv;
            for (d, &vi) in self.basis[rank * n..rank * n + n].iter_mut().zip(&self.v) {
                *d = vi * inv;
            }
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

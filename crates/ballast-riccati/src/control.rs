//! Controllability test by the orthogonal staircase reduction (Van Dooren 1981; Varga 1981).
use nalgebra::DMatrix;

/// Whether `(A, B)` is controllable.
///
/// Staircase algorithm: repeatedly split the state space into `range(B_k)` (rank by SVD with
/// tolerance `tol = 1e-10 · max(‖A‖_F, ‖B‖_F)`) and its orthogonal complement, and continue with
/// `(U₂ᵀ A_k U₂, U₂ᵀ A_k U₁)`; controllable iff the complement is exhausted before a rank-0
/// step. Returns false for non-finite or inconsistent input. Allocates (diagnostic use).
pub fn is_controllable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
    let n = a.nrows();
    if !a.is_square() || b.nrows() != n {
        return false;
    }
    if !(a.iter().all(|v| v.is_finite()) && b.iter().all(|v| v.is_finite())) {
        return false;
    }
    if n == 0 {
        return true;
    }
    let scale = a.norm().max(b.norm());
    if scale == 0.0 {
        return false;
    }
    let tol = 1e-10 * scale;
    let mut aa = a.clone();
    let mut bb = b.clone();
    loop {
        let k = aa.nrows();
        let cols = bb.ncols();
        let mut padded = DMatrix::zeros(k, k.max(cols));
        padded.columns_mut(0, cols).copy_from(&bb);
        let svd = padded.svd(true, false);
        let Some(u) = svd.u else { return false };
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
        let rank = order
            .iter()
            .filter(|&&i| svd.singular_values[i] > tol)
            .count();
        if rank == 0 {
            return false;
        }
        if rank >= k {
            return true;
        }
        let u1 = DMatrix::from_fn(k, rank, |i, j| u[(i, order[j])]);
        let u2 = DMatrix::from_fn(k, k - rank, |i, j| u[(i, order[rank + j])]);
        bb = u2.transpose() * &aa * &u1;
        aa = u2.transpose() * &aa * &u2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn staircase() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert!(is_controllable(
            &a,
            &DMatrix::from_row_slice(2, 1, &[0.0, 1.0])
        ));
        assert!(!is_controllable(
            &a,
            &DMatrix::from_row_slice(2, 1, &[1.0, 0.0])
        ));
        let d = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        assert!(!is_controllable(
            &d,
            &DMatrix::from_row_slice(2, 1, &[0.0, 1.0])
        ));
        assert!(is_controllable(
            &d,
            &DMatrix::from_row_slice(2, 1, &[1.0, 1.0])
        ));
    }
}

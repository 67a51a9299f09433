//! The matrix a Francis QR sweep works on, `H` (and `Z`), with its reflector updates: `H ← P H
//! P`, `Z ← Z P` for `P = I − τ w wᵀ`, `w = (1, q, r)` at rows/columns `k, k+1, k+2`. The
//! iteration (`qr.rs`) is written once over this trait; `Dyn` (any n, `qr.rs`) and `Fixed` (n
//! known at compile time, `small.rs`) implement it.

/// The matrix `H` (and `Z`) a QR iteration works on, with the reflector updates: n x n
/// column-major of any n with the delayed updates (`Dyn`), or of a fixed n (`Fixed`).
pub(super) trait Sweep {
    /// n
    fn n(&self) -> usize;
    /// `h(i, j)`
    fn get(&self, i: usize, j: usize) -> f64;
    /// `h(i, j) = v`
    fn set(&mut self, i: usize, j: usize, v: f64);
    /// Apply the reflector at position `k` of a sweep over the window `l..=nu` (`v = [x, y,
    /// z, q, r]`; two rows/columns when `last`) from both sides, and to Z.
    fn reflect(&mut self, k: usize, l: usize, nu: usize, last: bool, v: [f64; 5]);
    /// Position `k` of the sweep (window ending at `nu`) is done.
    fn done(&mut self, _k: usize, _nu: usize) {}
    /// The sweep (window ending at `nu`) is done.
    fn end(&mut self, _nu: usize) {}
}

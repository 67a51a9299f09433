//! Retry of a failed CARE/DARE solve on a diagonally rescaled problem (shared by both drivers).
//!
//! For the scaled state `D⁻¹x`, `D = diag(d)`, the data become `(D⁻¹AD, D⁻¹B, DQD, R, DS)` and
//! the solution `DXD` (CARE and DARE alike). `d` is tried first from the failed attempt's X
//! ([`solution_scaling`]: `DXD` gets a unit diagonal, which balances problems whose solution
//! entries span many orders of magnitude, CAREX 4.1), then from the data (`balance_scaling`:
//! a badly scaled state whose failed X is unusable). The scaled problem must pass every check of
//! a cold solve; its solution is mapped back and Newton-polished on the original data, and if
//! that polish fails its checks the mapped-back X is kept when its residual on the original data
//! is below the threshold (its closed loop is similar to the scaled one, whose eigenvalues
//! passed; recomputing them from a badly scaled matrix without eigenvalue balancing can fail).
//! Powers of two make the scaling exact. Allocates (a fallback path only).
use crate::RiccatiError;
use ballast_linalg::{scale_problem, solution_scaling, unscale_solution};
use nalgebra::DMatrix;

/// What the retry needs from a solver object.
pub(crate) trait Rescalable {
    /// Relative residual reported with the current solution.
    fn rel_residual_mut(&mut self) -> &mut f64;
    /// Current solution X.
    fn x_mut(&mut self) -> &mut DMatrix<f64>;
    /// `balance_scaling` of the loaded (folded) data.
    fn data_balance(&self) -> Option<Vec<f64>>;
    /// Validate and load data.
    fn load_data(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<(), RiccatiError>;
    /// Cold solve of the loaded data with the final checks.
    fn cold_and_checks(&mut self) -> Result<(), RiccatiError>;
    /// Residual (with gain and closed loop) of X on the loaded data.
    fn residual_only(&mut self);
    /// Newton refinement from X (residual evaluated); false on failure.
    fn newton_ok(&mut self) -> bool;
    /// The final checks of a cold solve (closed-loop stability, residual threshold).
    fn checks_ok(&mut self) -> bool;
    /// Bernoulli reflection of the unstable closed-loop modes, then Newton; false if not
    /// applicable (X unchanged then, or Newton failed).
    fn reflect_unstable_modes(&mut self) -> bool;
    /// Residual of X on the loaded data, Newton, final checks.
    fn polish_and_checks(&mut self) -> bool {
        self.residual_only();
        self.newton_ok() && self.checks_ok()
    }
    /// Residual of X on the loaded data; true if below the acceptance threshold.
    fn residual_acceptable(&mut self) -> bool;
    /// Iteration counter.
    fn iterations_mut(&mut self) -> &mut usize;
    /// Closed-loop stability measure reported with the solution.
    fn closed_loop_mut(&mut self) -> &mut f64;
}

/// Retry of a failed solve of `(a, b, q, r, s)` (loaded, X of the failed attempt in place); true
/// if a rescaled solve succeeded (solution in place), else the original data are reloaded.
pub(crate) fn retry_rescaled<T: Rescalable>(
    t: &mut T,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> bool {
    let candidates = [solution_scaling(t.x_mut()), t.data_balance()];
    for d in candidates.into_iter().flatten() {
        let (sa, sb, sq, ss) = scale_problem(&d, a, b, q, s);
        let iters = *t.iterations_mut();
        let ok = t.load_data(&sa, &sb, &sq, r, ss.as_ref()).is_ok() && t.cold_and_checks().is_ok();
        let xs = t.x_mut().clone();
        let iters = iters + *t.iterations_mut();
        let closed_loop = *t.closed_loop_mut();
        if t.load_data(a, b, q, r, s).is_err() {
            return false;
        }
        if !ok {
            continue;
        }
        *t.iterations_mut() = iters;
        unscale_solution(&d, &xs, t.x_mut());
        let x_mapped = t.x_mut().clone();
        if t.polish_and_checks() {
            return true;
        }
        t.x_mut().copy_from(&x_mapped);
        let accept = t.residual_acceptable();
        *t.closed_loop_mut() = closed_loop;
        if accept {
            return true;
        }
    }
    false
}

/// Last resort after a failed cold solve and rescaled retry: Newton from `X₀ = D`, the
/// stabilizing solution of the equation with `Q = 0` (the Bernoulli reflection of the unstable
/// modes of the closed loop at `X = 0`), or from `X₀ = 0` when that closed loop is stable — the
/// classical stabilizing start of Newton–Kleinman / Hewer. Close to the solution when Q is tiny
/// or when doubling broke down (CAREX 2.4 at ε = 1e-8). The result must pass the usual checks.
pub(crate) fn newton_from_reflected_zero<T: Rescalable>(t: &mut T) -> bool {
    t.x_mut().fill(0.0);
    t.residual_only();
    if !t.reflect_unstable_modes() {
        t.x_mut().fill(0.0);
        t.residual_only();
        if !t.newton_ok() {
            return false;
        }
    }
    t.checks_ok()
}

/// An accepted relative residual above this triggers [`improve_suspicious`]: a correct
/// double-precision solve of every reference case reaches ≤ 1e-12.
pub(crate) const SUSPICIOUS_RESIDUAL: f64 = 1e-12;

/// After an accepted cold solve (solution in place): if its residual is above
/// [`SUSPICIOUS_RESIDUAL`] — usually a badly scaled problem, e.g. a state scaled by 10^±7, where
/// a CARE was accepted at 4e-9 yet off by 1.5e-5 — re-solve the rescaled problem
/// ([`retry_rescaled`]) and keep that solution if it passes every check with a smaller
/// residual; otherwise the first solution is restored (it passed the checks). Allocates (a rare
/// path).
pub(crate) fn improve_suspicious<T: Rescalable>(
    t: &mut T,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) {
    let rel = *t.rel_residual_mut();
    if !(rel > SUSPICIOUS_RESIDUAL) {
        return;
    }
    let (x, iterations, closed_loop) =
        (t.x_mut().clone(), *t.iterations_mut(), *t.closed_loop_mut());
    if retry_rescaled(t, a, b, q, r, s) && *t.rel_residual_mut() < rel {
        return;
    }
    t.x_mut().copy_from(&x);
    t.residual_only();
    *t.iterations_mut() = iterations;
    *t.closed_loop_mut() = closed_loop;
    *t.rel_residual_mut() = rel; // as first reported (the DARE's may be the double-double one)
}

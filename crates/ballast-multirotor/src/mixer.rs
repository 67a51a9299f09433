//! Control allocation (the "mixer"): body wrench [F_B; τ_B] → squared rotor speeds ω², with the
//! rotor-speed bounds ω_min ≤ ω_i ≤ ω_max (paper eq. 43, ω_min ≥ 0).
//!
//! * Unconstrained: ω²_u = M_X⁻¹ w for n = 6 at full rank (LU inverse precomputed at construction),
//!   the SVD pseudo-inverse M_X⁺ w otherwise (least squares for n < 6, minimum norm for n > 6).
//! * [`AllocationStrategy::Clip`] (the paper's): ω² = clamp(ω²_u, ω_min², ω_max²) component-wise.
//!   A negative ω²_u (asked for when gravity is not compensated) is clipped to ω_min² and flagged.
//! * [`AllocationStrategy::BoundedLeastSquares`]: the ω² in the box [ω_min², ω_max²]ⁿ that minimises
//!   the weighted wrench error ½‖S (M_X ω² − w)‖² (+ ½ μ‖ω²‖² with a tiny μ only when M_X has rank
//!   < n, to make the minimiser unique), S = diag(force weights, torque weights). Solved exactly (to
//!   rounding) by a primal active-set method on the n × n normal matrix: a feasible start (the clipped
//!   solution), equality-constrained steps on the free rotors by an in-place Cholesky, blocking
//!   bounds added, the bound with the most negative multiplier released. It terminates with the KKT
//!   conditions met (finite cap of iterations, reported). Guarantee: its weighted error is never
//!   larger than clipping's (the clipped point is feasible for the same problem) and it equals the
//!   unconstrained solution whenever that is within the bounds. The default torque weights are
//!   large (torque is prioritized): when the torque alone is feasible, the remaining torque error is
//!   of order ‖force error‖ · (w_F / w_τ)² (measured in the tests).
//!
//! No heap allocation after [`Mixer::new`].

use crate::geometry::{allocation_matrix, conditioning, AllocationConditioning};
use crate::{MultirotorError, VehicleParams};
use ballast_linalg::{chol_solve, cholesky};
use nalgebra::{DMatrix, DVector, Vector6};

pub use crate::allocation::{AllocationReport, AllocationStrategy, AllocationWeights};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Bound {
    Free,
    Lower,
    Upper,
}

/// The allocator. Build once per vehicle; [`Mixer::allocate`] is allocation-free.
#[derive(Debug, Clone)]
pub struct Mixer {
    n: usize,
    m: DMatrix<f64>,
    pinv: DMatrix<f64>,
    cond: AllocationConditioning,
    /// Per-rotor bounds on ω², rad²/s².
    lo: DVector<f64>,
    hi: DVector<f64>,
    strategy: AllocationStrategy,
    weights: [f64; 6],
    /// Normal matrix H = (S M)ᵀ (S M) + μ I.
    h: DMatrix<f64>,
    mu: f64,
    max_iter: usize,
    // workspace
    c: DVector<f64>,
    z: DVector<f64>,
    rhs: DVector<f64>,
    /// The free block H_FF (nf × nf, column-major with leading dimension nf) and then its
    /// Cholesky factor.
    chol: Vec<f64>,
    status: Vec<Bound>,
    free: Vec<usize>,
    report: AllocationReport,
}

impl Mixer {
    /// Build the mixer of `params` (validated) with a strategy and default weights.
    pub fn new(
        params: &VehicleParams,
        strategy: AllocationStrategy,
    ) -> Result<Self, MultirotorError> {
        Self::with_weights(params, strategy, AllocationWeights::default())
    }

    /// Build with explicit wrench-error weights (all > 0).
    pub fn with_weights(
        params: &VehicleParams,
        strategy: AllocationStrategy,
        weights: AllocationWeights,
    ) -> Result<Self, MultirotorError> {
        params.validate()?;
        let n = params.rotor_count;
        let lo = vec![params.omega_min * params.omega_min; n];
        let hi = vec![params.omega_max * params.omega_max; n];
        Self::from_matrix(allocation_matrix(params), &lo, &hi, strategy, weights)
    }

    /// Build from any allocation matrix M_X (6 × n, column i the wrench of rotor i per unit ω²,
    /// e.g. [`crate::aerial`]'s rotor list) with per-rotor bounds on ω² (`omega_sq_min[i]`,
    /// `omega_sq_max[i]`, rad²/s², 0 ≤ min < max, finite).
    pub fn from_matrix(
        m: DMatrix<f64>,
        omega_sq_min: &[f64],
        omega_sq_max: &[f64],
        strategy: AllocationStrategy,
        weights: AllocationWeights,
    ) -> Result<Self, MultirotorError> {
        let wa = weights.as_array();
        const NAMES: [&str; 6] = [
            "weights.force[0]",
            "weights.force[1]",
            "weights.force[2]",
            "weights.torque[0]",
            "weights.torque[1]",
            "weights.torque[2]",
        ];
        for (j, &v) in wa.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) {
                return Err(MultirotorError::InvalidParam {
                    key: NAMES[j],
                    value: format!("{v}"),
                    reason: "allocation weights must be finite and > 0",
                });
            }
        }
        let n = m.ncols();
        if m.nrows() != 6 || n == 0 {
            return Err(MultirotorError::DimensionMismatch {
                what: "allocation matrix rows (6, with at least one column)",
                expected: 6,
                got: if n == 0 { 0 } else { m.nrows() },
            });
        }
        for (what, v) in [
            ("omega_sq_min", omega_sq_min),
            ("omega_sq_max", omega_sq_max),
        ] {
            if v.len() != n {
                return Err(MultirotorError::DimensionMismatch {
                    what,
                    expected: n,
                    got: v.len(),
                });
            }
        }
        for i in 0..n {
            let (l, h) = (omega_sq_min[i], omega_sq_max[i]);
            if !(l.is_finite() && h.is_finite() && 0.0 <= l && l < h) {
                return Err(MultirotorError::InvalidParam {
                    key: "omega_min/omega_max",
                    value: format!("rotor {}: [{l}, {h}] rad^2/s^2", i + 1),
                    reason: "need finite 0 <= omega_min < omega_max",
                });
            }
        }
        if let Some(index) = m.iter().position(|v| !v.is_finite()) {
            return Err(MultirotorError::NonFinite {
                what: "allocation matrix",
                index,
            });
        }
        let cond = conditioning(&m)?;
        let smax = cond.singular_values[0];
        let pinv = if n == 6 && cond.rank == 6 {
            m.clone()
                .lu()
                .try_inverse()
                .ok_or(MultirotorError::DegenerateGeometry {
                    reason: "LU is singular",
                })?
        } else {
            m.clone()
                .svd(true, true)
                .pseudo_inverse(1e-12 * smax)
                .map_err(|_| MultirotorError::DegenerateGeometry {
                    reason: "SVD failed",
                })?
        };
        let mut sm = m.clone();
        for r in 0..6 {
            for c in 0..n {
                sm[(r, c)] *= wa[r];
            }
        }
        let mut h = sm.transpose() * &sm;
        let mu = if cond.rank < n {
            1e-12 * h.trace() / n as f64
        } else {
            0.0
        };
        for i in 0..n {
            h[(i, i)] += mu;
        }
        Ok(Mixer {
            n,
            m,
            pinv,
            cond,
            lo: DVector::from_column_slice(omega_sq_min),
            hi: DVector::from_column_slice(omega_sq_max),
            strategy,
            weights: wa,
            h,
            mu,
            max_iter: 10 * n + 20,
            c: DVector::zeros(n),
            z: DVector::zeros(n),
            rhs: DVector::zeros(n),
            chol: vec![0.0; n * n],
            status: vec![Bound::Free; n],
            free: Vec::with_capacity(n),
            report: AllocationReport::new(n),
        })
    }

    /// Number of rotors n.
    pub fn rotor_count(&self) -> usize {
        self.n
    }

    /// The allocation matrix M_X (6 × n).
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.m
    }

    /// The precomputed inverse (n = 6, full rank) or pseudo-inverse (n × 6).
    pub fn inverse(&self) -> &DMatrix<f64> {
        &self.pinv
    }

    /// Singular values, rank and condition number of M_X.
    pub fn conditioning(&self) -> &AllocationConditioning {
        &self.cond
    }

    /// Bounds on ω², rad²/s²: (ω_min², ω_max²); with per-rotor bands
    /// ([`Mixer::from_matrix`]) the smallest lower and the largest upper bound.
    pub fn omega_sq_bounds(&self) -> (f64, f64) {
        (self.lo.min(), self.hi.max())
    }

    /// Bounds on ω² of rotor `i` (0-based), rad²/s²; `None` past the last rotor.
    pub fn rotor_omega_sq_bounds(&self, i: usize) -> Option<(f64, f64)> {
        (i < self.n).then(|| (self.lo[i], self.hi[i]))
    }

    /// Regularization μ added to the normal matrix (0 at full column rank).
    pub fn regularization(&self) -> f64 {
        self.mu
    }

    /// Current default strategy.
    pub fn strategy(&self) -> AllocationStrategy {
        self.strategy
    }

    /// Change the default strategy.
    pub fn set_strategy(&mut self, s: AllocationStrategy) {
        self.strategy = s;
    }

    /// Weighted error norm ‖S e‖ used by the bounded least squares.
    pub fn weighted_norm(&self, e: &Vector6<f64>) -> f64 {
        (0..6)
            .map(|j| (self.weights[j] * e[j]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The objective ½‖S (M y − w)‖² + ½ μ ‖y‖² of the bounded least squares at `y` = ω².
    pub fn objective(&self, y: &[f64], w: &Vector6<f64>) -> f64 {
        let mut e = -w;
        for (i, &yi) in y.iter().enumerate() {
            for r in 0..6 {
                e[r] += self.m[(r, i)] * yi;
            }
        }
        let reg: f64 = y.iter().map(|v| v * v).sum::<f64>() * self.mu;
        0.5 * (self.weighted_norm(&e).powi(2) + reg)
    }

    /// The last report.
    pub fn report(&self) -> &AllocationReport {
        &self.report
    }

    /// Allocate `wrench` = [F_B; τ_B] with the default strategy.
    pub fn allocate(
        &mut self,
        wrench: &Vector6<f64>,
    ) -> Result<&AllocationReport, MultirotorError> {
        self.allocate_with(self.strategy, wrench)
    }

    /// Allocate with an explicit strategy.
    pub fn allocate_with(
        &mut self,
        strategy: AllocationStrategy,
        wrench: &Vector6<f64>,
    ) -> Result<&AllocationReport, MultirotorError> {
        if let Some(index) = wrench.iter().position(|v| !v.is_finite()) {
            return Err(MultirotorError::NonFinite {
                what: "wrench",
                index,
            });
        }
        let n = self.n;
        let rep = &mut self.report;
        rep.strategy = strategy;
        rep.requested = *wrench;
        // Unconstrained solution.
        for i in 0..n {
            let mut s = 0.0;
            for r in 0..6 {
                s += self.pinv[(i, r)] * wrench[r];
            }
            rep.omega_sq_unconstrained[i] = s;
        }
        for i in 0..n {
            let (lo, hi) = (self.lo[i], self.hi[i]);
            let u = rep.omega_sq_unconstrained[i];
            rep.negative_omega_sq[i] = u < 0.0;
            let (y, st) = if u <= lo {
                (lo, Bound::Lower)
            } else if u >= hi {
                (hi, Bound::Upper)
            } else {
                (u, Bound::Free)
            };
            rep.omega_sq[i] = y;
            self.status[i] = st;
        }
        rep.iterations = 0;
        rep.converged = true;
        // Within the bounds at full column rank the unconstrained solution is the exact optimum of
        // the bounded problem (zero error): take it as is, from the precomputed inverse.
        let all_free = self.status.iter().all(|s| *s == Bound::Free);
        if strategy == AllocationStrategy::BoundedLeastSquares && !(all_free && self.mu == 0.0) {
            self.solve_bls();
        }
        let rep = &mut self.report;
        rep.saturated_count = 0;
        rep.negative_count = 0;
        for i in 0..n {
            rep.at_lower[i] = self.status[i] == Bound::Lower;
            rep.at_upper[i] = self.status[i] == Bound::Upper;
            rep.saturated_count += usize::from(rep.at_lower[i] || rep.at_upper[i]);
            rep.negative_count += usize::from(rep.negative_omega_sq[i]);
            rep.omega[i] = rep.omega_sq[i].max(0.0).sqrt();
        }
        let mut a = Vector6::zeros();
        for i in 0..n {
            for r in 0..6 {
                a[r] += self.m[(r, i)] * rep.omega_sq[i];
            }
        }
        rep.achieved = a;
        rep.unallocated = wrench - a;
        Ok(&self.report)
    }

    /// Primal active-set method for min ½ yᵀ H y − cᵀ y on lo ≤ y ≤ hi, started at the clipped
    /// point held in `report.omega_sq` with the clipped rotors fixed.
    fn solve_bls(&mut self) {
        let n = self.n;
        // c = (S M)ᵀ S w = Mᵀ S² w.
        for i in 0..n {
            let mut s = 0.0;
            for r in 0..6 {
                s += self.m[(r, i)] * self.weights[r] * self.weights[r] * self.report.requested[r];
            }
            self.c[i] = s;
        }
        let hmax = self.h.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let cmax = self.c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-13 * (hmax * self.hi.max() + cmax);
        let y = &mut self.report.omega_sq;
        let mut converged = false;
        let mut it = 0;
        while it < self.max_iter {
            it += 1;
            self.free.clear();
            for i in 0..n {
                if self.status[i] == Bound::Free {
                    self.free.push(i);
                }
            }
            let nf = self.free.len();
            // Equality-constrained minimiser over the free rotors: H_FF z_F = c_F − H_FB y_B.
            for (a, &i) in self.free.iter().enumerate() {
                let mut r = self.c[i];
                for j in 0..n {
                    if self.status[j] != Bound::Free {
                        r -= self.h[(i, j)] * y[j];
                    }
                }
                self.rhs[a] = r;
                for (b, &j) in self.free.iter().enumerate() {
                    self.chol[a + b * nf] = self.h[(i, j)];
                }
            }
            let hff = &mut self.chol[..nf * nf];
            if nf > 0 && !cholesky(nf, hff, 0.0) {
                break; // not positive definite: keep the feasible iterate, report non-convergence
            }
            chol_solve(nf, hff, &mut self.rhs.as_mut_slice()[..nf], 1);
            let mut alpha = 1.0;
            let mut block: Option<(usize, Bound)> = None;
            for (a, &i) in self.free.iter().enumerate() {
                let zi = self.rhs[a];
                self.z[i] = zi;
                let d = zi - y[i];
                let (lo, hi) = (self.lo[i], self.hi[i]);
                if zi < lo && d < 0.0 {
                    let t = (lo - y[i]) / d;
                    if t < alpha {
                        alpha = t.max(0.0);
                        block = Some((i, Bound::Lower));
                    }
                } else if zi > hi && d > 0.0 {
                    let t = (hi - y[i]) / d;
                    if t < alpha {
                        alpha = t.max(0.0);
                        block = Some((i, Bound::Upper));
                    }
                }
            }
            match block {
                Some((b, bound)) => {
                    for &i in &self.free {
                        y[i] += alpha * (self.z[i] - y[i]);
                        y[i] = y[i].clamp(self.lo[i], self.hi[i]);
                    }
                    y[b] = if bound == Bound::Lower {
                        self.lo[b]
                    } else {
                        self.hi[b]
                    };
                    self.status[b] = bound;
                }
                None => {
                    for &i in &self.free {
                        y[i] = self.z[i];
                    }
                    // Multipliers of the fixed bounds: gradient g = H y − c.
                    let mut worst = -tol;
                    let mut release = None;
                    for i in 0..n {
                        if self.status[i] == Bound::Free {
                            continue;
                        }
                        let mut g = -self.c[i];
                        for j in 0..n {
                            g += self.h[(i, j)] * y[j];
                        }
                        let lambda = if self.status[i] == Bound::Lower {
                            g
                        } else {
                            -g
                        };
                        if lambda < worst {
                            worst = lambda;
                            release = Some(i);
                        }
                    }
                    match release {
                        Some(i) => self.status[i] = Bound::Free,
                        None => {
                            converged = true;
                            break;
                        }
                    }
                }
            }
        }
        self.report.iterations = it;
        self.report.converged = converged;
    }
}

//! The allocation problem's options and result: the strategy ([`AllocationStrategy::Clip`],
//! the paper's eq. 43, or [`AllocationStrategy::BoundedLeastSquares`]), the weights S of the
//! wrench error ½‖S (M_X ω² − w)‖² (force and torque rows), and the [`AllocationReport`] of one
//! allocation (ω², ω in rad/s, rotors at a bound, negative ω² asked for, achieved and
//! unallocated wrench [F_B; τ_B] in N and N m). The allocator itself is [`crate::Mixer`].

use nalgebra::{DVector, Vector6};

/// How rotor-speed saturation is handled (`serde` feature: named as in `crate::names`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AllocationStrategy {
    /// Component-wise clipping of the unconstrained solution (paper eq. 43).
    #[default]
    Clip,
    /// Box-constrained weighted least squares on ω² (torque prioritized by its weights).
    BoundedLeastSquares,
}

/// Weights S of the wrench error for [`AllocationStrategy::BoundedLeastSquares`]:
/// cost = Σ_j (S_j e_j)², e = M_X ω² − w.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllocationWeights {
    /// Weights on the force error (fx, fy, fz), 1/N (default 1).
    pub force: [f64; 3],
    /// Weights on the torque error (τx, τy, τz), 1/(N m) (default 1e4: torque first).
    pub torque: [f64; 3],
}

impl Default for AllocationWeights {
    fn default() -> Self {
        AllocationWeights {
            force: [1.0; 3],
            torque: [1e4; 3],
        }
    }
}

impl AllocationWeights {
    /// The diagonal of S: force weights, then torque weights.
    pub(crate) fn as_array(&self) -> [f64; 6] {
        let (f, t) = (self.force, self.torque);
        [f[0], f[1], f[2], t[0], t[1], t[2]]
    }
}

/// Result of one allocation, overwritten in place by each call.
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationReport {
    /// Strategy used.
    pub strategy: AllocationStrategy,
    /// Requested body wrench w = [F_B; τ_B] (N, N m).
    pub requested: Vector6<f64>,
    /// Wrench produced by the commanded (saturated) ω²: M_X ω².
    pub achieved: Vector6<f64>,
    /// Unallocated wrench: requested − achieved.
    pub unallocated: Vector6<f64>,
    /// Unconstrained solution M_X⁻¹ w (or M_X⁺ w), rad²/s² (may be negative).
    pub omega_sq_unconstrained: DVector<f64>,
    /// Commanded ω² after saturation, rad²/s², always in [ω_min², ω_max²].
    pub omega_sq: DVector<f64>,
    /// Commanded ω = √ω², rad/s (never NaN).
    pub omega: DVector<f64>,
    /// Rotor at its lower bound ω_min because of saturation.
    pub at_lower: Vec<bool>,
    /// Rotor at its upper bound ω_max because of saturation.
    pub at_upper: Vec<bool>,
    /// The unconstrained ω² of this rotor was negative (clipped to ω_min²).
    pub negative_omega_sq: Vec<bool>,
    /// Number of saturated rotors (lower or upper).
    pub saturated_count: usize,
    /// Number of rotors with negative unconstrained ω².
    pub negative_count: usize,
    /// Active-set iterations (0 for Clip and when the unconstrained solution is within bounds).
    pub iterations: usize,
    /// False only if the active-set method hit its iteration cap (result still within bounds).
    pub converged: bool,
}

impl AllocationReport {
    /// An empty report for `n` rotors.
    pub(crate) fn new(n: usize) -> Self {
        AllocationReport {
            strategy: AllocationStrategy::Clip,
            requested: Vector6::zeros(),
            achieved: Vector6::zeros(),
            unallocated: Vector6::zeros(),
            omega_sq_unconstrained: DVector::zeros(n),
            omega_sq: DVector::zeros(n),
            omega: DVector::zeros(n),
            at_lower: vec![false; n],
            at_upper: vec![false; n],
            negative_omega_sq: vec![false; n],
            saturated_count: 0,
            negative_count: 0,
            iterations: 0,
            converged: true,
        }
    }

    /// True if any rotor saturated.
    pub fn saturated(&self) -> bool {
        self.saturated_count > 0
    }

    /// Indices (0-based) of the saturated rotors.
    pub fn saturated_rotors(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.omega.len()).filter(|&i| self.at_lower[i] || self.at_upper[i])
    }

    /// Indices (0-based) of the rotors whose unconstrained ω² was negative.
    pub fn negative_rotors(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.omega.len()).filter(|&i| self.negative_omega_sq[i])
    }
}

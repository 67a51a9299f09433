//! The error type of the crate.

/// Why a solve failed. `Display` is `"<Variant>: <message>"`.
#[derive(Debug, Clone, PartialEq, thiserror::Error, strum::IntoStaticStr)]
#[non_exhaustive]
pub enum RiccatiError {
    /// No stabilizing solution exists (unstabilizable/undetectable mode on the boundary, Hamiltonian
    /// eigenvalues on the imaginary axis, symplectic ones on the unit circle), or the computed
    /// solution does not stabilize the closed loop.
    #[error("NoStabilizingSolution: {reason}")]
    NoStabilizingSolution {
        /// What was detected.
        reason: String,
    },
    /// `R` is not symmetric positive definite (CARE) / semidefinite (DARE), or `BᵀXB + R` is
    /// singular at the solution.
    #[error("InvalidR: {reason}")]
    InvalidR {
        /// What is wrong with `R`.
        reason: String,
    },
    /// An input matrix violates a requirement (e.g. `Q` not symmetric, a negative time).
    #[error("InvalidInput: matrix {matrix}: {reason}")]
    InvalidInput {
        /// Name of the offending input (`"Q"`, `"R"`, `"tf"`, ...).
        matrix: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// An input matrix has a NaN or infinite entry.
    #[error("NonFinite: matrix {matrix} has a non-finite entry")]
    NonFinite {
        /// Name of the offending input.
        matrix: &'static str,
    },
    /// An input has the wrong shape.
    #[error("DimensionMismatch: matrix {matrix} is {}x{}, expected {}x{}", got.0, got.1, expected.0, expected.1)]
    DimensionMismatch {
        /// Name of the offending input.
        matrix: &'static str,
        /// Expected (rows, columns).
        expected: (usize, usize),
        /// Actual (rows, columns).
        got: (usize, usize),
    },
    /// A Lyapunov/Stein (or Sylvester) operator is singular: `λi + λj = 0` (continuous) or
    /// `λi λj = 1` (discrete) for eigenvalues of `A`, within a relative tolerance.
    #[error("SingularOperator: {operator}: {reason}")]
    SingularOperator {
        /// Which operator (`"lyapunov"`, `"stein"`, `"cayley"`, `"doubling"`, ...).
        operator: &'static str,
        /// Details.
        reason: String,
    },
    /// An iteration did not converge within its cap.
    #[error("NoConvergence: after {iterations} iterations: {reason}")]
    NoConvergence {
        /// Iterations performed.
        iterations: usize,
        /// Details.
        reason: String,
    },
    /// The final relative residual is above the documented acceptance threshold.
    #[error("ResidualTooLarge: relative residual {rel_residual:e} above threshold {threshold:e}")]
    ResidualTooLarge {
        /// Achieved relative residual.
        rel_residual: f64,
        /// Acceptance threshold.
        threshold: f64,
    },
}

impl RiccatiError {
    /// Category string of the reference data (`error_category`).
    ///
    /// `NoConvergence` and `ResidualTooLarge` map to `no_stabilizing_solution`: with valid,
    /// finite input both happen when the stable invariant subspace is (numerically) not separated
    /// from the unstable one, i.e. no (computable) stabilizing solution exists.
    pub fn category(&self) -> &'static str {
        match self {
            RiccatiError::NoStabilizingSolution { .. } => "no_stabilizing_solution",
            RiccatiError::InvalidR { .. } => "invalid_R",
            RiccatiError::InvalidInput { .. } => "invalid_input",
            RiccatiError::NonFinite { .. } => "non_finite",
            RiccatiError::DimensionMismatch { .. } => "dimension_mismatch",
            RiccatiError::SingularOperator { .. } => "singular_operator",
            RiccatiError::NoConvergence { .. } => "no_stabilizing_solution",
            RiccatiError::ResidualTooLarge { .. } => "no_stabilizing_solution",
        }
    }

    /// The variant's name, e.g. `"InvalidR"`.
    pub fn variant_name(&self) -> &'static str {
        self.into()
    }
}

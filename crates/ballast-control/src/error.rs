//! The crate's error type.

use ballast_dynamics::DynamicsError;
use ballast_riccati::RiccatiError;

/// Everything that can go wrong while building or running a controller or a plant.
///
/// Errors raised during a control step carry the time `t` (s) and the state `x` at which they
/// happened (a copy: building the error allocates, the successful path does not). Plants do not
/// know the time; their errors carry `t = NaN` until a controller fills it in.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// A vector or matrix has the wrong shape.
    #[error("DimensionMismatch: {what}: expected {expected:?}, got {got:?}")]
    DimensionMismatch {
        /// What has the wrong shape (e.g. "x", "Q", "x_des").
        what: &'static str,
        /// Expected (rows, cols); vectors are (len, 1).
        expected: (usize, usize),
        /// Shape received.
        got: (usize, usize),
    },
    /// A configuration field is invalid (not symmetric, not definite, inconsistent horizon, ...).
    #[error("InvalidConfig: {field}: {reason}")]
    InvalidConfig {
        /// The offending field.
        field: &'static str,
        /// Why it is refused.
        reason: String,
    },
    /// The SDC pair (A(x), B(x)) failed the controllability rank test (Assumption 1 / 4).
    #[error("Uncontrollable: (A(x), B(x)) has controllable rank {rank} < {n} at t = {t} s, x = {state:?}")]
    Uncontrollable {
        /// Time of the step, s.
        t: f64,
        /// State at which the test failed.
        state: Vec<f64>,
        /// Numerical rank of the controllability subspace found.
        rank: usize,
        /// State dimension.
        n: usize,
    },
    /// A Riccati solve (CARE, DARE, DRE, ZOH) failed.
    #[error("Riccati: {source} (t = {t} s, x = {state:?})")]
    Riccati {
        /// Time of the step, s (NaN at construction).
        t: f64,
        /// State at the failure (the design point at construction).
        state: Vec<f64>,
        /// The underlying solver error.
        #[source]
        source: RiccatiError,
    },
    /// A rigid-body dynamics call of a plant failed.
    #[error("Dynamics: {source} (t = {t} s, x = {state:?})")]
    Dynamics {
        /// Time of the step, s (NaN when raised by a plant outside a controller).
        t: f64,
        /// State passed to the plant.
        state: Vec<f64>,
        /// The underlying dynamics error.
        #[source]
        source: DynamicsError,
    },
    /// A state, an SDC matrix or a computed input is not finite.
    #[error("NonFinite: {what} is not finite at t = {t} s, x = {state:?}")]
    NonFinite {
        /// What is not finite ("x", "A(x)", "u", ...).
        what: &'static str,
        /// Time of the step, s.
        t: f64,
        /// State at the failure.
        state: Vec<f64>,
    },
    /// The controller needs the mechanical terms M(q), h(q, q̇) and the plant has none.
    #[error("NotMechanical: controller {controller} needs M(q) and the bias h(q, qd), plant does not provide them")]
    NotMechanical {
        /// Controller name.
        controller: &'static str,
    },
}

impl ControlError {
    /// The variant name, e.g. `"Uncontrollable"`.
    pub fn variant_name(&self) -> &'static str {
        match self {
            ControlError::DimensionMismatch { .. } => "DimensionMismatch",
            ControlError::InvalidConfig { .. } => "InvalidConfig",
            ControlError::Uncontrollable { .. } => "Uncontrollable",
            ControlError::Riccati { .. } => "Riccati",
            ControlError::Dynamics { .. } => "Dynamics",
            ControlError::NonFinite { .. } => "NonFinite",
            ControlError::NotMechanical { .. } => "NotMechanical",
        }
    }

    /// The state carried by the error, if any.
    pub fn state(&self) -> Option<&[f64]> {
        match self {
            ControlError::Uncontrollable { state, .. }
            | ControlError::Riccati { state, .. }
            | ControlError::Dynamics { state, .. }
            | ControlError::NonFinite { state, .. } => Some(state),
            _ => None,
        }
    }

    /// The time carried by the error, if any (NaN when unknown).
    pub fn time(&self) -> Option<f64> {
        match self {
            ControlError::Uncontrollable { t, .. }
            | ControlError::Riccati { t, .. }
            | ControlError::Dynamics { t, .. }
            | ControlError::NonFinite { t, .. } => Some(*t),
            _ => None,
        }
    }

    /// Fill in the time of an error raised by a plant (which does not know it).
    pub fn at_time(mut self, time: f64) -> Self {
        match &mut self {
            ControlError::Uncontrollable { t, .. }
            | ControlError::Riccati { t, .. }
            | ControlError::Dynamics { t, .. }
            | ControlError::NonFinite { t, .. }
                if t.is_nan() =>
            {
                *t = time;
            }
            _ => {}
        }
        self
    }
}

pub(crate) fn dim(
    what: &'static str,
    expected: (usize, usize),
    got: (usize, usize),
) -> ControlError {
    ControlError::DimensionMismatch {
        what,
        expected,
        got,
    }
}

pub(crate) fn invalid(field: &'static str, reason: impl Into<String>) -> ControlError {
    ControlError::InvalidConfig {
        field,
        reason: reason.into(),
    }
}

//! The crate's error type.

use ballast_dynamics::DynamicsError;
use ballast_riccati::RiccatiError;

/// Everything that can go wrong while building or running a controller or a plant.
///
/// Errors raised during a control step carry the time `t` (s) and the state `x` at which they
/// happened (a copy: building the error allocates, the successful path does not). The time is
/// attached by the layer that knows it: a plant (which does not know the time) and a controller's
/// construction raise `t: None`, and the control step adds its time with
/// [`ControlError::with_time`]. `Display` shows `t = … s` only when the time is known.
#[non_exhaustive]
#[derive(Debug, thiserror::Error, strum::IntoStaticStr)]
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
    #[error("Uncontrollable: (A(x), B(x)) has controllable rank {rank} < {n}{}, x = {state:?}", Time(*t, " at t = ", " s"))]
    Uncontrollable {
        /// Time of the step, s (`None` at construction).
        t: Option<f64>,
        /// State at which the test failed.
        state: Vec<f64>,
        /// Numerical rank of the controllability subspace found.
        rank: usize,
        /// State dimension.
        n: usize,
    },
    /// A Riccati solve (CARE, DARE, DRE, ZOH) failed.
    #[error("Riccati: {source} ({}x = {state:?})", Time(*t, "t = ", " s, "))]
    Riccati {
        /// Time of the step, s (`None` at construction).
        t: Option<f64>,
        /// State at the failure (the design point at construction).
        state: Vec<f64>,
        /// The underlying solver error.
        #[source]
        source: RiccatiError,
    },
    /// A rigid-body dynamics call of a plant failed.
    #[error("Dynamics: {source} ({}x = {state:?})", Time(*t, "t = ", " s, "))]
    Dynamics {
        /// Time of the step, s (`None` when raised by a plant outside a controller step).
        t: Option<f64>,
        /// State passed to the plant.
        state: Vec<f64>,
        /// The underlying dynamics error.
        #[source]
        source: DynamicsError,
    },
    /// A state, an SDC matrix or a computed input is not finite.
    #[error("NonFinite: {what} is not finite{}, x = {state:?}", Time(*t, " at t = ", " s"))]
    NonFinite {
        /// What is not finite ("x", "A(x)", "u", ...).
        what: &'static str,
        /// Time of the step, s (`None` when raised by a plant outside a controller step).
        t: Option<f64>,
        /// State at the failure.
        state: Vec<f64>,
    },
    /// The controller needs the mechanical terms M(q), h(q, q̇) and the plant has none.
    #[error("NotMechanical: controller {controller} needs M(q) and the bias h(q, qd), plant does not provide them")]
    NotMechanical {
        /// Controller name.
        controller: &'static str,
    },
    /// A plant's own model failed (a lower crate's error, kept with its type: e.g. a
    /// `ballast_multirotor::MultirotorError` of the mixer; downcast the source to inspect it).
    #[error("Plant: {0}")]
    Plant(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// `{before}{t}{after}` when the time `t` is known, nothing otherwise.
struct Time(Option<f64>, &'static str, &'static str);

impl std::fmt::Display for Time {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(t) => write!(f, "{}{t}{}", self.1, self.2),
            None => Ok(()),
        }
    }
}

impl ControlError {
    /// The variant name, e.g. `"Uncontrollable"`.
    pub fn variant_name(&self) -> &'static str {
        self.into()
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

    /// The time carried by the error, if known.
    pub fn time(&self) -> Option<f64> {
        match self {
            ControlError::Uncontrollable { t, .. }
            | ControlError::Riccati { t, .. }
            | ControlError::Dynamics { t, .. }
            | ControlError::NonFinite { t, .. } => *t,
            _ => None,
        }
    }

    /// Attach the time of the control step to an error raised without one (by a plant, which
    /// does not know the time); a time already attached is kept.
    pub fn with_time(mut self, time: f64) -> Self {
        match &mut self {
            ControlError::Uncontrollable { t, .. }
            | ControlError::Riccati { t, .. }
            | ControlError::Dynamics { t, .. }
            | ControlError::NonFinite { t, .. }
                if t.is_none() =>
            {
                *t = Some(time);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variant_name_is_the_first_word_of_display() {
        let errors = [
            dim("x", (2, 1), (3, 1)),
            invalid("Q", "not symmetric"),
            ControlError::NonFinite {
                what: "u",
                t: Some(0.5),
                state: vec![1.0],
            },
            ControlError::NotMechanical { controller: "pd" },
            ControlError::Plant("mixer failed".into()),
        ];
        let names = [
            "DimensionMismatch",
            "InvalidConfig",
            "NonFinite",
            "NotMechanical",
            "Plant",
        ];
        for (e, name) in errors.iter().zip(names) {
            assert_eq!(e.variant_name(), name);
            assert!(e.to_string().starts_with(&format!("{name}: ")), "{e}");
        }
    }

    #[test]
    fn the_time_is_shown_once_known_and_kept() {
        let plant = ControlError::NonFinite {
            what: "x",
            t: None,
            state: vec![0.0, 1.0],
        };
        assert_eq!(plant.time(), None);
        assert_eq!(
            plant.to_string(),
            "NonFinite: x is not finite, x = [0.0, 1.0]"
        );
        let step = plant.with_time(0.25);
        assert_eq!(step.time(), Some(0.25));
        assert_eq!(
            step.to_string(),
            "NonFinite: x is not finite at t = 0.25 s, x = [0.0, 1.0]"
        );
        // a second, outer layer does not overwrite the time of the step
        assert_eq!(step.with_time(9.0).time(), Some(0.25));
        let r = ControlError::Riccati {
            t: Some(1.5),
            state: vec![2.0],
            source: ballast_riccati::RiccatiError::NonFinite { matrix: "Q" },
        };
        assert_eq!(
            r.to_string(),
            "Riccati: NonFinite: matrix Q has a non-finite entry (t = 1.5 s, x = [2.0])"
        );
    }
}

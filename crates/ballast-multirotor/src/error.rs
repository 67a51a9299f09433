//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in `ballast-multirotor`. Each variant names the key, matrix or
/// state at fault.
#[derive(Debug, Clone, PartialEq, Error, strum::IntoStaticStr)]
#[non_exhaustive]
pub enum MultirotorError {
    /// A vehicle parameter is out of its valid range (`key` is the TOML key).
    #[error("InvalidParam: `{key}` = {value}: {reason}")]
    InvalidParam {
        /// TOML key of the parameter.
        key: &'static str,
        /// Offending value (as text).
        value: String,
        /// What is expected.
        reason: &'static str,
    },
    /// A vector or matrix argument has the wrong size.
    #[error("DimensionMismatch: `{what}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Argument name.
        what: &'static str,
        /// Expected length / rows.
        expected: usize,
        /// Actual length / rows.
        got: usize,
    },
    /// A NaN or infinity in an argument.
    #[error("NonFinite: `{what}` has a non-finite entry at index {index}")]
    NonFinite {
        /// Argument name.
        what: &'static str,
        /// First bad index.
        index: usize,
    },
    /// The ZYX Euler-rate map is singular (|cos θ| too small): gimbal lock.
    #[error("SingularEulerMap: pitch theta = {theta} rad is at gimbal lock (|cos theta| < 1e-9)")]
    SingularEulerMap {
        /// Pitch angle, rad.
        theta: f64,
    },
    /// A rotor entry of a multibody vehicle (a `[[rotor]]` of its file) is invalid (`index`
    /// 1-based; 0: the rotor list as a whole).
    #[error("InvalidRotor: rotor {index}: `{key}`: {reason}")]
    InvalidRotor {
        /// Rotor number, 1-based (0 for the rotor list as a whole).
        index: usize,
        /// Key at fault.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The rotor geometry gives an allocation matrix without any rank (all-zero) or non-finite.
    #[error("DegenerateGeometry: allocation matrix {reason}")]
    DegenerateGeometry {
        /// What is wrong.
        reason: &'static str,
    },
}

impl MultirotorError {
    /// The variant's name, e.g. `"InvalidParam"`.
    pub fn variant_name(&self) -> &'static str {
        self.into()
    }
}

//! Rust errors → Python exceptions.
//!
//! The classes live in `ballast/errors.py` (so that `InvalidInput` can derive from both
//! `BallastError` and `ValueError`); they are looked up once and cached. Every exception carries
//! `.variant` (the Rust variant name) and, as its message, the error's `Display` line, which is
//! what the `ballast` command prints after `error: `.
//!
//! | Rust enum | class | input variants (also `InvalidInput`) | no stabilizing solution |
//! |---|---|---|---|
//! | `DynamicsError` | `DynamicsError` | `DimensionMismatch`, `NonFiniteInput`, `InvalidOption` | |
//! | `RiccatiError` | `RiccatiError` | `DimensionMismatch`, `NonFinite`, `InvalidInput`, `InvalidR` | `NoStabilizingSolution`, `NoConvergence`, `ResidualTooLarge` |
//! | `ControlError` | `ControlError` | `DimensionMismatch`, `InvalidConfig` | a `Riccati` source that is |
//! | `MultirotorError` | `MultirotorError` | `DimensionMismatch`, `NonFinite`, `InvalidParam` | |
//! | `SimError` | `SimError` (`Scenario` → `ScenarioError`) | `InvalidSettings` | |
use ballast_control::ControlError;
use ballast_dynamics::DynamicsError;
use ballast_multirotor::MultirotorError;
use ballast_riccati::RiccatiError;
use ballast_sim::SimError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

/// The Python classes, in the order of [`Class`].
const NAMES: [&str; 15] = [
    "BallastError",
    "InvalidInput",
    "DynamicsError",
    "DynamicsInvalidInput",
    "RiccatiError",
    "RiccatiInvalidInput",
    "NoStabilizingSolution",
    "ControlError",
    "ControlInvalidInput",
    "ControlNoStabilizingSolution",
    "MultirotorError",
    "MultirotorInvalidInput",
    "SimError",
    "SimInvalidInput",
    "ScenarioError",
];

/// Index into [`NAMES`].
#[derive(Clone, Copy)]
#[allow(dead_code)]
pub enum Class {
    Ballast = 0,
    InvalidInput,
    Dynamics,
    DynamicsInput,
    Riccati,
    RiccatiInput,
    NoStabilizing,
    Control,
    ControlInput,
    ControlNoStabilizing,
    Multirotor,
    MultirotorInput,
    Sim,
    SimInput,
    Scenario,
}

static CLASSES: [PyOnceLock<Py<PyType>>; 15] = [const { PyOnceLock::new() }; 15];

/// An exception of class `class` with message `message` and `.variant = variant`.
pub fn make(class: Class, variant: &str, message: String) -> PyErr {
    Python::attach(|py| {
        let i = class as usize;
        let ty = match CLASSES[i].import(py, "ballast.errors", NAMES[i]) {
            Ok(t) => t.clone(),
            Err(e) => return e,
        };
        match ty.call1((message, variant)) {
            Ok(obj) => PyErr::from_value(obj),
            Err(e) => e,
        }
    })
}

/// A bad argument detected by the binding (shape, dtype, non-finite entry, bad option).
pub fn invalid(variant: &str, message: impl Into<String>) -> PyErr {
    make(Class::InvalidInput, variant, message.into())
}

/// Conversion of a crate error into its Python exception.
pub trait ToPyErr {
    /// The exception.
    fn to_py(&self) -> PyErr;
}

impl ToPyErr for DynamicsError {
    fn to_py(&self) -> PyErr {
        let v = self.variant_name();
        let c = match v {
            "DimensionMismatch" | "NonFiniteInput" | "InvalidOption" => Class::DynamicsInput,
            _ => Class::Dynamics,
        };
        make(c, v, self.to_string())
    }
}

impl ToPyErr for RiccatiError {
    fn to_py(&self) -> PyErr {
        let v = self.variant_name();
        let c = match self.category() {
            "no_stabilizing_solution" => Class::NoStabilizing,
            "singular_operator" => Class::Riccati,
            _ => Class::RiccatiInput,
        };
        make(c, v, self.to_string())
    }
}

impl ToPyErr for ControlError {
    fn to_py(&self) -> PyErr {
        let v = self.variant_name();
        let c = match self {
            ControlError::Riccati { source, .. }
                if source.category() == "no_stabilizing_solution" =>
            {
                Class::ControlNoStabilizing
            }
            ControlError::DimensionMismatch { .. } | ControlError::InvalidConfig { .. } => {
                Class::ControlInput
            }
            _ => Class::Control,
        };
        make(c, v, self.to_string())
    }
}

impl ToPyErr for MultirotorError {
    fn to_py(&self) -> PyErr {
        let v = self.variant_name();
        let c = match v {
            "DimensionMismatch" | "NonFinite" | "InvalidParam" => Class::MultirotorInput,
            _ => Class::Multirotor,
        };
        make(c, v, self.to_string())
    }
}

impl ToPyErr for SimError {
    fn to_py(&self) -> PyErr {
        let v = self.variant_name();
        let c = match self {
            SimError::Scenario { .. } => Class::Scenario,
            SimError::InvalidSettings { .. } => Class::SimInput,
            _ => Class::Sim,
        };
        make(c, v, self.to_string())
    }
}

/// `result.map_err(|e| e.to_py())`.
pub trait PyResultExt<T> {
    /// Map the error into its Python exception.
    fn py(self) -> PyResult<T>;
}

impl<T, E: ToPyErr> PyResultExt<T> for Result<T, E> {
    fn py(self) -> PyResult<T> {
        self.map_err(|e| e.to_py())
    }
}

//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in a simulation, a scenario file, or writing its results.
/// `Display` is `"<Variant>: <what, naming the key, state or time at fault>"`.
#[derive(Debug, thiserror::Error, strum::IntoStaticStr)]
#[non_exhaustive]
pub enum SimError {
    /// A state component became non-finite or exceeded the blow-up limit.
    #[error(
        "Diverged: at t = {time:.6} s state x[{index}] ({name}) = {value:e} ({reason}); \
         the closed loop is unstable or the step/control period is too coarse for its fastest pole"
    )]
    Diverged {
        /// Simulation time, s.
        time: f64,
        /// State index.
        index: usize,
        /// State name (`q0`, `qd3`, `x`, ...).
        name: String,
        /// The offending value.
        value: f64,
        /// `"non-finite"` or `"exceeds limit L"`.
        reason: String,
    },
    /// The adaptive integrator could not meet its tolerance.
    #[error("StepSizeTooSmall: at t = {time:.6} s the adaptive step fell to {step:e} s")]
    StepSizeTooSmall {
        /// Simulation time, s.
        time: f64,
        /// Step size, s.
        step: f64,
    },
    /// The implicit integrator's iteration matrix I − γhJ was singular.
    #[error("SingularIteration: at t = {time:.6} s: {reason}")]
    SingularIteration {
        /// Simulation time, s.
        time: f64,
        /// Which matrix and step.
        reason: String,
    },
    /// The controller failed (and the failure policy was `stop`), or the plant failed while
    /// the run integrated it; `time` is the simulation time of the evaluation.
    #[error("Control: at t = {time:.6} s: {source}")]
    Control {
        /// Simulation time, s.
        time: f64,
        /// The controller's (or the plant's) error, boxed: it carries the state.
        #[source]
        source: Box<ballast_control::ControlError>,
    },
    /// The plant model failed to load or evaluate.
    #[error("Dynamics: {0}")]
    Dynamics(#[from] ballast_dynamics::DynamicsError),
    /// The vehicle model or its allocation failed (the lower crate's error, with its type; a
    /// failure of a multibody vehicle's plant during a run is a [`SimError::Control`]).
    #[error("Multirotor: {0}")]
    Multirotor(#[from] ballast_multirotor::MultirotorError),
    /// A vehicle file is not valid TOML for its format (unknown keys are errors; the message
    /// names the key), or has too many lines.
    #[error("Toml: `{path}`: {message}")]
    Toml {
        /// File path (or `<string>`).
        path: String,
        /// Parser message, naming the key at fault.
        message: String,
    },
    /// A scenario file is malformed: the key at fault and why.
    #[error("Scenario: {file}: `{key}`: {reason}")]
    Scenario {
        /// The scenario file.
        file: String,
        /// Dotted key, e.g. `controller.Q`.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// The simulation settings are inconsistent.
    #[error("InvalidSettings: `{key}`: {reason}")]
    InvalidSettings {
        /// The setting at fault.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// File I/O.
    #[error("Io: {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// An input file or stream refused before parsing: not a regular file, too large, binary
    /// or not UTF-8.
    #[error("Input: {path}: {reason}")]
    Input {
        /// The file (`<stdin>` for `-`).
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A work budget would be exceeded (`--limit NAME=VALUE`); checked before any work.
    #[error(
        "Limit: `{key}`: {what} needs {count} {name}, above the limit of {limit} \
         (raise it with --limit {name}=N)"
    )]
    Limit {
        /// Budget name (`steps`, `rows`, `grid_points`, `horizon`, `matrix_size`, `input_bytes`).
        name: &'static str,
        /// The key or file that sets the count.
        key: String,
        /// What is counted.
        what: String,
        /// The count.
        count: u128,
        /// The limit.
        limit: u64,
    },
    /// Writing CSV.
    #[error("Csv: {path}: {reason}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        reason: String,
    },
    /// A sweep shard or part (`--shard I/N`, `sweep-merge`): out of range, from another sweep,
    /// duplicated, missing or malformed.
    #[error("Shard: {part}: {reason}")]
    Shard {
        /// The part file or argument at fault.
        part: String,
        /// What is wrong.
        reason: String,
    },
    /// Drawing a figure.
    #[error("Plot: {path}: {reason}")]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// The cause.
        reason: String,
    },
}

impl SimError {
    /// The variant's name (stable, for JSON `failure` fields and tests).
    pub fn variant_name(&self) -> &'static str {
        self.into()
    }

    /// Simulation time of the failure, where there is one.
    pub fn time(&self) -> Option<f64> {
        match self {
            SimError::Diverged { time, .. }
            | SimError::StepSizeTooSmall { time, .. }
            | SimError::SingularIteration { time, .. }
            | SimError::Control { time, .. } => Some(*time),
            _ => None,
        }
    }
}

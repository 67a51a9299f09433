//! Scenario files (TOML). Every key is documented in `docs/scenarios.md`.
//!
//! Parsing is two-stage: [`Scenario::from_file`] / `Scenario::from_str` check the syntax, the
//! types and that no key is unknown; sizes are checked against the loaded plant by
//! [`MatrixSpec::to_matrix`] and [`check_len`] (the joint count is only known then). Every error
//! names the dotted key at fault (`controller.Q`, `initial.q[3]`).
//!
//! Overrides (`ballast run --set sim.duration=1`, `ballast sweep --param KEY=V1,V2`) are applied to
//! the TOML table before validation, so an override is checked exactly like the file.

use crate::limits::Limits;
use crate::SimError;
use nalgebra::DMatrix;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The plant to simulate.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantSpec {
    /// A fixed-base arm from a URDF file.
    Arm {
        /// URDF path (resolved relative to the scenario file).
        urdf: PathBuf,
        /// Joints locked at a value (removed from the state).
        lock: Vec<(String, f64)>,
        /// Tip frame for tip errors and `target.tip_position`; `None`: the model's default tip.
        tip: Option<String>,
        /// Base link of a base→tip chain (`plant.base`): the link welded to the world; joints off
        /// the path to `tip` are locked. `None`: the URDF root.
        base: Option<String>,
        /// Couple `<mimic>` joints (`plant.enforce_mimic`, default false: independent joints).
        enforce_mimic: bool,
        /// World gravity, m/s² (default (0, 0, −9.81)).
        gravity: [f64; 3],
        /// Joint damping (`plant.damping`: `"urdf"` default, `"none"`, or one value per joint).
        damping: ballast_dynamics::Damping,
    },
    /// A multirotor from a vehicle TOML file (`ballast_multirotor::VehicleParams`).
    Vehicle {
        /// Vehicle file (resolved relative to the scenario file).
        path: PathBuf,
        /// Rotor allocation: `"clip"` (the paper's eq. 43) or `"desaturate"`.
        allocation: String,
        /// Rotor-speed limits: `None` = the vehicle file's band; `Some((lo, hi))` in rpm
        /// (`rotor_limits_rpm = "none"` gives `(0, ∞)`).
        rotor_limits_rpm: Option<(f64, f64)>,
        /// `plant.mixer_force`: `"body"` (default, F_B) or `"world_unrotated"` (the world force
        /// R F_B fed to the mixer unrotated: the paper's Fig. 12 reading,
        /// `ballast_multirotor::MixerForceInput`).
        mixer_force: String,
        /// `plant.dynamics`: `"rigid_body"` (default: the full Newton–Euler model flown by the
        /// rotor speeds) or `"hover"` (the hover/SDC model of eq. 38 flown by the commanded u,
        /// held over the control period; the rotor speeds are only reported).
        dynamics: String,
    },
}

/// Controller families (the `controller.kind` key).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// Continuous LQR linearized at the target.
    Lqr,
    /// Discrete LQR (ZOH model at the target).
    Dlqr,
    /// Infinite-horizon SDRE (a CARE per evaluation).
    Sdre,
    /// Finite-horizon SDDRE (eq. 15).
    Sddre,
    /// Discrete finite-horizon SDRE (eqs. 24–33).
    Dsdre,
    /// PD plus gravity.
    PdGravity,
    /// Computed torque (feedback linearization).
    ComputedTorque,
}

impl ControllerKind {
    /// All kinds with their scenario names.
    pub const ALL: [(&'static str, ControllerKind); 7] = [
        ("lqr", ControllerKind::Lqr),
        ("dlqr", ControllerKind::Dlqr),
        ("sdre", ControllerKind::Sdre),
        ("sddre", ControllerKind::Sddre),
        ("dsdre", ControllerKind::Dsdre),
        ("pd-gravity", ControllerKind::PdGravity),
        ("computed-torque", ControllerKind::ComputedTorque),
    ];

    /// Parses a scenario name (`"sdre"`, `"pd-gravity"`, ...).
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == s).map(|(_, k)| *k)
    }

    /// The scenario name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, k)| *k == self)
            .map(|(n, _)| *n)
            .unwrap_or("?")
    }
}

/// A weight matrix as written: scalar (times identity), 1-D (diagonal) or 2-D (rows).
#[derive(Debug, Clone, PartialEq)]
pub enum MatrixSpec {
    /// `s · I`.
    Scalar(f64),
    /// `diag(v)`.
    Diag(Vec<f64>),
    /// Row-major rows.
    Rows(Vec<Vec<f64>>),
}

impl MatrixSpec {
    /// The `n × n` matrix, or an error naming `key` if the size is wrong.
    pub fn to_matrix(&self, file: &str, key: &str, n: usize) -> Result<DMatrix<f64>, SimError> {
        let err = |reason: String| SimError::Scenario {
            file: file.to_string(),
            key: key.to_string(),
            reason,
        };
        match self {
            MatrixSpec::Scalar(s) => Ok(DMatrix::identity(n, n) * *s),
            MatrixSpec::Diag(v) => {
                if v.len() != n {
                    return Err(err(format!(
                        "expected {n} diagonal entries (one per state/input), got {}",
                        v.len()
                    )));
                }
                Ok(DMatrix::from_diagonal(
                    &nalgebra::DVector::from_column_slice(v),
                ))
            }
            MatrixSpec::Rows(rows) => {
                if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                    let got = rows.iter().map(|r| r.len().to_string()).collect::<Vec<_>>();
                    return Err(err(format!(
                        "expected {n} rows of {n}, got {} rows of [{}]",
                        rows.len(),
                        got.join(", ")
                    )));
                }
                Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
            }
        }
    }
}

/// Actuator limits applied by the simulation to the controller's output.
#[derive(Debug, Clone, PartialEq)]
pub enum InputLimits {
    /// From the URDF effort limits (arms); no clipping on inputs for vehicles (rotor limits act).
    Urdf,
    /// No limits.
    None,
    /// Explicit `[lo, hi]` per input.
    Explicit(Vec<(f64, f64)>),
}

/// The `[controller]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    /// Controller family.
    pub kind: ControllerKind,
    /// Add g(q) to the optimal law (the paper's gravity compensation). Default true.
    pub gravity_compensation: bool,
    /// State weight (n × n).
    pub q: Option<MatrixSpec>,
    /// Input weight (m × m).
    pub r: Option<MatrixSpec>,
    /// Terminal weight (n × n), finite-horizon kinds.
    pub f: Option<MatrixSpec>,
    /// Horizon t_f, s (finite-horizon kinds; default: `sim.duration`).
    pub horizon: Option<f64>,
    /// Sample time Ts, s (discrete kinds).
    pub sample_time: Option<f64>,
    /// Number of control moves N (discrete finite horizon).
    pub steps: Option<usize>,
    /// Actuator limits.
    pub input_limits: InputLimits,
    /// Proportional gains (PD / computed torque), 1-D per joint or scalar.
    pub kp: Option<MatrixSpec>,
    /// Derivative gains.
    pub kd: Option<MatrixSpec>,
    /// `"hold"` (keep the last good gain) or `"stop"` when a Riccati solve fails. Default "stop".
    pub on_failure: String,
    /// SDDRE route: `"closed-form"` (default) or `"integration"`.
    pub route: String,
    /// After the horizon (`sddre`, `dsdre`): `"receding"` (default: the time-to-go is the full
    /// horizon again) or `"hold"` (keep the terminal gain, K = F).
    pub after_horizon: String,
}

/// Where the run ends up.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetSpec {
    /// Joint (generalized-coordinate) target and optional velocity.
    Joints {
        /// Target coordinates.
        q: Vec<f64>,
        /// Target velocities (default zeros).
        qd: Option<Vec<f64>>,
    },
    /// Tip position in the world frame, m; solved by inverse kinematics from `seed` (default:
    /// `initial.q`).
    Tip {
        /// Target point.
        position: [f64; 3],
        /// IK seed.
        seed: Option<Vec<f64>>,
    },
}

/// Integrator choice (`sim.integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Fixed-step RK4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
    /// Fixed-step linearly implicit Rosenbrock ROS2 (order 2, L-stable; `ode::Ros2`).
    Implicit,
    /// The default when the key is absent: RK4 when every mode of the plant's stiff Jacobian at
    /// the initial state lies inside RK4's stability region at `sim.step` with a 25 % margin,
    /// else `Implicit` (`sim::resolve_integrator`).
    Auto,
}

impl IntegratorKind {
    /// The scenario spelling (`"rk4"`, `"dopri5"`, `"implicit"`, `"auto"`).
    pub fn as_str(self) -> &'static str {
        match self {
            IntegratorKind::Rk4 => "rk4",
            IntegratorKind::Dopri5 => "dopri5",
            IntegratorKind::Implicit => "implicit",
            IntegratorKind::Auto => "auto",
        }
    }
}

/// The `[sim]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSpec {
    /// Simulated time, s.
    pub duration: f64,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Step (RK4) or first trial step / max step (dopri5), s.
    pub step: f64,
    /// Control update period, s; 0 = the law is evaluated at every integrator stage. Default: `step`.
    /// Discrete controllers always use their own sample time.
    pub control_period: Option<f64>,
    /// Recording period, s (default: max(step, control period, duration / 2000)).
    pub record_period: Option<f64>,
    /// dopri5 relative tolerance (default 1e-8).
    pub rtol: f64,
    /// dopri5 absolute tolerance (default 1e-10).
    pub atol: f64,
    /// |x_i| beyond this counts as divergence (default 1e6).
    pub divergence_limit: f64,
}

/// A parsed, type-checked scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it came from (for messages), or `"<string>"`.
    pub file: String,
    /// Optional name (`name` at the top level; default: the file stem).
    pub name: String,
    /// Plant.
    pub plant: PlantSpec,
    /// Controller.
    pub controller: ControllerSpec,
    /// Initial coordinates.
    pub initial_q: Vec<f64>,
    /// Initial velocities (default zeros).
    pub initial_qd: Option<Vec<f64>>,
    /// Target.
    pub target: TargetSpec,
    /// Simulation settings.
    pub sim: SimSpec,
    /// `[truth]`: the simulated plant's own parameters (`None`: the truth is the model).
    pub truth: Option<crate::truth::TruthSpec>,
    /// Keys that are valid but have no effect with this plant and controller kind (one message
    /// each, naming the key), e.g. `controller.F` with `kind = "sdre"`. `ballast run` prints them.
    pub warnings: Vec<String>,
    /// `plant.joint_limits`: what an initial or target q outside the URDF joint limits does.
    pub joint_limits: JointLimitPolicy,
    /// Work budgets the run is checked against before it starts (`--limit`; default
    /// [`Limits::default`]).
    pub limits: Limits,
}

/// `plant.joint_limits`: an initial or target coordinate outside the URDF position limits is an
/// error (`"error"`, the default) or a warning (`"warn"`). On joints without limits (continuous)
/// |q| > [`UNLIMITED_JOINT_BOUND`] rad is an error either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointLimitPolicy {
    /// Refuse the scenario.
    #[default]
    Error,
    /// Warn and run.
    Warn,
}

/// Largest |q| accepted on a joint without position limits, rad (or m).
pub const UNLIMITED_JOINT_BOUND: f64 = 1e3;

/// Checks `q` (the vector under `key`) against the position limits `lo`, `hi` of the joints
/// `names`. Returns the warnings (policy `Warn`) or the error naming the key and joint.
pub fn check_joint_limits(
    file: &str,
    key: &str,
    q: &[f64],
    lo: &[f64],
    hi: &[f64],
    names: &[String],
    policy: JointLimitPolicy,
) -> Result<Vec<String>, SimError> {
    let err = |i: usize, reason: String| SimError::Scenario {
        file: file.to_string(),
        key: format!("{key}[{i}]"),
        reason,
    };
    let mut warnings = Vec::new();
    for (i, &v) in q.iter().enumerate() {
        let (l, h) = (
            lo.get(i).copied().unwrap_or(f64::NEG_INFINITY),
            hi.get(i).copied().unwrap_or(f64::INFINITY),
        );
        let name = names.get(i).map_or("?", |s| s.as_str());
        if !(l.is_finite() && h.is_finite()) && v.abs() > UNLIMITED_JOINT_BOUND {
            return Err(err(
                i,
                format!(
                    "{v} on joint {name:?} (no position limits): |q| must be <= {UNLIMITED_JOINT_BOUND}"
                ),
            ));
        }
        if v < l || v > h {
            let msg = format!(
                "{v} is outside the URDF limits [{l}, {h}] of joint {name:?} \
                 (plant.joint_limits = \"warn\" to run anyway)"
            );
            match policy {
                JointLimitPolicy::Error => return Err(err(i, msg)),
                JointLimitPolicy::Warn => warnings.push(format!("`{key}[{i}]`: {msg}")),
            }
        }
    }
    Ok(warnings)
}

/// Controller keys and the kinds that read them; a key given with another kind has no effect.
const KEY_KINDS: &[(&str, &[ControllerKind])] = {
    use ControllerKind::*;
    &[
        ("Q", &[Lqr, Dlqr, Sdre, Sddre, Dsdre]),
        ("R", &[Lqr, Dlqr, Sdre, Sddre, Dsdre]),
        ("F", &[Sddre, Dsdre]),
        ("horizon", &[Sddre, Dsdre]),
        ("after_horizon", &[Sddre, Dsdre]),
        ("sample_time", &[Dlqr, Dsdre]),
        ("steps", &[Dsdre]),
        ("kp", &[PdGravity, ComputedTorque]),
        ("kd", &[PdGravity, ComputedTorque]),
        ("on_failure", &[Sdre, Sddre, Dsdre]),
        ("route", &[Sddre]),
    ]
};

/// Messages for keys that `kind` does not read (and vehicle-only / arm-only inert keys).
fn inert_keys(ctrl: &Table, kind: ControllerKind, vehicle: bool) -> Vec<String> {
    let mut w = Vec::new();
    for (k, kinds) in KEY_KINDS {
        if ctrl.contains_key(*k) && !kinds.contains(&kind) {
            let users: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
            w.push(format!(
                "`controller.{k}` has no effect with kind {:?} (read by: {})",
                kind.name(),
                users.join(", ")
            ));
        }
    }
    if vehicle && ctrl.contains_key("input_limits") {
        w.push(
            "`controller.input_limits` has no effect on a vehicle (rotor limits act through the \
             mixer: `plant.rotor_limits_rpm`)"
                .into(),
        );
    }
    w
}

/// Checks a vector's length against the plant, naming the key.
pub fn check_len(file: &str, key: &str, v: &[f64], n: usize, what: &str) -> Result<(), SimError> {
    if v.len() != n {
        return Err(SimError::Scenario {
            file: file.to_string(),
            key: key.to_string(),
            reason: format!("expected {n} values ({what}), got {}", v.len()),
        });
    }
    Ok(())
}

/// A table being read: remembers which keys were used so that leftovers are reported.
struct Section<'a> {
    file: &'a str,
    prefix: String,
    table: &'a Table,
    used: BTreeSet<&'static str>,
    allowed: &'static [&'static str],
}

impl<'a> Section<'a> {
    fn new(
        file: &'a str,
        prefix: &str,
        table: &'a Table,
        allowed: &'static [&'static str],
    ) -> Self {
        Section {
            file,
            prefix: prefix.to_string(),
            table,
            used: BTreeSet::new(),
            allowed,
        }
    }

    fn key(&self, k: &str) -> String {
        if self.prefix.is_empty() {
            k.to_string()
        } else {
            format!("{}.{k}", self.prefix)
        }
    }

    fn err(&self, k: &str, reason: impl Into<String>) -> SimError {
        SimError::Scenario {
            file: self.file.to_string(),
            key: self.key(k),
            reason: reason.into(),
        }
    }

    fn get(&mut self, k: &'static str) -> Option<&'a Value> {
        self.used.insert(k);
        self.table.get(k)
    }

    fn finish(self) -> Result<(), SimError> {
        for k in self.table.keys() {
            if !self.allowed.contains(&k.as_str()) {
                return Err(self.err(
                    k,
                    format!("unknown key (expected one of: {})", self.allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }

    fn f64_opt(&mut self, k: &'static str) -> Result<Option<f64>, SimError> {
        match self.get(k) {
            None => Ok(None),
            Some(v) => Ok(Some(num(v).map_err(|r| self.err(k, r))?)),
        }
    }

    fn f64_req(&mut self, k: &'static str) -> Result<f64, SimError> {
        self.f64_opt(k)?
            .ok_or_else(|| self.err(k, "missing required key"))
    }

    fn str_opt(&mut self, k: &'static str) -> Result<Option<String>, SimError> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(self.err(k, format!("expected a string, got {}", v.type_str()))),
        }
    }

    fn bool_opt(&mut self, k: &'static str) -> Result<Option<bool>, SimError> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => Err(self.err(k, format!("expected true or false, got {}", v.type_str()))),
        }
    }

    fn vec_opt(&mut self, k: &'static str) -> Result<Option<Vec<f64>>, SimError> {
        match self.get(k) {
            None => Ok(None),
            Some(v) => {
                let key = self.key(k);
                Ok(Some(vector(v).map_err(|(i, r)| SimError::Scenario {
                    file: self.file.to_string(),
                    key: i.map_or(key.clone(), |i| format!("{key}[{i}]")),
                    reason: r,
                })?))
            }
        }
    }

    fn matrix_opt(&mut self, k: &'static str) -> Result<Option<MatrixSpec>, SimError> {
        let Some(v) = self.get(k) else {
            return Ok(None);
        };
        let key = self.key(k);
        let e = |sub: String, reason: String| SimError::Scenario {
            file: self.file.to_string(),
            key: format!("{key}{sub}"),
            reason,
        };
        match v {
            Value::Array(a) if a.iter().any(|x| x.is_array()) => {
                let mut rows = Vec::with_capacity(a.len());
                for (i, r) in a.iter().enumerate() {
                    let row = vector(r).map_err(|(j, reason)| {
                        e(
                            j.map_or(format!("[{i}]"), |j| format!("[{i}][{j}]")),
                            reason,
                        )
                    })?;
                    rows.push(row);
                }
                Ok(Some(MatrixSpec::Rows(rows)))
            }
            Value::Array(_) => {
                Ok(Some(MatrixSpec::Diag(vector(v).map_err(|(i, r)| {
                    e(i.map_or(String::new(), |i| format!("[{i}]")), r)
                })?)))
            }
            _ => Ok(Some(MatrixSpec::Scalar(
                num(v).map_err(|r| e(String::new(), r))?,
            ))),
        }
    }

    fn table(&mut self, k: &'static str) -> Result<Option<&'a Table>, SimError> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(self.err(k, format!("expected a table, got {}", v.type_str()))),
        }
    }
}

/// `Ok` for a positive normal number; the reason otherwise (negative, zero, subnormal).
fn positive_normal(v: f64) -> Result<(), String> {
    if v <= 0.0 {
        Err(format!("must be > 0, got {v}"))
    } else if !v.is_normal() {
        Err(format!(
            "{v:e} is subnormal (below {:e}); give a normal positive number",
            f64::MIN_POSITIVE
        ))
    } else {
        Ok(())
    }
}

/// A scenario name is a file name: not empty, no path separator, not `.`/`..`, no NUL, at most
/// 200 bytes (`--out` is the way to choose a directory).
fn check_name(file: &str, key: &str, name: &str) -> Result<(), SimError> {
    let bad = |reason: &str| SimError::Scenario {
        file: file.to_string(),
        key: key.split(' ').next().unwrap_or(key).to_string(),
        reason: format!(
            "{name:?} {reason}; the name is a file name, choose a directory with --out"
        ),
    };
    if name.contains('/') || name.contains('\\') {
        return Err(bad("contains a path separator"));
    }
    if name == "." || name == ".." || name.starts_with(".partial-") {
        return Err(bad("is not a file name"));
    }
    if name.chars().any(|c| c.is_control()) {
        return Err(bad("contains a control character"));
    }
    if name.trim().is_empty() {
        return Err(bad("is blank"));
    }
    if name.len() > 200 {
        return Err(bad("is longer than 200 bytes"));
    }
    Ok(())
}

/// Parses TOML text; a syntax error names the line and carries the caret diagram below.
fn parse_toml(text: &str, file: &str) -> Result<Table, SimError> {
    // Whitespace around the document is cut before parsing (the TOML parser takes ~50 bytes of
    // memory per byte of whitespace); whole leading lines only, so columns stay right, and the
    // error's line counts them.
    let ws = text.len() - text.trim_start().len();
    let start = text[..ws].rfind('\n').map_or(0, |i| i + 1);
    let lead_lines = text[..start].matches('\n').count();
    let body = text[start..].trim_end();
    // The parser's memory grows with the number of lines (~50 bytes each), so blank lines inside
    // the document are bounded here, before it runs.
    let lines = body.matches('\n').count() + 1;
    if lines > ballast_multirotor::MAX_TOML_LINES {
        return Err(SimError::Scenario {
            file: file.to_string(),
            key: "lines".into(),
            reason: format!(
                "{lines} lines after the surrounding whitespace is cut; a TOML file may have at \
                 most {} (the parser needs about 50 bytes per line)",
                ballast_multirotor::MAX_TOML_LINES
            ),
        });
    }
    toml::from_str(body).map_err(|e| {
        let (line, msg) = crate::input::toml_error(body, &e);
        let (line, msg) = if lead_lines == 0 || line == 0 {
            (line, msg)
        } else {
            // renumber the diagram's line too
            let real = line + lead_lines;
            let msg = msg
                .replacen(&format!("\n{line} | "), &format!("\n{real} | "), 1)
                .replace(
                    &format!("{:w$} |", "", w = line.to_string().len()),
                    &format!("{:w$} |", "", w = real.to_string().len()),
                );
            (real, msg)
        };
        SimError::Scenario {
            file: file.to_string(),
            key: format!("line {line}"),
            reason: format!("TOML syntax: {msg}"),
        }
    })
}

fn num(v: &Value) -> Result<f64, String> {
    let x = match v {
        Value::Float(f) => *f,
        Value::Integer(i) => *i as f64,
        other => return Err(format!("expected a number, got {}", other.type_str())),
    };
    if !x.is_finite() {
        return Err(format!("value is {x}; only finite numbers are allowed"));
    }
    Ok(x)
}

fn vector(v: &Value) -> Result<Vec<f64>, (Option<usize>, String)> {
    match v {
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, x)| num(x).map_err(|r| (Some(i), r)))
            .collect(),
        other => Err((
            None,
            format!("expected an array of numbers, got {}", other.type_str()),
        )),
    }
}

/// Applies `KEY=VALUE` overrides (dotted keys; VALUE is a TOML value, bare words become strings).
pub fn apply_override(table: &mut Table, assignment: &str) -> Result<(), SimError> {
    let bad = |reason: String| SimError::Scenario {
        file: "<override>".into(),
        key: assignment.to_string(),
        reason,
    };
    let (key, val) = assignment
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=VALUE".to_string()))?;
    let key = key.trim();
    let val = val.trim();
    let parsed: Value = match toml::from_str::<Table>(&format!("v = {val}")) {
        Ok(mut t) => t.remove("v").unwrap_or(Value::String(val.to_string())),
        Err(_) => Value::String(val.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for (i, p) in parts.iter().enumerate() {
        if p.is_empty() {
            return Err(bad("empty key component".into()));
        }
        if i + 1 == parts.len() {
            cur.insert(p.to_string(), parsed);
            return Ok(());
        }
        let entry = cur
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        cur = match entry {
            Value::Table(t) => t,
            _ => return Err(bad(format!("`{p}` is not a table"))),
        };
    }
    Ok(())
}

impl Scenario {
    /// Reads and checks a scenario file; relative paths are resolved against its directory.
    pub fn from_file(path: &Path, overrides: &[String]) -> Result<Scenario, SimError> {
        Self::from_file_limited(path, overrides, &Limits::default())
    }

    /// [`Scenario::from_file`] under `limits` (the file is read through the bounded reader,
    /// [`crate::input::read_path`], and the scenario carries the limits for its checks).
    pub fn from_file_limited(
        path: &Path,
        overrides: &[String],
        limits: &Limits,
    ) -> Result<Scenario, SimError> {
        let table = Self::read_table(path, limits)?;
        Self::from_table(&table, path, overrides, limits)
    }

    /// Reads and parses a scenario file into its TOML table (no validation), bounded by
    /// `limits.input_bytes`; [`Scenario::from_table`] validates it, with overrides.
    pub fn read_table(path: &Path, limits: &Limits) -> Result<Table, SimError> {
        let text = crate::input::read_path(path, limits.input_bytes)?;
        parse_toml(&text, &path.display().to_string())
    }

    /// Validates a table read by [`Scenario::read_table`] from `path` after `overrides`.
    pub fn from_table(
        table: &Table,
        path: &Path,
        overrides: &[String],
        limits: &Limits,
    ) -> Result<Scenario, SimError> {
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut table = table.clone();
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        let mut s = Self::from_parsed(table, &path.display().to_string(), &base)?;
        if s.name.is_empty() {
            s.name = path
                .file_stem()
                .map(|x| x.to_string_lossy().into_owned())
                .unwrap_or_default();
            check_name(&s.file, "name (the file stem)", &s.name)?;
        }
        s.limits = *limits;
        Ok(s)
    }

    /// Parses scenario text; `file` names it in errors, `base` resolves relative paths.
    pub fn parse_str(
        text: &str,
        file: &str,
        base: &Path,
        overrides: &[String],
    ) -> Result<Scenario, SimError> {
        let mut table = parse_toml(text, file)?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        Self::from_parsed(table, file, base)
    }

    fn from_parsed(table: Table, file: &str, base: &Path) -> Result<Scenario, SimError> {
        let mut top = Section::new(
            file,
            "",
            &table,
            &[
                "name",
                "plant",
                "controller",
                "initial",
                "target",
                "sim",
                "truth",
            ],
        );
        let name = top.str_opt("name")?.unwrap_or_default();
        if !name.is_empty() {
            check_name(file, "name", &name)?;
        }
        let missing = |k: &str| SimError::Scenario {
            file: file.to_string(),
            key: format!("[{k}]"),
            reason: "missing required table".into(),
        };
        let plant_t = top.table("plant")?;
        let ctrl_t = top.table("controller")?;
        let init_t = top.table("initial")?;
        let target_t = top.table("target")?;
        let sim_t = top.table("sim")?;
        let truth_t = top.table("truth")?;
        top.finish()?;
        let plant_t = plant_t.ok_or_else(|| missing("plant"))?;
        let ctrl_t = ctrl_t.ok_or_else(|| missing("controller"))?;
        let init_t = init_t.ok_or_else(|| missing("initial"))?;
        let target_t = target_t.ok_or_else(|| missing("target"))?;
        let sim_t = sim_t.ok_or_else(|| missing("sim"))?;

        // [plant]
        let mut p = Section::new(
            file,
            "plant",
            plant_t,
            &[
                "urdf",
                "vehicle",
                "lock",
                "tip",
                "base",
                "enforce_mimic",
                "gravity",
                "damping",
                "allocation",
                "rotor_limits_rpm",
                "mixer_force",
                "dynamics",
                "joint_limits",
            ],
        );
        let joint_limits = match p.str_opt("joint_limits")?.as_deref() {
            None | Some("error") => JointLimitPolicy::Error,
            Some("warn") => JointLimitPolicy::Warn,
            Some(o) => {
                return Err(p.err(
                    "joint_limits",
                    format!("unknown {o:?} (expected \"error\" or \"warn\")"),
                ))
            }
        };
        let urdf = p.str_opt("urdf")?;
        let vehicle = p.str_opt("vehicle")?;
        let plant = match (urdf, vehicle) {
            (Some(_), Some(_)) => {
                return Err(p.err("vehicle", "give either `urdf` or `vehicle`, not both"))
            }
            (None, None) => return Err(p.err("urdf", "missing: give `urdf` or `vehicle`")),
            (Some(u), None) => {
                let mut lock = Vec::new();
                if let Some(t) = p.table("lock")? {
                    for (j, v) in t {
                        let x = num(v).map_err(|r| SimError::Scenario {
                            file: file.to_string(),
                            key: format!("plant.lock.{j}"),
                            reason: r,
                        })?;
                        lock.push((j.clone(), x));
                    }
                }
                let tip = p.str_opt("tip")?;
                let base_link = p.str_opt("base")?;
                let enforce_mimic = p.bool_opt("enforce_mimic")?.unwrap_or(false);
                if base_link.is_some() && tip.is_none() {
                    return Err(p.err(
                        "base",
                        "a base->tip chain needs `plant.tip` (the tip link) as well",
                    ));
                }
                let gravity = match p.vec_opt("gravity")? {
                    None => [0.0, 0.0, -9.81],
                    Some(g) => {
                        check_len(file, "plant.gravity", &g, 3, "x, y, z in m/s^2")?;
                        [g[0], g[1], g[2]]
                    }
                };
                let damping = match p.get("damping") {
                    None => ballast_dynamics::Damping::Urdf,
                    Some(Value::String(x)) if x == "urdf" => ballast_dynamics::Damping::Urdf,
                    Some(Value::String(x)) if x == "none" => ballast_dynamics::Damping::None,
                    Some(v @ Value::Array(_)) => ballast_dynamics::Damping::Values(
                        vector(v).map_err(|(_, r)| p.err("damping", r))?,
                    ),
                    Some(_) => {
                        return Err(p.err(
                            "damping",
                            "expected \"urdf\", \"none\" or one value per joint [d1, ...]",
                        ))
                    }
                };
                for k in ["allocation", "rotor_limits_rpm", "mixer_force", "dynamics"] {
                    if p.table.contains_key(k) {
                        return Err(p.err(k, "only valid with `vehicle`"));
                    }
                }
                PlantSpec::Arm {
                    urdf: base.join(u),
                    lock,
                    tip,
                    base: base_link,
                    enforce_mimic,
                    gravity,
                    damping,
                }
            }
            (None, Some(v)) => {
                for k in [
                    "lock",
                    "tip",
                    "base",
                    "enforce_mimic",
                    "gravity",
                    "joint_limits",
                    "damping",
                ] {
                    if p.table.contains_key(k) {
                        return Err(p.err(k, "only valid with `urdf`"));
                    }
                }
                let allocation = p.str_opt("allocation")?.unwrap_or_else(|| "clip".into());
                if allocation != "clip" && allocation != "desaturate" {
                    return Err(p.err("allocation", "expected \"clip\" or \"desaturate\""));
                }
                let rotor_limits_rpm = match p.get("rotor_limits_rpm") {
                    None => None,
                    Some(Value::String(x)) if x == "vehicle" => None,
                    Some(Value::String(x)) if x == "none" => Some((0.0, f64::INFINITY)),
                    Some(v) => {
                        let lh = vector(v).map_err(|(_, r)| p.err("rotor_limits_rpm", r))?;
                        if lh.len() != 2 || !(0.0 <= lh[0] && lh[0] < lh[1]) {
                            return Err(p.err(
                                "rotor_limits_rpm",
                                "expected \"vehicle\", \"none\" or [lo, hi] with 0 <= lo < hi",
                            ));
                        }
                        Some((lh[0], lh[1]))
                    }
                };
                let mixer_force = p.str_opt("mixer_force")?.unwrap_or_else(|| "body".into());
                if mixer_force != "body" && mixer_force != "world_unrotated" {
                    return Err(p.err("mixer_force", "expected \"body\" or \"world_unrotated\""));
                }
                let dynamics = p
                    .str_opt("dynamics")?
                    .unwrap_or_else(|| "rigid_body".into());
                if dynamics != "rigid_body" && dynamics != "hover" {
                    return Err(p.err("dynamics", "expected \"rigid_body\" or \"hover\""));
                }
                PlantSpec::Vehicle {
                    path: base.join(v),
                    allocation,
                    rotor_limits_rpm,
                    mixer_force,
                    dynamics,
                }
            }
        };
        p.finish()?;
        let truth = truth_t
            .map(|t| {
                crate::truth::TruthSpec::parse(file, t, matches!(plant, PlantSpec::Vehicle { .. }))
            })
            .transpose()?;

        // [controller]
        let mut c = Section::new(
            file,
            "controller",
            ctrl_t,
            &[
                "kind",
                "gravity_compensation",
                "Q",
                "R",
                "F",
                "horizon",
                "sample_time",
                "steps",
                "input_limits",
                "kp",
                "kd",
                "on_failure",
                "route",
                "after_horizon",
            ],
        );
        let kind_s = c
            .str_opt("kind")?
            .ok_or_else(|| c.err("kind", "missing required key"))?;
        let kind = ControllerKind::parse(&kind_s).ok_or_else(|| {
            let names: Vec<&str> = ControllerKind::ALL.iter().map(|(n, _)| *n).collect();
            c.err(
                "kind",
                format!(
                    "unknown kind {kind_s:?} (expected one of: {})",
                    names.join(", ")
                ),
            )
        })?;
        let gravity_compensation = c.bool_opt("gravity_compensation")?.unwrap_or(true);
        let q = c.matrix_opt("Q")?;
        let r = c.matrix_opt("R")?;
        let f = c.matrix_opt("F")?;
        let horizon = c.f64_opt("horizon")?;
        let sample_time = c.f64_opt("sample_time")?;
        let steps = match c.f64_opt("steps")? {
            None => None,
            Some(s) if s >= 1.0 && s.fract() == 0.0 => Some(s as usize),
            Some(s) => return Err(c.err("steps", format!("expected a positive integer, got {s}"))),
        };
        let input_limits = match c.get("input_limits") {
            None => InputLimits::Urdf,
            Some(Value::String(s)) if s == "urdf" => InputLimits::Urdf,
            Some(Value::String(s)) if s == "none" => InputLimits::None,
            Some(Value::Array(a)) => {
                let mut v = Vec::new();
                for (i, pair) in a.iter().enumerate() {
                    let p2 = vector(pair).map_err(|(_, r)| {
                        c.err(
                            "input_limits",
                            format!("entry {i}: {r} (expected [lo, hi])"),
                        )
                    })?;
                    if p2.len() != 2 || p2[0] > p2[1] {
                        return Err(c.err(
                            "input_limits",
                            format!("entry {i}: expected [lo, hi] with lo <= hi"),
                        ));
                    }
                    v.push((p2[0], p2[1]));
                }
                InputLimits::Explicit(v)
            }
            Some(_) => {
                return Err(c.err(
                    "input_limits",
                    "expected \"urdf\", \"none\" or [[lo, hi], ...]",
                ))
            }
        };
        let kp = c.matrix_opt("kp")?;
        let kd = c.matrix_opt("kd")?;
        let on_failure = c.str_opt("on_failure")?.unwrap_or_else(|| "stop".into());
        if on_failure != "stop" && on_failure != "hold" {
            return Err(c.err("on_failure", "expected \"stop\" or \"hold\""));
        }
        let route = c.str_opt("route")?.unwrap_or_else(|| "closed-form".into());
        if route != "closed-form" && route != "integration" {
            return Err(c.err("route", "expected \"closed-form\" or \"integration\""));
        }
        let after_horizon = c
            .str_opt("after_horizon")?
            .unwrap_or_else(|| "receding".into());
        if after_horizon != "receding" && after_horizon != "hold" {
            return Err(c.err("after_horizon", "expected \"receding\" or \"hold\""));
        }
        for (k, v) in [("horizon", horizon), ("sample_time", sample_time)] {
            if let Some(v) = v {
                positive_normal(v).map_err(|r| c.err(k, r))?;
            }
        }
        let needs_qr = !matches!(
            kind,
            ControllerKind::PdGravity | ControllerKind::ComputedTorque
        );
        let q_missing = needs_qr && q.is_none();
        let r_missing = needs_qr && r.is_none();
        let (e_q, e_r) = (
            c.err("Q", format!("missing (required for kind {kind_s:?})")),
            c.err("R", format!("missing (required for kind {kind_s:?})")),
        );
        c.finish()?;
        if q_missing {
            return Err(e_q);
        }
        if r_missing {
            return Err(e_r);
        }
        let controller = ControllerSpec {
            kind,
            gravity_compensation,
            q,
            r,
            f,
            horizon,
            sample_time,
            steps,
            input_limits,
            kp,
            kd,
            on_failure,
            route,
            after_horizon,
        };

        // [initial]
        let mut i = Section::new(file, "initial", init_t, &["q", "qd"]);
        let initial_q = i
            .vec_opt("q")?
            .ok_or_else(|| i.err("q", "missing required key"))?;
        let initial_qd = i.vec_opt("qd")?;
        i.finish()?;

        // [target]
        let mut t = Section::new(
            file,
            "target",
            target_t,
            &["q", "qd", "tip_position", "ik_seed"],
        );
        let tq = t.vec_opt("q")?;
        let tqd = t.vec_opt("qd")?;
        let tip = t.vec_opt("tip_position")?;
        let seed = t.vec_opt("ik_seed")?;
        let target = match (tq, tip) {
            (Some(_), Some(_)) => {
                return Err(t.err(
                    "tip_position",
                    "give either `q` or `tip_position`, not both",
                ))
            }
            (None, None) => return Err(t.err("q", "missing: give `q` or `tip_position`")),
            (Some(q), None) => {
                if seed.is_some() {
                    return Err(t.err("ik_seed", "only valid with `tip_position`"));
                }
                TargetSpec::Joints { q, qd: tqd }
            }
            (None, Some(p)) => {
                check_len(file, "target.tip_position", &p, 3, "x, y, z in m")?;
                if tqd.is_some() {
                    return Err(t.err("qd", "only valid with `q`"));
                }
                TargetSpec::Tip {
                    position: [p[0], p[1], p[2]],
                    seed,
                }
            }
        };
        t.finish()?;

        // [sim]
        let mut s = Section::new(
            file,
            "sim",
            sim_t,
            &[
                "duration",
                "integrator",
                "step",
                "control_period",
                "record_period",
                "rtol",
                "atol",
                "divergence_limit",
            ],
        );
        let duration = s.f64_req("duration")?;
        positive_normal(duration).map_err(|r| s.err("duration", r))?;
        let integrator = match s.str_opt("integrator")?.as_deref() {
            None | Some("auto") => IntegratorKind::Auto,
            Some("rk4") => IntegratorKind::Rk4,
            Some("dopri5") => IntegratorKind::Dopri5,
            Some("implicit") => IntegratorKind::Implicit,
            Some(o) => {
                return Err(s.err(
                    "integrator",
                    format!("unknown {o:?} (expected auto, rk4, dopri5 or implicit)"),
                ))
            }
        };
        let step = s.f64_opt("step")?.unwrap_or(1e-3);
        positive_normal(step).map_err(|r| s.err("step", r))?;
        if step > duration {
            return Err(s.err(
                "step",
                format!("must be in (0, duration], got {step} > sim.duration = {duration}"),
            ));
        }
        let mut period_warnings = Vec::new();
        let control_period = s.f64_opt("control_period")?;
        if let Some(cp) = control_period {
            // 0 keeps its meaning: continuous control.
            if cp != 0.0 {
                positive_normal(cp).map_err(|r| {
                    s.err("control_period", format!("{r} (or 0: continuous control)"))
                })?;
            }
            if cp > duration {
                period_warnings.push(format!(
                    "`sim.control_period` = {cp} s is longer than `sim.duration` = {duration} s: \
                     the law is evaluated once, at t = 0"
                ));
            }
        }
        let record_period = s.f64_opt("record_period")?;
        if let Some(rp) = record_period {
            positive_normal(rp).map_err(|r| s.err("record_period", r))?;
        }
        let rtol = s.f64_opt("rtol")?.unwrap_or(1e-8);
        let atol = s.f64_opt("atol")?.unwrap_or(1e-10);
        let divergence_limit = s.f64_opt("divergence_limit")?.unwrap_or(1e6);
        for (k, v) in [
            ("rtol", rtol),
            ("atol", atol),
            ("divergence_limit", divergence_limit),
        ] {
            positive_normal(v).map_err(|r| s.err(k, r))?;
        }
        s.finish()?;
        let sim = SimSpec {
            duration,
            integrator,
            step,
            control_period,
            record_period,
            rtol,
            atol,
            divergence_limit,
        };
        let mut warnings = inert_keys(
            ctrl_t,
            controller.kind,
            matches!(plant, PlantSpec::Vehicle { .. }),
        );
        warnings.extend(period_warnings);
        // A state beyond the divergence limit would end the run at t = 0 as "Diverged".
        let vecs = [
            ("initial.q", Some(&initial_q)),
            ("initial.qd", initial_qd.as_ref()),
            (
                "target.q",
                match &target {
                    TargetSpec::Joints { q, .. } => Some(q),
                    TargetSpec::Tip { .. } => None,
                },
            ),
            (
                "target.qd",
                match &target {
                    TargetSpec::Joints { qd, .. } => qd.as_ref(),
                    TargetSpec::Tip { .. } => None,
                },
            ),
        ];
        for (key, v) in vecs {
            if let Some((i, x)) = v.and_then(|v| {
                v.iter()
                    .enumerate()
                    .find(|(_, x)| x.abs() >= divergence_limit)
            }) {
                return Err(SimError::Scenario {
                    file: file.to_string(),
                    key: format!("{key}[{i}]"),
                    reason: format!(
                        "{x:e} is beyond sim.divergence_limit = {divergence_limit:e} (the run \
                         would count as diverged at t = 0)"
                    ),
                });
            }
        }
        Ok(Scenario {
            file: file.to_string(),
            name,
            plant,
            controller,
            initial_q,
            initial_qd,
            target,
            sim,
            truth,
            warnings,
            joint_limits,
            limits: Limits::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn blank_lines_inside_a_scenario_are_bounded_before_parsing() {
        let text = format!(
            "name = \"x\"\n{}[sim]\nduration = 1.0\n",
            "\n".repeat(ballast_multirotor::MAX_TOML_LINES + 1)
        );
        let e = parse_toml(&text, "big.toml").unwrap_err().to_string();
        assert!(e.contains("big.toml") && e.contains("lines"), "{e}");
        // Trailing whitespace is cut first, so it does not count.
        let text = format!(
            "name = \"x\"\n{}",
            "\n".repeat(2 * ballast_multirotor::MAX_TOML_LINES)
        );
        assert!(parse_toml(&text, "tail.toml").is_ok());
    }

    use super::*;

    /// The example of issue 6, verbatim.
    pub(crate) const ISSUE_EXAMPLE: &str = r#"
[plant]
urdf = "../models/panda.urdf"      # or: vehicle = "../models/hexacopter.toml"
lock = { panda_finger_joint1 = 0.0, panda_finger_joint2 = 0.0 }
tip = "panda_hand_tcp"
[controller]
kind = "sdre"        # lqr | dlqr | sdre | sddre | dsdre | pd-gravity | computed-torque
gravity_compensation = true
Q = [100, 100, 100, 100, 100, 100, 100, 1, 1, 1, 1, 1, 1, 1]
R = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
# F = [...]; horizon = 10.0; sample_time = 0.2083; steps = 49   (finite-horizon and discrete kinds)
input_limits = "urdf"              # "urdf" | "none" | [[lo, hi], ...]
[initial]
q = [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854]
[target]
q = [0.5, -0.4854, -0.4, -1.8562, 0.3, 1.1708, 1.2854]   # or: tip_position = [x, y, z] (inverse kinematics)
[sim]
duration = 5.0
integrator = "rk4"                 # rk4 | dopri5
step = 0.001
control_period = 0.001             # 0: the law is evaluated at every integrator stage
"#;

    fn parse(s: &str) -> Result<Scenario, SimError> {
        Scenario::parse_str(s, "t.toml", Path::new("/base/scen"), &[])
    }

    fn err_key(s: &str) -> String {
        match parse(s) {
            Err(SimError::Scenario { key, .. }) => key,
            other => panic!("expected a scenario error, got {other:?}"),
        }
    }

    #[test]
    fn issue_example_parses() {
        let s = parse(ISSUE_EXAMPLE).unwrap();
        match &s.plant {
            PlantSpec::Arm {
                urdf, lock, tip, ..
            } => {
                assert_eq!(urdf, &PathBuf::from("/base/scen/../models/panda.urdf"));
                assert_eq!(lock.len(), 2);
                assert_eq!(tip.as_deref(), Some("panda_hand_tcp"));
            }
            _ => panic!(),
        }
        assert_eq!(s.controller.kind, ControllerKind::Sdre);
        let q = s
            .controller
            .q
            .as_ref()
            .unwrap()
            .to_matrix("f", "controller.Q", 14)
            .unwrap();
        assert_eq!(q[(0, 0)], 100.0);
        assert_eq!(q[(13, 13)], 1.0);
        assert_eq!(q[(0, 1)], 0.0);
        assert_eq!(s.sim.control_period, Some(0.001));
        assert_eq!(s.initial_q.len(), 7);
    }

    #[test]
    fn matrix_forms() {
        let rows = MatrixSpec::Rows(vec![vec![1.0, 2.0], vec![3.0, 4.0]]);
        let m = rows.to_matrix("f", "k", 2).unwrap();
        assert_eq!(m[(0, 1)], 2.0);
        assert_eq!(m[(1, 0)], 3.0);
        assert_eq!(
            MatrixSpec::Scalar(2.0).to_matrix("f", "k", 3).unwrap()[(2, 2)],
            2.0
        );
        let e = MatrixSpec::Diag(vec![1.0; 3])
            .to_matrix("f", "controller.R", 7)
            .unwrap_err();
        assert!(e.to_string().contains("controller.R") && e.to_string().contains("expected 7"));
    }

    #[test]
    fn unknown_and_missing_keys_are_named() {
        assert_eq!(
            err_key(&ISSUE_EXAMPLE.replace("step = 0.001", "stepp = 0.001")),
            "sim.stepp"
        );
        assert_eq!(
            err_key(&ISSUE_EXAMPLE.replace("kind = \"sdre\"", "")),
            "controller.kind"
        );
        assert_eq!(
            err_key(&ISSUE_EXAMPLE.replace("duration = 5.0", "")),
            "sim.duration"
        );
        assert_eq!(
            err_key(&ISSUE_EXAMPLE.replace("R = [", "RR = [")),
            "controller.RR"
        );
        assert_eq!(
            err_key(&ISSUE_EXAMPLE.replace("Q = [100,", "Q = [nan,")),
            "controller.Q[0]"
        );
        assert_eq!(
            err_key(&ISSUE_EXAMPLE.replace("\"sdre\"", "\"mpc\"")),
            "controller.kind"
        );
        assert_eq!(err_key(&ISSUE_EXAMPLE.replace("[sim]", "[simm]")), "simm");
    }

    #[test]
    fn vehicle_mixer_force_and_dynamics_are_checked() {
        let veh = ISSUE_EXAMPLE
            .lines()
            .filter(|l| !l.starts_with("urdf") && !l.starts_with("lock") && !l.starts_with("tip"))
            .collect::<Vec<_>>()
            .join("\n")
            .replace("[plant]", "[plant]\nvehicle = \"v.toml\"");
        let s = parse(&veh).unwrap();
        assert!(matches!(
            &s.plant,
            PlantSpec::Vehicle { mixer_force, dynamics, .. }
                if mixer_force == "body" && dynamics == "rigid_body"
        ));
        let ok = veh.replace(
            "[plant]",
            "[plant]\nmixer_force = \"world_unrotated\"\ndynamics = \"hover\"",
        );
        assert!(matches!(
            &parse(&ok).unwrap().plant,
            PlantSpec::Vehicle { mixer_force, dynamics, .. }
                if mixer_force == "world_unrotated" && dynamics == "hover"
        ));
        let bad = veh.replace("[plant]", "[plant]\nmixer_force = \"world\"");
        assert_eq!(err_key(&bad), "plant.mixer_force");
        let bad = veh.replace("[plant]", "[plant]\ndynamics = \"sdc\"");
        assert_eq!(err_key(&bad), "plant.dynamics");
        let arm = ISSUE_EXAMPLE.replace("[plant]", "[plant]\ndynamics = \"hover\"");
        assert_eq!(err_key(&arm), "plant.dynamics");
    }

    #[test]
    fn overrides_apply_and_are_checked() {
        let s = Scenario::parse_str(
            ISSUE_EXAMPLE,
            "t",
            Path::new("."),
            &["sim.duration=0.5".into(), "controller.kind=lqr".into()],
        )
        .unwrap();
        assert_eq!(s.sim.duration, 0.5);
        assert_eq!(s.controller.kind, ControllerKind::Lqr);
        let e = Scenario::parse_str(ISSUE_EXAMPLE, "t", Path::new("."), &["sim.bogus=1".into()]);
        assert!(matches!(e, Err(SimError::Scenario { key, .. }) if key == "sim.bogus"));
    }
}

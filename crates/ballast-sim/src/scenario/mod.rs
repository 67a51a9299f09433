//! Scenario files (TOML). Every key is documented in `docs/scenarios.md`.
//!
//! One typed schema, read once: the text is bounded and parsed into a TOML table
//! (`text::parse_toml`), `KEY=VALUE` overrides edit that table ([`apply_override`]: `ballast
//! run --set`, `sweep --param`, `--sample`, `--replay`), and `serde` reads it into the schema
//! (`schema::RawScenario` and its tables, `#[serde(deny_unknown_fields)]`), so an override is
//! checked exactly like the file. Each table's `build` then checks what types cannot (one of
//! `urdf` / `vehicle`, positive times, `Q` and `R` present) and fills the defaults. Sizes are
//! checked against the loaded plant by [`MatrixSpec::to_matrix`] and [`check_len`] (the joint
//! count is only known then). Every error names the dotted key at fault (`controller.Q`,
//! `initial.q[3]`), with the wording of `value` (see there for how keys are tracked).
//!
//! Files: `schema` (the top level and the key list of the docs), `plant` / `arm` / `vehicle`,
//! `controller`, `state` (`[initial]`, `[target]`), `settings` (`[sim]`: `SimSettings` and its checks), `warn` (keys without
//! effect), `text` (text → table, overrides, names), `value` (leaf values and their errors).

mod arm;
mod controller;
mod plant;
mod schema;
mod settings;
mod state;
mod text;
mod truth;
mod value;
mod vehicle;
mod warn;

pub use arm::{check_joint_limits, JointLimitPolicy, UNLIMITED_JOINT_BOUND};
pub use controller::{ControllerKind, ControllerSpec, InputLimits, MatrixSpec};
pub use plant::PlantSpec;
pub use schema::schema_keys;
pub use settings::{IntegratorKind, SimSettings};
pub use state::{check_len, TargetSpec};
pub use text::apply_override;
pub use vehicle::VehicleDynamics;

use crate::limits::Limits;
use crate::SimError;
use std::path::Path;
use toml::Table;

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
    /// Simulation settings (the `[sim]` table).
    pub sim: SimSettings,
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
        text::parse_toml(&text, &path.display().to_string())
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
            text::check_name(&s.file, "name (the file stem)", &s.name)?;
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
        let mut table = text::parse_toml(text, file)?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        Self::from_parsed(table, file, base)
    }

    /// The table read into the schema, each part checked and completed with its defaults.
    fn from_parsed(table: Table, file: &str, base: &Path) -> Result<Scenario, SimError> {
        let top = schema::read(file, table)?;
        let name = top.value.name.clone().map(|n| n.0).unwrap_or_default();
        if !name.is_empty() {
            text::check_name(file, "name", &name)?;
        }
        // The tables' types first, in the reference's order (their contents come later).
        let raw = &top.value;
        let types = [
            raw.plant.as_ref().map(|t| t.expect_table(file, "plant")),
            raw.controller
                .as_ref()
                .map(|t| t.expect_table(file, "controller")),
            raw.initial
                .as_ref()
                .map(|t| t.expect_table(file, "initial")),
            raw.target.as_ref().map(|t| t.expect_table(file, "target")),
            raw.sim.as_ref().map(|t| t.expect_table(file, "sim")),
            raw.truth.as_ref().map(|t| t.expect_table(file, "truth")),
        ];
        for checked in types {
            checked.transpose()?;
        }
        top.finish(file, "")?;
        let raw = top.value;
        let missing = |k: &str| SimError::Scenario {
            file: file.to_string(),
            key: format!("[{k}]"),
            reason: "missing required table".into(),
        };
        let plant = raw.plant.ok_or_else(|| missing("plant"))?;
        let controller = raw.controller.ok_or_else(|| missing("controller"))?;
        let initial = raw.initial.ok_or_else(|| missing("initial"))?;
        let target = raw.target.ok_or_else(|| missing("target"))?;
        let sim = raw.sim.ok_or_else(|| missing("sim"))?;

        let plant = plant.get(file, "plant")?;
        let (spec, joint_limits) = plant::build(file, base, plant.value.clone())?;
        plant.finish(file, "plant")?;
        let plant = spec;
        let vehicle = matches!(plant, PlantSpec::Vehicle { .. });
        let truth = raw
            .truth
            .map(|t| truth::read(file, t, vehicle))
            .transpose()?;
        let controller = controller.get(file, "controller")?;
        let mut warnings = warn::inert_keys(&controller.value, vehicle);
        let controller = controller::build(file, controller)?;
        let initial = initial.get(file, "initial")?;
        initial.finish(file, "initial")?;
        let initial_q = initial.value.q.0;
        let initial_qd = initial.value.qd.map(|v| v.0);
        let target = target.get(file, "target")?;
        let target_spec = state::target(file, target.value.clone())?;
        target.finish(file, "target")?;
        let target = target_spec;
        let sim = sim.get(file, "sim")?;
        let period_warnings = settings::check(file, &sim.value)?;
        sim.finish(file, "sim")?;
        let sim = sim.value;
        warnings.extend(period_warnings);
        state::check_divergence(
            file,
            &initial_q,
            initial_qd.as_deref(),
            &target,
            sim.divergence_limit,
        )?;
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
mod tests;
#[cfg(test)]
mod truth_tests;

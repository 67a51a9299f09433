//! The scenario schema's top level, its reading, and its key list.
//!
//! Contract: [`RawScenario`] is the whole file as written: `name` and the tables `[plant]`,
//! `[controller]`, `[initial]`, `[target]`, `[sim]` (required, checked by the caller) and
//! `[truth]` (optional), each read when its turn comes ([`Lazy`]); every table is a `#[serde(deny_unknown_fields)]` struct of its own
//! file. [`read`] turns a serde error into `SimError::Scenario` naming the dotted key.
//! [`schema_keys`] lists every key from the derived schemas themselves: it is the source of
//! the key tables in `docs/scenarios.md` (a test checks them).

use super::controller::RawController;
use super::plant::RawPlant;
use super::settings::SimSettings;
use super::state::{RawInitial, RawTarget};
use super::truth::RawTruth;
use super::value::{fields, from_value, wrap_datetimes, Lazy, Section, Text};
use crate::SimError;
use serde::Deserialize;
use toml::{Table, Value};

/// Schema of a scenario file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub name: Option<Text>,
    pub plant: Option<Lazy<Section<RawPlant>>>,
    pub controller: Option<Lazy<Section<RawController>>>,
    pub initial: Option<Lazy<Section<RawInitial>>>,
    pub target: Option<Lazy<Section<RawTarget>>>,
    pub sim: Option<Lazy<Section<SimSettings>>>,
    /// Its schema is the plant family's (`super::truth::read`).
    pub truth: Option<Lazy<RawTruth>>,
}

/// `table` read into the schema (the tables themselves are read when the caller asks, in the
/// reference's order: `[plant]`, `[truth]`, `[controller]`, `[initial]`, `[target]`,
/// `[sim]`); an error names `file` and the dotted key.
pub(super) fn read(file: &str, table: Table) -> Result<Section<RawScenario>, SimError> {
    let mut doc = Value::Table(table);
    wrap_datetimes(&mut doc);
    from_value(doc).map_err(|(key, reason)| SimError::Scenario {
        file: file.to_string(),
        key,
        reason,
    })
}

/// Every key of the scenario schema, per table: `("", [name, plant, …])` for the top level,
/// then `("plant", [urdf, vehicle, …])`, `("controller", …)`, `("initial", …)`,
/// `("target", …)`, `("sim", …)` and `("truth", …)` (arm keys, then vehicle keys), each in
/// declaration order.
pub fn schema_keys() -> Vec<(&'static str, Vec<&'static str>)> {
    vec![
        ("", fields::<RawScenario>().to_vec()),
        ("plant", fields::<RawPlant>().to_vec()),
        ("controller", fields::<RawController>().to_vec()),
        ("initial", fields::<RawInitial>().to_vec()),
        ("target", fields::<RawTarget>().to_vec()),
        ("sim", fields::<SimSettings>().to_vec()),
        ("truth", super::truth::keys()),
    ]
}

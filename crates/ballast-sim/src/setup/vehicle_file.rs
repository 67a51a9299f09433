//! Vehicle files (TOML) to the typed models of `ballast-multirotor`, which does no file I/O.
//!
//! Contract: two formats, told apart by a top-level `urdf` key ([`is_multibody_vehicle`]):
//! - the parametric multirotor, [`VehicleParams`] (`models/hexacopter.toml`): every key of the
//!   struct, `name`, `propeller_radius` and `first_rotor_spin` optional;
//! - the multibody vehicle, [`MultibodyVehicleFile`] (`models/aerial-manipulator.toml`):
//!   `urdf = "…"` (relative to the file) and 1 to [`MAX_ROTORS`] `[[rotor]]` tables
//!   ([`RotorSpec`]).
//!
//! Unknown keys are errors naming the key. The text is bounded before the parser runs (at most
//! `max_bytes` bytes read, see `crate::input`; at most [`MAX_TOML_LINES`] lines); a syntax error
//! is [`SimError::Toml`] (`Toml: `path`: <parser message naming the key> (line, column)` and the
//! caret diagram); a value out of range is the model's `MultirotorError`
//! ([`SimError::Multirotor`], the key named).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ballast_dynamics::{LoadOptions, Model};
use ballast_multirotor::aerial::{resolve_rotors, MAX_ROTORS};
use ballast_multirotor::VehicleParams;
use ballast_multirotor::{AerialManipulator, AllocationStrategy, MultirotorError, RotorSpec};
use nalgebra::Vector3;
use serde::Deserialize;

pub use crate::input::MAX_TOML_LINES;
use crate::SimError;

/// A multibody vehicle file: `urdf = "…"` (airframe + arm, loaded on a floating base; relative to
/// the file) and `[[rotor]]` entries. Unknown keys are errors.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultibodyVehicleFile {
    /// Free text name.
    #[serde(default)]
    pub name: String,
    /// URDF path (relative to the vehicle file).
    pub urdf: String,
    /// Gravity constant g > 0, m/s² along −Z (default 9.81).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// The rotors.
    pub rotor: Vec<RotorSpec>,
}

fn default_gravity() -> f64 {
    9.81
}

/// True if the TOML text is a multibody vehicle (has a top-level `urdf` key), false for the
/// parametric format of [`VehicleParams`] (or text that is not TOML).
pub fn is_multibody_vehicle(text: &str) -> bool {
    let text = text.trim_end();
    if text.matches('\n').count() + 1 > MAX_TOML_LINES {
        return false;
    }
    text.parse::<toml::Table>()
        .map(|t| t.contains_key("urdf"))
        .unwrap_or(false)
}

/// The text without its trailing whitespace, refused above [`MAX_TOML_LINES`] lines (the TOML
/// parser's memory grows by about 50 bytes per line).
fn bounded<'a>(s: &'a str, path: &str, why: &str) -> Result<&'a str, SimError> {
    let s = s.trim_end();
    let lines = s.matches('\n').count() + 1;
    if lines > MAX_TOML_LINES {
        return Err(SimError::Toml {
            path: path.to_string(),
            message: format!("{lines} lines; a TOML file may have at most {MAX_TOML_LINES}{why}"),
        });
    }
    Ok(s)
}

impl MultibodyVehicleFile {
    /// Parse and check the keys (the rotors' ranges are checked by
    /// `ballast_multirotor::aerial::resolve_rotors`).
    pub fn from_toml_str(s: &str, path: &str) -> Result<Self, SimError> {
        let s = bounded(s, path, "")?;
        let f: MultibodyVehicleFile = toml::from_str(s).map_err(|e| SimError::Toml {
            path: path.to_string(),
            message: e.message().replace('\n', " "),
        })?;
        if f.rotor.is_empty() || f.rotor.len() > MAX_ROTORS {
            return Err(MultirotorError::InvalidRotor {
                index: 0,
                key: "rotor",
                reason: format!(
                    "{} [[rotor]] entries; give 1 to {MAX_ROTORS}",
                    f.rotor.len()
                ),
            }
            .into());
        }
        if !(f.gravity.is_finite() && f.gravity > 0.0) {
            return Err(MultirotorError::InvalidParam {
                key: "gravity",
                value: format!("{}", f.gravity),
                reason: "must be > 0 m/s^2",
            }
            .into());
        }
        Ok(f)
    }

    /// Read a file of at most `max_bytes` bytes (see [`MultibodyVehicleFile::from_toml_str`]).
    pub fn from_toml_file(path: &Path, max_bytes: u64) -> Result<Self, SimError> {
        let text = crate::input::read_path(path, max_bytes)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The URDF path resolved against the directory of the vehicle file `file`.
    pub fn urdf_path(&self, file: &Path) -> PathBuf {
        file.parent().unwrap_or(Path::new(".")).join(&self.urdf)
    }
}

/// The parser's message first (naming the key), then where, then the caret diagram on the lines
/// below: `unknown field `x`, expected ... (TOML parse error at line 2, column 1)\n  |\n2 | ...`.
fn toml_message(e: &toml::de::Error) -> String {
    let full = e.to_string();
    let msg = e.message().trim();
    let body = full.trim_end().strip_suffix(msg).unwrap_or("").trim_end();
    match body.split_once('\n') {
        Some((location, diagram)) if !msg.is_empty() => {
            format!(
                "{} ({})\n{diagram}",
                msg.replace('\n', " "),
                location.trim()
            )
        }
        _ => full.trim_end().to_string(),
    }
}

/// Parse a parametric vehicle (unknown keys are errors naming the key) and validate it;
/// `path` names the text in messages (`<string>` when there is no file).
pub fn parse_vehicle_params(s: &str, path: &str) -> Result<VehicleParams, SimError> {
    let s = bounded(s, path, " (the parser needs about 50 bytes per line)")?;
    let p: VehicleParams = toml::from_str(s).map_err(|e| SimError::Toml {
        path: path.to_string(),
        message: toml_message(&e),
    })?;
    p.validate()?;
    Ok(p)
}

/// Read a parametric vehicle file of at most `max_bytes` bytes (see [`parse_vehicle_params`]).
pub fn read_vehicle_params(path: &Path, max_bytes: u64) -> Result<VehicleParams, SimError> {
    let text = crate::input::read_path(path, max_bytes)?;
    parse_vehicle_params(&text, &path.display().to_string())
}

/// The parametric vehicle as TOML (read back by [`parse_vehicle_params`]).
pub fn vehicle_params_to_toml(p: &VehicleParams) -> String {
    toml::to_string(p).unwrap_or_default()
}

/// Load a multibody vehicle file: its URDF on a floating base with gravity (0, 0, −g), then the
/// rotors, then the plant. Returns the plant, the file and the URDF loader's warnings.
pub fn load_aerial_manipulator(
    path: &Path,
    strategy: AllocationStrategy,
    max_bytes: u64,
) -> Result<(AerialManipulator, MultibodyVehicleFile, Vec<String>), SimError> {
    let file = MultibodyVehicleFile::from_toml_file(path, max_bytes)?;
    let urdf = file.urdf_path(path);
    crate::input::check_file(&urdf, max_bytes)?;
    let opts = LoadOptions {
        floating_base: true,
        gravity: Vector3::new(0.0, 0.0, -file.gravity),
        ..Default::default()
    };
    let loaded = Model::from_urdf_file(&urdf, &opts)?;
    let warnings = loaded.warnings.iter().map(|w| w.to_string()).collect();
    let model = Arc::new(loaded.model);
    let rotors = resolve_rotors(&model, &file.rotor)?;
    let plant = AerialManipulator::new(model, rotors, strategy, file.gravity)?;
    Ok((plant, file, warnings))
}

/// The message of a vehicle-file error inside a scenario error: a model error without the
/// `Multirotor: ` wrapper (as the vehicle file's own message).
pub(super) fn reason(e: &SimError) -> String {
    match e {
        SimError::Multirotor(m) => m.to_string(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ballast_multirotor::Spin;

    fn models() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
    }

    #[test]
    fn blank_lines_inside_a_vehicle_file_are_bounded() {
        let text = format!("mass = 1.0\n{}g = 9.81\n", "\n".repeat(MAX_TOML_LINES + 1));
        let e = parse_vehicle_params(&text, "<string>").unwrap_err();
        assert_eq!(e.variant_name(), "Toml");
        assert!(e.to_string().contains("lines"), "{e}");
    }

    #[test]
    fn unknown_key_is_an_error_naming_it() {
        let mut s = vehicle_params_to_toml(&VehicleParams::default());
        s.push_str("\nmass_typo = 3.0\n");
        let e = parse_vehicle_params(&s, "<string>").unwrap_err();
        assert_eq!(e.variant_name(), "Toml");
        assert!(
            e.to_string()
                .starts_with("Toml: `<string>`: unknown field `mass_typo`"),
            "{e}"
        );
    }

    #[test]
    fn an_invalid_value_is_the_models_error_naming_the_key() {
        let s =
            vehicle_params_to_toml(&VehicleParams::default()).replace("mass = 1.2", "mass = -1.0");
        let e = parse_vehicle_params(&s, "<string>").unwrap_err();
        assert!(
            matches!(
                e,
                SimError::Multirotor(MultirotorError::InvalidParam { key: "mass", .. })
            ),
            "{e}"
        );
        assert!(
            reason(&e).starts_with("InvalidParam: `mass`"),
            "{}",
            reason(&e)
        );
    }

    #[test]
    fn roundtrip_toml() {
        let p = VehicleParams::default();
        let q = parse_vehicle_params(&vehicle_params_to_toml(&p), "<string>").unwrap();
        assert_eq!(p, q);
    }

    #[test]
    fn a_missing_file_is_named() {
        let e = read_vehicle_params(&models().join("missing.toml"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("missing.toml"), "{e}");
    }

    #[test]
    fn model_file_is_the_default_vehicle() {
        let p = read_vehicle_params(&models().join("hexacopter.toml"), 1 << 20).unwrap();
        let d = VehicleParams::default();
        // The file writes pi/6 and 2970 rpm in rad/s to 16 digits: equal to 1e-12 relative.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        assert!(close(p.alpha, d.alpha) && close(p.beta, d.beta));
        assert!(close(p.omega_max, d.omega_max) && close(p.omega_min, d.omega_min));
        assert_eq!(p.inertia, d.inertia);
        assert_eq!(
            (p.mass, p.lift_k, p.drag_k, p.arm_length),
            (d.mass, d.lift_k, d.drag_k, d.arm_length)
        );
        assert_eq!(p.drag_f, d.drag_f);
        assert_eq!(p.rotor_count, 6);
        assert_eq!(p.first_rotor_spin, Spin::Cw);
    }

    #[test]
    fn vehicle_files_are_told_apart_and_bad_rotors_named() {
        let hex = std::fs::read_to_string(models().join("hexacopter.toml")).unwrap();
        let am = std::fs::read_to_string(models().join("aerial-manipulator.toml")).unwrap();
        assert!(!is_multibody_vehicle(&hex));
        assert!(is_multibody_vehicle(&am));
        assert!(parse_vehicle_params(&hex, "hex").is_ok());
        let f = MultibodyVehicleFile::from_toml_str(&am, "am").unwrap();
        assert_eq!(f.rotor.len(), 6);
        assert_eq!(f.rotor[1].spin, Spin::Ccw);
        // Unknown key, no rotors, a frame that moves with the arm, a bad band.
        let e = MultibodyVehicleFile::from_toml_str(
            &am.replace("spin = \"cw\"", "spinn = \"cw\""),
            "x",
        )
        .unwrap_err();
        assert!(e.to_string().contains("spinn"), "{e}");
        let e =
            MultibodyVehicleFile::from_toml_str("urdf = \"a.urdf\"\nrotor = []", "x").unwrap_err();
        assert!(
            matches!(
                e,
                SimError::Multirotor(MultirotorError::InvalidRotor { index: 0, .. })
            ),
            "{e}"
        );
        let dir = std::env::temp_dir().join(format!("ballast-vehicle-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(
            models().join("aerial-manipulator.urdf"),
            dir.join("aerial-manipulator.urdf"),
        )
        .unwrap();
        let load = |text: &str| {
            std::fs::write(dir.join("v.toml"), text).unwrap();
            load_aerial_manipulator(&dir.join("v.toml"), AllocationStrategy::Clip, 1 << 24)
        };
        let (plant, file, _) = load(&am).unwrap();
        assert_eq!((plant.rotors().len(), plant.joint_count()), (6, 3));
        assert_eq!(file.gravity, 9.81);
        let e = load(&am.replacen("frame = \"rotor_1\"", "frame = \"arm_fore\"", 1)).unwrap_err();
        assert!(
            e.to_string().contains("rotor 1") && e.to_string().contains("moves"),
            "{e}"
        );
        let e = load(&am.replacen("omega_min = 209.43951023931953", "omega_min = 500.0", 1))
            .unwrap_err();
        assert!(
            e.to_string().contains("rotor 1") && e.to_string().contains("omega_max"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

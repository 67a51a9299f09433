//! Vehicle parameters ([`VehicleParams`]): defaults are the paper's Table 1 with the rotor-speed band
//! resolved as documented in `docs/multirotor.md`; other vehicles load from TOML.

use crate::MultirotorError;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Spin direction of rotor 1 seen from above along its own thrust axis; rotors alternate.
///
/// The aerodynamic reaction torque on the body is opposite to the spin: a rotor spinning clockwise
/// (negative about its thrust axis `z_i`) pushes the body with `+k_ψ ω² z_i`. The paper's drag matrix
/// H = [R_P3,1, −R_P3,2, …] (eq. 42) is therefore rotor 1 = [`Spin::Cw`] (the default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spin {
    /// Clockwise about the thrust axis: drag torque `+k_ψ ω² z_i` on the body.
    Cw,
    /// Counter-clockwise: drag torque `−k_ψ ω² z_i`.
    Ccw,
}

/// Physical parameters of a tilted-rotor multirotor (SI units, angles in rad).
///
/// Frames: world Z up, gravity `−g e3`; body x along arm 1, z up. Rotor `i` (1-based) sits at
/// `L (cos λ_i, sin λ_i, 0)`, λ_i = (i−1)·2π/n, with frame R_P,i = Rz(λ_i) Rx(α_i) Ry(β),
/// α_i = (−1)^(i−1) α.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Free text name.
    #[serde(default)]
    pub name: String,
    /// Total mass m, kg.
    pub mass: f64,
    /// Principal moments [Ixx, Iyy, Izz] in the body frame, kg m².
    pub inertia: [f64; 3],
    /// Distance L from the centre of mass to each rotor, m.
    pub arm_length: f64,
    /// Propeller radius, m (informational; not used by the models).
    #[serde(default)]
    pub propeller_radius: f64,
    /// Number of rotors n.
    pub rotor_count: usize,
    /// Tilt α about the arm, rad (alternating sign, α_i = (−1)^(i−1) α).
    pub alpha: f64,
    /// Tilt β about the rotor's y_2 axis (outward), rad.
    pub beta: f64,
    /// Lift constant k: thrust T_i = k ω_i², N s²/rad².
    pub lift_k: f64,
    /// Drag constant k_ψ: reaction torque k_ψ ω_i², N m s²/rad².
    pub drag_k: f64,
    /// Translational drag D_f = diag(Dx, Dy, Dz) on the world velocity, kg/s.
    pub drag_f: [f64; 3],
    /// Lower rotor-speed bound ω_min ≥ 0, rad/s.
    pub omega_min: f64,
    /// Upper rotor-speed bound ω_max > ω_min, rad/s.
    pub omega_max: f64,
    /// Gravity constant g > 0, m/s² (acts along −Z world).
    pub gravity: f64,
    /// Spin of rotor 1 (see [`Spin`]); default `cw` = the paper's H.
    #[serde(default = "default_spin")]
    pub first_rotor_spin: Spin,
}

fn default_spin() -> Spin {
    Spin::Cw
}

/// rad/s → rpm.
pub fn rad_s_to_rpm(w: f64) -> f64 {
    w * 60.0 / (2.0 * PI)
}

/// rpm → rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * 2.0 * PI / 60.0
}

impl Default for VehicleParams {
    /// The paper's Table 1 hexacopter. Rotor band: ω_min = 282.83 rad/s (Table 1's "ω_max", = 2700
    /// rpm) and ω_max = 2970 rpm ≈ 311.02 rad/s (the text's band); see `docs/multirotor.md`.
    fn default() -> Self {
        VehicleParams {
            name: "hexacopter (paper Table 1)".to_string(),
            mass: 1.2,
            inertia: [7e-3, 7.3e-3, 3.3e-3],
            arm_length: 0.2,
            propeller_radius: 0.125,
            rotor_count: 6,
            alpha: PI / 6.0,
            beta: PI / 6.0,
            lift_k: 2.98e-5,
            drag_k: 1.14e-6,
            drag_f: [0.25, 0.25, 0.25],
            omega_min: 282.83,
            omega_max: rpm_to_rad_s(2970.0),
            gravity: 9.81,
            first_rotor_spin: Spin::Cw,
        }
    }
}

fn check(key: &'static str, v: f64, ok: bool, reason: &'static str) -> Result<(), MultirotorError> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(MultirotorError::InvalidParam {
            key,
            value: format!("{v}"),
            reason,
        })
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

impl VehicleParams {
    /// Parse a TOML document (unknown keys are errors naming the key) and validate it.
    pub fn from_toml_str(s: &str) -> Result<Self, MultirotorError> {
        Self::parse(s, "<string>")
    }

    /// Read and parse a TOML file (see [`VehicleParams::from_toml_str`]).
    pub fn from_toml_file(path: impl AsRef<std::path::Path>) -> Result<Self, MultirotorError> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|e| MultirotorError::Io {
            path: p.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text, &p.display().to_string())
    }

    fn parse(s: &str, path: &str) -> Result<Self, MultirotorError> {
        // Trailing whitespace is cut, and the line count bounded, before the TOML parser runs
        // (its memory grows by about 50 bytes per line).
        let s = s.trim_end();
        let lines = s.matches('\n').count() + 1;
        if lines > MAX_TOML_LINES {
            return Err(MultirotorError::Toml {
                path: path.to_string(),
                message: format!(
                    "{lines} lines; a TOML file may have at most {MAX_TOML_LINES} (the parser \
                     needs about 50 bytes per line)"
                ),
            });
        }
        let p: VehicleParams = toml::from_str(s).map_err(|e| MultirotorError::Toml {
            path: path.to_string(),
            message: toml_message(&e),
        })?;
        p.validate()?;
        Ok(p)
    }

    /// Serialize to TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Check every parameter's range; the error names the key.
    pub fn validate(&self) -> Result<(), MultirotorError> {
        check("mass", self.mass, self.mass > 0.0, "must be > 0 kg")?;
        for (key, v) in [
            ("inertia[0]", self.inertia[0]),
            ("inertia[1]", self.inertia[1]),
            ("inertia[2]", self.inertia[2]),
        ] {
            check(key, v, v > 0.0, "principal moments must be > 0 kg m^2")?;
        }
        let [a, b, c] = self.inertia;
        let tri = a + b >= c && b + c >= a && a + c >= b;
        check(
            "inertia",
            a + b + c,
            tri,
            "principal moments violate the triangle inequality",
        )?;
        check(
            "arm_length",
            self.arm_length,
            self.arm_length > 0.0,
            "must be > 0 m",
        )?;
        check(
            "propeller_radius",
            self.propeller_radius,
            self.propeller_radius >= 0.0,
            "must be >= 0 m",
        )?;
        if !(1..=64).contains(&self.rotor_count) {
            return Err(MultirotorError::InvalidParam {
                key: "rotor_count",
                value: self.rotor_count.to_string(),
                reason: "must be in 1..=64",
            });
        }
        check(
            "alpha",
            self.alpha,
            self.alpha.abs() < PI / 2.0,
            "|alpha| must be < pi/2",
        )?;
        check(
            "beta",
            self.beta,
            self.beta.abs() < PI / 2.0,
            "|beta| must be < pi/2",
        )?;
        check(
            "lift_k",
            self.lift_k,
            self.lift_k > 0.0,
            "must be > 0 N s^2/rad^2",
        )?;
        check(
            "drag_k",
            self.drag_k,
            self.drag_k >= 0.0,
            "must be >= 0 N m s^2/rad^2",
        )?;
        for (key, v) in [
            ("drag_f[0]", self.drag_f[0]),
            ("drag_f[1]", self.drag_f[1]),
            ("drag_f[2]", self.drag_f[2]),
        ] {
            check(key, v, v >= 0.0, "must be >= 0 kg/s")?;
        }
        check(
            "omega_min",
            self.omega_min,
            self.omega_min >= 0.0,
            "must be >= 0 rad/s",
        )?;
        check(
            "omega_max",
            self.omega_max,
            self.omega_max > self.omega_min,
            "must be > omega_min (rad/s)",
        )?;
        check(
            "gravity",
            self.gravity,
            self.gravity > 0.0,
            "must be > 0 m/s^2",
        )?;
        Ok(())
    }

    /// The drag-torque sign s_i ∈ {+1, −1} of rotor `i` (0-based): the body feels `s_i k_ψ ω² z_i`.
    pub fn drag_sign(&self, i: usize) -> f64 {
        let first = match self.first_rotor_spin {
            Spin::Cw => 1.0,
            Spin::Ccw => -1.0,
        };
        if i.is_multiple_of(2) {
            first
        } else {
            -first
        }
    }

    /// Arm angle λ_i = i·2π/n of rotor `i` (0-based), rad.
    pub fn arm_angle(&self, i: usize) -> f64 {
        i as f64 * 2.0 * PI / self.rotor_count as f64
    }

    /// Tilt α_i = (−1)^i α of rotor `i` (0-based), rad.
    pub fn alpha_i(&self, i: usize) -> f64 {
        if i.is_multiple_of(2) {
            self.alpha
        } else {
            -self.alpha
        }
    }
}

/// Most lines a TOML file (vehicle or scenario) may have: the parser takes about 50 bytes of
/// memory per line, so this keeps a hostile file of blank lines near 50 MB.
pub const MAX_TOML_LINES: usize = 1_000_000;

#[cfg(test)]
mod tests {
    #[test]
    fn blank_lines_inside_a_vehicle_file_are_bounded() {
        let text = format!("mass = 1.0\n{}g = 9.81\n", "\n".repeat(MAX_TOML_LINES + 1));
        let e = VehicleParams::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("lines"), "{e}");
    }

    use super::*;

    #[test]
    fn rpm_conversion_by_hand() {
        // 282.83 rad/s * 60 / (2 pi) = 16969.8 / 6.283185 = 2700.83 rpm.
        assert!((rad_s_to_rpm(282.83) - 2700.83).abs() < 0.01);
        // 2970 rpm * 2 pi / 60 = 311.018 rad/s.
        assert!((rpm_to_rad_s(2970.0) - 311.018).abs() < 1e-3);
    }

    #[test]
    fn unknown_key_is_an_error_naming_it() {
        let mut s = VehicleParams::default().to_toml_string();
        s.push_str("\nmass_typo = 3.0\n");
        let e = VehicleParams::from_toml_str(&s).unwrap_err();
        assert_eq!(e.variant_name(), "Toml");
        assert!(e.to_string().contains("mass_typo"), "{e}");
    }

    #[test]
    fn invalid_values_name_the_key() {
        let p = VehicleParams {
            omega_max: 100.0,
            ..VehicleParams::default()
        };
        let e = p.validate().unwrap_err();
        assert!(e.to_string().contains("omega_max"), "{e}");
        let mut p = VehicleParams::default();
        p.inertia[1] = -1.0;
        assert!(p.validate().unwrap_err().to_string().contains("inertia[1]"));
        let p = VehicleParams {
            mass: f64::NAN,
            ..VehicleParams::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("mass"));
    }

    #[test]
    fn roundtrip_toml() {
        let p = VehicleParams::default();
        let q = VehicleParams::from_toml_str(&p.to_toml_string()).unwrap();
        assert_eq!(p, q);
    }

    #[test]
    fn model_file_is_the_default_vehicle() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/hexacopter.toml");
        let p = VehicleParams::from_toml_file(path).unwrap();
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
}

//! Vehicle parameters ([`VehicleParams`]): defaults are the paper's Table 1 with the rotor-speed band
//! resolved as documented in `docs/multirotor.md`; other vehicles are read from TOML by
//! `ballast-sim` (`ballast_sim::setup::vehicle_file`) into this struct.

use crate::MultirotorError;
use std::f64::consts::PI;

/// Spin direction of rotor 1 seen from above along its own thrust axis; rotors alternate.
///
/// The aerodynamic reaction torque on the body is opposite to the spin: a rotor spinning clockwise
/// (negative about its thrust axis `z_i`) pushes the body with `+k_ψ ω² z_i`. The paper's drag matrix
/// H = [R_P3,1, −R_P3,2, …] (eq. 42) is therefore rotor 1 = [`Spin::Cw`] (the default).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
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
///
/// With the `serde` feature it (de)serializes as the parametric vehicle file (unknown keys are
/// errors; reading the file is `ballast-sim`'s).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct VehicleParams {
    /// Free text name.
    #[cfg_attr(feature = "serde", serde(default))]
    pub name: String,
    /// Total mass m, kg.
    pub mass: f64,
    /// Principal moments [Ixx, Iyy, Izz] in the body frame, kg m².
    pub inertia: [f64; 3],
    /// Distance L from the centre of mass to each rotor, m.
    pub arm_length: f64,
    /// Propeller radius, m (informational; not used by the models).
    #[cfg_attr(feature = "serde", serde(default))]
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
    #[cfg_attr(feature = "serde", serde(default = "default_spin"))]
    pub first_rotor_spin: Spin,
}

#[cfg(feature = "serde")]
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

impl VehicleParams {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpm_conversion_by_hand() {
        // 282.83 rad/s * 60 / (2 pi) = 16969.8 / 6.283185 = 2700.83 rpm.
        assert!((rad_s_to_rpm(282.83) - 2700.83).abs() < 0.01);
        // 2970 rpm * 2 pi / 60 = 311.018 rad/s.
        assert!((rpm_to_rad_s(2970.0) - 311.018).abs() < 1e-3);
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
}

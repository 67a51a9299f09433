//! The rotors of a multibody vehicle: a list of [`RotorSpec`] (a URDF frame welded to the base,
//! or a position and axis in the base frame) resolved against the floating-base model into
//! [`Rotor`]s, and their allocation matrix.
//!
//! Contract: rotor i at r_i (base frame, m) with unit thrust axis z_i, lift k_i (N s²/rad²),
//! drag k_ψ,i (N m s²/rad²) and spin s_i (+1 `cw`) contributes the base wrench column
//!
//! ```text
//!   M_X[:, i] = [k_i z_i;  k_i r_i × z_i + s_i k_ψ,i z_i]   per unit ω_i²
//! ```
//!
//! (the paper's M_X, eq. 40–42, for any layout). Every value is checked on resolution (finite,
//! k > 0, k_ψ ≥ 0, 0 ≤ ω_min < ω_max); errors are `MultirotorError::InvalidRotor` with the
//! 1-based rotor number and the key at fault.

use ballast_dynamics::{self as dynamics, Data, Model};
use nalgebra::{DMatrix, Vector3, Vector6};

use crate::{MultirotorError, Spin};

/// One rotor entry of a multibody vehicle (a `[[rotor]]` table of its file). Give `frame` (a
/// URDF link or joint frame welded to the base: position its origin, axis its z axis unless
/// `axis` is given) or `position` (base frame, m) with `axis`. With the `serde` feature it
/// deserializes from that table (unknown keys are errors).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct RotorSpec {
    /// URDF frame of the rotor (welded to the base link).
    #[cfg_attr(feature = "serde", serde(default))]
    pub frame: Option<String>,
    /// Rotor centre in the base frame, m.
    #[cfg_attr(feature = "serde", serde(default))]
    pub position: Option<[f64; 3]>,
    /// Thrust direction in the base frame (normalised here); default with `frame`: its z axis.
    #[cfg_attr(feature = "serde", serde(default))]
    pub axis: Option<[f64; 3]>,
    /// Spin seen along the thrust axis (`"cw"`: reaction torque +k_ψ ω² z).
    pub spin: Spin,
    /// Lift constant k, N s²/rad².
    pub lift_k: f64,
    /// Drag (reaction torque) constant k_ψ, N m s²/rad².
    pub drag_k: f64,
    /// Lowest rotor speed, rad/s (≥ 0).
    pub omega_min: f64,
    /// Highest rotor speed, rad/s (> omega_min).
    pub omega_max: f64,
}

/// Largest number of rotors accepted in a vehicle.
pub const MAX_ROTORS: usize = 64;

/// A resolved rotor: position and unit thrust axis in the base frame, constants, band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotor {
    /// Centre in the base frame, m.
    pub position: Vector3<f64>,
    /// Unit thrust axis in the base frame.
    pub axis: Vector3<f64>,
    /// +1 for `cw` (reaction torque +k_ψ ω² z), −1 for `ccw`.
    pub spin_sign: f64,
    /// Lift constant, N s²/rad².
    pub lift_k: f64,
    /// Drag constant, N m s²/rad².
    pub drag_k: f64,
    /// Speed band, rad/s.
    pub omega_min: f64,
    /// Speed band, rad/s.
    pub omega_max: f64,
}

impl Rotor {
    /// Base wrench [force; moment about the base origin] per unit ω², base frame.
    pub fn wrench_per_omega_sq(&self) -> Vector6<f64> {
        let f = self.axis * self.lift_k;
        let n = self.position.cross(&f) + self.axis * (self.spin_sign * self.drag_k);
        Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
    }
}

pub(crate) fn rotor_err(
    index: usize,
    key: &'static str,
    reason: impl Into<String>,
) -> MultirotorError {
    MultirotorError::InvalidRotor {
        index,
        key,
        reason: reason.into(),
    }
}

/// Resolve the rotor entries against a floating-base model (frames must be welded to the base:
/// their placement relative to the base may not depend on the joints). `index` in errors is
/// 1-based.
pub fn resolve_rotors(model: &Model, specs: &[RotorSpec]) -> Result<Vec<Rotor>, MultirotorError> {
    if !model.is_floating() {
        return Err(rotor_err(
            0,
            "urdf",
            "the model must be loaded with a floating base",
        ));
    }
    let mut d = Data::new(model);
    let q0 = model.neutral_configuration();
    let mut q1 = q0.clone();
    for i in 7..q1.len() {
        q1[i] = 0.3 + 0.1 * i as f64;
    }
    let mut out = Vec::with_capacity(specs.len());
    for (k, s) in specs.iter().enumerate() {
        let i = k + 1;
        let (mut pos, mut axis) = (None, None);
        if let Some(f) = &s.frame {
            let id = model
                .frame_id(f)
                .ok_or_else(|| rotor_err(i, "frame", format!("no frame `{f}` in the URDF")))?;
            let p0 = dynamics::frame_placement(model, &mut d, q0.as_slice(), id)
                .map_err(|e| rotor_err(i, "frame", e.to_string()))?;
            let (r0, t0) = (p0.rotation, p0.translation);
            let p1 = dynamics::frame_placement(model, &mut d, q1.as_slice(), id)
                .map_err(|e| rotor_err(i, "frame", e.to_string()))?;
            let (r1, t1) = (p1.rotation, p1.translation);
            if (t1 - t0).norm() > 1e-12 || (r1 - r0).norm() > 1e-12 {
                return Err(rotor_err(
                    i,
                    "frame",
                    format!("frame `{f}` moves with the arm's joints; a rotor must be welded to the base"),
                ));
            }
            pos = Some(t0);
            axis = Some(r0.column(2).into_owned());
        }
        if let Some(p) = s.position {
            if s.frame.is_some() {
                return Err(rotor_err(
                    i,
                    "position",
                    "give `frame` or `position`, not both",
                ));
            }
            pos = Some(Vector3::from(p));
        }
        if let Some(a) = s.axis {
            axis = Some(Vector3::from(a));
        }
        let pos =
            pos.ok_or_else(|| rotor_err(i, "position", "missing: give `frame` or `position`"))?;
        let axis = axis.ok_or_else(|| rotor_err(i, "axis", "missing (needed with `position`)"))?;
        if pos.iter().any(|v| !v.is_finite()) {
            return Err(rotor_err(i, "position", "must be finite"));
        }
        let an = axis.norm();
        if !(an.is_finite() && an > 1e-9) {
            return Err(rotor_err(i, "axis", "must be a finite non-zero vector"));
        }
        for (key, v, ok) in [
            ("lift_k", s.lift_k, s.lift_k > 0.0),
            ("drag_k", s.drag_k, s.drag_k >= 0.0),
            ("omega_min", s.omega_min, s.omega_min >= 0.0),
            ("omega_max", s.omega_max, s.omega_max > s.omega_min),
        ] {
            if !(v.is_finite() && ok) {
                return Err(rotor_err(
                    i,
                    key,
                    format!(
                        "{v}: need lift_k > 0, drag_k >= 0, 0 <= omega_min < omega_max (finite)"
                    ),
                ));
            }
        }
        out.push(Rotor {
            position: pos,
            axis: axis / an,
            spin_sign: if s.spin == Spin::Cw { 1.0 } else { -1.0 },
            lift_k: s.lift_k,
            drag_k: s.drag_k,
            omega_min: s.omega_min,
            omega_max: s.omega_max,
        });
    }
    Ok(out)
}

/// The allocation matrix M_X (6 × n) of a rotor list: column i = [`Rotor::wrench_per_omega_sq`].
pub fn rotor_allocation_matrix(rotors: &[Rotor]) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(6, rotors.len());
    for (i, r) in rotors.iter().enumerate() {
        m.set_column(i, &r.wrench_per_omega_sq());
    }
    m
}

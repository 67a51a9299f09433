//! Rotor geometry and the allocation matrix M_X (paper eqs. 40–42), computed from the definitions.
//!
//! Rotor `i` (0-based here; the paper counts from 1) sits at `p_i = L (cos λ_i, sin λ_i, 0)` in the
//! body frame with λ_i = i·2π/n. Its frame is R_P,i = Rz(λ_i) Rx(α_i) Ry(β) (proper rotations;
//! the paper's printed R2 has a sign typo in row 3), α_i = (−1)^i α. The thrust acts along
//! z_i = R_P,i e3 (the "R_P3,i" column). At unit ω_i² the rotor applies on the body
//!
//! ```text
//! F_i = k z_i,    τ_i = p_i × (k z_i) + s_i k_ψ z_i,
//! ```
//!
//! with the drag sign s_i of [`VehicleParams::drag_sign`] (+1 for rotor 1 by default, = the paper's H).
//! Column i of M_X is [F_i; τ_i], so `[F_B; τ_B] = M_X ω²`.

use crate::{MultirotorError, VehicleParams};
use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3, Vector6};

/// Rz(a): rotation about z (the paper's R1).
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rx(a): rotation about x (the paper's R2, with the proper +sin in row 3, column 2).
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Ry(a): rotation about y (the paper's R3).
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Geometry of one rotor in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorFrame {
    /// Arm angle λ_i, rad.
    pub lambda: f64,
    /// Tilt α_i, rad.
    pub alpha: f64,
    /// Rotor frame R_P,i = Rz(λ_i) Rx(α_i) Ry(β).
    pub rotation: Matrix3<f64>,
    /// Rotor position p_i, m.
    pub position: Vector3<f64>,
    /// Thrust axis z_i = R_P,i e3 (unit).
    pub axis: Vector3<f64>,
    /// Drag-torque sign s_i.
    pub drag_sign: f64,
}

/// Frame of rotor `i` (0-based).
pub fn rotor_frame(p: &VehicleParams, i: usize) -> RotorFrame {
    let lambda = p.arm_angle(i);
    let alpha = p.alpha_i(i);
    let rotation = rot_z(lambda) * rot_x(alpha) * rot_y(p.beta);
    RotorFrame {
        lambda,
        alpha,
        rotation,
        position: Vector3::new(lambda.cos(), lambda.sin(), 0.0) * p.arm_length,
        axis: rotation.column(2).into_owned(),
        drag_sign: p.drag_sign(i),
    }
}

/// Wrench [F; τ] of rotor `i` on the body at squared speed `omega_sq` (rad²/s²).
pub fn rotor_wrench(p: &VehicleParams, i: usize, omega_sq: f64) -> Vector6<f64> {
    let f = rotor_frame(p, i);
    let thrust = f.axis * (p.lift_k * omega_sq);
    let torque = f.position.cross(&thrust) + f.axis * (f.drag_sign * p.drag_k * omega_sq);
    Vector6::new(thrust.x, thrust.y, thrust.z, torque.x, torque.y, torque.z)
}

/// The allocation matrix M_X (6 × n): `[F_B; τ_B] = M_X ω²`.
pub fn allocation_matrix(p: &VehicleParams) -> DMatrix<f64> {
    let n = p.rotor_count;
    let mut m = DMatrix::zeros(6, n);
    for i in 0..n {
        m.set_column(i, &rotor_wrench(p, i, 1.0));
    }
    m
}

/// Singular values, rank and 2-norm condition number of M_X.
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationConditioning {
    /// Singular values, descending.
    pub singular_values: Vec<f64>,
    /// Numerical rank (σ_i > 1e-12 σ_max).
    pub rank: usize,
    /// σ_max / σ_min over the min(6, n) singular values (∞ when rank-deficient).
    pub condition_number: f64,
}

/// SVD-based conditioning of an allocation matrix.
pub fn conditioning(m: &DMatrix<f64>) -> Result<AllocationConditioning, MultirotorError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(MultirotorError::DegenerateGeometry {
            reason: "has non-finite entries",
        });
    }
    let mut sv: Vec<f64> = m
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    let smax = sv.first().copied().unwrap_or(0.0);
    if smax <= 0.0 {
        return Err(MultirotorError::DegenerateGeometry { reason: "is zero" });
    }
    let rank = sv.iter().filter(|&&s| s > 1e-12 * smax).count();
    let smin = sv.last().copied().unwrap_or(0.0);
    let condition_number = if rank == sv.len() {
        smax / smin
    } else {
        f64::INFINITY
    };
    Ok(AllocationConditioning {
        singular_values: sv,
        rank,
        condition_number,
    })
}

/// Rotation matrix check used in tests: orthonormal with det +1.
pub fn is_rotation(r: &Matrix3<f64>, tol: f64) -> bool {
    (r.transpose() * r - Matrix3::identity()).abs().max() < tol
        && (r.determinant() - 1.0).abs() < tol
}

/// R_ZYX(φ, θ, ψ) = Rz(ψ) Ry(θ) Rx(φ): body → world.
pub fn r_zyx(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    Rotation3::from_euler_angles(phi, theta, psi).into_inner()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Independent single-rotor wrench: the thrust direction is obtained by rotating e3 with
    /// axis-angle rotations (nalgebra `Rotation3::from_axis_angle`) in the order Rz(λ) Rx(α) Ry(β);
    /// the moment is written out component by component (no `cross`).
    fn reference_column(p: &VehicleParams, i: usize) -> [f64; 6] {
        let lam = i as f64 * 2.0 * PI / p.rotor_count as f64;
        let al = if i.is_multiple_of(2) {
            p.alpha
        } else {
            -p.alpha
        };
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), lam);
        let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), al);
        let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), p.beta);
        let z = rz * (rx * (ry * Vector3::z()));
        // The printed third column of R_P,i (eq. after R3), which the paper's text gets right.
        let (sl, cl) = lam.sin_cos();
        let (sa, ca) = al.sin_cos();
        let (sb, cb) = p.beta.sin_cos();
        let printed = Vector3::new(cl * sb + sa * cb * sl, sb * sl - sa * cb * cl, ca * cb);
        assert!((z - printed).norm() < 1e-15);
        let (k, kd, l) = (p.lift_k, p.drag_k, p.arm_length);
        let s = if i.is_multiple_of(2) { 1.0 } else { -1.0 };
        let (px, py) = (l * cl, l * sl);
        [
            k * z.x,
            k * z.y,
            k * z.z,
            k * (py * z.z) + s * kd * z.x,
            k * (-px * z.z) + s * kd * z.y,
            k * (px * z.y - py * z.x) + s * kd * z.z,
        ]
    }

    #[test]
    fn columns_match_independent_single_rotor_wrench() {
        for (alpha, beta, n) in [
            (PI / 6.0, PI / 6.0, 6),
            (0.3, -0.2, 6),
            (0.1, 0.4, 8),
            (0.2, 0.1, 4),
        ] {
            let p = VehicleParams {
                alpha,
                beta,
                rotor_count: n,
                ..VehicleParams::default()
            };
            let m = allocation_matrix(&p);
            for i in 0..n {
                let r = reference_column(&p, i);
                for row in 0..6 {
                    // Entries are ~1e-5; the two computations round differently at ~1e-21.
                    assert!((m[(row, i)] - r[row]).abs() < 1e-18, "col {i} row {row}");
                }
            }
        }
    }

    #[test]
    fn rotor_frames_are_rotations() {
        let p = VehicleParams::default();
        for i in 0..6 {
            assert!(is_rotation(&rotor_frame(&p, i).rotation, 1e-14));
        }
    }

    #[test]
    fn full_rank_at_paper_tilts() {
        let c = conditioning(&allocation_matrix(&VehicleParams::default())).unwrap();
        assert_eq!(c.rank, 6);
        assert!(c.condition_number.is_finite());
        // Untilted hexacopter: no lateral force, rank 4.
        let flat = VehicleParams {
            alpha: 0.0,
            beta: 0.0,
            ..VehicleParams::default()
        };
        assert_eq!(conditioning(&allocation_matrix(&flat)).unwrap().rank, 4);
    }

    #[test]
    fn zyx_matches_product() {
        let (a, b, c) = (0.3, -0.2, 1.1);
        let r = rot_z(c) * rot_y(b) * rot_x(a);
        assert!((r_zyx(a, b, c) - r).abs().max() < 1e-15);
    }
}

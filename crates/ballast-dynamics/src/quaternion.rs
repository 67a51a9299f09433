//! The unit quaternion of a floating base, `Q = (qx, qy, qz, qw)` (Hamilton convention, `w`
//! last, as Pinocchio stores it): its check and normalisation, its rotation matrix `R(Q)`
//! (`x_world = R(Q) x_base`) and the Hamilton product. Shared by the argument checks of the
//! algorithms (`algorithms::config_parts`) and the configuration-space operations
//! (`liegroup`), below both.

use crate::error::DynamicsError;
use crate::spatial::M3;

/// Tolerance on `|‖Q‖ − 1|` of a base quaternion: beyond it an error, within it the
/// quaternion is normalised silently.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// Rotation matrix of the quaternion `x = (qx, qy, qz, qw)` (normalised first).
pub(crate) fn quat_to_matrix(argument: &'static str, x: &[f64]) -> Result<M3, DynamicsError> {
    let [qx, qy, qz, qw] = unit_quat(argument, x)?;
    let (xx, yy, zz) = (qx * qx, qy * qy, qz * qz);
    let (xy, xz, yz) = (qx * qy, qx * qz, qy * qz);
    let (wx, wy, wz) = (qw * qx, qw * qy, qw * qz);
    Ok(M3::new(
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    ))
}

/// The quaternion normalised, or `InvalidQuaternion` if its norm is off by more than 1e-6.
pub(crate) fn unit_quat(argument: &'static str, x: &[f64]) -> Result<[f64; 4], DynamicsError> {
    let n = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]).sqrt();
    if !((n - 1.0).abs() <= QUATERNION_NORM_TOLERANCE) {
        return Err(DynamicsError::InvalidQuaternion { argument, norm: n });
    }
    Ok([x[0] / n, x[1] / n, x[2] / n, x[3] / n])
}

/// Hamilton product `a b` of `(x, y, z, w)` quaternions.
pub(crate) fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = *a;
    let [bx, by, bz, bw] = *b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

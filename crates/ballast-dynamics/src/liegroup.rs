//! Configuration-space operations: [`integrate`] and [`difference`], and the unit quaternion
//! of a floating base.
//!
//! A floating base's configuration is `(p, Q)`: position `p` of the base origin in the world
//! (m) and the unit quaternion `Q = (qx, qy, qz, qw)` rotating base into world coordinates
//! (`x_world = R(Q) x_base + p`). Its velocity is the base twist in the base frame,
//! `(ν, ω)` (linear, then angular), and configurations move on SE(3) as Pinocchio's
//! `JointModelFreeFlyer`: `integrate` is `(p, R) · exp6((ν, ω) dt)`, `difference` is
//! `log6((p0, R0)⁻¹ (p1, R1))`. Joint coordinates (continuous joints too, as angles) add:
//! `q + q̇ dt` and `q1 − q0` (no wrapping of angles).
use crate::algorithms::{check_len_finite, config_parts};
use crate::error::DynamicsError;
use crate::model::Model;
use crate::quaternion::{quat_mul, unit_quat};
use crate::spatial::{skew, V3};

/// `(1 − cos θ)/θ²`, `(θ − sin θ)/θ³` (series below θ = 1e-2; truncation < 1e-17).
fn exp_coefficients(t2: f64) -> (f64, f64) {
    if t2 < 1e-4 {
        (
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
        )
    } else {
        let t = t2.sqrt();
        let h = (0.5 * t).sin();
        (2.0 * h * h / t2, (t - t.sin()) / (t2 * t))
    }
}

/// `q_out = q ⊕ v dt`: the base by `(p, R) exp6(v_base dt)`, the joints by `q + q̇ dt`.
/// `q` has length nq, `v` nv, `out` nq; the output quaternion is unit (and on the same
/// hemisphere as the input's, as Pinocchio's). No allocation.
pub fn integrate(
    m: &Model,
    q: &[f64],
    v: &[f64],
    dt: f64,
    out: &mut [f64],
) -> Result<(), DynamicsError> {
    let (pose, qj) = config_parts(m, q, "q")?;
    check_len_finite(v, m.nv(), "v", |i| m.coordinate_name(i).to_string())?;
    check_len_finite(&[dt], 1, "dt", |_| "time step".into())?;
    if out.len() != m.nq() {
        return Err(DynamicsError::DimensionMismatch {
            argument: "out",
            expected: m.nq(),
            got: out.len(),
        });
    }
    let (oq, ov) = (m.q_offset(), m.v_offset());
    for (i, x) in qj.iter().enumerate() {
        out[oq + i] = x + v[ov + i] * dt;
    }
    if oq == 0 {
        return Ok(());
    }
    let quat = unit_quat("q", &q[3..7])?;
    let nu = V3::new(v[0], v[1], v[2]) * dt;
    let w = V3::new(v[3], v[4], v[5]) * dt;
    let t2 = w.norm_squared();
    let (a, b) = exp_coefficients(t2);
    // translation of exp6: V(ω) ν, V = E + a [ω] + b [ω]²
    let wx = w.cross(&nu);
    let dp = nu + wx * a + w.cross(&wx) * b;
    let p = pose.p + pose.r * dp;
    // rotation of exp6 as a quaternion: (ω/θ sin(θ/2), cos(θ/2))
    let t = t2.sqrt();
    let s = if t2 < 1e-8 {
        0.5 - t2 / 48.0
    } else {
        (0.5 * t).sin() / t
    };
    let e = [w.x * s, w.y * s, w.z * s, (0.5 * t).cos()];
    let mut r = quat_mul(&quat, &e);
    let dot: f64 = (0..4).map(|k| r[k] * quat[k]).sum();
    let n = r.iter().map(|x| x * x).sum::<f64>().sqrt();
    let sgn = if dot < 0.0 { -1.0 } else { 1.0 } / n;
    for k in 0..4 {
        r[k] *= sgn;
    }
    out[..3].copy_from_slice(p.as_slice());
    out[3..7].copy_from_slice(&r);
    Ok(())
}

/// `v = q1 ⊖ q0` (length nv) with `integrate(q0, v, 1) = q1`: the base by
/// `log6((p0, R0)⁻¹ (p1, R1))` (linear, angular; angle in [0, π]), the joints by `q1 − q0`.
/// No allocation.
pub fn difference(m: &Model, q0: &[f64], q1: &[f64], out: &mut [f64]) -> Result<(), DynamicsError> {
    let (pose0, qj0) = config_parts(m, q0, "q0")?;
    let (_, qj1) = config_parts(m, q1, "q1")?;
    if out.len() != m.nv() {
        return Err(DynamicsError::DimensionMismatch {
            argument: "out",
            expected: m.nv(),
            got: out.len(),
        });
    }
    let ov = m.v_offset();
    for i in 0..qj0.len() {
        out[ov + i] = qj1[i] - qj0[i];
    }
    if ov == 0 {
        return Ok(());
    }
    let a = unit_quat("q0", &q0[3..7])?;
    let b = unit_quat("q1", &q1[3..7])?;
    // relative rotation conj(a) b, on the hemisphere w >= 0 (shortest rotation)
    let mut r = quat_mul(&[-a[0], -a[1], -a[2], a[3]], &b);
    if r[3] < 0.0 {
        for x in r.iter_mut() {
            *x = -*x;
        }
    }
    let sv = V3::new(r[0], r[1], r[2]);
    let s = sv.norm();
    let theta = 2.0 * s.atan2(r[3]);
    let ratio = if s < 1e-6 {
        2.0 / r[3] * (1.0 - s * s / (3.0 * r[3] * r[3]))
    } else {
        theta / s
    };
    let w = sv * ratio;
    let dp = pose0
        .r
        .tr_mul(&V3::new(q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]));
    // V(ω)⁻¹ = E − ½ [ω] + c [ω]², c = (1 − (θ/2) cot(θ/2)) / θ²
    let t2 = theta * theta;
    let c = if t2 < 1e-4 {
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        let h = 0.5 * theta;
        (1.0 - h * h.cos() / h.sin()) / t2
    };
    let wx = skew(&w);
    let nu = dp - wx * dp * 0.5 + wx * (wx * dp) * c;
    for r in 0..3 {
        out[r] = nu[r];
        out[r + 3] = w[r];
    }
    Ok(())
}

//! Damped-least-squares inverse kinematics of a frame to a target position.
use nalgebra::{DVector, Matrix3, Vector3};

use crate::algorithms::{frame_jacobian, frame_placement};
use crate::data::Data;
use crate::error::DynamicsError;
use crate::model::{FrameId, Model};

/// Options of [`inverse_kinematics`].
#[derive(Clone, Debug, PartialEq)]
pub struct IkOptions {
    /// Stop when the frame origin is within this distance of the target (m).
    pub tolerance: f64,
    /// Maximum number of iterations.
    pub max_iterations: usize,
    /// Damping λ of `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` (m).
    pub damping: f64,
    /// Largest joint step per iteration (rad or m, infinity norm).
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            tolerance: 1e-9,
            max_iterations: 500,
            damping: 1e-3,
            max_step: 0.2,
        }
    }
}

/// Joint coordinates that put the origin of frame `f` at `target` (world, m), starting from
/// `q0`, by damped least squares on the position part of the frame Jacobian, each iterate
/// projected onto the joint limits. `Unreachable` if the distance stays above
/// `opts.tolerance` (target out of reach, blocked by limits, or a local minimum).
pub fn inverse_kinematics(
    m: &Model,
    d: &mut Data,
    f: FrameId,
    target: &Vector3<f64>,
    q0: &[f64],
    opts: &IkOptions,
) -> Result<DVector<f64>, DynamicsError> {
    if !(opts.tolerance > 0.0) || !(opts.damping >= 0.0) || !(opts.max_step > 0.0) {
        return Err(DynamicsError::InvalidOption {
            option: "IkOptions",
            reason: "tolerance and max_step must be > 0, damping >= 0".into(),
        });
    }
    if !target.iter().all(|v| v.is_finite()) {
        return Err(DynamicsError::InvalidOption {
            option: "target",
            reason: "target position is not finite".into(),
        });
    }
    if m.is_floating() {
        return Err(DynamicsError::InvalidOption {
            option: "inverse_kinematics",
            reason: "fixed-base models only (the floating base would move instead of the joints)"
                .into(),
        });
    }
    let name = m.check_frame(f)?.name.clone();
    let n = m.nv();
    let mut q = DVector::from_column_slice(q0);
    if q.len() != n {
        return Err(DynamicsError::DimensionMismatch {
            argument: "q0",
            expected: n,
            got: q.len(),
        });
    }
    for i in 0..n {
        q[i] = q[i].clamp(m.lower[i], m.upper[i]);
    }
    let lam2 = opts.damping * opts.damping;
    let mut best = f64::INFINITY;
    let mut best_q = q.clone();
    let mut dq = DVector::zeros(n);
    for it in 0..opts.max_iterations {
        let p = frame_placement(m, d, q.as_slice(), f)?.translation;
        let e = target - p;
        let dist = e.norm();
        if dist < best {
            best = dist;
            best_q.copy_from(&q);
        }
        if dist <= opts.tolerance {
            return Ok(q);
        }
        let j = frame_jacobian(m, d, q.as_slice(), f)?;
        let jl = j.rows(0, 3);
        let mut jjt = Matrix3::<f64>::zeros();
        for a in 0..3 {
            for b in 0..3 {
                jjt[(a, b)] = jl.row(a).dot(&jl.row(b));
            }
            jjt[(a, a)] += lam2;
        }
        let Some(inv) = jjt.try_inverse() else {
            return Err(DynamicsError::Unreachable {
                frame: name,
                distance: best,
                iterations: it,
            });
        };
        let y = inv * e;
        let mut mx: f64 = 0.0;
        for i in 0..n {
            dq[i] = jl[(0, i)] * y[0] + jl[(1, i)] * y[1] + jl[(2, i)] * y[2];
            mx = mx.max(dq[i].abs());
        }
        let sc = if mx > opts.max_step {
            opts.max_step / mx
        } else {
            1.0
        };
        let mut moved: f64 = 0.0;
        for i in 0..n {
            let nq = (q[i] + sc * dq[i]).clamp(m.lower[i], m.upper[i]);
            moved = moved.max((nq - q[i]).abs());
            q[i] = nq;
        }
        if moved < 1e-15 {
            break;
        }
    }
    let p = frame_placement(m, d, best_q.as_slice(), f)?.translation;
    let dist = (target - p).norm();
    if dist <= opts.tolerance {
        return Ok(best_q);
    }
    Err(DynamicsError::Unreachable {
        frame: name,
        distance: dist,
        iterations: opts.max_iterations,
    })
}

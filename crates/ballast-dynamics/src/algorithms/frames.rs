//! Kinematics: forward kinematics `oMi = oMλ(i) · X_tree,i · X_J(q_i)` (world placement of
//! every body), the placement of any frame `oMf = oMi · iMf`, and the frame Jacobian
//! `[ṗ; ω] = J(q) q̇` (6 × nv, LOCAL_WORLD_ALIGNED: the velocity of the frame origin and the
//! angular velocity, both in world coordinates; column `k` is `(v_k + ω_k × p, ω_k)` for the
//! world-frame joint twist `(ω_k, v_k)` of each joint on the path to the root).
use nalgebra::{DMatrix, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::coriolis::base_column;
use super::{check_q, take_full};
use crate::data::Data;
use crate::error::DynamicsError;
use crate::joint::{body_placement, subspace};
use crate::model::{FrameId, Model};
use crate::spatial::{Motion, Pose};

/// Forward kinematics with model coordinates (expanded for coupled mimic joints), the base
/// at its placement `root`.
pub(super) fn fk_any(
    m: &Model,
    d: &mut Data,
    root: &Pose,
    qj: &[f64],
) -> Result<(), DynamicsError> {
    d.base_o = *root;
    match &m.coupling {
        None => forward_kinematics_inner(m, d, qj, root),
        Some(c) => {
            let f = take_full(c, d, qj, None, None)?;
            forward_kinematics_inner(m, d, &f.q, root);
            d.full = Some(f);
        }
    }
    Ok(())
}

avx2_dispatch! {
    /// [`forward_kinematics_tree`] (AVX2 when the CPU has it).
    fn forward_kinematics_inner(m: &Model, d: &mut Data, q: &[f64], root: &Pose)
        = forward_kinematics_tree, forward_kinematics_tree
}

/// World placements `o` (the relative ones are not needed by the callers: `rnea`, `gravity`
/// and `aba` compute theirs). `root` places the floating base (ignored for a fixed base).
#[inline(always)]
fn forward_kinematics_tree(m: &Model, d: &mut Data, q: &[f64], root: &Pose) {
    let floating = m.base.is_some();
    for (i, b) in m.bodies.iter().enumerate() {
        let parent = match b.parent {
            Some(p) => Some(d.o[p]),
            None if floating => Some(*root),
            None => None,
        };
        d.o[i] = match parent {
            // o_p ∘ (E, t) ∘ X_J = X_J applied to (R_p, p_p + R_p t): no 3 × 3 product
            Some(op) if b.tree_rot_identity => {
                let base = Pose {
                    r: op.r,
                    p: op.p + op.r * b.tree.p,
                };
                body_placement(&base, b.kind, &b.axis, q[i])
            }
            Some(op) => op.compose(&body_placement(&b.tree, b.kind, &b.axis, q[i])),
            None => body_placement(&b.tree, b.kind, &b.axis, q[i]),
        };
    }
}

/// Forward kinematics: world placement of every body into the workspace (what
/// [`frame_placement`] and [`frame_jacobian`] start with).
pub fn forward_kinematics(m: &Model, d: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    let (root, qj) = check_q(m, d, q)?;
    fk_any(m, d, &root, qj)
}

/// World pose of frame `f` from the placements of the last forward kinematics.
fn frame_pose_after_fk(m: &Model, d: &Data, f: FrameId) -> Result<Pose, DynamicsError> {
    let fr = m.check_frame(f)?;
    Ok(match fr.body {
        Some(b) => d.o[b].compose(&fr.placement),
        None if m.base.is_some() => d.base_o.compose(&fr.placement),
        None => fr.placement,
    })
}

/// World placement of a frame (Pinocchio's `data.oMf[f]`): a point with coordinates `p` in
/// the frame is at `rotation · p + translation` in the world (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Orientation world-from-frame (a rotation matrix).
    pub rotation: Matrix3<f64>,
    /// Position of the frame origin in the world, m.
    pub translation: Vector3<f64>,
}

impl Placement {
    /// The same placement as an `Isometry3` (rotation as a unit quaternion).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rot = nalgebra::Rotation3::from_matrix_unchecked(self.rotation);
        Isometry3::from_parts(
            Translation3::from(self.translation),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }
}

/// World placement of any frame (a link, also one merged through fixed joints, or a joint
/// frame) at configuration `q`: forward kinematics, then the frame's fixed placement on its
/// body. The one frame-pose function of the crate.
pub fn frame_placement(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    f: FrameId,
) -> Result<Placement, DynamicsError> {
    let (root, qj) = check_q(m, d, q)?;
    fk_any(m, d, &root, qj)?;
    let p = frame_pose_after_fk(m, d, f)?;
    Ok(Placement {
        rotation: p.r,
        translation: p.p,
    })
}

/// Frame Jacobian, 6 × nv, rows `[linear; angular]`, **LOCAL_WORLD_ALIGNED**: the linear
/// rows give the velocity of the frame origin, the angular rows the angular velocity, both
/// in world coordinates (`[ṗ; ω] = J q̇`).
pub fn frame_jacobian<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    f: FrameId,
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    let (root, qj) = check_q(m, d, q)?;
    fk_any(m, d, &root, qj)?;
    let pose = frame_pose_after_fk(m, d, f)?;
    let body = m.frames[f.0].body;
    let Some(c) = &m.coupling else {
        jacobian_inner(m, d, body, &pose);
        return Ok(&d.jac);
    };
    // J G: columns of coupled bodies add to their source's column
    let Some(mut full) = d.full.take() else {
        return Err(DynamicsError::DimensionMismatch {
            argument: "data (made for another model)",
            expected: m.bodies.len(),
            got: 0,
        });
    };
    std::mem::swap(&mut d.jac, &mut full.jac);
    jacobian_inner(m, d, body, &pose);
    std::mem::swap(&mut d.jac, &mut full.jac);
    d.jac.as_mut_slice().fill(0.0);
    let o = m.v_offset();
    for k in 0..o {
        for r in 0..6 {
            d.jac[(r, k)] = full.jac[(r, k)];
        }
    }
    for k in 0..m.bodies.len() {
        for r in 0..6 {
            d.jac[(r, o + c.coord[k])] += c.mult[k] * full.jac[(r, o + k)];
        }
    }
    d.full = Some(full);
    Ok(&d.jac)
}

/// Body-indexed Jacobian columns of the bodies from `body` to the root (and of the floating
/// base, first), at `pose`.
fn jacobian_inner(m: &Model, d: &mut Data, body: Option<usize>, pose: &Pose) {
    d.jac.as_mut_slice().fill(0.0);
    let o = m.v_offset();
    let put = |jac: &mut DMatrix<f64>, col: usize, s: &Motion| {
        let lin = s.v + s.w.cross(&pose.p);
        for r in 0..3 {
            jac[(r, col)] = lin[r];
            jac[(r + 3, col)] = s.w[r];
        }
    };
    let mut j = body;
    while let Some(k) = j {
        let b = &m.bodies[k];
        let s = d.o[k].act_motion(&subspace(b.kind, &b.axis));
        put(&mut d.jac, o + k, &s);
        j = b.parent;
    }
    for c in 0..o {
        let s = d.base_o.act_motion(&base_column(c));
        put(&mut d.jac, c, &s);
    }
}

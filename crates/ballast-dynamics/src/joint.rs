//! Moving joints: the joint transform `X_J(q)`, the placement `X_tree ∘ X_J(q)` of a body in
//! its parent, the motion subspace `S`, and the mimic coupling `q_body = G q + offset`.
//!
//! Revolute joint about the unit axis `a`: `X_J(q) = (Rot(a, q), 0)`, `S = (a, 0)`;
//! prismatic: `X_J(q) = (E, a q)`, `S = (0, a)` (spatial vectors `(ω, v)`, the joint frame's
//! coordinates; q in rad or m). A coupled mimic joint `i` follows its source `k`:
//! `q_i = mult_i q_k + offset_i`, so `G = ∂q_body/∂q` is constant and every algorithm of a
//! coupled model is the tree's contracted by `G` (`Gᵀ M G`, `Gᵀ τ`).
use crate::spatial::{axis_angle, sin_cos, Motion, Pose, M3, V3};
use crate::spec::CoupledMimic;

/// Moving-joint kind after loading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Revolute,
    Prismatic,
}

/// Mimic couplings of a model loaded with `enforce_mimic` (per body).
#[derive(Clone, Debug)]
pub(crate) struct Coupling {
    /// Coordinate of each body (a coupled body shares its source's coordinate).
    pub coord: Vec<usize>,
    /// `q_body = mult q[coord] + offset`.
    pub mult: Vec<f64>,
    pub offset: Vec<f64>,
    /// Source body of a coupled body.
    pub source: Vec<Option<usize>>,
    /// Every coupled joint and what it follows.
    pub joints: Vec<CoupledMimic>,
}

impl Coupling {
    /// Body coordinates from model coordinates (`with_offset` for positions).
    #[inline]
    pub fn expand(&self, x: &[f64], out: &mut [f64], with_offset: bool) {
        for i in 0..out.len() {
            out[i] =
                self.mult[i] * x[self.coord[i]] + if with_offset { self.offset[i] } else { 0.0 };
        }
    }
    /// `out = Gᵀ x` for a body-indexed `x`.
    #[inline]
    pub fn contract(&self, x: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for i in 0..x.len() {
            out[self.coord[i]] += self.mult[i] * x[i];
        }
    }
}

/// `tree ∘ X_J(q)`: placement of the body in its parent body.
#[inline(always)]
pub(crate) fn body_placement(tree: &Pose, kind: Kind, axis: &V3, q: f64) -> Pose {
    match kind {
        Kind::Revolute => {
            // axis-aligned joints (the common case): multiply by the elementary rotation
            // column by column instead of forming it
            let r = &tree.r;
            let (c0, c1, c2) = (r.column(0), r.column(1), r.column(2));
            let m = if axis.x == 0.0 && axis.y == 0.0 {
                let (s, c) = sin_cos(q * axis.z);
                Some(M3::from_columns(&[
                    c0 * c + c1 * s,
                    c1 * c - c0 * s,
                    c2.into_owned(),
                ]))
            } else if axis.x == 0.0 && axis.z == 0.0 {
                let (s, c) = sin_cos(q * axis.y);
                Some(M3::from_columns(&[
                    c0 * c - c2 * s,
                    c1.into_owned(),
                    c0 * s + c2 * c,
                ]))
            } else if axis.y == 0.0 && axis.z == 0.0 {
                let (s, c) = sin_cos(q * axis.x);
                Some(M3::from_columns(&[
                    c0.into_owned(),
                    c1 * c + c2 * s,
                    c2 * c - c1 * s,
                ]))
            } else {
                None
            };
            match m {
                Some(m) => Pose { r: m, p: tree.p },
                None => Pose {
                    r: tree.r * axis_angle(axis, q),
                    p: tree.p,
                },
            }
        }
        Kind::Prismatic => Pose {
            r: tree.r,
            p: tree.p + tree.r * (axis * q),
        },
    }
}

/// `Some(k)` for a revolute joint about a coordinate axis `±e_k` (what [`body_placement`]
/// and the articulated-body algorithm specialise), `None` otherwise.
pub(crate) fn principal_axis(kind: Kind, a: &V3) -> Option<usize> {
    if kind != Kind::Revolute {
        None
    } else if a.x == 0.0 && a.y == 0.0 {
        Some(2)
    } else if a.x == 0.0 && a.z == 0.0 {
        Some(1)
    } else if a.y == 0.0 && a.z == 0.0 {
        Some(0)
    } else {
        None
    }
}

/// The joint's motion `X_J(q)` for a moving joint.
#[inline(always)]
pub(crate) fn joint_pose(kind: Kind, axis: &V3, q: f64) -> Pose {
    match kind {
        Kind::Revolute => Pose {
            r: axis_angle(axis, q),
            p: V3::zeros(),
        },
        Kind::Prismatic => Pose {
            r: M3::identity(),
            p: axis * q,
        },
    }
}

/// Motion subspace `S` of a moving joint in its own frame: `(ω, v) = (a, 0)` (revolute) or
/// `(0, a)` (prismatic), so that the joint twist is `S q̇`.
#[inline(always)]
pub(crate) fn subspace(kind: Kind, axis: &V3) -> Motion {
    match kind {
        Kind::Revolute => Motion {
            w: *axis,
            v: V3::zeros(),
        },
        Kind::Prismatic => Motion {
            w: V3::zeros(),
            v: *axis,
        },
    }
}

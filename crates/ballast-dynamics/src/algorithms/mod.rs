//! Rigid-body algorithms (Featherstone's spatial-vector formulation), Pinocchio-style free
//! functions over a [`Model`] and a [`Data`] workspace, one algorithm per file. None of them
//! allocates.
//!
//! Equation of motion: `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ` (rigid-body terms only: joint
//! damping and friction are *not* included; see [`Model::damping`]).
//!
//! | file | computes |
//! |---|---|
//! | `rnea.rs` | `τ = rnea(q, q̇, q̈)`, `g(q) = rnea(q, 0, 0)`, `C q̇ + g = rnea(q, q̇, 0)` |
//! | `rnea_batch.rs` | `rnea` of many samples, four in lockstep (vector lanes) |
//! | `crba.rs` | `M(q)` (composite rigid bodies), `M⁻¹ b` (Cholesky) |
//! | `minv.rs` | `M(q)⁻¹` (articulated-body recursion on unit torques, O(nv · depth)) |
//! | `coriolis.rs` | `C(q, q̇)` with `Ṁ − 2C` skew-symmetric |
//! | `aba.rs` | `q̈ = M⁻¹ (τ − C q̇ − g)` (articulated bodies) |
//! | `frames.rs` | forward kinematics, frame placements, frame Jacobians |
//!
//! This file holds what they share: argument checks (length, finiteness, unit quaternion,
//! a `Data` of the right model), the floating base's split of `q`, the mimic-coupling
//! expansion and contraction (`q_body = G q + offset`, `Gᵀ x`, `Gᵀ M G`), and the
//! world-frame quantities of CRBA and the Coriolis matrix.
use nalgebra::DMatrix;

/// `fn $name(args) -> R` running `$avx(args)` compiled for AVX2 when the CPU has it
/// ([`has_avx2`]) and `$base(args)` otherwise. AVX2 here only means VEX three-operand code
/// and wider moves: the same IEEE operations in the same order (no FMA), so the same
/// results bit for bit, with fewer instructions. `$avx`, `$base` are `#[inline(always)]`.
macro_rules! avx2_dispatch {
    ($(#[$doc:meta])* $vis:vis fn $name:ident($($a:ident: $t:ty),* $(,)?) $(-> $r:ty)?
        = $avx:path, $base:path) => {
        $(#[$doc])*
        $vis fn $name($($a: $t),*) $(-> $r)? {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2($($a: $t),*) $(-> $r)? {
                $avx($($a),*)
            }
            #[cfg(target_arch = "x86_64")]
            if $crate::algorithms::has_avx2() {
                // SAFETY: the CPU supports AVX2 (checked just above), the only requirement
                // of the `#[target_feature(enable = "avx2")]` function; it is otherwise safe.
                #[allow(unsafe_code)]
                return unsafe { avx2($($a),*) };
            }
            $base($($a),*)
        }
    };
}

use crate::data::{Data, Full};
use crate::error::DynamicsError;
use crate::joint::{body_placement, subspace, Coupling, Kind};
use crate::model::Model;
use crate::spatial::{ArtInertia, Force, Inertia, Motion, Pose, V3};

mod aba;
mod articulated;
mod coriolis;
mod crba;
mod frames;
mod minv;
mod rnea;
mod rnea_batch;

pub use aba::aba;
pub use coriolis::coriolis_matrix;
pub use crba::{crba, mass_matrix_solve};
pub use frames::{forward_kinematics, frame_jacobian, frame_placement, Placement};
pub use minv::mass_matrix_inverse;
pub use rnea::{gravity, nonlinear_effects, rnea};
pub use rnea_batch::{rnea_batch, RneaBatch};

/// Whether the kernels compiled with `#[target_feature(enable = "avx2")]` (ABA, the batched
/// RNEA, ...) may run: the workspace's one cached CPU test, `ballast_linalg::has_avx2_fma`
/// (AVX2 and FMA; these builds use only AVX2).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn has_avx2() -> bool {
    ballast_linalg::has_avx2_fma()
}

pub(super) fn check_data(m: &Model, d: &Data) -> Result<(), DynamicsError> {
    if d.nv != m.nv() || d.li.len() != m.bodies.len() || d.full.is_some() != m.coupling.is_some() {
        return Err(DynamicsError::DimensionMismatch {
            argument: "data (made for another model)",
            expected: m.bodies.len(),
            got: d.li.len(),
        });
    }
    Ok(())
}

/// Length `n` and finiteness of an argument; `names(i)` names the coordinate of entry `i`.
pub(crate) fn check_len_finite(
    x: &[f64],
    n: usize,
    name: &'static str,
    names: impl Fn(usize) -> String,
) -> Result<(), DynamicsError> {
    if x.len() != n {
        return Err(DynamicsError::DimensionMismatch {
            argument: name,
            expected: n,
            got: x.len(),
        });
    }
    for (i, v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(DynamicsError::NonFiniteInput {
                argument: name,
                index: i,
                joint: names(i),
            });
        }
    }
    Ok(())
}

/// A velocity-like argument (`q̇`, `q̈`, `τ`, length `nv`).
pub(super) fn check(
    m: &Model,
    d: &Data,
    x: &[f64],
    name: &'static str,
) -> Result<(), DynamicsError> {
    check_data(m, d)?;
    check_len_finite(x, m.nv(), name, |i| m.coordinate_name(i).to_string())
}

/// A configuration `q` (length `nq`): on a floating base, the world placement of the base
/// (quaternion normalised) and the joint part `q[7..]`.
pub(super) fn check_q<'q>(
    m: &Model,
    d: &Data,
    q: &'q [f64],
) -> Result<(Pose, &'q [f64]), DynamicsError> {
    check_data(m, d)?;
    config_parts(m, q, "q")
}

/// The checks of [`check_q`] and [`check`] for `q` and two velocity-like arguments at once on
/// a fixed base, without naming anything: `true` if all pass (right data, lengths, all
/// entries finite: `0 · x` is ±0 for a finite `x`, NaN otherwise). On `false` the caller runs
/// the individual checks for the error.
#[inline(always)]
pub(super) fn fixed_base_args_ok(m: &Model, d: &Data, q: &[f64], x: &[f64], y: &[f64]) -> bool {
    let nv = m.nv();
    // one pass over the three (a fixed base has nq = nv): `0 · x` is NaN for ±inf and NaN
    let finite = |q: &[f64], x: &[f64], y: &[f64]| {
        let mut acc = 0.0;
        for i in 0..nv {
            acc += (q[i] * 0.0 + x[i] * 0.0) + y[i] * 0.0;
        }
        acc == 0.0
    };
    m.base.is_none()
        && d.nv == nv
        && d.li.len() == m.bodies.len()
        && d.full.is_some() == m.coupling.is_some()
        && q.len() == nv
        && x.len() == nv
        && y.len() == nv
        && finite(&q[..nv], &x[..nv], &y[..nv])
}

/// [`check_q`] for the algorithms that do not depend on the base placement (CRBA, `M⁻¹`,
/// the Coriolis matrix): the same checks, only the joint coordinates returned.
#[inline(always)]
pub(super) fn check_q_joints<'q>(
    m: &Model,
    d: &Data,
    q: &'q [f64],
) -> Result<&'q [f64], DynamicsError> {
    if m.base.is_some() {
        return check_q(m, d, q).map(|(_, qj)| qj);
    }
    check_data(m, d)?;
    check_len_finite(q, m.nq(), "q", |i| m.joint_names[i].clone())?;
    Ok(q)
}

/// Validates a configuration (length, finiteness, unit quaternion within 1e-6) and splits it
/// into the base placement (identity for a fixed base) and the joint coordinates.
pub(crate) fn config_parts<'q>(
    m: &Model,
    q: &'q [f64],
    name: &'static str,
) -> Result<(Pose, &'q [f64]), DynamicsError> {
    let o = m.q_offset();
    check_len_finite(q, m.nq(), name, |i| {
        if i < o {
            crate::model::ROOT_JOINT.to_string()
        } else {
            m.joint_names[i - o].clone()
        }
    })?;
    if o == 0 {
        return Ok((Pose::IDENTITY, q));
    }
    let r = crate::quaternion::quat_to_matrix(name, &q[3..7])?;
    Ok((
        Pose {
            r,
            p: V3::new(q[0], q[1], q[2]),
        },
        &q[7..],
    ))
}

/// Base twist `(linear, angular)` of a velocity-like vector as a motion (zero if fixed).
#[inline(always)]
pub(super) fn base_motion(m: &Model, x: &[f64]) -> Motion {
    if m.base.is_some() {
        Motion {
            w: V3::new(x[3], x[4], x[5]),
            v: V3::new(x[0], x[1], x[2]),
        }
    } else {
        Motion::ZERO
    }
}

/// `out = [f; n of the base force (floating only), joint part (contracted if coupled)]`.
pub(super) fn gather(m: &Model, uu: &[f64], base_f: &Force, out: &mut [f64]) {
    let o = m.v_offset();
    if o == 6 {
        for r in 0..3 {
            out[r] = base_f.f[r];
            out[r + 3] = base_f.n[r];
        }
    }
    match &m.coupling {
        None => out[o..].copy_from_slice(&uu[..m.nj]),
        Some(c) => c.contract(uu, &mut out[o..]),
    }
}

/// For a model with coupled mimic joints: the body scratch taken out of `d`, holding the body
/// coordinates `q_b = G q + offset`, `q̇_b = G q̇`, `q̈_b = G q̈` (put it back after use).
pub(super) fn take_full(
    c: &Coupling,
    d: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
) -> Result<Box<Full>, DynamicsError> {
    let Some(mut f) = d.full.take() else {
        return Err(DynamicsError::DimensionMismatch {
            argument: "data (made for another model)",
            expected: c.coord.len(),
            got: 0,
        });
    };
    c.expand(q, &mut f.q, true);
    if let Some(qd) = qd {
        c.expand(qd, &mut f.qd, false);
    }
    if let Some(qdd) = qdd {
        c.expand(qdd, &mut f.qdd, false);
    }
    Ok(f)
}

/// `out = Gᵀ full G` for a body-indexed square matrix (the first `o` rows and columns, the
/// floating base's, map to themselves).
pub(super) fn contract_matrix(c: &Coupling, o: usize, full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    out.as_mut_slice().fill(0.0);
    let n = full.nrows();
    let map = |i: usize| {
        if i < o {
            (i, 1.0)
        } else {
            (o + c.coord[i - o], c.mult[i - o])
        }
    };
    for j in 0..n {
        let (cj, mj) = map(j);
        for i in 0..n {
            let (ci, mi) = map(i);
            out[(ci, cj)] += mi * mj * full[(i, j)];
        }
    }
}

/// The articulated-body pivot of body `i`: `U = I^A S`, `D⁻¹ = 1 / Sᵀ U` (ABA and the
/// recursive `M⁻¹`); `D` at or below the model's tolerance is `SingularMassMatrix` naming
/// the joint.
#[inline(always)]
pub(super) fn articulated_pivot(
    m: &Model,
    i: usize,
    ia: &ArtInertia,
    s: &Motion,
) -> Result<(Force, f64), DynamicsError> {
    let u = ia.mul_motion(s);
    let dd = s.dot(&u);
    if !(dd > m.pivot_tol) {
        return Err(DynamicsError::SingularMassMatrix {
            joint: m.joint_names[i].clone(),
            pivot: dd,
        });
    }
    Ok((u, 1.0 / dd))
}

/// Velocity and acceleration of the body the tree hangs from, in its own frame: the world
/// (at rest, accelerating by `−g` to account for gravity) or the floating base.
#[derive(Clone, Copy)]
pub(super) struct Root {
    pub(super) v: Motion,
    pub(super) a: Motion,
}

impl Root {
    /// [`Root::new`] of a fixed base: at rest, `a = (0, −g)`.
    #[inline(always)]
    pub(super) fn fixed(m: &Model) -> Root {
        let mut a = Motion::ZERO;
        a.v -= m.gravity;
        Root { v: Motion::ZERO, a }
    }

    /// From the base pose and the base parts of `v`, `v̇` (zero and ignored for a fixed base).
    pub(super) fn new(m: &Model, pose: &Pose, qd: Option<&[f64]>, qdd: Option<&[f64]>) -> Root {
        let mut a = qdd.map_or(Motion::ZERO, |x| base_motion(m, x));
        if m.base.is_some() {
            a.v -= pose.r.tr_mul(&m.gravity);
        } else {
            a.v -= m.gravity;
        }
        Root {
            v: qd.map_or(Motion::ZERO, |x| base_motion(m, x)),
            a,
        }
    }
}

/// World-frame kinematics and inertias shared by CRBA and the Coriolis matrix. Both are
/// invariant under one rigid motion of all frames, so the "world" of these two is chosen to
/// save work: a floating base is put at the origin (its placement does not matter, the base
/// twist being in the base frame), and on a fixed base each root body's own frame is the
/// world of its subtree (M and C do not depend on a root joint's coordinate; subtrees of
/// different root bodies do not couple): no sincos, no pose product and no inertia
/// transform for the root bodies.
#[inline(always)]
pub(super) fn world_quantities(m: &Model, d: &mut Data, q: &[f64]) {
    let floating = m.base.is_some();
    let n = m.bodies.len();
    // equal lengths up front: no bounds checks per body below
    let (po, sw, ic, q, ends) = (
        &mut d.o[..n],
        &mut d.sw[..n],
        &mut d.ic[..n],
        &q[..n],
        &m.subtree_end[..n],
    );
    for (i, b) in m.bodies.iter().enumerate() {
        let o = match b.parent {
            // the parent is a fixed root body, the reference frame itself
            Some(p) if !floating && m.bodies[p].parent.is_none() => {
                body_placement(&b.tree, b.kind, &b.axis, q[i])
            }
            Some(p) => {
                let op = po[p];
                if b.tree_rot_identity {
                    let base = Pose {
                        r: op.r,
                        p: op.p + op.r * b.tree.p,
                    };
                    body_placement(&base, b.kind, &b.axis, q[i])
                } else {
                    op.compose(&body_placement(&b.tree, b.kind, &b.axis, q[i]))
                }
            }
            None if floating => body_placement(&b.tree, b.kind, &b.axis, q[i]),
            None => {
                // the reference frame itself (its children take the first arm above)
                sw[i] = subspace(b.kind, &b.axis);
                ic[i] = b.inertia;
                continue;
            }
        };
        if ends[i] > i + 1 {
            // read by the children only
            po[i] = o;
        }
        // the joint axis in the world: (R a, p × R a) or (0, R a)
        let ra = o.r * b.axis;
        sw[i] = match b.kind {
            Kind::Revolute => Motion {
                w: ra,
                v: o.p.cross(&ra),
            },
            Kind::Prismatic => Motion {
                w: V3::zeros(),
                v: ra,
            },
        };
        ic[i] = Inertia::transformed_com(b.inertia.m, &b.com, &b.icom, &o);
    }
}

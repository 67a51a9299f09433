//! Rigid-body algorithms (Featherstone's spatial-vector formulation), Pinocchio-style free
//! functions over a [`Model`] and a [`Data`] workspace. None of them allocates.
//!
//! Equation of motion: `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ` (rigid-body terms only: joint
//! damping and friction are *not* included; see [`Model::damping`]).
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::data::{Data, Full};
use crate::error::DynamicsError;
use crate::model::{body_placement, Coupling, FrameId, Kind, Model};
use crate::spatial::{ArtInertia, Force, Inertia, Motion, Pose, V3};

#[inline(always)]
fn subspace(kind: Kind, axis: &V3) -> Motion {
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

fn check_data(m: &Model, d: &Data) -> Result<(), DynamicsError> {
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
fn check(m: &Model, d: &Data, x: &[f64], name: &'static str) -> Result<(), DynamicsError> {
    check_data(m, d)?;
    check_len_finite(x, m.nv(), name, |i| m.coordinate_name(i).to_string())
}

/// A configuration `q` (length `nq`): on a floating base, the world placement of the base
/// (quaternion normalised) and the joint part `q[7..]`.
fn check_q<'q>(m: &Model, d: &Data, q: &'q [f64]) -> Result<(Pose, &'q [f64]), DynamicsError> {
    check_data(m, d)?;
    config_parts(m, q, "q")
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
    let r = crate::liegroup::quat_to_matrix(name, &q[3..7])?;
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
fn base_motion(m: &Model, x: &[f64]) -> Motion {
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
fn gather(m: &Model, uu: &[f64], base_f: &Force, out: &mut [f64]) {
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
fn take_full(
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
fn contract_matrix(c: &Coupling, o: usize, full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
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

/// Forward kinematics with model coordinates (expanded for coupled mimic joints), the base
/// at its placement `root`.
fn fk_any(m: &Model, d: &mut Data, root: &Pose, qj: &[f64]) -> Result<(), DynamicsError> {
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

/// World placements `o` (the relative ones are not needed by the callers: `rnea`, `gravity`
/// and `aba` compute theirs). `root` places the floating base (ignored for a fixed base).
#[inline(always)]
fn forward_kinematics_inner(m: &Model, d: &mut Data, q: &[f64], root: &Pose) {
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

/// Forward kinematics: world placement of every body (used by `frame_placement` and
/// `frame_jacobian`; call it yourself to then read several frames with
/// [`frame_placement_after_fk`]).
pub fn forward_kinematics(m: &Model, d: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    let (root, qj) = check_q(m, d, q)?;
    fk_any(m, d, &root, qj)
}

/// Velocity and acceleration of the body the tree hangs from, in its own frame: the world
/// (at rest, accelerating by `−g` to account for gravity) or the floating base.
#[derive(Clone, Copy)]
struct Root {
    v: Motion,
    a: Motion,
}

impl Root {
    /// From the base pose and the base parts of `v`, `v̇` (zero and ignored for a fixed base).
    fn new(m: &Model, pose: &Pose, qd: Option<&[f64]>, qdd: Option<&[f64]>) -> Root {
        let mut a = qdd.map_or(Motion::ZERO, |x| base_motion(m, x));
        a.v -= pose.r.tr_mul(&m.gravity);
        Root {
            v: qd.map_or(Motion::ZERO, |x| base_motion(m, x)),
            a,
        }
    }
}

/// Inverse dynamics by the recursive Newton–Euler algorithm:
/// `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` (N m for revolute, N for prismatic joints; on a
/// floating base `τ[0..6]` is the base wrench `[force; moment]` in the base frame).
pub fn rnea<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    let (pose, qj) = check_q(m, d, q)?;
    check(m, d, qd, "qd")?;
    check(m, d, qdd, "qdd")?;
    let root = Root::new(m, &pose, Some(qd), Some(qdd));
    let o = m.v_offset();
    match &m.coupling {
        None => rnea_inner(m, d, qj, &qd[o..], Some(&qdd[o..]), &root),
        Some(c) => {
            let f = take_full(c, d, qj, Some(&qd[o..]), Some(&qdd[o..]))?;
            rnea_inner(m, d, &f.q, &f.qd, Some(&f.qdd), &root);
            d.full = Some(f);
        }
    }
    gather(m, &d.uu, &d.base_f, d.tau.as_mut_slice());
    Ok(&d.tau)
}

/// RNEA into `d.uu` (bodies) and `d.base_f` (floating base); `qdd = None` means zero
/// acceleration.
fn rnea_inner(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], qdd: Option<&[f64]>, root: &Root) {
    for (i, b) in m.bodies.iter().enumerate() {
        let li = body_placement(&b.tree, b.kind, &b.axis, q[i]);
        d.li[i] = li;
        let s = subspace(b.kind, &b.axis);
        let vj = s.scale(qd[i]);
        let (vp, ap) = match b.parent {
            Some(p) => (d.v[p], d.a[p]),
            None => (root.v, root.a),
        };
        let v = li.inv_act_motion(&vp).add(&vj);
        let mut a = li.inv_act_motion(&ap).add(&v.cross_motion(&vj));
        if let Some(qdd) = qdd {
            a = a.add(&s.scale(qdd[i]));
        }
        let iv = b.inertia.mul_motion(&v);
        let mut f = b.inertia.mul_motion(&a);
        f.add_assign(&v.cross_force(&iv));
        d.v[i] = v;
        d.a[i] = a;
        d.f[i] = f;
    }
    let floating = if let Some(ib) = &m.base {
        let mut f = ib.mul_motion(&root.a);
        f.add_assign(&root.v.cross_force(&ib.mul_motion(&root.v)));
        d.base_f = f;
        true
    } else {
        false
    };
    for i in (0..m.bodies.len()).rev() {
        let b = &m.bodies[i];
        let s = subspace(b.kind, &b.axis);
        d.uu[i] = s.dot(&d.f[i]);
        propagate_force(d, i, b.parent, floating);
    }
}

/// Backward pass of RNEA: body `i`'s force, in its parent's frame, added to the parent's
/// (or to the floating base's).
#[inline(always)]
fn propagate_force(d: &mut Data, i: usize, parent: Option<usize>, floating: bool) {
    if parent.is_none() && !floating {
        return;
    }
    let fp = d.li[i].act_force(&d.f[i]);
    match parent {
        Some(p) => d.f[p].add_assign(&fp),
        None => d.base_f.add_assign(&fp),
    }
}

/// Generalized gravity `g(q) = rnea(q, 0, 0)`: the torque that holds the robot still
/// (left-hand side of `M q̈ + C q̇ + g = τ`, as Pinocchio; Drake's `τ_g` is `−g`).
pub fn gravity<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    let (pose, qj) = check_q(m, d, q)?;
    let g0 = -pose.r.tr_mul(&m.gravity);
    match &m.coupling {
        None => gravity_inner(m, d, qj, g0),
        Some(c) => {
            let f = take_full(c, d, qj, None, None)?;
            gravity_inner(m, d, &f.q, g0);
            d.full = Some(f);
        }
    }
    gather(m, &d.uu, &d.base_f, d.g.as_mut_slice());
    Ok(&d.g)
}

/// Gravity torques of the bodies into `d.uu` (and the base's into `d.base_f`); `g0` is the
/// linear "acceleration" `−g` in the frame the tree hangs from.
#[inline(always)]
fn gravity_inner(m: &Model, d: &mut Data, q: &[f64], g0: V3) {
    // body-frame "acceleration" of gravity (linear part only) and force
    for (i, b) in m.bodies.iter().enumerate() {
        let li = body_placement(&b.tree, b.kind, &b.axis, q[i]);
        d.li[i] = li;
        let ap = match b.parent {
            Some(p) => d.ag[p],
            None => g0,
        };
        let a = li.r.tr_mul(&ap);
        d.ag[i] = a;
        d.f[i] = Force {
            f: a * b.inertia.m,
            n: b.inertia.h.cross(&a),
        };
    }
    let floating = if let Some(ib) = &m.base {
        d.base_f = Force {
            f: g0 * ib.m,
            n: ib.h.cross(&g0),
        };
        true
    } else {
        false
    };
    for i in (0..m.bodies.len()).rev() {
        let b = &m.bodies[i];
        d.uu[i] = match b.kind {
            Kind::Revolute => b.axis.dot(&d.f[i].n),
            Kind::Prismatic => b.axis.dot(&d.f[i].f),
        };
        propagate_force(d, i, b.parent, floating);
    }
}

/// Nonlinear effects `C(q, q̇) q̇ + g(q) = rnea(q, q̇, 0)`.
pub fn nonlinear_effects<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    let (pose, qj) = check_q(m, d, q)?;
    check(m, d, qd, "qd")?;
    let root = Root::new(m, &pose, Some(qd), None);
    let o = m.v_offset();
    match &m.coupling {
        None => rnea_inner(m, d, qj, &qd[o..], None, &root),
        Some(c) => {
            let f = take_full(c, d, qj, Some(&qd[o..]), None)?;
            rnea_inner(m, d, &f.q, &f.qd, None, &root);
            d.full = Some(f);
        }
    }
    gather(m, &d.uu, &d.base_f, d.nle.as_mut_slice());
    Ok(&d.nle)
}

/// World-frame kinematics and inertias shared by CRBA and the Coriolis matrix. Both are
/// invariant under one rigid motion of all frames, so the "world" of these two is chosen to
/// save work: a floating base is put at the origin (its placement does not matter, the base
/// twist being in the base frame), and on a fixed base each root body's own frame is the
/// world of its subtree (M and C do not depend on a root joint's coordinate; subtrees of
/// different root bodies do not couple): no sincos, no pose product and no inertia
/// transform for the root bodies.
#[inline(always)]
fn world_quantities(m: &Model, d: &mut Data, q: &[f64]) {
    let floating = m.base.is_some();
    for (i, b) in m.bodies.iter().enumerate() {
        let o = match b.parent {
            // the parent is a fixed root body, the reference frame itself
            Some(p) if !floating && m.bodies[p].parent.is_none() => {
                body_placement(&b.tree, b.kind, &b.axis, q[i])
            }
            Some(p) => {
                let op = d.o[p];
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
                d.o[i] = Pose::IDENTITY;
                d.sw[i] = subspace(b.kind, &b.axis);
                d.ic[i] = b.inertia;
                continue;
            }
        };
        d.o[i] = o;
        // the joint axis in the world: (R a, p × R a) or (0, R a)
        let ra = o.r * b.axis;
        d.sw[i] = match b.kind {
            Kind::Revolute => Motion {
                w: ra,
                v: o.p.cross(&ra),
            },
            Kind::Prismatic => Motion {
                w: V3::zeros(),
                v: ra,
            },
        };
        d.ic[i] = Inertia::transformed_com(b.inertia.m, &b.com, &b.icom, &o);
    }
}

/// Joint-space mass matrix by the composite-rigid-body algorithm (full symmetric `M(q)`,
/// nv × nv; on a floating base the first 6 rows/columns are the base's, linear then angular).
pub fn crba<'d>(m: &Model, d: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>, DynamicsError> {
    let (_, qj) = check_q(m, d, q)?;
    crba_any(m, d, qj)?;
    Ok(&d.m)
}

/// CRBA into `d.m` with model (joint) coordinates (`Gᵀ M G` for coupled mimic joints).
fn crba_any(m: &Model, d: &mut Data, qj: &[f64]) -> Result<(), DynamicsError> {
    match &m.coupling {
        None => crba_inner(m, d, qj),
        Some(c) => {
            let mut f = take_full(c, d, qj, None, None)?;
            std::mem::swap(&mut d.m, &mut f.mat);
            crba_inner(m, d, &f.q);
            std::mem::swap(&mut d.m, &mut f.mat);
            contract_matrix(c, m.v_offset(), &f.mat, &mut d.m);
            d.full = Some(f);
        }
    }
    Ok(())
}

/// Writes the base rows and columns `k` of a symmetric matrix from a base-frame force
/// `f` (`M[base, k] = [f.f; f.n]`).
#[inline(always)]
fn set_base_column(mat: &mut DMatrix<f64>, k: usize, f: &Force) {
    for r in 0..3 {
        mat[(r, k)] = f.f[r];
        mat[(k, r)] = f.f[r];
        mat[(r + 3, k)] = f.n[r];
        mat[(k, r + 3)] = f.n[r];
    }
}

fn crba_inner(m: &Model, d: &mut Data, q: &[f64]) {
    world_quantities(m, d, q);
    let n = m.bodies.len();
    let o = m.v_offset();
    d.m.as_mut_slice().fill(0.0);
    if let Some(ib) = &m.base {
        d.base_ic = *ib;
    }
    for i in (0..n).rev() {
        let f = d.ic[i].mul_motion(&d.sw[i]);
        d.m[(o + i, o + i)] = d.sw[i].dot(&f);
        let mut j = m.bodies[i].parent;
        while let Some(k) = j {
            let v = d.sw[k].dot(&f);
            d.m[(o + i, o + k)] = v;
            d.m[(o + k, o + i)] = v;
            j = m.bodies[k].parent;
        }
        if o > 0 {
            set_base_column(&mut d.m, o + i, &f);
        }
        let ci = d.ic[i];
        match m.bodies[i].parent {
            Some(p) => d.ic[p].add_assign(&ci),
            None if o > 0 => d.base_ic.add_assign(&ci),
            None => {}
        }
    }
    if o > 0 {
        // M_bb = [[m E, −[h]], [[h], I]] of the whole robot about the base origin
        let ic = d.base_ic;
        let hx = crate::spatial::skew(&ic.h);
        for r in 0..3 {
            d.m[(r, r)] = ic.m;
            for c in 0..3 {
                d.m[(r, c + 3)] = -hx[(r, c)];
                d.m[(r + 3, c)] = hx[(r, c)];
                d.m[(r + 3, c + 3)] = ic.i[(r, c)];
            }
        }
    }
}

/// Coriolis matrix `C(q, q̇)` with the Christoffel symbols of `M`:
/// `C_ij = Σ_k Γ_ijk q̇_k`, `Γ_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)`, so that
/// `C q̇` is the Coriolis/centrifugal torque and `Ṁ − 2C` is skew-symmetric (as Pinocchio's
/// `computeCoriolisMatrix`). On a floating base (whose velocities are not derivatives of
/// coordinates) `C` is Pinocchio's: `C v = nle − g` and `Ṁ − 2C` skew still hold.
///
/// Algorithm (world frame, after Echeandia & Wensing 2021): `C = Σ_b J_bᵀ (I_b J̇_b + B_b J_b)`
/// with the body's spatial inertia `I_b`, its velocity `V_b` and
/// `B_b = ½ (V_b×* I_b − I_b V_b× + (I_b V_b)×̄*)`, where `(h)×̄* X = X ×* h`; sums over
/// subtrees give one backward pass. The free-flyer's columns are the base frame's unit
/// twists, with `J̇ = V_base × J`.
pub fn coriolis_matrix<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    let (_, qj) = check_q(m, d, q)?;
    check(m, d, qd, "qd")?;
    let o = m.v_offset();
    let vb = base_motion(m, qd);
    match &m.coupling {
        None => coriolis_inner(m, d, qj, &qd[o..], &vb),
        Some(c) => {
            // C of the coupled model is Gᵀ C(q_b, G q̇) G (G is constant)
            let mut f = take_full(c, d, qj, Some(&qd[o..]), None)?;
            std::mem::swap(&mut d.cor, &mut f.mat);
            coriolis_inner(m, d, &f.q, &f.qd, &vb);
            std::mem::swap(&mut d.cor, &mut f.mat);
            contract_matrix(c, o, &f.mat, &mut d.cor);
            d.full = Some(f);
        }
    }
    Ok(&d.cor)
}

/// Unit twist of base column `c` (linear x, y, z, angular x, y, z) in the base frame.
#[inline(always)]
fn base_column(c: usize) -> Motion {
    let mut e = Motion::ZERO;
    if c < 3 {
        e.v[c] = 1.0;
    } else {
        e.w[c - 3] = 1.0;
    }
    e
}

/// `(B22, momentum)` of a body of inertia `ic` moving with `vw`:
/// `B22 = ½ (W I − I W − (h v0ᵀ + v0 hᵀ − 2 (v0·h) E) − [n0])`.
#[inline(always)]
fn coriolis_b22(ic: &crate::spatial::Inertia, vw: &Motion) -> (crate::spatial::M3, Force) {
    let h0 = ic.mul_motion(vw);
    let w = crate::spatial::skew(&vw.w);
    let mut b22 = w * ic.i - ic.i * w;
    b22 -= ic.h * vw.v.transpose() + vw.v * ic.h.transpose();
    let dvh = 2.0 * vw.v.dot(&ic.h);
    b22[(0, 0)] += dvh;
    b22[(1, 1)] += dvh;
    b22[(2, 2)] += dvh;
    b22 -= crate::spatial::skew(&h0.n);
    (b22 * 0.5, h0)
}

fn coriolis_inner(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], vb: &Motion) {
    let n = m.bodies.len();
    let o = m.v_offset();
    world_quantities(m, d, q);
    for i in 0..n {
        let b = &m.bodies[i];
        let vw = match b.parent {
            Some(p) => d.v[p].add(&d.sw[i].scale(qd[i])),
            None if o > 0 => vb.add(&d.sw[i].scale(qd[i])),
            None => d.sw[i].scale(qd[i]),
        };
        d.v[i] = vw;
        d.sdw[i] = vw.cross_motion(&d.sw[i]);
        let (b22, h0) = coriolis_b22(&d.ic[i], &vw);
        d.bf[i] = h0.f;
        d.b22[i] = b22;
    }
    if let Some(ib) = &m.base {
        d.base_ic = *ib;
        let (b22, h0) = coriolis_b22(ib, vb);
        d.base_bf = h0.f;
        d.base_b22 = b22;
        for c in 0..6 {
            d.base_sdw[c] = vb.cross_motion(&base_column(c));
        }
    }
    d.cor.as_mut_slice().fill(0.0);
    for i in (0..n).rev() {
        let s = d.sw[i];
        let ic = d.ic[i];
        // F_i = Ic_i Ṡ_i + Bc_i S_i, Bc S = (moment B22 s_w, force s_w × f)
        let mut fi = ic.mul_motion(&d.sdw[i]);
        fi.n += d.b22[i] * s.w;
        fi.f += s.w.cross(&d.bf[i]);
        d.fk[i] = fi;
        for k in i..m.subtree_end[i] {
            d.cor[(o + i, o + k)] = s.dot(&d.fk[k]);
        }
        // strict ancestors k: C_ik = (Ic_i S_i)·Ṡ_k + (Bc_iᵀ S_i)·S_k
        let a = ic.mul_motion(&s);
        let bt = d.bf[i].cross(&s.v) + d.b22[i].tr_mul(&s.w);
        let mut j = m.bodies[i].parent;
        while let Some(k) = j {
            d.cor[(o + i, o + k)] = d.sdw[k].dot(&a) + bt.dot(&d.sw[k].w);
            j = m.bodies[k].parent;
        }
        if o > 0 {
            // the base is an ancestor of every body: rows e_r · F_i, columns as above
            for r in 0..3 {
                d.cor[(r, o + i)] = fi.f[r];
                d.cor[(r + 3, o + i)] = fi.n[r];
            }
            for c in 0..6 {
                let bs = if c < 3 { 0.0 } else { bt[c - 3] };
                d.cor[(o + i, c)] = d.base_sdw[c].dot(&a) + bs;
            }
        }
        let (bf, b22) = (d.bf[i], d.b22[i]);
        match m.bodies[i].parent {
            Some(p) => {
                d.ic[p].add_assign(&ic);
                d.bf[p] += bf;
                d.b22[p] += b22;
            }
            None if o > 0 => {
                d.base_ic.add_assign(&ic);
                d.base_bf += bf;
                d.base_b22 += b22;
            }
            None => {}
        }
    }
    if o > 0 {
        let ic = d.base_ic;
        for c in 0..6 {
            let mut fc = ic.mul_motion(&d.base_sdw[c]);
            if c >= 3 {
                let e = base_column(c).w;
                fc.n += d.base_b22 * e;
                fc.f += e.cross(&d.base_bf);
            }
            for r in 0..3 {
                d.cor[(r, c)] = fc.f[r];
                d.cor[(r + 3, c)] = fc.n[r];
            }
        }
    }
}

/// Forward dynamics by the articulated-body algorithm:
/// `q̈ = M⁻¹ (τ − C q̇ − g)` (on a floating base `q̈[0..6]` is the base's `v̇`, body frame).
pub fn aba<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    let (pose, qj) = check_q(m, d, q)?;
    check(m, d, qd, "qd")?;
    check(m, d, tau, "tau")?;
    let o = m.v_offset();
    let root = Root::new(m, &pose, Some(qd), None);
    let Some(c) = &m.coupling else {
        aba_inner(m, d, qj, &qd[o..], tau, &root)?;
        return Ok(&d.qdd);
    };
    // coupled mimic joints: the tree's ABA does not apply; q̈ = (Gᵀ M G)⁻¹ (τ − Gᵀ nle)
    let f = take_full(c, d, qj, Some(&qd[o..]), None)?;
    rnea_inner(m, d, &f.q, &f.qd, None, &root);
    d.full = Some(f);
    gather(m, &d.uu, &d.base_f, d.qdd.as_mut_slice());
    for i in 0..m.nv() {
        d.qdd[i] = tau[i] - d.qdd[i];
    }
    crba_any(m, d, qj)?;
    factor_mass_matrix(m, d)?;
    solve_factored(&d.chol, &mut d.qdd);
    Ok(&d.qdd)
}

/// ABA into `d.qdd`; `tau` is the whole (nv) vector, `root` holds the base velocity and
/// `−g` in the base frame (a fixed base: zero velocity, `a = (0, −g)`).
fn aba_inner(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    root: &Root,
) -> Result<(), DynamicsError> {
    let n = m.bodies.len();
    let o = m.v_offset();
    for (i, b) in m.bodies.iter().enumerate() {
        let li = body_placement(&b.tree, b.kind, &b.axis, q[i]);
        d.li[i] = li;
        let vj = subspace(b.kind, &b.axis).scale(qd[i]);
        let v = match b.parent {
            Some(p) => li.inv_act_motion(&d.v[p]).add(&vj),
            None if o > 0 => li.inv_act_motion(&root.v).add(&vj),
            None => vj,
        };
        d.v[i] = v;
        d.c[i] = v.cross_motion(&vj);
        d.ia[i] = ArtInertia::from_rigid(&b.inertia);
        d.pa[i] = v.cross_force(&b.inertia.mul_motion(&v));
    }
    if let Some(ib) = &m.base {
        d.base_ia = ArtInertia::from_rigid(ib);
        d.base_pa = root.v.cross_force(&ib.mul_motion(&root.v));
    }
    for i in (0..n).rev() {
        let b = &m.bodies[i];
        let s = subspace(b.kind, &b.axis);
        let u = d.ia[i].mul_motion(&s);
        let dd = s.dot(&u);
        if !(dd > m.pivot_tol) {
            return Err(DynamicsError::SingularMassMatrix {
                joint: m.joint_names[i].clone(),
                pivot: dd,
            });
        }
        let dinv = 1.0 / dd;
        let uu = tau[o + i] - s.dot(&d.pa[i]);
        d.u[i] = u;
        d.dinv[i] = dinv;
        d.uu[i] = uu;
        if b.parent.is_some() || o > 0 {
            let mut ia = d.ia[i];
            ia.sub_outer(&u, dinv);
            let mut pa = d.pa[i];
            pa.add_assign(&ia.mul_motion(&d.c[i]));
            pa.n += u.n * (uu * dinv);
            pa.f += u.f * (uu * dinv);
            let li = d.li[i];
            let iap = ia.transformed(&li);
            let pap = li.act_force(&pa);
            match b.parent {
                Some(p) => {
                    d.ia[p].add_assign(&iap);
                    d.pa[p].add_assign(&pap);
                }
                None => {
                    d.base_ia.add_assign(&iap);
                    d.base_pa.add_assign(&pap);
                }
            }
        }
    }
    let a_root = if o > 0 {
        // the base: IA_b a_b + pA_b = τ_b (S = identity), a_b = v̇_b + (0, −g_b)
        let a = solve_base(&d.base_ia, &d.base_pa, tau)?;
        let vdot = Motion {
            w: a.w - root.a.w,
            v: a.v - root.a.v,
        };
        for r in 0..3 {
            d.qdd[r] = vdot.v[r];
            d.qdd[r + 3] = vdot.w[r];
        }
        a
    } else {
        root.a
    };
    for i in 0..n {
        let b = &m.bodies[i];
        let ap = match b.parent {
            Some(p) => d.a[p],
            None => a_root,
        };
        let a = d.li[i].inv_act_motion(&ap).add(&d.c[i]);
        let qdd = (d.uu[i] - a.dot(&d.u[i])) * d.dinv[i];
        d.qdd[o + i] = qdd;
        d.a[i] = a.add(&subspace(b.kind, &b.axis).scale(qdd));
    }
    Ok(())
}

/// `a = IA⁻¹ (τ_base − pA)` for the 6 × 6 articulated inertia of the floating base
/// (symmetric positive definite unless the whole robot is massless).
fn solve_base(ia: &ArtInertia, pa: &Force, tau: &[f64]) -> Result<Motion, DynamicsError> {
    // column-major 6 x 6 [[aa, av], [avᵀ, vv]] (motion (w, v) to force (n, f))
    let mut k = [0.0; 36];
    for c in 0..3 {
        for r in 0..3 {
            k[r + 6 * c] = ia.aa[(r, c)];
            k[r + 6 * (c + 3)] = ia.av[(r, c)];
            k[r + 3 + 6 * c] = ia.av[(c, r)];
            k[r + 3 + 6 * (c + 3)] = ia.vv[(r, c)];
        }
    }
    let mut x = [
        tau[3] - pa.n[0],
        tau[4] - pa.n[1],
        tau[5] - pa.n[2],
        tau[0] - pa.f[0],
        tau[1] - pa.f[1],
        tau[2] - pa.f[2],
    ];
    if let Err(e) = ballast_linalg::cholesky_checked(6, &mut k, 1e-13) {
        return Err(DynamicsError::SingularMassMatrix {
            joint: crate::model::ROOT_JOINT.into(),
            pivot: e.pivot,
        });
    }
    ballast_linalg::chol_solve(6, &k, &mut x, 1);
    Ok(Motion {
        w: V3::new(x[0], x[1], x[2]),
        v: V3::new(x[3], x[4], x[5]),
    })
}

/// `M(q)⁻¹` by CRBA and a Cholesky factorisation `M = L Lᵀ` (`ballast-linalg`; no
/// allocation). `SingularMassMatrix` names the joint whose pivot vanished.
pub fn mass_matrix_inverse<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    let (_, qj) = check_q(m, d, q)?;
    crba_any(m, d, qj)?;
    factor_mass_matrix(m, d)?;
    let n = m.nv();
    // M⁻¹ = Yᵀ Y with Y = L⁻¹: forward substitution (column-oriented, vectorisable), then
    // one blocked product; the back substitution by dot products is latency-bound and was
    // 3× slower at nv = 38
    d.minv.fill_with_identity();
    ballast_linalg::chol_lsolve(n, d.chol.as_slice(), d.minv.as_mut_slice(), n);
    ballast_linalg::transpose(n, n, d.minv.as_slice(), d.scratch.as_mut_slice());
    ballast_linalg::gemm(
        n,
        n,
        n,
        1.0,
        d.scratch.as_slice(),
        n.max(1),
        d.minv.as_slice(),
        n.max(1),
        0.0,
        d.chol.as_mut_slice(),
        n.max(1),
    );
    // exactly symmetric: the lower triangle mirrored
    for j in 0..n {
        for i in j..n {
            let v = d.chol[(i, j)];
            d.minv[(i, j)] = v;
            d.minv[(j, i)] = v;
        }
    }
    Ok(&d.minv)
}

/// `d.chol` = the Cholesky factor of `d.m` (lower triangle); a pivot at or below
/// `1e-13 max_i M_ii` is `SingularMassMatrix` naming its coordinate.
fn factor_mass_matrix(m: &Model, d: &mut Data) -> Result<(), DynamicsError> {
    d.chol.copy_from(&d.m);
    let n = m.nv();
    ballast_linalg::cholesky_checked(n, d.chol.as_mut_slice(), 1e-13).map_err(|e| {
        DynamicsError::SingularMassMatrix {
            joint: m.coordinate_name(e.index).to_string(),
            pivot: e.pivot,
        }
    })
}

/// Solve `M(q) x = b` (CRBA + Cholesky), result in `d.qdd`-sized scratch returned by
/// reference. No allocation.
pub fn mass_matrix_solve<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    b: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    let (_, qj) = check_q(m, d, q)?;
    check(m, d, b, "b")?;
    crba_any(m, d, qj)?;
    factor_mass_matrix(m, d)?;
    d.tmp.as_mut_slice().copy_from_slice(b);
    solve_factored(&d.chol, &mut d.tmp);
    Ok(&d.tmp)
}

/// `x ← (L Lᵀ)⁻¹ x` with the lower triangle `L` of `l`.
fn solve_factored(l: &DMatrix<f64>, x: &mut DVector<f64>) {
    let n = x.len();
    ballast_linalg::chol_solve(n, l.as_slice(), x.as_mut_slice(), 1);
}

fn frame_pose_after_fk(m: &Model, d: &Data, f: FrameId) -> Result<Pose, DynamicsError> {
    let fr = m.check_frame(f)?;
    Ok(match fr.body {
        Some(b) => d.o[b].compose(&fr.placement),
        None if m.base.is_some() => d.base_o.compose(&fr.placement),
        None => fr.placement,
    })
}

/// World placement of a frame as `(R, t)`: `p_world = R p_frame + t`.
pub fn frame_pose(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    f: FrameId,
) -> Result<(Matrix3<f64>, Vector3<f64>), DynamicsError> {
    let (root, qj) = check_q(m, d, q)?;
    fk_any(m, d, &root, qj)?;
    let p = frame_pose_after_fk(m, d, f)?;
    Ok((p.r, p.p))
}

/// Like [`frame_pose`] but reuses the last [`forward_kinematics`] call (with no `crba`,
/// `coriolis_matrix` or `mass_matrix_*` call in between: those keep placements relative to
/// the root bodies in the same workspace).
pub fn frame_placement_after_fk(
    m: &Model,
    d: &Data,
    f: FrameId,
) -> Result<(Matrix3<f64>, Vector3<f64>), DynamicsError> {
    let p = frame_pose_after_fk(m, d, f)?;
    Ok((p.r, p.p))
}

/// World placement of any frame (link, also merged through fixed joints, or joint frame).
pub fn frame_placement(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    f: FrameId,
) -> Result<Isometry3<f64>, DynamicsError> {
    let (r, t) = frame_pose(m, d, q, f)?;
    let rot = nalgebra::Rotation3::from_matrix_unchecked(r);
    Ok(Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&rot),
    ))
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

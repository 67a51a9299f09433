//! Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone 2008, §5.3):
//! forward pass `v_i = X_i v_λ(i) + S_i q̇_i`, `a_i = X_i a_λ(i) + S_i q̈_i + v_i × S_i q̇_i`,
//! `f_i = I_i a_i + v_i ×* I_i v_i`; backward pass `τ_i = S_iᵀ f_i`, `f_λ(i) += X_iᵀ f_i`.
//! Gravity enters as the base acceleration `a_0 = −g` (so `τ = M q̈ + C q̇ + g`); `g(q)` and
//! `C q̇ + g` are the same recursion with `q̇ = q̈ = 0` and `q̈ = 0`.
use nalgebra::DVector;

use super::{check, check_q, gather, take_full, Root};
use crate::data::Data;
use crate::error::DynamicsError;
use crate::joint::{body_placement, subspace, Kind};
use crate::model::Model;
use crate::spatial::{Force, V3};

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
pub(super) fn rnea_inner(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: Option<&[f64]>,
    root: &Root,
) {
    rnea_avx2_or_not(m, d, (q, qd, qdd, root));
}

/// The arguments of [`rnea_tree`]: `(q, q̇, q̈, root)`.
type Args<'a> = (&'a [f64], &'a [f64], Option<&'a [f64]>, &'a Root);

avx2_dispatch! {
    /// [`rnea_tree`] (AVX2 when the CPU has it).
    fn rnea_avx2_or_not(m: &Model, d: &mut Data, args: Args<'_>) = rnea_tree, rnea_tree
}

#[inline(always)]
fn rnea_tree(m: &Model, d: &mut Data, (q, qd, qdd, root): Args<'_>) {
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

avx2_dispatch! {
    /// [`gravity_tree`] (AVX2 when the CPU has it).
    fn gravity_inner(m: &Model, d: &mut Data, q: &[f64], g0: V3) = gravity_tree, gravity_tree
}

/// Gravity torques of the bodies into `d.uu` (and the base's into `d.base_f`); `g0` is the
/// linear "acceleration" `−g` in the frame the tree hangs from.
#[inline(always)]
fn gravity_tree(m: &Model, d: &mut Data, q: &[f64], g0: V3) {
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

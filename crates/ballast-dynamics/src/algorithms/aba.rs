//! Forward dynamics by the articulated-body algorithm (Featherstone 2008, §7.3):
//! `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q))` in O(n): articulated inertias
//! `I^A_λ += X*(I^A_i − U_i D_i⁻¹ U_iᵀ)X`, `U_i = I^A_i S_i`, `D_i = S_iᵀ U_i`, then
//! `q̈_i = D_i⁻¹ (u_i − U_iᵀ a'_i)`. A pivot `D_i` at or below the model's tolerance is
//! `SingularMassMatrix` naming the joint. With coupled mimic joints (no tree ABA),
//! `q̈ = (Gᵀ M G)⁻¹ (τ − Gᵀ nle)` by CRBA and Cholesky.
use nalgebra::DVector;

use super::articulated::{
    act_force, elementary_axis, elementary_placement, pivot, project, transform, AxisOffset,
    Elementary, General, Offset, Rotation, Shift,
};
use super::crba::{crba_any, factor_mass_matrix, solve_factored};
use super::rnea::rnea_inner;
use super::{check, check_q, fixed_base_args_ok, gather, take_full, Root};
use crate::data::Data;
use crate::error::DynamicsError;
use crate::joint::{body_placement, subspace, Kind};
use crate::model::Model;
use crate::spatial::{ArtInertia, Force, Motion, Pose, V3};

/// Forward dynamics by the articulated-body algorithm:
/// `q̈ = M⁻¹ (τ − C q̇ − g)` (on a floating base `q̈[0..6]` is the base's `v̇`, body frame).
pub fn aba<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    let (root, qj) = if fixed_base_args_ok(m, d, q, qd, tau) {
        (Root::fixed(m), q)
    } else {
        let (pose, qj) = check_q(m, d, q)?;
        check(m, d, qd, "qd")?;
        check(m, d, tau, "tau")?;
        (Root::new(m, &pose, Some(qd), None), qj)
    };
    let o = m.v_offset();
    let Some(c) = &m.coupling else {
        aba_inner(m, d, (qj, &qd[o..], tau, &root))?;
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

/// The arguments of [`aba_inner`]: `(q, q̇, τ)` (joint coordinates, joint velocities, the whole
/// nv vector `τ`) and the root motion.
type Args<'a> = (&'a [f64], &'a [f64], &'a [f64], &'a Root);

avx2_dispatch! {
    /// ABA into `d.qdd`; `tau` is the whole (nv) vector, `root` holds the base velocity and
    /// `−g` in the base frame (a fixed base: zero velocity, `a = (0, −g)`).
    fn aba_inner(m: &Model, d: &mut Data, args: Args<'_>) -> Result<(), DynamicsError>
        = aba_tree::<true>, aba_tree::<false>
}

/// The articulated-body algorithm's three passes; `INLINE` inlines the elementary transform
/// (the AVX2 build, where that is cheaper on every robot measured; out of line otherwise).
#[inline(always)]
fn aba_tree<const INLINE: bool>(
    m: &Model,
    d: &mut Data,
    (q, qd, tau, root): Args<'_>,
) -> Result<(), DynamicsError> {
    let n = m.bodies.len();
    let o = m.v_offset();
    // equal lengths up front: no bounds checks per body below (parents still checked)
    let (q, qd, tau_j) = (&q[..n], &qd[..n], &tau[o..o + n]);
    let (li, vel, c, ia, pa) = (
        &mut d.li[..n],
        &mut d.v[..n],
        &mut d.c[..n],
        &mut d.ia[..n],
        &mut d.pa[..n],
    );
    let (us, dinvs, uus) = (&mut d.u[..n], &mut d.dinv[..n], &mut d.uu[..n]);
    for (i, b) in m.bodies.iter().enumerate() {
        let l = match elementary_axis(b) {
            Some(k) => elementary_placement(b, k, q[i]),
            None => body_placement(&b.tree, b.kind, &b.axis, q[i]),
        };
        li[i] = l;
        let vj = subspace(b.kind, &b.axis).scale(qd[i]);
        let vp = match b.parent {
            Some(p) => Some(&vel[p]),
            None if o > 0 => Some(&root.v),
            None => None,
        };
        let Some(vp) = vp else {
            // a root body of a fixed base: v = vj, v × vj = 0
            vel[i] = vj;
            c[i] = Motion::ZERO;
            ia[i] = ArtInertia::from_rigid(&b.inertia);
            pa[i] = vj.cross_force(&b.inertia.mul_motion(&vj));
            continue;
        };
        let v = l.inv_act_motion(vp).add(&vj);
        vel[i] = v;
        // v × vj with vj = (ω_j, 0) or (0, v_j)
        c[i] = match b.kind {
            Kind::Revolute => Motion {
                w: v.w.cross(&vj.w),
                v: v.v.cross(&vj.w),
            },
            Kind::Prismatic => Motion {
                w: V3::zeros(),
                v: v.w.cross(&vj.v),
            },
        };
        ia[i] = ArtInertia::from_rigid(&b.inertia);
        pa[i] = v.cross_force(&b.inertia.mul_motion(&v));
    }
    if let Some(ib) = &m.base {
        d.base_ia = ArtInertia::from_rigid(ib);
        d.base_pa = root.v.cross_force(&ib.mul_motion(&root.v));
    }
    for i in (0..n).rev() {
        let b = &m.bodies[i];
        let s = subspace(b.kind, &b.axis);
        let (u, dinv) = pivot(m, i, &ia[i], b, &s)?;
        let uu = tau_j[i]
            - match b.principal {
                Some(k) => b.axis[k] * pa[i].n[k],
                None => s.dot(&pa[i]),
            };
        us[i] = u;
        dinvs[i] = dinv;
        uus[i] = uu;
        if b.parent.is_some() || o > 0 {
            let iai = project(&ia[i], &u, dinv);
            let mut pai = pa[i];
            pai.add_assign(&iai.mul_motion(&c[i]));
            pai.n += u.n * (uu * dinv);
            pai.f += u.f * (uu * dinv);
            let l = &li[i];
            let (ia_p, pa_p) = match b.parent {
                Some(p) => (&mut ia[p], &mut pa[p]),
                None => (&mut d.base_ia, &mut d.base_pa),
            };
            match elementary_axis(b) {
                Some(0) if INLINE => accumulate::<0>(l, &iai, &pai, ia_p, pa_p),
                Some(1) if INLINE => accumulate::<1>(l, &iai, &pai, ia_p, pa_p),
                Some(_) if INLINE => accumulate::<2>(l, &iai, &pai, ia_p, pa_p),
                Some(0) => accumulate_elementary::<0>(l, &iai, &pai, ia_p, pa_p),
                Some(1) => accumulate_elementary::<1>(l, &iai, &pai, ia_p, pa_p),
                Some(_) => accumulate_elementary::<2>(l, &iai, &pai, ia_p, pa_p),
                None => {
                    let (r, p) = (General(&l.r), Offset(&l.p));
                    ia_p.add_assign(&transform(&r, &p, &iai));
                    pa_p.add_assign(&act_force(&r, &p, &pai));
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
    let (acc, qdd) = (&mut d.a[..n], &mut d.qdd.as_mut_slice()[o..o + n]);
    for (i, b) in m.bodies.iter().enumerate() {
        let ap = match b.parent {
            Some(p) => acc[p],
            None => a_root,
        };
        let a = li[i].inv_act_motion(&ap).add(&c[i]);
        let x = (uus[i] - a.dot(&us[i])) * dinvs[i];
        qdd[i] = x;
        acc[i] = match b.principal {
            Some(k) => {
                let mut a = a;
                a.w[k] += b.axis[k] * x;
                a
            }
            None => a.add(&subspace(b.kind, &b.axis).scale(x)),
        };
    }
    Ok(())
}

/// `I^A_λ += X* I^A X⁻¹`, `p^A_λ += X* p^A` for a placement rotating by the elementary
/// `R_K` (out of line: inlined beside the general arm it costs the other bodies more than it
/// saves, callgrind).
#[inline(never)]
fn accumulate_elementary<const K: usize>(
    li: &Pose,
    ia: &ArtInertia,
    pa: &Force,
    ia_p: &mut ArtInertia,
    pa_p: &mut Force,
) {
    accumulate::<K>(li, ia, pa, ia_p, pa_p);
}

/// [`accumulate_elementary`], inlined.
#[inline(always)]
fn accumulate<const K: usize>(
    li: &Pose,
    ia: &ArtInertia,
    pa: &Force,
    ia_p: &mut ArtInertia,
    pa_p: &mut Force,
) {
    let r = Elementary::<K>::of(&li.r);
    let p = &li.p;
    match (p.x == 0.0, p.y == 0.0, p.z == 0.0) {
        (_, true, true) => shifted(&r, &AxisOffset::<0>(p.x), ia, pa, ia_p, pa_p),
        (true, _, true) => shifted(&r, &AxisOffset::<1>(p.y), ia, pa, ia_p, pa_p),
        (true, true, _) => shifted(&r, &AxisOffset::<2>(p.z), ia, pa, ia_p, pa_p),
        _ => shifted(&r, &Offset(p), ia, pa, ia_p, pa_p),
    }
}

/// `I^A_λ += X* I^A X⁻¹`, `p^A_λ += X* p^A` for the placement `(r, p)`.
#[inline(always)]
fn shifted(
    r: &impl Rotation,
    p: &impl Shift,
    ia: &ArtInertia,
    pa: &Force,
    ia_p: &mut ArtInertia,
    pa_p: &mut Force,
) {
    ia_p.add_assign(&transform(r, p, ia));
    pa_p.add_assign(&act_force(r, p, pa));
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

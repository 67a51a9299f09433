//! Forward dynamics by the articulated-body algorithm (Featherstone 2008, §7.3):
//! `q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q))` in O(n): articulated inertias
//! `I^A_λ += X*(I^A_i − U_i D_i⁻¹ U_iᵀ)X`, `U_i = I^A_i S_i`, `D_i = S_iᵀ U_i`, then
//! `q̈_i = D_i⁻¹ (u_i − U_iᵀ a'_i)`. A pivot `D_i` at or below the model's tolerance is
//! `SingularMassMatrix` naming the joint. With coupled mimic joints (no tree ABA),
//! `q̈ = (Gᵀ M G)⁻¹ (τ − Gᵀ nle)` by CRBA and Cholesky.
use nalgebra::DVector;

use super::crba::{crba_any, factor_mass_matrix, solve_factored};
use super::rnea::rnea_inner;
use super::{articulated_pivot, check, check_q, gather, take_full, Root};
use crate::data::Data;
use crate::error::DynamicsError;
use crate::joint::{body_placement, subspace};
use crate::model::Model;
use crate::spatial::{ArtInertia, Force, Motion, Pose, M3, V3};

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
        let (u, dinv) = articulated_pivot(m, i, &d.ia[i], &s)?;
        let uu = tau[o + i] - s.dot(&d.pa[i]);
        d.u[i] = u;
        d.dinv[i] = dinv;
        d.uu[i] = uu;
        if b.parent.is_some() || o > 0 {
            let ia = project(&d.ia[i], &u, dinv);
            let mut pa = d.pa[i];
            pa.add_assign(&ia.mul_motion(&d.c[i]));
            pa.n += u.n * (uu * dinv);
            pa.f += u.f * (uu * dinv);
            let li = &d.li[i];
            let iap = transform_sym(&ia, li);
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

/// `I^A − U D⁻¹ Uᵀ` for a symmetric `I^A`: the six independent entries of the diagonal
/// blocks only (the result is exactly symmetric).
#[inline(always)]
fn project(ia: &ArtInertia, u: &Force, dinv: f64) -> ArtInertia {
    let un = u.n * dinv;
    let uf = u.f * dinv;
    let sym = |a: &M3, x: &V3, y: &V3| {
        let e = |i: usize, j: usize| a[(i, j)] - x[i] * y[j];
        let (e01, e02, e12) = (e(0, 1), e(0, 2), e(1, 2));
        M3::new(e(0, 0), e01, e02, e01, e(1, 1), e12, e02, e12, e(2, 2))
    };
    ArtInertia {
        aa: sym(&ia.aa, &un, &u.n),
        av: ia.av - un * u.f.transpose(),
        vv: sym(&ia.vv, &uf, &u.f),
    }
}

/// `R A Rᵀ` for a symmetric `A`: `B = R A`, then the six entries `b_i · r_j` (`i ≤ j`).
#[inline(always)]
fn rot_sym(r: &M3, a: &M3) -> M3 {
    let b = r * a;
    let e =
        |i: usize, j: usize| b[(i, 0)] * r[(j, 0)] + b[(i, 1)] * r[(j, 1)] + b[(i, 2)] * r[(j, 2)];
    let (e01, e02, e12) = (e(0, 1), e(0, 2), e(1, 2));
    M3::new(e(0, 0), e01, e02, e01, e(1, 1), e12, e02, e12, e(2, 2))
}

/// The symmetric articulated inertia in the parent frame of `pose` (`X* I X⁻¹`), for
/// symmetric diagonal blocks: rotated `aa = R aa Rᵀ`, `av = R av Rᵀ`, `vv = R vv Rᵀ`, then
/// the origin shifted by `p` (`P = [p]`): `av' = av + P vv`, `aa' = aa + P avᵀ − av' P`
/// (symmetric: `P avᵀ − av P` and `−P vv P` are), the column `j` of `P avᵀ` being
/// `p × (row j of av)` and the row `i` of `av' P` being `(row i of av') × p`; six entries of
/// `aa'`.
#[inline(always)]
fn transform_sym(ia: &ArtInertia, pose: &Pose) -> ArtInertia {
    let r = &pose.r;
    let p = &pose.p;
    let aa = rot_sym(r, &ia.aa);
    let vv = rot_sym(r, &ia.vv);
    let av = r * ia.av * r.transpose();
    let av_p = M3::from_columns(&[
        av.column(0) + p.cross(&vv.column(0)),
        av.column(1) + p.cross(&vv.column(1)),
        av.column(2) + p.cross(&vv.column(2)),
    ]);
    let row = |m: &M3, i: usize| V3::new(m[(i, 0)], m[(i, 1)], m[(i, 2)]);
    // x[j] = p × (row j of av), y[i] = (row i of av') × p
    let x = [
        p.cross(&row(&av, 0)),
        p.cross(&row(&av, 1)),
        p.cross(&row(&av, 2)),
    ];
    let y = [
        row(&av_p, 0).cross(p),
        row(&av_p, 1).cross(p),
        row(&av_p, 2).cross(p),
    ];
    let e = |i: usize, j: usize| aa[(i, j)] + x[j][i] - y[i][j];
    let (e01, e02, e12) = (e(0, 1), e(0, 2), e(1, 2));
    ArtInertia {
        aa: M3::new(e(0, 0), e01, e02, e01, e(1, 1), e12, e02, e12, e(2, 2)),
        av: av_p,
        vv,
    }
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

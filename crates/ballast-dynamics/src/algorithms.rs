//! Rigid-body algorithms (Featherstone's spatial-vector formulation), Pinocchio-style free
//! functions over a [`Model`] and a [`Data`] workspace. None of them allocates.
//!
//! Equation of motion: `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ` (rigid-body terms only: joint
//! damping and friction are *not* included; see [`Model::damping`]).
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::data::{Data, Full};
use crate::error::DynamicsError;
use crate::model::{body_placement, Coupling, FrameId, Kind, Model};
use crate::spatial::{ArtInertia, Force, Motion, Pose, V3};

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

fn check(m: &Model, d: &Data, x: &[f64], name: &'static str) -> Result<(), DynamicsError> {
    let n = m.nv();
    if x.len() != n {
        return Err(DynamicsError::DimensionMismatch {
            argument: name,
            expected: n,
            got: x.len(),
        });
    }
    if d.nv != n || d.li.len() != m.bodies.len() || d.full.is_some() != m.coupling.is_some() {
        return Err(DynamicsError::DimensionMismatch {
            argument: "data (made for another model)",
            expected: m.bodies.len(),
            got: d.li.len(),
        });
    }
    for (i, v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(DynamicsError::NonFiniteInput {
                argument: name,
                index: i,
                joint: m.joint_names[i].clone(),
            });
        }
    }
    Ok(())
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

/// `out = Gᵀ full G` for a body-indexed square matrix.
fn contract_matrix(c: &Coupling, full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    out.as_mut_slice().fill(0.0);
    let n = full.nrows();
    for j in 0..n {
        let (cj, mj) = (c.coord[j], c.mult[j]);
        for i in 0..n {
            out[(c.coord[i], cj)] += c.mult[i] * mj * full[(i, j)];
        }
    }
}

/// Forward kinematics with model coordinates (expanded for coupled mimic joints).
fn fk_any(m: &Model, d: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    match &m.coupling {
        None => forward_kinematics_inner(m, d, q),
        Some(c) => {
            let f = take_full(c, d, q, None, None)?;
            forward_kinematics_inner(m, d, &f.q);
            d.full = Some(f);
        }
    }
    Ok(())
}

/// World placements `o` (the relative ones are not needed by the callers: `rnea`, `gravity`
/// and `aba` compute theirs).
#[inline(always)]
fn forward_kinematics_inner(m: &Model, d: &mut Data, q: &[f64]) {
    for (i, b) in m.bodies.iter().enumerate() {
        let li = body_placement(&b.tree, b.kind, &b.axis, q[i]);
        d.o[i] = match b.parent {
            Some(p) => d.o[p].compose(&li),
            None => li,
        };
    }
}

/// Forward kinematics: world placement of every body (used by `frame_placement` and
/// `frame_jacobian`; call it yourself to then read several frames with
/// [`frame_placement_after_fk`]).
pub fn forward_kinematics(m: &Model, d: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    check(m, d, q, "q")?;
    fk_any(m, d, q)
}

/// Inverse dynamics by the recursive Newton–Euler algorithm:
/// `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` (N m for revolute, N for prismatic joints).
pub fn rnea<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check(m, d, q, "q")?;
    check(m, d, qd, "qd")?;
    check(m, d, qdd, "qdd")?;
    match &m.coupling {
        None => {
            rnea_inner(m, d, q, qd, Some(qdd));
            for i in 0..m.nv() {
                d.tau[i] = d.uu[i];
            }
        }
        Some(c) => {
            let f = take_full(c, d, q, Some(qd), Some(qdd))?;
            rnea_inner(m, d, &f.q, &f.qd, Some(&f.qdd));
            d.full = Some(f);
            c.contract(&d.uu, d.tau.as_mut_slice());
        }
    }
    Ok(&d.tau)
}

/// RNEA into `d.uu`; `qdd = None` means zero acceleration.
fn rnea_inner(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], qdd: Option<&[f64]>) {
    let a0 = Motion {
        w: V3::zeros(),
        v: -m.gravity,
    };
    for (i, b) in m.bodies.iter().enumerate() {
        let li = body_placement(&b.tree, b.kind, &b.axis, q[i]);
        d.li[i] = li;
        let s = subspace(b.kind, &b.axis);
        let vj = s.scale(qd[i]);
        let (vp, ap) = match b.parent {
            Some(p) => (d.v[p], d.a[p]),
            None => (Motion::ZERO, a0),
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
    for i in (0..m.bodies.len()).rev() {
        let b = &m.bodies[i];
        let s = subspace(b.kind, &b.axis);
        d.uu[i] = s.dot(&d.f[i]);
        if let Some(p) = b.parent {
            let fp = d.li[i].act_force(&d.f[i]);
            d.f[p].add_assign(&fp);
        }
    }
}

/// Generalized gravity `g(q) = rnea(q, 0, 0)`: the torque that holds the robot still
/// (left-hand side of `M q̈ + C q̇ + g = τ`, as Pinocchio; Drake's `τ_g` is `−g`).
pub fn gravity<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check(m, d, q, "q")?;
    match &m.coupling {
        None => {
            gravity_inner(m, d, q);
            for i in 0..m.nv() {
                d.g[i] = d.uu[i];
            }
        }
        Some(c) => {
            let f = take_full(c, d, q, None, None)?;
            gravity_inner(m, d, &f.q);
            d.full = Some(f);
            c.contract(&d.uu, d.g.as_mut_slice());
        }
    }
    Ok(&d.g)
}

/// Gravity torques of the bodies into `d.uu`.
#[inline(always)]
fn gravity_inner(m: &Model, d: &mut Data, q: &[f64]) {
    let g0 = -m.gravity;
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
    for i in (0..m.bodies.len()).rev() {
        let b = &m.bodies[i];
        d.uu[i] = match b.kind {
            Kind::Revolute => b.axis.dot(&d.f[i].n),
            Kind::Prismatic => b.axis.dot(&d.f[i].f),
        };
        if let Some(p) = b.parent {
            let fp = d.li[i].act_force(&d.f[i]);
            d.f[p].add_assign(&fp);
        }
    }
}

/// Nonlinear effects `C(q, q̇) q̇ + g(q) = rnea(q, q̇, 0)`.
pub fn nonlinear_effects<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check(m, d, q, "q")?;
    check(m, d, qd, "qd")?;
    match &m.coupling {
        None => {
            rnea_inner(m, d, q, qd, None);
            for i in 0..m.nv() {
                d.nle[i] = d.uu[i];
            }
        }
        Some(c) => {
            let f = take_full(c, d, q, Some(qd), None)?;
            rnea_inner(m, d, &f.q, &f.qd, None);
            d.full = Some(f);
            c.contract(&d.uu, d.nle.as_mut_slice());
        }
    }
    Ok(&d.nle)
}

/// World-frame kinematics and inertias shared by CRBA and the Coriolis matrix.
#[inline(always)]
fn world_quantities(m: &Model, d: &mut Data, q: &[f64]) {
    forward_kinematics_inner(m, d, q);
    for (i, b) in m.bodies.iter().enumerate() {
        let o = d.o[i];
        d.sw[i] = o.act_motion(&subspace(b.kind, &b.axis));
        d.ic[i] = b.inertia.transformed(&o);
    }
}

/// Joint-space mass matrix by the composite-rigid-body algorithm (full symmetric `M(q)`).
pub fn crba<'d>(m: &Model, d: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check(m, d, q, "q")?;
    crba_any(m, d, q)?;
    Ok(&d.m)
}

/// CRBA into `d.m` with model coordinates (`Gᵀ M G` for coupled mimic joints).
fn crba_any(m: &Model, d: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    match &m.coupling {
        None => crba_inner(m, d, q),
        Some(c) => {
            let mut f = take_full(c, d, q, None, None)?;
            std::mem::swap(&mut d.m, &mut f.mat);
            crba_inner(m, d, &f.q);
            std::mem::swap(&mut d.m, &mut f.mat);
            contract_matrix(c, &f.mat, &mut d.m);
            d.full = Some(f);
        }
    }
    Ok(())
}

fn crba_inner(m: &Model, d: &mut Data, q: &[f64]) {
    world_quantities(m, d, q);
    let n = m.bodies.len();
    d.m.as_mut_slice().fill(0.0);
    for i in (0..n).rev() {
        let f = d.ic[i].mul_motion(&d.sw[i]);
        d.m[(i, i)] = d.sw[i].dot(&f);
        let mut j = m.bodies[i].parent;
        while let Some(k) = j {
            let v = d.sw[k].dot(&f);
            d.m[(i, k)] = v;
            d.m[(k, i)] = v;
            j = m.bodies[k].parent;
        }
        if let Some(p) = m.bodies[i].parent {
            let ci = d.ic[i];
            d.ic[p].add_assign(&ci);
        }
    }
}

/// Coriolis matrix `C(q, q̇)` with the Christoffel symbols of `M`:
/// `C_ij = Σ_k Γ_ijk q̇_k`, `Γ_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)`, so that
/// `C q̇` is the Coriolis/centrifugal torque and `Ṁ − 2C` is skew-symmetric (as Pinocchio's
/// `computeCoriolisMatrix`).
///
/// Algorithm (world frame, after Echeandia & Wensing 2021): `C = Σ_b J_bᵀ (I_b J̇_b + B_b J_b)`
/// with the body's spatial inertia `I_b`, its velocity `V_b` and
/// `B_b = ½ (V_b×* I_b − I_b V_b× + (I_b V_b)×̄*)`, where `(h)×̄* X = X ×* h`; sums over
/// subtrees give one backward pass.
pub fn coriolis_matrix<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check(m, d, q, "q")?;
    check(m, d, qd, "qd")?;
    match &m.coupling {
        None => coriolis_inner(m, d, q, qd),
        Some(c) => {
            // C of the coupled model is Gᵀ C(q_b, G q̇) G (G is constant)
            let mut f = take_full(c, d, q, Some(qd), None)?;
            std::mem::swap(&mut d.cor, &mut f.mat);
            coriolis_inner(m, d, &f.q, &f.qd);
            std::mem::swap(&mut d.cor, &mut f.mat);
            contract_matrix(c, &f.mat, &mut d.cor);
            d.full = Some(f);
        }
    }
    Ok(&d.cor)
}

fn coriolis_inner(m: &Model, d: &mut Data, q: &[f64], qd: &[f64]) {
    let n = m.bodies.len();
    world_quantities(m, d, q);
    for i in 0..n {
        let b = &m.bodies[i];
        let vw = match b.parent {
            Some(p) => d.v[p].add(&d.sw[i].scale(qd[i])),
            None => d.sw[i].scale(qd[i]),
        };
        d.v[i] = vw;
        d.sdw[i] = vw.cross_motion(&d.sw[i]);
        let ic = &d.ic[i];
        // momentum of the body
        let h0 = ic.mul_motion(&vw);
        d.bf[i] = h0.f;
        // B22 = ½ (W I − I W − (h v0ᵀ + v0 hᵀ − 2 (v0·h) E) − [n0])
        let w = crate::spatial::skew(&vw.w);
        let mut b22 = w * ic.i - ic.i * w;
        b22 -= ic.h * vw.v.transpose() + vw.v * ic.h.transpose();
        let dvh = 2.0 * vw.v.dot(&ic.h);
        b22[(0, 0)] += dvh;
        b22[(1, 1)] += dvh;
        b22[(2, 2)] += dvh;
        b22 -= crate::spatial::skew(&h0.n);
        d.b22[i] = b22 * 0.5;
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
            d.cor[(i, k)] = s.dot(&d.fk[k]);
        }
        // strict ancestors k: C_ik = (Ic_i S_i)·Ṡ_k + (Bc_iᵀ S_i)·S_k
        let a = ic.mul_motion(&s);
        let bt = d.bf[i].cross(&s.v) + d.b22[i].tr_mul(&s.w);
        let mut j = m.bodies[i].parent;
        while let Some(k) = j {
            d.cor[(i, k)] = d.sdw[k].dot(&a) + bt.dot(&d.sw[k].w);
            j = m.bodies[k].parent;
        }
        if let Some(p) = m.bodies[i].parent {
            d.ic[p].add_assign(&ic);
            let bf = d.bf[i];
            d.bf[p] += bf;
            let b22 = d.b22[i];
            d.b22[p] += b22;
        }
    }
}

/// Forward dynamics by the articulated-body algorithm:
/// `q̈ = M⁻¹ (τ − C q̇ − g)`.
pub fn aba<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check(m, d, q, "q")?;
    check(m, d, qd, "qd")?;
    check(m, d, tau, "tau")?;
    let Some(c) = &m.coupling else {
        aba_inner(m, d, q, qd, tau)?;
        return Ok(&d.qdd);
    };
    // coupled mimic joints: the tree's ABA does not apply; q̈ = (Gᵀ M G)⁻¹ (τ − Gᵀ nle)
    let f = take_full(c, d, q, Some(qd), None)?;
    rnea_inner(m, d, &f.q, &f.qd, None);
    d.full = Some(f);
    c.contract(&d.uu, d.qdd.as_mut_slice());
    for i in 0..m.nv() {
        d.qdd[i] = tau[i] - d.qdd[i];
    }
    crba_any(m, d, q)?;
    cholesky_in_place(m, d)?;
    cholesky_solve(&d.chol, &mut d.qdd);
    Ok(&d.qdd)
}

fn aba_inner(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<(), DynamicsError> {
    let n = m.bodies.len();
    for (i, b) in m.bodies.iter().enumerate() {
        let li = body_placement(&b.tree, b.kind, &b.axis, q[i]);
        d.li[i] = li;
        let vj = subspace(b.kind, &b.axis).scale(qd[i]);
        let v = match b.parent {
            Some(p) => li.inv_act_motion(&d.v[p]).add(&vj),
            None => vj,
        };
        d.v[i] = v;
        d.c[i] = v.cross_motion(&vj);
        d.ia[i] = ArtInertia::from_rigid(&b.inertia);
        d.pa[i] = v.cross_force(&b.inertia.mul_motion(&v));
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
        let uu = tau[i] - s.dot(&d.pa[i]);
        d.u[i] = u;
        d.dinv[i] = dinv;
        d.uu[i] = uu;
        if let Some(p) = b.parent {
            let mut ia = d.ia[i];
            ia.sub_outer(&u, dinv);
            let mut pa = d.pa[i];
            pa.add_assign(&ia.mul_motion(&d.c[i]));
            pa.n += u.n * (uu * dinv);
            pa.f += u.f * (uu * dinv);
            let li = d.li[i];
            let iap = ia.transformed(&li);
            d.ia[p].add_assign(&iap);
            let pap = li.act_force(&pa);
            d.pa[p].add_assign(&pap);
        }
    }
    let a0 = Motion {
        w: V3::zeros(),
        v: -m.gravity,
    };
    for i in 0..n {
        let b = &m.bodies[i];
        let ap = match b.parent {
            Some(p) => d.a[p],
            None => a0,
        };
        let a = d.li[i].inv_act_motion(&ap).add(&d.c[i]);
        let qdd = (d.uu[i] - a.dot(&d.u[i])) * d.dinv[i];
        d.qdd[i] = qdd;
        d.a[i] = a.add(&subspace(b.kind, &b.axis).scale(qdd));
    }
    Ok(())
}

/// `M(q)⁻¹` by CRBA and a Cholesky factorisation `M = L Lᵀ` (no allocation).
/// `SingularMassMatrix` names the joint whose pivot vanished.
pub fn mass_matrix_inverse<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check(m, d, q, "q")?;
    crba_any(m, d, q)?;
    cholesky_in_place(m, d)?;
    let n = m.nv();
    // minv = L^-T L^-1: first L^-1 into minv's lower triangle (column by column)
    let l = &d.chol;
    let x = &mut d.minv;
    x.as_mut_slice().fill(0.0);
    for j in 0..n {
        x[(j, j)] = 1.0 / l[(j, j)];
        for i in j + 1..n {
            let mut s = 0.0;
            for k in j..i {
                s -= l[(i, k)] * x[(k, j)];
            }
            x[(i, j)] = s / l[(i, i)];
        }
    }
    // (L^-T L^-1)_{ij} = sum_k>=max(i,j) X_ki X_kj ; compute into chol's upper part via tmp
    for i in 0..n {
        for j in 0..=i {
            let mut s = 0.0;
            for k in i..n {
                s += x[(k, i)] * x[(k, j)];
            }
            d.chol[(j, i)] = s; // upper triangle of chol is free scratch
        }
    }
    for i in 0..n {
        for j in 0..=i {
            let v = d.chol[(j, i)];
            d.minv[(i, j)] = v;
            d.minv[(j, i)] = v;
        }
    }
    Ok(&d.minv)
}

fn cholesky_in_place(m: &Model, d: &mut Data) -> Result<(), DynamicsError> {
    let n = m.nv();
    let a = &d.m;
    let l = &mut d.chol;
    l.as_mut_slice().fill(0.0);
    let mut maxdiag: f64 = 0.0;
    for i in 0..n {
        maxdiag = maxdiag.max(a[(i, i)]);
    }
    let tol = 1e-13 * maxdiag.max(f64::MIN_POSITIVE);
    for j in 0..n {
        let mut s = a[(j, j)];
        for k in 0..j {
            s -= l[(j, k)] * l[(j, k)];
        }
        if !(s > tol) {
            return Err(DynamicsError::SingularMassMatrix {
                joint: m.joint_names[j].clone(),
                pivot: s,
            });
        }
        let ljj = s.sqrt();
        l[(j, j)] = ljj;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / ljj;
        }
    }
    Ok(())
}

/// Solve `M(q) x = b` (CRBA + Cholesky), result in `d.qdd`-sized scratch returned by
/// reference. No allocation.
pub fn mass_matrix_solve<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
    b: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check(m, d, q, "q")?;
    check(m, d, b, "b")?;
    crba_any(m, d, q)?;
    cholesky_in_place(m, d)?;
    d.tmp.as_mut_slice().copy_from_slice(b);
    cholesky_solve(&d.chol, &mut d.tmp);
    Ok(&d.tmp)
}

/// `x ← (L Lᵀ)⁻¹ x` with the lower triangle `L` of `l`.
fn cholesky_solve(l: &DMatrix<f64>, x: &mut DVector<f64>) {
    let n = x.len();
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
}

fn frame_pose_after_fk(m: &Model, d: &Data, f: FrameId) -> Result<Pose, DynamicsError> {
    let fr = m.check_frame(f)?;
    Ok(match fr.body {
        Some(b) => d.o[b].compose(&fr.placement),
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
    check(m, d, q, "q")?;
    fk_any(m, d, q)?;
    let p = frame_pose_after_fk(m, d, f)?;
    Ok((p.r, p.p))
}

/// Like [`frame_pose`] but reuses the last [`forward_kinematics`] call.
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
    check(m, d, q, "q")?;
    fk_any(m, d, q)?;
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
    for k in 0..m.bodies.len() {
        for r in 0..6 {
            d.jac[(r, c.coord[k])] += c.mult[k] * full.jac[(r, k)];
        }
    }
    d.full = Some(full);
    Ok(&d.jac)
}

/// Body-indexed Jacobian columns of the bodies from `body` to the root, at `pose`.
fn jacobian_inner(m: &Model, d: &mut Data, body: Option<usize>, pose: &Pose) {
    d.jac.as_mut_slice().fill(0.0);
    let mut j = body;
    while let Some(k) = j {
        let b = &m.bodies[k];
        let s = d.o[k].act_motion(&subspace(b.kind, &b.axis));
        let lin = s.v + s.w.cross(&pose.p);
        for r in 0..3 {
            d.jac[(r, k)] = lin[r];
            d.jac[(r + 3, k)] = s.w[r];
        }
        j = b.parent;
    }
}

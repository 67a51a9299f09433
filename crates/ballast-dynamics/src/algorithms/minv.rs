//! `M(q)⁻¹` without forming or factorising `M`: the articulated-body recursion applied to the
//! nv unit torques at once (Carpentier & Mansard 2018, "Analytical derivatives of rigid body
//! dynamics algorithms", §IV-B; Pinocchio's `computeMinverse`), O(nv · depth) instead of
//! CRBA + Cholesky's O(nv³). Everything in the world frame of [`world_quantities`] (a floating
//! base at the origin), so the 6 × nv blocks are never transformed:
//!
//! * backward (leaves first), body `i` with world subspace `S_i`, articulated inertia `I^A_i`
//!   (initially the rigid one): `U_i = I^A_i S_i`, `D_i = S_iᵀ U_i`;
//!   `M⁻¹[i, i] = D_i⁻¹`, `M⁻¹[i, k] = −D_i⁻¹ S_iᵀ F[:, k]` for `k` in the subtree of `i`
//!   (`k ≠ i`), then `F[:, k] += U_i M⁻¹[i, k]` over the subtree (`F[:, i] = U_i D_i⁻¹`) and
//!   `I^A_λ += I^A_i − U_i D_i⁻¹ U_iᵀ`. `F[:, k]` is the articulated bias force of the unit
//!   torque `e_k`; subtrees are contiguous, so one 6 × nv `F` serves every body;
//! * a floating base: `D = Sᵀ I^A_b S` is its 6 × 6 articulated inertia (S = the identity in
//!   the order linear, angular), `M⁻¹[b, ·] = D⁻¹ [E | −Sᵀ F]` by one Cholesky solve;
//! * forward (root first): `M⁻¹[i, k] −= D_i⁻¹ U_iᵀ A_λ[:, k]` and
//!   `A_i[:, k] = S_i M⁻¹[i, k] + A_λ[:, k]` for `k ≥ i` (the accelerations of the unit
//!   torques; a fixed root's `A_λ` is zero).
//!
//! Only `k ≥ i` is computed (the lower triangle of the column-major `d.minv`, column `i`
//! contiguous), then mirrored: `M⁻¹` comes out exactly symmetric. A pivot `D_i` at or below
//! the model's tolerance is `SingularMassMatrix` naming the joint, as in `aba`. Coupled mimic
//! joints (`(Gᵀ M G)⁻¹` is not a tree recursion) take CRBA, Cholesky and `Yᵀ Y`.
use nalgebra::DMatrix;

use super::crba::{crba_any, factor_mass_matrix};
use super::{articulated_pivot, check_q_joints, world_quantities};
use crate::data::Data;
use crate::error::DynamicsError;
use crate::model::Model;
use crate::spatial::{ArtInertia, Force, Motion, M3};

/// `M(q)⁻¹` (full symmetric, nv × nv) by the recursive algorithm above (coupled mimic
/// joints: CRBA + Cholesky). No allocation. `SingularMassMatrix` names the joint whose
/// articulated pivot vanished (`root_joint` for the floating base).
pub fn mass_matrix_inverse<'d>(
    m: &Model,
    d: &'d mut Data,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    let qj = check_q_joints(m, d, q)?;
    if m.coupling.is_some() {
        dense_inverse(m, d, qj)?;
    } else {
        recursive_inverse(m, d, qj)?;
    }
    Ok(&d.minv)
}

/// [`recursive_tree`] (baseline code only: its AVX2 build had fewer instructions but was 5–7 %
/// slower in wall time, side-by-side bench).
fn recursive_inverse(m: &Model, d: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    recursive_tree(m, d, q)
}

#[inline(always)]
fn recursive_tree(m: &Model, d: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    world_quantities(m, d, q);
    let n = m.bodies.len();
    let o = m.v_offset();
    let nv = m.nv();
    for i in 0..n {
        d.ia[i] = ArtInertia::from_rigid(&d.ic[i]);
    }
    if let Some(ib) = &m.base {
        d.base_ia = ArtInertia::from_rigid(ib);
    }
    let minv = d.minv.as_mut_slice();
    let f = &mut d.minv_f[..];
    for i in (0..n).rev() {
        let (ci, ce) = (o + i, o + m.subtree_end[i]);
        let s = d.sw[i];
        let ia = d.ia[i];
        let (u, dinv) = articulated_pivot(m, i, &ia, &s)?;
        let col = &mut minv[nv * ci..nv * ci + nv];
        col[ci] = dinv;
        f[ci] = scaled(&u, dinv);
        for k in ci + 1..ce {
            let x = -dinv * s.dot(&f[k]);
            col[k] = x;
            axpy(&mut f[k], &u, x);
        }
        col[ce..].fill(0.0);
        d.u[i] = u;
        d.dinv[i] = dinv;
        let mut ia = ia;
        ia.sub_outer(&u, dinv);
        match m.bodies[i].parent {
            Some(p) => d.ia[p].add_assign(&ia),
            None if o > 0 => d.base_ia.add_assign(&ia),
            None => {}
        }
    }
    let (rows, base_a) = d.minv_a.split_at_mut(n * nv);
    if o > 0 {
        base_rows(&d.base_ia, f, base_a, minv, nv)?;
    }
    for i in 0..n {
        let ci = o + i;
        let b = &m.bodies[i];
        let (before, rest) = rows.split_at_mut(i * nv);
        let ap: Option<&[Motion]> = match b.parent {
            Some(p) => Some(&before[p * nv..p * nv + nv]),
            None if o > 0 => Some(&base_a[..]),
            None => None,
        };
        let col = &mut minv[nv * ci..nv * ci + nv];
        if let Some(ap) = ap {
            let ud = scaled(&d.u[i], d.dinv[i]);
            for k in ci..nv {
                col[k] -= ap[k].dot(&ud);
            }
        }
        if m.subtree_end[i] > i + 1 {
            // A_i is read by the descendants only, at columns k > i
            let s = d.sw[i];
            let ai = &mut rest[..nv];
            match ap {
                Some(ap) => {
                    for k in ci + 1..nv {
                        ai[k] = s.scale(col[k]).add(&ap[k]);
                    }
                }
                None => {
                    for k in ci + 1..nv {
                        ai[k] = s.scale(col[k]);
                    }
                }
            }
        }
    }
    // exactly symmetric: the lower triangle mirrored
    for c in 0..nv {
        for r in c + 1..nv {
            minv[c + nv * r] = minv[r + nv * c];
        }
    }
    Ok(())
}

/// The floating base's rows `M⁻¹[b, ·] = D⁻¹ [E | −Sᵀ F]`, lower triangle into `minv`, and
/// its unit-torque accelerations `A_b[:, k] = S M⁻¹[b, k]` (joint columns) into `a`. `D` is
/// the base's 6 × 6 articulated inertia in the order (linear, angular),
/// `[[A, Bᵀ], [B, C]]` with `A = vv`, `B = av`, `C = aa`, inverted by blocks:
/// `W = B A⁻¹`, `Σ = C − W Bᵀ`, `D⁻¹ = [[A⁻¹ + Wᵀ Σ⁻¹ W, −Wᵀ Σ⁻¹], [−Σ⁻¹ W, Σ⁻¹]]`. The six
/// pivots checked are those of `D = L Lᵀ` (`ballast-linalg`'s test: each above `1e-13`
/// times the largest diagonal entry).
fn base_rows(
    ia: &ArtInertia,
    f: &[Force],
    a: &mut [Motion],
    minv: &mut [f64],
    nv: usize,
) -> Result<(), DynamicsError> {
    let dmax = (0..3).fold(0.0f64, |x, r| x.max(ia.vv[(r, r)]).max(ia.aa[(r, r)]));
    let tol = 1e-13 * dmax;
    let singular = |pivot: f64| DynamicsError::SingularMassMatrix {
        joint: crate::model::ROOT_JOINT.into(),
        pivot,
    };
    let ai = sym3_inverse(&ia.vv, tol).map_err(singular)?;
    let w = ia.av * ai;
    let sigma = ia.aa - w * ia.av.transpose();
    let si = sym3_inverse(&sigma, tol).map_err(singular)?;
    let la = -(w.transpose() * si); // D⁻¹[lin, ang]
    let ll = ai - la * w; // A⁻¹ + Wᵀ Σ⁻¹ W
    for c in 0..3 {
        for r in c..3 {
            minv[r + nv * c] = ll[(r, c)];
            minv[r + 3 + nv * (c + 3)] = si[(r, c)];
        }
        for r in 0..3 {
            minv[r + 3 + nv * c] = la[(c, r)];
        }
    }
    for k in 6..nv {
        // x = −D⁻¹ (F_f, F_n)
        let (gf, gn) = (f[k].f, f[k].n);
        let xl = -(ll * gf + la * gn);
        let xa = -(la.tr_mul(&gf) + si * gn);
        for r in 0..3 {
            minv[k + nv * r] = xl[r];
            minv[k + nv * (r + 3)] = xa[r];
        }
        a[k] = Motion { v: xl, w: xa };
    }
    Ok(())
}

/// Inverse of a symmetric 3 × 3 matrix by cofactors; `Err(pivot)` if one of its LDLᵀ
/// pivots is at or below `tol` (not positive definite).
#[inline(always)]
fn sym3_inverse(a: &M3, tol: f64) -> Result<M3, f64> {
    let (a00, a01, a02, a11, a12, a22) = (
        a[(0, 0)],
        a[(0, 1)],
        a[(0, 2)],
        a[(1, 1)],
        a[(1, 2)],
        a[(2, 2)],
    );
    if !(a00 > tol) {
        return Err(a00);
    }
    let m2 = a00 * a11 - a01 * a01;
    if !(m2 > tol * a00) {
        return Err(m2 / a00);
    }
    let c00 = a11 * a22 - a12 * a12;
    let c01 = a02 * a12 - a01 * a22;
    let c02 = a01 * a12 - a02 * a11;
    let c11 = a00 * a22 - a02 * a02;
    let c12 = a01 * a02 - a00 * a12;
    let det = a00 * c00 + a01 * c01 + a02 * c02;
    if !(det > tol * m2) || !det.is_finite() {
        return Err(det / m2);
    }
    let s = 1.0 / det;
    Ok(M3::new(
        c00 * s,
        c01 * s,
        c02 * s,
        c01 * s,
        c11 * s,
        c12 * s,
        c02 * s,
        c12 * s,
        m2 * s,
    ))
}

#[inline(always)]
fn scaled(u: &Force, s: f64) -> Force {
    Force {
        n: u.n * s,
        f: u.f * s,
    }
}

#[inline(always)]
fn axpy(y: &mut Force, u: &Force, s: f64) {
    y.n += u.n * s;
    y.f += u.f * s;
}

/// Coupled mimic joints: `M⁻¹ = Yᵀ Y` with `Y = L⁻¹`, `M = L Lᵀ` (CRBA of `Gᵀ M G`).
fn dense_inverse(m: &Model, d: &mut Data, qj: &[f64]) -> Result<(), DynamicsError> {
    crba_any(m, d, qj)?;
    factor_mass_matrix(m, d)?;
    let n = m.nv();
    // forward substitution (column-oriented, vectorisable), then one blocked product; the
    // back substitution by dot products is latency-bound and was 3× slower at nv = 38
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
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sym3_inverse_inverts_and_rejects_singular() {
        let a = M3::new(2.0, 0.3, -0.1, 0.3, 1.5, 0.2, -0.1, 0.2, 0.7);
        let x = sym3_inverse(&a, 1e-13 * 2.0).unwrap();
        assert!((a * x - M3::identity()).abs().max() < 1e-15);
        // rank 2 (third row = first + second): the last pivot is ~0
        let s = M3::new(1.0, 0.5, 1.5, 0.5, 2.0, 2.5, 1.5, 2.5, 4.0);
        assert!(sym3_inverse(&s, 1e-13 * 4.0).is_err());
        // indefinite
        let n = M3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(sym3_inverse(&n, 1e-13).is_err());
    }
}

//! The Coriolis matrix `C(q, q̇)` with `C q̇ = rnea(q, q̇, 0) − g(q)` and `Ṁ − 2C`
//! skew-symmetric (Christoffel symbols of `M`), by one forward and one backward pass in world
//! coordinates (Echeandia & Wensing 2021): `C = Σ_b J_bᵀ (I_b J̇_b + B_b J_b)`.
use nalgebra::DMatrix;

use super::{base_motion, check, check_q_joints, contract_matrix, take_full, world_quantities};
use crate::data::Data;
use crate::error::DynamicsError;
use crate::model::Model;
use crate::spatial::{Force, Motion};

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
    let qj = check_q_joints(m, d, q)?;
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
pub(super) fn base_column(c: usize) -> Motion {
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

avx2_dispatch! {
    /// [`coriolis_tree`] (AVX2 when the CPU has it).
    fn coriolis_inner(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], vb: &Motion)
        = coriolis_tree, coriolis_tree
}

#[inline(always)]
fn coriolis_tree(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], vb: &Motion) {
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

//! Joint-space mass matrix by the composite-rigid-body algorithm (Featherstone 2008, §6.2), in
//! world coordinates: `I^c_i = I_i + Σ_children I^c_j`, `M_ij = S_iᵀ I^c_j S_j` for `i` an
//! ancestor of (or equal to) `j`, both triangles written (M is full and exactly symmetric).
//! `M⁻¹ b` comes from the Cholesky factor `M = L Lᵀ` (`ballast-linalg`); `M⁻¹` itself from
//! the recursion of `minv.rs` (Cholesky only with coupled mimic joints).
use nalgebra::{DMatrix, DVector};

use super::{check, check_q_joints, contract_matrix, take_full, world_quantities};
use crate::data::Data;
use crate::error::DynamicsError;
use crate::model::Model;
use crate::spatial::Force;

/// Joint-space mass matrix by the composite-rigid-body algorithm (full symmetric `M(q)`,
/// nv × nv; on a floating base the first 6 rows/columns are the base's, linear then angular).
pub fn crba<'d>(m: &Model, d: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>, DynamicsError> {
    let qj = check_q_joints(m, d, q)?;
    crba_any(m, d, qj)?;
    Ok(&d.m)
}

/// CRBA into `d.m` with model (joint) coordinates (`Gᵀ M G` for coupled mimic joints).
pub(super) fn crba_any(m: &Model, d: &mut Data, qj: &[f64]) -> Result<(), DynamicsError> {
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

/// [`crba_tree`] (baseline code only: its AVX2 build had fewer instructions but was 10–19 %
/// slower in wall time on the Panda and the paper arm, side-by-side bench).
fn crba_inner(m: &Model, d: &mut Data, q: &[f64]) {
    crba_tree(m, d, q)
}

#[inline(always)]
fn crba_tree(m: &Model, d: &mut Data, q: &[f64]) {
    world_quantities(m, d, q);
    let n = m.bodies.len();
    let o = m.v_offset();
    d.m.as_mut_slice().fill(0.0);
    if let Some(ib) = &m.base {
        d.base_ic = *ib;
    }
    // equal lengths up front: no bounds checks per body below
    let (sw, ic, bodies) = (&d.sw[..n], &mut d.ic[..n], &m.bodies[..n]);
    for i in (0..n).rev() {
        let f = ic[i].mul_motion(&sw[i]);
        d.m[(o + i, o + i)] = sw[i].dot(&f);
        let mut j = bodies[i].parent;
        while let Some(k) = j {
            let v = sw[k].dot(&f);
            d.m[(o + i, o + k)] = v;
            d.m[(o + k, o + i)] = v;
            j = bodies[k].parent;
        }
        if o > 0 {
            set_base_column(&mut d.m, o + i, &f);
        }
        let ci = ic[i];
        match bodies[i].parent {
            Some(p) => ic[p].add_assign(&ci),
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

/// `d.chol` = the Cholesky factor of `d.m` (lower triangle); a pivot at or below
/// `1e-13 max_i M_ii` is `SingularMassMatrix` naming its coordinate.
pub(super) fn factor_mass_matrix(m: &Model, d: &mut Data) -> Result<(), DynamicsError> {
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
    let qj = check_q_joints(m, d, q)?;
    check(m, d, b, "b")?;
    crba_any(m, d, qj)?;
    factor_mass_matrix(m, d)?;
    d.tmp.as_mut_slice().copy_from_slice(b);
    solve_factored(&d.chol, &mut d.tmp);
    Ok(&d.tmp)
}

/// `x ← (L Lᵀ)⁻¹ x` with the lower triangle `L` of `l`.
pub(super) fn solve_factored(l: &DMatrix<f64>, x: &mut DVector<f64>) {
    let n = x.len();
    ballast_linalg::chol_solve(n, l.as_slice(), x.as_mut_slice(), 1);
}

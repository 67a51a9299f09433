//! The articulated-body algorithm's per-body spatial algebra, written for the structure of
//! the operands (Featherstone 2008, §7.3; the transform as in Pinocchio's symmetric 3 × 3).
//!
//! * The projection `I^A − U D⁻¹ Uᵀ` and the transform `X* I^A X⁻¹` to the parent keep the
//!   diagonal blocks `aa`, `vv` symmetric and compute six entries of each.
//! * The transform is a rotation `aa ← R aa Rᵀ`, `av ← R av Rᵀ`, `vv ← R vv Rᵀ` followed by
//!   the shift of the origin by `p` (`P = [p]`): `av' = av + P vv`, `aa' = aa + P avᵀ − av' P`
//!   (symmetric, because `P avᵀ − av P` and `−P vv P` are).
//! * A body whose joint is revolute about a coordinate axis `±e_k` and whose tree placement
//!   does not rotate has `R = R_k(±q)`, an elementary rotation in the plane
//!   `(i, j) = (k + 1, k + 2) mod 3`: `R e_i = c e_i + s e_j`, `R e_j = −s e_i + c e_j`,
//!   `R e_k = e_k`. [`Elementary`] applies it with 4 products per vector (9 in general) and
//!   18 per symmetric block (45), reading `c = r_ii`, `s = r_ji` from the stored placement.
//! * Revolute about `a_k e_k`: the pivot `U = I^A S` is `a_k (aa e_k, avᵀ e_k)` (a column of
//!   `aa` and a row of `av`) and `D = a_k U_n,k`, the same numbers as the full product.
use super::articulated_pivot;
use crate::error::DynamicsError;
use crate::model::{Body, Model};
use crate::spatial::{sin_cos, ArtInertia, Force, Motion, Pose, M3, V3};

/// A symmetric 3 × 3 matrix from its entries `e(i, j)`, `i ≤ j`.
#[inline(always)]
fn sym(e: impl Fn(usize, usize) -> f64) -> M3 {
    let (e01, e02, e12) = (e(0, 1), e(0, 2), e(1, 2));
    M3::new(e(0, 0), e01, e02, e01, e(1, 1), e12, e02, e12, e(2, 2))
}

/// `I^A − U D⁻¹ Uᵀ` for a symmetric `I^A` (the result exactly symmetric).
#[inline(always)]
pub(super) fn project(ia: &ArtInertia, u: &Force, dinv: f64) -> ArtInertia {
    let un = u.n * dinv;
    let uf = u.f * dinv;
    ArtInertia {
        aa: sym(|i, j| ia.aa[(i, j)] - un[i] * u.n[j]),
        av: ia.av - un * u.f.transpose(),
        vv: sym(|i, j| ia.vv[(i, j)] - uf[i] * u.f[j]),
    }
}

/// The rotation part of a body's placement in its parent, `R` of `X_λ,i`.
pub(super) trait Rotation {
    /// `R x`.
    fn rot(&self, x: &V3) -> V3;
    /// `R A Rᵀ` for a symmetric `A`.
    fn rot_sym(&self, a: &M3) -> M3;
    /// `R A Rᵀ`.
    fn rot_gen(&self, a: &M3) -> M3;
}

/// A general rotation matrix.
pub(super) struct General<'a>(pub &'a M3);

impl Rotation for General<'_> {
    #[inline(always)]
    fn rot(&self, x: &V3) -> V3 {
        self.0 * x
    }
    #[inline(always)]
    fn rot_sym(&self, a: &M3) -> M3 {
        let r = self.0;
        let b = r * a;
        sym(|i, j| b[(i, 0)] * r[(j, 0)] + b[(i, 1)] * r[(j, 1)] + b[(i, 2)] * r[(j, 2)])
    }
    #[inline(always)]
    fn rot_gen(&self, a: &M3) -> M3 {
        self.0 * a * self.0.transpose()
    }
}

/// The elementary rotation `R_K` (see the module docs): `c`, `s` of the angle.
pub(super) struct Elementary<const K: usize> {
    c: f64,
    s: f64,
}

impl<const K: usize> Elementary<K> {
    const I: usize = (K + 1) % 3;
    const J: usize = (K + 2) % 3;
    /// From a placement whose rotation is `R_K`.
    #[inline(always)]
    pub(super) fn of(r: &M3) -> Self {
        Elementary {
            c: r[(Self::I, Self::I)],
            s: r[(Self::J, Self::I)],
        }
    }
}

impl<const K: usize> Rotation for Elementary<K> {
    #[inline(always)]
    fn rot(&self, x: &V3) -> V3 {
        let (i, j, c, s) = (Self::I, Self::J, self.c, self.s);
        let mut y = *x;
        y[i] = c * x[i] - s * x[j];
        y[j] = s * x[i] + c * x[j];
        y
    }
    #[inline(always)]
    fn rot_sym(&self, a: &M3) -> M3 {
        let (i, j, k, c, s) = (Self::I, Self::J, K, self.c, self.s);
        // B = R A on rows i, j (columns i, j), then B Rᵀ on columns i, j
        let (bii, bij) = (c * a[(i, i)] - s * a[(j, i)], c * a[(i, j)] - s * a[(j, j)]);
        let (bji, bjj) = (s * a[(i, i)] + c * a[(j, i)], s * a[(i, j)] + c * a[(j, j)]);
        let mut o = *a;
        o[(i, i)] = c * bii - s * bij;
        o[(j, j)] = s * bji + c * bjj;
        let oij = s * bii + c * bij;
        let oik = c * a[(i, k)] - s * a[(j, k)];
        let ojk = s * a[(i, k)] + c * a[(j, k)];
        (o[(i, j)], o[(j, i)]) = (oij, oij);
        (o[(i, k)], o[(k, i)]) = (oik, oik);
        (o[(j, k)], o[(k, j)]) = (ojk, ojk);
        o
    }
    #[inline(always)]
    fn rot_gen(&self, a: &M3) -> M3 {
        let (i, j, c, s) = (Self::I, Self::J, self.c, self.s);
        let mut b = *a;
        for col in 0..3 {
            b[(i, col)] = c * a[(i, col)] - s * a[(j, col)];
            b[(j, col)] = s * a[(i, col)] + c * a[(j, col)];
        }
        let mut o = b;
        for row in 0..3 {
            o[(row, i)] = c * b[(row, i)] - s * b[(row, j)];
            o[(row, j)] = s * b[(row, i)] + c * b[(row, j)];
        }
        o
    }
}

/// The origin offset `p` of a body's placement in its parent, `p × x` and `x × p`.
pub(super) trait Shift {
    /// `p × x`.
    fn p_cross(&self, x: &V3) -> V3;
    /// `x × p`.
    fn cross_p(&self, x: &V3) -> V3;
}

/// A general offset.
pub(super) struct Offset<'a>(pub &'a V3);

impl Shift for Offset<'_> {
    #[inline(always)]
    fn p_cross(&self, x: &V3) -> V3 {
        self.0.cross(x)
    }
    #[inline(always)]
    fn cross_p(&self, x: &V3) -> V3 {
        x.cross(self.0)
    }
}

/// An offset along the coordinate axis `e_M`, `p = p_M e_M` (links along one axis, as in
/// DH-style URDFs): with `(M, M1, M2)` cyclic, `(p × x)_M1 = −p_M x_M2`,
/// `(p × x)_M2 = p_M x_M1`, `(p × x)_M = 0`, the same products as the general cross product
/// (its other terms are `0 · x`), 2 multiplications instead of 6.
pub(super) struct AxisOffset<const M: usize>(pub f64);

impl<const M: usize> Shift for AxisOffset<M> {
    #[inline(always)]
    fn p_cross(&self, x: &V3) -> V3 {
        let (m1, m2) = ((M + 1) % 3, (M + 2) % 3);
        let mut y = V3::zeros();
        y[m1] = -(self.0 * x[m2]);
        y[m2] = self.0 * x[m1];
        y
    }
    #[inline(always)]
    fn cross_p(&self, x: &V3) -> V3 {
        let (m1, m2) = ((M + 1) % 3, (M + 2) % 3);
        let mut y = V3::zeros();
        y[m1] = x[m2] * self.0;
        y[m2] = -(x[m1] * self.0);
        y
    }
}

/// Force from child to parent coordinates of the placement `(R, p)`.
#[inline(always)]
pub(super) fn act_force(r: &impl Rotation, p: &impl Shift, f: &Force) -> Force {
    let ff = r.rot(&f.f);
    Force {
        f: ff,
        n: r.rot(&f.n) + p.p_cross(&ff),
    }
}

/// `X* I^A X⁻¹`: the symmetric articulated inertia in the parent frame of `(R, p)`; the
/// column `j` of `P avᵀ` is `p × (row j of av)`, the row `i` of `av' P` is
/// `(row i of av') × p`.
#[inline(always)]
pub(super) fn transform(r: &impl Rotation, p: &impl Shift, ia: &ArtInertia) -> ArtInertia {
    let aa = r.rot_sym(&ia.aa);
    let vv = r.rot_sym(&ia.vv);
    let av = r.rot_gen(&ia.av);
    let av_p = M3::from_columns(&[
        av.column(0) + p.p_cross(&vv.column(0).into_owned()),
        av.column(1) + p.p_cross(&vv.column(1).into_owned()),
        av.column(2) + p.p_cross(&vv.column(2).into_owned()),
    ]);
    let row = |m: &M3, i: usize| V3::new(m[(i, 0)], m[(i, 1)], m[(i, 2)]);
    let x = [
        p.p_cross(&row(&av, 0)),
        p.p_cross(&row(&av, 1)),
        p.p_cross(&row(&av, 2)),
    ];
    let y = [
        p.cross_p(&row(&av_p, 0)),
        p.cross_p(&row(&av_p, 1)),
        p.cross_p(&row(&av_p, 2)),
    ];
    ArtInertia {
        aa: sym(|i, j| aa[(i, j)] + x[j][i] - y[i][j]),
        av: av_p,
        vv,
    }
}

/// The principal axis `k` of a revolute body whose tree placement does not rotate, so that
/// its placement in the parent rotates by the elementary `R_k`.
#[inline(always)]
pub(super) fn elementary_axis(b: &Body) -> Option<usize> {
    if b.tree_rot_identity {
        b.principal
    } else {
        None
    }
}

/// The placement `(R_k(a_k q), p_tree)` of a body with [`elementary_axis`] `Some(k)` (what
/// `body_placement` gives for an identity tree rotation, without the product by it).
#[inline(always)]
pub(super) fn elementary_placement(b: &Body, k: usize, q: f64) -> Pose {
    let (s, c) = sin_cos(q * b.axis[k]);
    let r = match k {
        0 => M3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => M3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => M3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    };
    Pose { r, p: b.tree.p }
}

/// [`articulated_pivot`] with the column and row of a principal revolute axis.
#[inline(always)]
pub(super) fn pivot(
    m: &Model,
    i: usize,
    ia: &ArtInertia,
    b: &Body,
    s: &Motion,
) -> Result<(Force, f64), DynamicsError> {
    let Some(k) = b.principal else {
        return articulated_pivot(m, i, ia, s);
    };
    let ak = b.axis[k];
    let u = Force {
        n: ia.aa.column(k) * ak,
        f: ia.av.row(k).transpose() * ak,
    };
    let dd = ak * u.n[k];
    if !(dd > m.pivot_tol) {
        return Err(DynamicsError::SingularMassMatrix {
            joint: m.joint_names[i].clone(),
            pivot: dd,
        });
    }
    Ok((u, 1.0 / dd))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::{axis_angle, Inertia, Pose};

    fn inertia() -> ArtInertia {
        let i = Inertia::from_com(
            1.7,
            V3::new(0.1, -0.2, 0.05),
            M3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25),
        );
        let u = Force {
            n: V3::new(0.2, -0.1, 0.3),
            f: V3::new(-0.4, 0.5, 0.1),
        };
        project(&ArtInertia::from_rigid(&i), &u, 0.7)
    }

    fn close(a: &ArtInertia, b: &ArtInertia) {
        for (x, y) in [(a.aa, b.aa), (a.av, b.av), (a.vv, b.vv)] {
            assert!((x - y).amax() < 1e-14, "{x} vs {y}");
        }
    }

    #[test]
    fn transforms_match_the_general_one() {
        let ia = inertia();
        let p = V3::new(0.3, -0.5, 0.7);
        let axis = V3::new(0.48, 0.6, 0.64);
        let pose = Pose {
            r: axis_angle(&axis, 0.9),
            p,
        };
        close(
            &transform(&General(&pose.r), &Offset(&p), &ia),
            &ia.transformed(&pose),
        );
        for k in 0..3 {
            let mut e = V3::zeros();
            e[k] = 1.0;
            let pose = Pose {
                r: axis_angle(&e, -2.3),
                p,
            };
            let want = ia.transformed(&pose);
            let got = match k {
                0 => transform(&Elementary::<0>::of(&pose.r), &Offset(&p), &ia),
                1 => transform(&Elementary::<1>::of(&pose.r), &Offset(&p), &ia),
                _ => transform(&Elementary::<2>::of(&pose.r), &Offset(&p), &ia),
            };
            close(&got, &want);
            let f = Force {
                n: V3::new(0.2, -0.1, 0.3),
                f: V3::new(-0.4, 0.5, 0.1),
            };
            let fg = act_force(&General(&pose.r), &Offset(&p), &f);
            let fe = match k {
                0 => act_force(&Elementary::<0>::of(&pose.r), &Offset(&p), &f),
                1 => act_force(&Elementary::<1>::of(&pose.r), &Offset(&p), &f),
                _ => act_force(&Elementary::<2>::of(&pose.r), &Offset(&p), &f),
            };
            assert!((fg.n - fe.n).amax() < 1e-15 && (fg.f - fe.f).amax() < 1e-15);
        }
    }

    #[test]
    fn axis_offsets_are_the_general_offset_exactly() {
        let ia = inertia();
        let r = General(&axis_angle(&V3::new(0.48, 0.6, 0.64), 0.9));
        let f = Force {
            n: V3::new(0.2, -0.1, 0.3),
            f: V3::new(-0.4, 0.5, 0.1),
        };
        for k in 0..3 {
            let mut p = V3::zeros();
            p[k] = -0.37;
            let (want, fw) = (
                transform(&r, &Offset(&p), &ia),
                act_force(&r, &Offset(&p), &f),
            );
            let (got, fa) = match k {
                0 => (
                    transform(&r, &AxisOffset::<0>(p[k]), &ia),
                    act_force(&r, &AxisOffset::<0>(p[k]), &f),
                ),
                1 => (
                    transform(&r, &AxisOffset::<1>(p[k]), &ia),
                    act_force(&r, &AxisOffset::<1>(p[k]), &f),
                ),
                _ => (
                    transform(&r, &AxisOffset::<2>(p[k]), &ia),
                    act_force(&r, &AxisOffset::<2>(p[k]), &f),
                ),
            };
            assert_eq!((got.aa, got.av, got.vv), (want.aa, want.av, want.vv));
            assert_eq!((fa.n, fa.f), (fw.n, fw.f));
        }
    }
}

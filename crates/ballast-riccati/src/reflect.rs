//! Reflection of unstable closed-loop modes (Bernoulli correction), shared by the CARE and the
//! DARE: `W` spans the left invariant subspace of the unstable modes (from the matrix sign
//! function's spectral projector), `D = W P⁻¹ Wᵀ` with `P` from a small Lyapunov/Stein equation;
//! the per-mode controllability measure and left eigenvectors of the stability test.
use nalgebra::DMatrix;

/// Bernoulli correction `D = W P⁻¹ Wᵀ` that reflects the unstable modes of a closed loop `acl`
/// (see [`Care::reflect_unstable`] and `Dare::reflect_unstable`). `W` spans the left invariant
/// subspace of `acl` for the eigenvalues with `Re μ > 0` of `sel` (`sel = acl` for the CARE, the
/// Cayley transform `(acl − I)⁻¹(acl + I)` for the DARE: `|λ| > 1 ⇔ Re μ > 0`), from the
/// spectral projector `(I + sign(sel))/2`; with `L = Wᵀ acl W`, `Gw = Wᵀ g W`, `P` solves
/// `L P + P Lᵀ = Gw` (continuous) or `L P Lᵀ − P = Gw` (discrete). `None` when the sign
/// iteration fails or `P` is not safely positive definite (an uncontrollable unstable mode).
pub(crate) fn reflection_correction(
    sel: &DMatrix<f64>,
    acl: &DMatrix<f64>,
    g: &DMatrix<f64>,
    discrete: bool,
) -> Option<DMatrix<f64>> {
    let n = acl.nrows();
    let sign = matrix_sign(sel)?;
    let proj_t = (DMatrix::identity(n, n) + sign).transpose() * 0.5;
    let svd = proj_t.svd(true, false);
    let u = svd.u?;
    // nonzero singular values of a projector are >= 1
    let idx: Vec<usize> = (0..n).filter(|&i| svd.singular_values[i] > 0.5).collect();
    if idx.is_empty() {
        return None;
    }
    let w = DMatrix::from_fn(n, idx.len(), |i, j| u[(i, idx[j])]);
    reflection_from_subspace(&w, acl, g, discrete)
}

/// The correction `D = W P⁻¹ Wᵀ` of [`reflection_correction`] for a given orthonormal basis `W`
/// (`n x k`) of the left invariant subspace of the modes to reflect.
pub(crate) fn reflection_from_subspace(
    w: &DMatrix<f64>,
    acl: &DMatrix<f64>,
    g: &DMatrix<f64>,
    discrete: bool,
) -> Option<DMatrix<f64>> {
    let k = w.ncols();
    let l = w.transpose() * acl * w;
    let mut gw = w.transpose() * g * w;
    gw = (&gw + gw.transpose()) * 0.5;
    let p = if discrete {
        crate::lyap::dlyap(&l, &(-gw))
    } else {
        crate::lyap::lyap(&l, &(-gw))
    }
    .ok()?;
    let p = (&p.x + p.x.transpose()) * 0.5;
    let pn = p.norm();
    let ch = p.cholesky()?;
    // P must be safely positive definite (an uncontrollable unstable mode gives P ≈ 0)
    let dmin = (0..k).map(|i| ch.l()[(i, i)]).fold(f64::INFINITY, f64::min);
    if !(dmin * dmin > 1e-12 * pn) {
        return None;
    }
    let d = w * ch.inverse() * w.transpose();
    d.iter().all(|v| v.is_finite()).then_some(d)
}

/// Orthonormal basis of the left invariant subspace of `acl` for the eigenvalues `(wr, wi)` with
/// `wr > 0`, from their left eigenvectors by inverse iteration (real and imaginary parts of one
/// vector per complex pair), orthonormalized by QR. Accurate where the spectral projector of the
/// sign function is not: eigenvalues very close to the imaginary axis relative to `‖acl‖`.
pub(crate) fn unstable_left_subspace(
    acl: &DMatrix<f64>,
    wr: &[f64],
    wi: &[f64],
) -> Option<DMatrix<f64>> {
    let n = acl.nrows();
    let mut cols: Vec<nalgebra::DVector<f64>> = Vec::new();
    for (&re, &im) in wr.iter().zip(wi) {
        if !(re > 0.0) || im < 0.0 {
            continue; // stable, or the conjugate of a pair already taken
        }
        let (u, v) = left_eigenvector(n, acl.as_slice(), re, im);
        cols.push(u);
        if im > 0.0 {
            cols.push(v);
        }
    }
    if cols.is_empty() {
        return None;
    }
    let qr = DMatrix::from_columns(&cols).qr();
    let r = qr.r();
    let rmax = (0..cols.len()).map(|i| r[(i, i)].abs()).fold(0.0, f64::max);
    if (0..cols.len()).any(|i| !(r[(i, i)].abs() > 1e-10 * rmax)) {
        return None; // eigenvectors (numerically) dependent: a defective mode
    }
    Some(qr.q())
}

pub(crate) fn matrix_sign(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let mut z = a.clone();
    let mut scale = true;
    for _ in 0..100 {
        let lu = z.clone().lu();
        let zi = lu.try_inverse()?;
        let c = if scale {
            (zi.norm() / z.norm()).sqrt()
        } else {
            1.0
        };
        let zn = (&z * c + zi / c) * 0.5;
        let change = (&zn - &z).norm() / zn.norm();
        z = zn;
        if !change.is_finite() {
            return None;
        }
        if change < 1e-2 {
            scale = false;
        }
        if change < 1e-13 {
            return Some(z);
        }
    }
    None
}

/// `|zᵀB| / (‖z‖ ‖B‖)` for `z` an eigenvector of `Aclᵀ` at `λ = re + i im` (allocates, used only
/// for eigenvalues near the imaginary axis).
pub(crate) fn mode_controllability(
    n: usize,
    m: usize,
    acl: &[f64],
    b: &[f64],
    re: f64,
    im: f64,
) -> f64 {
    let (u, v) = left_eigenvector(n, acl, re, im);
    let bm = DMatrix::from_column_slice(n, m, b);
    let ub = bm.transpose() * &u;
    let vb = bm.transpose() * &v;
    let num = (ub.norm_squared() + vb.norm_squared()).sqrt();
    let den = (u.norm_squared() + v.norm_squared()).sqrt() * bm.norm();
    if den > 0.0 {
        (num / den).min(1.0)
    } else {
        1.0
    }
}

/// Eigenvector `z = u + i v` of `Aclᵀ` (a left eigenvector of `Acl`) at `λ = re + i im`, by
/// inverse iteration on the real `2n x 2n` form with a slightly perturbed shift. Allocates.
pub(crate) fn left_eigenvector(
    n: usize,
    acl: &[f64],
    re: f64,
    im: f64,
) -> (nalgebra::DVector<f64>, nalgebra::DVector<f64>) {
    let k = 2 * n;
    let shift = re - 1e-10 * (1.0 + re.abs() + im.abs());
    let mut mat = DMatrix::<f64>::zeros(k, k);
    for i in 0..n {
        for j in 0..n {
            // Aclᵀ(i, j) = acl(j, i)
            let v = acl[j + i * n];
            mat[(i, j)] = v;
            mat[(n + i, n + j)] = v;
        }
        mat[(i, i)] -= shift;
        mat[(n + i, n + i)] -= shift;
        mat[(i, n + i)] = im;
        mat[(n + i, i)] = -im;
    }
    let lu = mat.lu();
    let mut y = nalgebra::DVector::<f64>::from_fn(k, |i, _| 1.0 + 0.1 * (i as f64).sin());
    for _ in 0..4 {
        match lu.solve(&y) {
            Some(z) if z.iter().all(|v| v.is_finite()) && z.norm() > 0.0 => y = &z / z.norm(),
            _ => break, // exactly singular shift: y is already an eigenvector to working accuracy
        }
    }
    (y.rows(0, n).clone_owned(), y.rows(n, n).clone_owned())
}

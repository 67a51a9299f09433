//! Batched inverse dynamics: `τ_k = rnea(q_k, q̇_k, q̈_k)` for many samples `k`, four at a time.
//!
//! The same recursive Newton–Euler passes as [`super::rnea`] (body frames, Featherstone's
//! spatial vectors, `τ_i = S_iᵀ f_i`, gravity as the base acceleration `−g`), evaluated on
//! `W = 4` samples in lockstep: every scalar of one sample becomes a lane `[f64; 4]`, so one
//! instruction stream serves four samples and the compiler maps the lanes to 256-bit vector
//! registers where the CPU has them (AVX2, detected at run time; plain SSE2 otherwise). The
//! sine and cosine are the crate's own fdlibm kernels, evaluated lane-wise without branches.
//!
//! Inputs are row-major `(N, nq)`, `(N, nv)`, `(N, nv)`, the output `(N, nv)`; a last block
//! of fewer than four samples is padded with its last sample. Results agree with the
//! single-sample [`super::rnea`] to rounding (the same operations, partly in another order).
//! Models with a floating base or coupled mimic joints take the single-sample path per row.
use crate::data::Data;
use crate::error::DynamicsError;
use crate::joint::Kind;
use crate::model::Model;
use crate::spatial::{sin_cos, sin_cos_reduced, M3, V3};

use super::{check_len_finite, rnea};

/// Samples per block (lanes).
const W: usize = 4;
/// One scalar of `W` samples.
type L = [f64; W];

#[inline(always)]
fn lane(f: impl FnMut(usize) -> f64) -> L {
    std::array::from_fn(f)
}

/// A 3-vector of lanes.
#[derive(Clone, Copy, Default)]
struct V3L([L; 3]);

/// A 3 × 3 matrix of lanes, row-major.
#[derive(Clone, Copy, Default)]
struct M3L([[L; 3]; 3]);

#[inline(always)]
fn add(a: &V3L, b: &V3L) -> V3L {
    V3L(std::array::from_fn(|i| lane(|k| a.0[i][k] + b.0[i][k])))
}

#[inline(always)]
fn sub(a: &V3L, b: &V3L) -> V3L {
    V3L(std::array::from_fn(|i| lane(|k| a.0[i][k] - b.0[i][k])))
}

#[inline(always)]
fn cross(a: &V3L, b: &V3L) -> V3L {
    let (a, b) = (&a.0, &b.0);
    V3L([
        lane(|k| a[1][k] * b[2][k] - a[2][k] * b[1][k]),
        lane(|k| a[2][k] * b[0][k] - a[0][k] * b[2][k]),
        lane(|k| a[0][k] * b[1][k] - a[1][k] * b[0][k]),
    ])
}

/// `c × b` for a constant `c`.
#[inline(always)]
fn cross_c(c: &V3, b: &V3L) -> V3L {
    let b = &b.0;
    V3L([
        lane(|k| c.y * b[2][k] - c.z * b[1][k]),
        lane(|k| c.z * b[0][k] - c.x * b[2][k]),
        lane(|k| c.x * b[1][k] - c.y * b[0][k]),
    ])
}

/// `c s` for a constant vector `c` and lanes `s`.
#[inline(always)]
fn scale_c(c: &V3, s: &L) -> V3L {
    V3L([
        lane(|k| c.x * s[k]),
        lane(|k| c.y * s[k]),
        lane(|k| c.z * s[k]),
    ])
}

#[inline(always)]
fn dot_c(c: &V3, b: &V3L) -> L {
    lane(|k| c.x * b.0[0][k] + c.y * b.0[1][k] + c.z * b.0[2][k])
}

/// `R v`.
#[inline(always)]
fn mul(r: &M3L, v: &V3L) -> V3L {
    V3L(std::array::from_fn(|i| {
        lane(|k| r.0[i][0][k] * v.0[0][k] + r.0[i][1][k] * v.0[1][k] + r.0[i][2][k] * v.0[2][k])
    }))
}

/// `Rᵀ v`.
#[inline(always)]
fn tr_mul(r: &M3L, v: &V3L) -> V3L {
    V3L(std::array::from_fn(|j| {
        lane(|k| r.0[0][j][k] * v.0[0][k] + r.0[1][j][k] * v.0[1][k] + r.0[2][j][k] * v.0[2][k])
    }))
}

/// `C v` for a constant matrix `C`.
#[inline(always)]
fn mul_c(c: &M3, v: &V3L) -> V3L {
    V3L(std::array::from_fn(|i| {
        lane(|k| c[(i, 0)] * v.0[0][k] + c[(i, 1)] * v.0[1][k] + c[(i, 2)] * v.0[2][k])
    }))
}

/// Lane-wise [`sin_cos`] (its kernel [`sin_cos_reduced`] per lane) without branches on the
/// quadrant (lanes beyond its reduction range fall back to the scalar function).
#[inline(always)]
fn sin_cos_l(x: &L) -> (L, L) {
    if !x.iter().all(|x| x.abs() < 1e5) {
        let sc: [(f64, f64); W] = std::array::from_fn(|k| sin_cos(x[k]));
        return (lane(|k| sc[k].0), lane(|k| sc[k].1));
    }
    let mut s = [0.0; W];
    let mut c = [0.0; W];
    for j in 0..W {
        let (sy, cy, quadrant) = sin_cos_reduced(x[j]);
        // (s, c), (c, −s), (−s, −c), (−c, s) for quadrants 0..3, by selects
        let (a, b) = if quadrant & 1 == 1 {
            (cy, sy)
        } else {
            (sy, cy)
        };
        s[j] = if quadrant & 2 != 0 { -a } else { a };
        c[j] = if (quadrant + 1) & 2 != 0 { -b } else { b };
    }
    (s, c)
}

/// Per-body state of one block: placement in the parent `(R, p)`, velocity, acceleration
/// and force (angular part first), all in the body frame.
#[derive(Clone, Copy, Default)]
struct BodyLanes {
    r: M3L,
    p: V3L,
    w: V3L,
    v: V3L,
    aw: V3L,
    av: V3L,
    n: V3L,
    f: V3L,
}

/// Workspace of [`rnea_batch`] for one model: the lanes of every body, and a [`Data`] for the
/// single-sample path. Made once ([`RneaBatch::new`]); a call allocates nothing.
#[derive(Clone)]
pub struct RneaBatch {
    bodies: Vec<BodyLanes>,
    data: Data,
}

impl std::fmt::Debug for RneaBatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RneaBatch")
            .field("bodies", &self.bodies.len())
            .finish_non_exhaustive()
    }
}

impl RneaBatch {
    /// The workspace for `m`.
    pub fn new(m: &Model) -> RneaBatch {
        RneaBatch {
            bodies: vec![BodyLanes::default(); m.bodies.len()],
            data: Data::new(m),
        }
    }
}

/// Inverse dynamics of `N` samples: row `k` of `tau` (`N × nv`, row-major) is
/// `rnea(q_k, q̇_k, q̈_k)` with `q` (`N × nq`), `qd` and `qdd` (`N × nv`) row-major.
///
/// Every row is checked as [`rnea`] checks its arguments (lengths, finiteness, unit
/// quaternion), before any work; the first bad row's error is returned and `tau` is left
/// unspecified. `ws` must have been made for `m`.
pub fn rnea_batch(
    m: &Model,
    ws: &mut RneaBatch,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<(), DynamicsError> {
    let (nq, nv) = (m.nq(), m.nv());
    if ws.bodies.len() != m.bodies.len() || ws.data.nv != nv {
        return Err(DynamicsError::DimensionMismatch {
            argument: "workspace (made for another model)",
            expected: m.bodies.len(),
            got: ws.bodies.len(),
        });
    }
    let n = tau.len().checked_div(nv).unwrap_or(0);
    for (arg, x, w) in [
        ("q", q, nq),
        ("qd", qd, nv),
        ("qdd", qdd, nv),
        ("tau", &*tau, nv),
    ] {
        if x.len() != n * w || (w == 0 && !x.is_empty()) {
            return Err(DynamicsError::DimensionMismatch {
                argument: arg,
                expected: n * w,
                got: x.len(),
            });
        }
    }
    if n == 0 {
        return Ok(());
    }
    if m.base.is_some() || m.coupling.is_some() {
        for k in 0..n {
            let t = rnea(
                m,
                &mut ws.data,
                &q[k * nq..(k + 1) * nq],
                &qd[k * nv..(k + 1) * nv],
                &qdd[k * nv..(k + 1) * nv],
            )?;
            tau[k * nv..(k + 1) * nv].copy_from_slice(t.as_slice());
        }
        return Ok(());
    }
    let name = |i: usize| m.joint_names[i].clone();
    // one branch-free pass over each argument; the rows are searched only when it fails, for
    // the error naming the first bad row's argument and joint
    let finite = |x: &[f64]| x.iter().fold(true, |ok, v| ok & v.is_finite());
    if !(finite(q) && finite(qd) && finite(qdd)) {
        for k in 0..n {
            check_len_finite(&q[k * nq..(k + 1) * nq], nq, "q", name)?;
            check_len_finite(&qd[k * nv..(k + 1) * nv], nv, "qd", name)?;
            check_len_finite(&qdd[k * nv..(k + 1) * nv], nv, "qdd", name)?;
        }
    }
    dispatch(m, &mut ws.bodies, q, qd, qdd, tau, n);
    Ok(())
}

/// Runs the blocks with the widest vector unit this CPU has.
#[allow(unsafe_code)]
fn dispatch(
    m: &Model,
    ws: &mut [BodyLanes],
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
    n: usize,
) {
    #[cfg(target_arch = "x86_64")]
    if super::has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked just above), the only requirement of a
        // `#[target_feature(enable = "avx2")]` function; `blocks_avx2` is otherwise safe.
        unsafe { blocks_avx2(m, ws, q, qd, qdd, tau, n) };
        return;
    }
    blocks(m, ws, q, qd, qdd, tau, n);
}

/// [`blocks`] compiled for AVX2 (256-bit lanes).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn blocks_avx2(
    m: &Model,
    ws: &mut [BodyLanes],
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
    n: usize,
) {
    blocks(m, ws, q, qd, qdd, tau, n);
}

/// All blocks of `W` samples (a short last block padded with its last sample).
#[inline(always)]
fn blocks(
    m: &Model,
    ws: &mut [BodyLanes],
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
    n: usize,
) {
    let (nq, nv) = (m.nq(), m.nv());
    let g0 = -m.gravity;
    let mut start = 0;
    while start < n {
        let rows: [usize; W] = std::array::from_fn(|k| (start + k).min(n - 1));
        // forward pass: placements, velocities, accelerations, body forces
        for (i, b) in m.bodies.iter().enumerate() {
            let qi = lane(|k| q[rows[k] * nq + i]);
            let qdi = lane(|k| qd[rows[k] * nv + i]);
            let qddi = lane(|k| qdd[rows[k] * nv + i]);
            let (r, p) = placement(b.kind, &b.axis, &b.tree.r, &b.tree.p, &qi);
            // parent motion in the parent frame (the world's for a root body: at rest,
            // accelerating at −g)
            let (before, rest) = ws.split_at_mut(i);
            let (mut w, mut v, mut aw, mut av) = match b.parent {
                Some(pi) => {
                    let pb = &before[pi];
                    // X⁻¹ applied to a motion: w' = Rᵀ w, v' = Rᵀ (v − p × w)
                    (
                        tr_mul(&r, &pb.w),
                        tr_mul(&r, &sub(&pb.v, &cross(&p, &pb.w))),
                        tr_mul(&r, &pb.aw),
                        tr_mul(&r, &sub(&pb.av, &cross(&p, &pb.aw))),
                    )
                }
                None => {
                    let z = V3L::default();
                    let g = scale_c(&g0, &[1.0; W]);
                    (
                        tr_mul(&r, &z),
                        tr_mul(&r, &sub(&z, &cross(&p, &z))),
                        tr_mul(&r, &z),
                        tr_mul(&r, &sub(&g, &cross(&p, &z))),
                    )
                }
            };
            // joint motion S q̇ and v × S q̇, then + S q̈
            match b.kind {
                Kind::Revolute => {
                    let sw = scale_c(&b.axis, &qdi);
                    w = add(&w, &sw);
                    // (w, v) × (sw, 0) = (w × sw, v × sw)
                    aw = add(&aw, &cross(&w, &sw));
                    av = add(&av, &cross(&v, &sw));
                    aw = add(&aw, &scale_c(&b.axis, &qddi));
                }
                Kind::Prismatic => {
                    let sv = scale_c(&b.axis, &qdi);
                    v = add(&v, &sv);
                    // (w, v) × (0, sv) = (0, w × sv)
                    av = add(&av, &cross(&w, &sv));
                    av = add(&av, &scale_c(&b.axis, &qddi));
                }
            }
            // f = I a + v ×* (I v), I v = (I w + h × v, m v − h × w)
            let ine = &b.inertia;
            let mlane = [ine.m; W];
            let scale = |x: &V3L| V3L(std::array::from_fn(|j| lane(|k| x.0[j][k] * mlane[k])));
            let iv_n = add(&mul_c(&ine.i, &w), &cross_c(&ine.h, &v));
            let iv_f = sub(&scale(&v), &cross_c(&ine.h, &w));
            let ia_n = add(&mul_c(&ine.i, &aw), &cross_c(&ine.h, &av));
            let ia_f = sub(&scale(&av), &cross_c(&ine.h, &aw));
            // (w, v) ×* (n, f) = (w × n + v × f, w × f)
            let nn = add(&ia_n, &add(&cross(&w, &iv_n), &cross(&v, &iv_f)));
            let ff = add(&ia_f, &cross(&w, &iv_f));
            rest[0] = BodyLanes {
                r,
                p,
                w,
                v,
                aw,
                av,
                n: nn,
                f: ff,
            };
        }
        // backward pass: τ_i = S_iᵀ f_i, parent force += X f_i
        for i in (0..m.bodies.len()).rev() {
            let b = &m.bodies[i];
            let (before, rest) = ws.split_at_mut(i);
            let bl = &rest[0];
            let t = match b.kind {
                Kind::Revolute => dot_c(&b.axis, &bl.n),
                Kind::Prismatic => dot_c(&b.axis, &bl.f),
            };
            for k in 0..W.min(n - start) {
                tau[(start + k) * nv + i] = t[k];
            }
            if let Some(pi) = b.parent {
                // X applied to a force: f' = R f, n' = R n + p × f'
                let fp = mul(&bl.r, &bl.f);
                let np = add(&mul(&bl.r, &bl.n), &cross(&bl.p, &fp));
                let pb = &mut before[pi];
                pb.n = add(&pb.n, &np);
                pb.f = add(&pb.f, &fp);
            }
        }
        start += W;
    }
}

/// The body's placement in its parent, `(R, p) = tree ∘ X_J(q)`, as [`crate::joint`] forms it.
#[inline(always)]
fn placement(kind: Kind, axis: &V3, tr: &M3, tp: &V3, q: &L) -> (M3L, V3L) {
    let constant_p = V3L([[tp.x; W], [tp.y; W], [tp.z; W]]);
    let constant_r = M3L(std::array::from_fn(|i| {
        std::array::from_fn(|j| [tr[(i, j)]; W])
    }));
    match kind {
        Kind::Prismatic => {
            // p = tree.p + tree.r (axis q)
            let aq = scale_c(axis, q);
            (constant_r, add(&constant_p, &mul_c(tr, &aq)))
        }
        Kind::Revolute => {
            let mut r = M3L::default();
            // columns of tree.r
            let col = |j: usize| [tr[(0, j)], tr[(1, j)], tr[(2, j)]];
            let (c0, c1, c2) = (col(0), col(1), col(2));
            let set_col = |r: &mut M3L, j: usize, x: [L; 3]| {
                for i in 0..3 {
                    r.0[i][j] = x[i];
                }
            };
            let comb = |a: [f64; 3], ca: &L, b: [f64; 3], cb: &L, sign: f64| -> [L; 3] {
                std::array::from_fn(|i| lane(|k| a[i] * ca[k] + sign * (b[i] * cb[k])))
            };
            let fixed = |a: [f64; 3]| -> [L; 3] { std::array::from_fn(|i| [a[i]; W]) };
            if axis.x == 0.0 && axis.y == 0.0 {
                let (s, c) = sin_cos_l(&lane(|k| q[k] * axis.z));
                set_col(&mut r, 0, comb(c0, &c, c1, &s, 1.0));
                set_col(&mut r, 1, comb(c1, &c, c0, &s, -1.0));
                set_col(&mut r, 2, fixed(c2));
            } else if axis.x == 0.0 && axis.z == 0.0 {
                let (s, c) = sin_cos_l(&lane(|k| q[k] * axis.y));
                set_col(&mut r, 0, comb(c0, &c, c2, &s, -1.0));
                set_col(&mut r, 1, fixed(c1));
                set_col(&mut r, 2, comb(c0, &s, c2, &c, 1.0));
            } else if axis.y == 0.0 && axis.z == 0.0 {
                let (s, c) = sin_cos_l(&lane(|k| q[k] * axis.x));
                set_col(&mut r, 0, fixed(c0));
                set_col(&mut r, 1, comb(c1, &c, c2, &s, 1.0));
                set_col(&mut r, 2, comb(c2, &c, c1, &s, -1.0));
            } else {
                // tree.r · Rodrigues(axis, q)
                let (s, c) = sin_cos_l(q);
                let (x, y, z) = (axis.x, axis.y, axis.z);
                let t = lane(|k| 1.0 - c[k]);
                let j: [[L; 3]; 3] = [
                    [
                        lane(|k| c[k] + t[k] * x * x),
                        lane(|k| t[k] * x * y - s[k] * z),
                        lane(|k| t[k] * x * z + s[k] * y),
                    ],
                    [
                        lane(|k| t[k] * x * y + s[k] * z),
                        lane(|k| c[k] + t[k] * y * y),
                        lane(|k| t[k] * y * z - s[k] * x),
                    ],
                    [
                        lane(|k| t[k] * x * z - s[k] * y),
                        lane(|k| t[k] * y * z + s[k] * x),
                        lane(|k| c[k] + t[k] * z * z),
                    ],
                ];
                for a in 0..3 {
                    for bcol in 0..3 {
                        r.0[a][bcol] = lane(|k| {
                            tr[(a, 0)] * j[0][bcol][k]
                                + tr[(a, 1)] * j[1][bcol][k]
                                + tr[(a, 2)] * j[2][bcol][k]
                        });
                    }
                }
            }
            (r, constant_p)
        }
    }
}

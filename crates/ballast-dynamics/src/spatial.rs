//! Small fixed-size spatial-algebra types (Featherstone), used per body on the hot path.
//!
//! Conventions: a motion vector is (angular `w`, linear `v`) with the linear part taken at the
//! origin of the frame it is expressed in; a force vector is (moment `n`, force `f`), the moment
//! taken about that origin. A [`Pose`] `(r, p)` places a child frame in a parent frame:
//! `x_parent = r x_child + p`.
use nalgebra::{Matrix3, Vector3};

pub(crate) type V3 = Vector3<f64>;
pub(crate) type M3 = Matrix3<f64>;

#[inline(always)]
pub(crate) fn skew(a: &V3) -> M3 {
    M3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Rigid placement of a child frame in a parent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Pose {
    pub r: M3,
    pub p: V3,
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        r: M3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: V3::new(0.0, 0.0, 0.0),
    };

    /// `self ∘ other`: the pose of `other`'s child in `self`'s parent.
    #[inline(always)]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            r: self.r * other.r,
            p: self.p + self.r * other.p,
        }
    }

    /// URDF `<origin xyz rpy>`: R = Rz(yaw) Ry(pitch) Rx(roll).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        Pose {
            r: rpy_matrix(rpy),
            p: V3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// Motion from child to parent coordinates.
    #[inline(always)]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.r * m.w;
        Motion {
            w,
            v: self.r * m.v + self.p.cross(&w),
        }
    }

    /// Motion from parent to child coordinates.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.r.tr_mul(&m.w),
            v: self.r.tr_mul(&(m.v - self.p.cross(&m.w))),
        }
    }

    /// Force from child to parent coordinates.
    #[inline(always)]
    pub fn act_force(&self, f: &Force) -> Force {
        let ff = self.r * f.f;
        Force {
            f: ff,
            n: self.r * f.n + self.p.cross(&ff),
        }
    }
}

/// R = Rz(yaw) Ry(pitch) Rx(roll), URDF's fixed-axis roll-pitch-yaw.
pub(crate) fn rpy_matrix(rpy: [f64; 3]) -> M3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    M3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// `(sin x, cos x)` for the joint angles: Cody–Waite reduction by π/2 (three-part constant,
/// exact products for |x| < 2^20 π/2) and the fdlibm kernel polynomials on [−π/4, π/4]
/// (error below one ulp there, as libm's); |x| ≥ 1e5 or non-finite falls back to libm.
/// About twice as fast as glibc's `sincos`, which was 11–17 % of a CRBA. For |x| < 0.78 the
/// reduction is skipped: there it gives `k = 0` and `y = x` exactly, so the result is the same
/// bit for bit (joint angles near the home pose, the common case, save ~20 instructions).
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < 0.78 {
        return sin_cos_kernel(x);
    }
    if !(x.abs() < 1e5) {
        return x.sin_cos();
    }
    let (s, c, quadrant) = sin_cos_reduced(x);
    match quadrant {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// The kernel of [`sin_cos`] for |x| < 1e5: `(sin y, cos y, k mod 4)` with `x = k π/2 + y`,
/// |y| ≤ π/4 (so `sin x, cos x` are `(s, c)`, `(c, −s)`, `(−s, −c)`, `(−c, s)` for k mod 4 =
/// 0..3). Also evaluated lane by lane by the batched RNEA.
// the constants as fdlibm publishes them
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub(crate) fn sin_cos_reduced(x: f64) -> (f64, f64, u64) {
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00; // first 33 bits of π/2
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11; // next 33 bits
    const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21; // π/2 − PIO2_1 − PIO2_2
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    // nearest integer by the 1.5·2^52 trick (`round` is a libm call without SSE4.1); the low
    // bits of the shifted sum are that integer mod 4 (1.5·2^52 is a multiple of 4)
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let shifted = x * TWO_OVER_PI + SHIFT;
    let k = shifted - SHIFT;
    let y = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_2T;
    let (s, c) = sin_cos_kernel(y);
    (s, c, shifted.to_bits() & 3)
}

/// `(sin y, cos y)` for |y| ≤ π/4: the fdlibm kernels `__kernel_sin` / `__kernel_cos` (tail
/// term 0).
// the constants as fdlibm publishes them
#[allow(clippy::excessive_precision)]
#[inline(always)]
fn sin_cos_kernel(y: f64) -> (f64, f64) {
    let z = y * y;
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-02;
    const C2: f64 = -1.388_888_888_887_410_957_49e-03;
    const C3: f64 = 2.480_158_728_947_672_941_78e-05;
    const C4: f64 = -2.755_731_435_139_066_330_35e-07;
    const C5: f64 = 2.087_572_321_298_174_827_90e-09;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let sr = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let s = y + y * z * (S1 + z * sr);
    let cr = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * cr);
    (s, c)
}

/// Rotation by angle `q` about the unit axis `a` (Rodrigues).
#[inline(always)]
pub(crate) fn axis_angle(a: &V3, q: f64) -> M3 {
    let (s, c) = sin_cos(q);
    let t = 1.0 - c;
    let (x, y, z) = (a.x, a.y, a.z);
    M3::new(
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )
}

/// Spatial motion vector (angular, linear).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub(crate) struct Motion {
    pub w: V3,
    pub v: V3,
}

impl Motion {
    pub const ZERO: Motion = Motion {
        w: V3::new(0.0, 0.0, 0.0),
        v: V3::new(0.0, 0.0, 0.0),
    };

    #[inline(always)]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }
    #[inline(always)]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            w: self.w * s,
            v: self.v * s,
        }
    }
    /// Motion cross product `self × m`.
    #[inline(always)]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }
    /// Force cross product `self ×* f`.
    #[inline(always)]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }
    /// Power pairing with a force.
    #[inline(always)]
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

/// Spatial force vector (moment, force).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub(crate) struct Force {
    pub n: V3,
    pub f: V3,
}

impl Force {
    pub const ZERO: Force = Force {
        n: V3::new(0.0, 0.0, 0.0),
        f: V3::new(0.0, 0.0, 0.0),
    };
    #[inline(always)]
    pub fn add_assign(&mut self, o: &Force) {
        self.n += o.n;
        self.f += o.f;
    }
}

/// Rigid-body spatial inertia about the frame origin: mass `m`, first moment `h = m c`,
/// rotational inertia `i` about the origin (not the CoM).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Inertia {
    pub m: f64,
    pub h: V3,
    pub i: M3,
}

impl Inertia {
    pub const ZERO: Inertia = Inertia {
        m: 0.0,
        h: V3::new(0.0, 0.0, 0.0),
        i: M3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From mass, CoM `c` and inertia `ic` about the CoM (all in the same frame).
    pub fn from_com(m: f64, c: V3, ic: M3) -> Inertia {
        let cx = skew(&c);
        Inertia {
            m,
            h: c * m,
            i: ic - cx * cx * m,
        }
    }

    /// `I · m` (momentum of a motion).
    #[inline(always)]
    pub fn mul_motion(&self, x: &Motion) -> Force {
        Force {
            f: x.v * self.m - self.h.cross(&x.w),
            n: self.i * x.w + self.h.cross(&x.v),
        }
    }

    /// The same inertia expressed in the parent frame of `pose`:
    /// `h' = R h + m p`, `I' = R I Rᵀ − ([Rh][p] + [p][Rh]) − m [p]²`
    /// (`[a][b] + [b][a] = b aᵀ + a bᵀ − 2 a·b E`, `[p]² = p pᵀ − |p|² E`); only the six
    /// independent entries of the symmetric result are computed.
    #[inline(always)]
    pub fn transformed(&self, pose: &Pose) -> Inertia {
        let r = &pose.r;
        let hr = r * self.h;
        let p = pose.p;
        let a = r * self.i; // R I
        let dd = 2.0 * hr.dot(&p) + self.m * p.norm_squared();
        let m = self.m;
        let e = |i: usize, j: usize| -> f64 {
            let rir = a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)];
            rir - (p[i] * hr[j] + hr[i] * p[j]) - m * p[i] * p[j]
        };
        let (i00, i11, i22) = (e(0, 0) + dd, e(1, 1) + dd, e(2, 2) + dd);
        let (i01, i02, i12) = (e(0, 1), e(0, 2), e(1, 2));
        Inertia {
            m,
            h: hr + p * m,
            i: M3::new(i00, i01, i02, i01, i11, i12, i02, i12, i22),
        }
    }

    #[inline(always)]
    pub fn add_assign(&mut self, o: &Inertia) {
        self.m += o.m;
        self.h += o.h;
        self.i += o.i;
    }

    /// CoM `c = h / m` (0 if massless) and the inertia about it, `I + m [c]²`.
    pub fn com_form(&self) -> (V3, M3) {
        if !(self.m > 0.0) {
            return (V3::zeros(), self.i);
        }
        let c = self.h / self.m;
        let cx = skew(&c);
        (c, self.i + cx * cx * self.m)
    }

    /// [`Inertia::transformed`] from the CoM form `(m, c, I_c)` of the same inertia:
    /// `c' = R c + p`, `I' = R I_c Rᵀ + m (|c'|² E − c' c'ᵀ)`, `h' = m c'` (about 25 fewer
    /// multiplications; the six independent entries only).
    #[inline(always)]
    pub fn transformed_com(m: f64, c: &V3, ic: &M3, pose: &Pose) -> Inertia {
        let r = &pose.r;
        let cw = r * c + pose.p;
        // R I_c: columns of R scaled when I_c is diagonal (principal axes along the link
        // frame, common in URDFs)
        let a = if ic[(0, 1)] == 0.0 && ic[(0, 2)] == 0.0 && ic[(1, 2)] == 0.0 {
            M3::from_columns(&[
                r.column(0) * ic[(0, 0)],
                r.column(1) * ic[(1, 1)],
                r.column(2) * ic[(2, 2)],
            ])
        } else {
            r * ic
        };
        let mc = cw * m;
        let dd = mc.dot(&cw);
        let e = |i: usize, j: usize| -> f64 {
            a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)] - mc[i] * cw[j]
        };
        let (i00, i11, i22) = (e(0, 0) + dd, e(1, 1) + dd, e(2, 2) + dd);
        let (i01, i02, i12) = (e(0, 1), e(0, 2), e(1, 2));
        Inertia {
            m,
            h: mc,
            i: M3::new(i00, i01, i02, i01, i11, i12, i02, i12, i22),
        }
    }
}

/// Symmetric 6×6 articulated inertia in blocks, motion (w, v) to force (n, f):
/// `n = aa w + av v`, `f = av^T w + vv v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ArtInertia {
    pub aa: M3,
    pub av: M3,
    pub vv: M3,
}

impl ArtInertia {
    pub fn from_rigid(i: &Inertia) -> ArtInertia {
        // n = I w + h x v  -> aa = I, av = [h];  f = m v - h x w = [h]^T w + m v
        ArtInertia {
            aa: i.i,
            av: skew(&i.h),
            vv: M3::identity() * i.m,
        }
    }

    #[inline(always)]
    pub fn mul_motion(&self, x: &Motion) -> Force {
        Force {
            n: self.aa * x.w + self.av * x.v,
            f: self.av.tr_mul(&x.w) + self.vv * x.v,
        }
    }

    /// Subtract `u u^T / d` where `u` is a force.
    #[inline(always)]
    pub fn sub_outer(&mut self, u: &Force, dinv: f64) {
        let un = u.n * dinv;
        let uf = u.f * dinv;
        self.aa -= un * u.n.transpose();
        self.av -= un * u.f.transpose();
        self.vv -= uf * u.f.transpose();
    }

    /// The same inertia expressed in the parent frame of `pose` (`X^* I X^{-1}`), for any
    /// (also non-symmetric) blocks: the reference of the tests (the articulated-body
    /// algorithm has its own, for symmetric blocks, in `algorithms/articulated.rs`).
    #[cfg(test)]
    pub fn transformed(&self, pose: &Pose) -> ArtInertia {
        let r = &pose.r;
        let aa = r * self.aa * r.transpose();
        let av = r * self.av * r.transpose();
        let vv = r * self.vv * r.transpose();
        // shift origin by p: w' = w, v_child = v - p x w = v + [p]^T... use P = [p]:
        // n_p = n + p x f, v_c = v_p - P w.
        let pm = skew(&pose.p);
        // n_p = aa w + av (v - P w) + P (av^T w + vv (v - P w))
        let av_p = av + pm * vv;
        let aa_p = aa - av * pm + pm * av.transpose() - pm * vv * pm;
        ArtInertia {
            aa: aa_p,
            av: av_p,
            vv,
        }
    }

    #[inline(always)]
    pub fn add_assign(&mut self, o: &ArtInertia) {
        self.aa += o.aa;
        self.av += o.av;
        self.vv += o.vv;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_matches_libm() {
        // within 2 ulp of libm's (both are within 1 ulp of the true value) over [-1e5, 1e5],
        // denser near 0 and at the quadrant boundaries; exact 0 at 0
        let mut worst: f64 = 0.0;
        let mut x = -1.0e5f64;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            for (a, b) in [(s, s0), (c, c0)] {
                let ulp = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
                worst = worst.max((a - b).abs() / ulp.max(1e-300));
                assert!(
                    (a - b).abs() <= 2.0 * f64::EPSILON * b.abs() + 1e-300,
                    "{x}: {a} vs {b}"
                );
            }
        };
        while x < 1.0e5 {
            check(x);
            x += 0.987_654_321;
        }
        for k in -2000..2000 {
            let b = k as f64 * std::f64::consts::FRAC_PI_4;
            for d in [-1e-9, -1e-15, 0.0, 1e-15, 1e-9] {
                check(b + d);
            }
            check(k as f64 * 1e-3);
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!(worst <= 2.0, "worst {worst} ulp");
    }

    #[test]
    fn sin_cos_small_angle_path_is_the_reduced_one_bit_for_bit() {
        // |x| < 0.78: the reduction would give k = 0, y = x; the shortcut must not change a bit
        for k in -78_000..=78_000 {
            let x = k as f64 * 1e-5 + 1.3e-7;
            let (s, c, quadrant) = sin_cos_reduced(x);
            assert_eq!(quadrant, 0, "{x}");
            let (s1, c1) = sin_cos(x);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (s1.to_bits(), c1.to_bits()),
                "{x}"
            );
        }
    }

    fn rand_pose(k: f64) -> Pose {
        Pose {
            r: axis_angle(&V3::new(0.3, -0.5, 0.8).normalize(), k),
            p: V3::new(0.1, -0.7 * k, 0.4),
        }
    }

    #[test]
    fn inertia_transform_matches_force_motion_duality() {
        // I_parent m_parent = X* (I_child (X^-1 m_parent)); checked on a random motion.
        let i = Inertia::from_com(
            1.3,
            V3::new(0.1, 0.2, -0.3),
            M3::new(0.2, 0.01, 0.0, 0.01, 0.3, 0.02, 0.0, 0.02, 0.1),
        );
        let pose = rand_pose(0.7);
        let m = Motion {
            w: V3::new(0.3, -1.0, 2.0),
            v: V3::new(-0.5, 0.25, 1.5),
        };
        let lhs = i.transformed(&pose).mul_motion(&m);
        let rhs = pose.act_force(&i.mul_motion(&pose.inv_act_motion(&m)));
        assert!((lhs.n - rhs.n).norm() < 1e-13 && (lhs.f - rhs.f).norm() < 1e-13);
        let (c, ic) = i.com_form();
        let t = Inertia::transformed_com(i.m, &c, &ic, &pose);
        let lhs3 = t.mul_motion(&m);
        assert!((lhs3.n - rhs.n).norm() < 1e-13 && (lhs3.f - rhs.f).norm() < 1e-13);
        let a = ArtInertia::from_rigid(&i);
        let lhs2 = a.transformed(&pose).mul_motion(&m);
        assert!((lhs2.n - rhs.n).norm() < 1e-13 && (lhs2.f - rhs.f).norm() < 1e-13);
    }
}

//! The preallocated workspace [`Data`].
use nalgebra::{DMatrix, DVector};

use crate::model::Model;
use crate::spatial::{ArtInertia, Force, Inertia, Motion, Pose, M3, V3};

/// Workspace of the algorithms: one preallocated entry per body, and the outputs.
/// Make one per thread with [`Data::new`]; no algorithm allocates afterwards.
#[derive(Clone, Debug)]
pub struct Data {
    pub(crate) nv: usize,
    /// Body placement in its parent body.
    pub(crate) li: Vec<Pose>,
    /// Body placement in the world.
    pub(crate) o: Vec<Pose>,
    pub(crate) v: Vec<Motion>,
    pub(crate) a: Vec<Motion>,
    pub(crate) f: Vec<Force>,
    pub(crate) ag: Vec<V3>,
    pub(crate) ic: Vec<Inertia>,
    pub(crate) sw: Vec<Motion>,
    pub(crate) sdw: Vec<Motion>,
    pub(crate) fk: Vec<Force>,
    pub(crate) bf: Vec<V3>,
    pub(crate) b22: Vec<M3>,
    pub(crate) ia: Vec<ArtInertia>,
    pub(crate) pa: Vec<Force>,
    pub(crate) u: Vec<Force>,
    pub(crate) dinv: Vec<f64>,
    pub(crate) uu: Vec<f64>,
    pub(crate) c: Vec<Motion>,
    pub(crate) tau: DVector<f64>,
    pub(crate) g: DVector<f64>,
    pub(crate) nle: DVector<f64>,
    pub(crate) qdd: DVector<f64>,
    pub(crate) m: DMatrix<f64>,
    pub(crate) cor: DMatrix<f64>,
    pub(crate) minv: DMatrix<f64>,
    pub(crate) chol: DMatrix<f64>,
    /// nv × nv scratch of `mass_matrix_inverse`.
    pub(crate) scratch: DMatrix<f64>,
    pub(crate) jac: DMatrix<f64>,
    pub(crate) tmp: DVector<f64>,
    /// Body-sized scratch of a model with coupled mimic joints.
    pub(crate) full: Option<Box<Full>>,
    /// Floating base (unused for a fixed base): world placement, and in the base frame its
    /// velocity, force, composite and articulated inertia, bias force, Coriolis terms.
    pub(crate) base_o: Pose,
    pub(crate) base_f: Force,
    pub(crate) base_ic: Inertia,
    pub(crate) base_ia: ArtInertia,
    pub(crate) base_pa: Force,
    pub(crate) base_bf: V3,
    pub(crate) base_b22: M3,
    /// `v_base × e_c` for the six base columns `e_c` (linear x, y, z, angular x, y, z).
    pub(crate) base_sdw: [Motion; 6],
}

/// Body-indexed arguments and results of a model with coupled mimic joints (`nb` bodies).
#[derive(Clone, Debug)]
pub(crate) struct Full {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    /// (6 + nb) x (6 + nb) on a floating base, else nb x nb (M or C of the uncoupled tree).
    pub mat: DMatrix<f64>,
    /// 6 x (6 + nb) on a floating base, else 6 x nb.
    pub jac: DMatrix<f64>,
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Data {
        let n = model.n_bodies();
        let nv = model.nv();
        let o = model.v_offset();
        let full = model.coupling.as_ref().map(|_| {
            Box::new(Full {
                q: vec![0.0; n],
                qd: vec![0.0; n],
                qdd: vec![0.0; n],
                mat: DMatrix::zeros(n + o, n + o),
                jac: DMatrix::zeros(6, n + o),
            })
        });
        let art0 = ArtInertia {
            aa: M3::zeros(),
            av: M3::zeros(),
            vv: M3::zeros(),
        };
        Data {
            nv,
            li: vec![Pose::IDENTITY; n],
            o: vec![Pose::IDENTITY; n],
            v: vec![Motion::ZERO; n],
            a: vec![Motion::ZERO; n],
            f: vec![Force::ZERO; n],
            ag: vec![V3::zeros(); n],
            ic: vec![Inertia::ZERO; n],
            sw: vec![Motion::ZERO; n],
            sdw: vec![Motion::ZERO; n],
            fk: vec![Force::ZERO; n],
            bf: vec![V3::zeros(); n],
            b22: vec![M3::zeros(); n],
            ia: vec![art0; n],
            pa: vec![Force::ZERO; n],
            u: vec![Force::ZERO; n],
            dinv: vec![0.0; n],
            uu: vec![0.0; n],
            c: vec![Motion::ZERO; n],
            tau: DVector::zeros(nv),
            g: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            qdd: DVector::zeros(nv),
            m: DMatrix::zeros(nv, nv),
            cor: DMatrix::zeros(nv, nv),
            minv: DMatrix::zeros(nv, nv),
            chol: DMatrix::zeros(nv, nv),
            scratch: DMatrix::zeros(nv, nv),
            jac: DMatrix::zeros(6, nv),
            tmp: DVector::zeros(nv),
            full,
            base_o: Pose::IDENTITY,
            base_f: Force::ZERO,
            base_ic: Inertia::ZERO,
            base_ia: art0,
            base_pa: Force::ZERO,
            base_bf: V3::zeros(),
            base_b22: M3::zeros(),
            base_sdw: [Motion::ZERO; 6],
        }
    }
    /// Last `crba` result M(q) (also filled by `mass_matrix_inverse`).
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.m
    }
    /// Last `coriolis_matrix` result C(q, q̇).
    pub fn coriolis(&self) -> &DMatrix<f64> {
        &self.cor
    }
    /// Last `gravity` result g(q).
    pub fn gravity_torque(&self) -> &DVector<f64> {
        &self.g
    }
    /// Last `rnea` result τ.
    pub fn tau(&self) -> &DVector<f64> {
        &self.tau
    }
    /// Last `nonlinear_effects` result C q̇ + g.
    pub fn nle(&self) -> &DVector<f64> {
        &self.nle
    }
    /// Last `aba` result q̈.
    pub fn qdd(&self) -> &DVector<f64> {
        &self.qdd
    }
    /// Last `mass_matrix_inverse` result M⁻¹.
    pub fn minv(&self) -> &DMatrix<f64> {
        &self.minv
    }
    /// Last `frame_jacobian` result (6 × nv, rows: linear then angular).
    pub fn jacobian(&self) -> &DMatrix<f64> {
        &self.jac
    }
}

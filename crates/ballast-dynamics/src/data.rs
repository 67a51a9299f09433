//! The preallocated workspace [`Data`].
use nalgebra::{DMatrix, DVector};

use crate::model::Model;
use crate::spatial::{ArtInertia, Force, Inertia, Motion, Pose, M3, V3};

/// Workspace of the algorithms: one preallocated entry per body, and the outputs.
/// Make one per thread with [`Data::new`]; no algorithm allocates afterwards.
#[derive(Clone, Debug)]
pub struct Data {
    /// Velocity dimension of the model this workspace was made for (checked by every call).
    pub(crate) nv: usize,
    /// Body placement in its parent body.
    pub(crate) li: Vec<Pose>,
    /// Body placement in the world.
    pub(crate) o: Vec<Pose>,
    /// Spatial velocity of each body, `(ω, v)`: body frame in RNEA/ABA, world frame in the Coriolis matrix.
    pub(crate) v: Vec<Motion>,
    /// Spatial acceleration of each body (body frame; RNEA with the gravity offset `−g`, ABA).
    pub(crate) a: Vec<Motion>,
    /// Spatial force on each body, `(n, f)`, body frame (RNEA backward pass, gravity).
    pub(crate) f: Vec<Force>,
    /// Gravity "acceleration" `−g` of each body in its frame (linear part only; `gravity`).
    pub(crate) ag: Vec<V3>,
    /// Composite (subtree) spatial inertia of each body, world frame (CRBA, Coriolis).
    pub(crate) ic: Vec<Inertia>,
    /// Joint motion subspace `S` of each body in the world frame (CRBA, Coriolis, Jacobian).
    pub(crate) sw: Vec<Motion>,
    /// `v × S`: time derivative of the world-frame subspace of each body (Coriolis).
    pub(crate) sdw: Vec<Motion>,
    /// `F_i = I^c_i Ṡ_i + B^c_i S_i` of each body (Coriolis backward pass, world frame).
    pub(crate) fk: Vec<Force>,
    /// Linear momentum `(I v)_f` of each body, summed over its subtree: the force part of `B` (Coriolis).
    pub(crate) bf: Vec<V3>,
    /// Per-body 3 × 3 block `B22` of the Coriolis matrix recursion, summed over the subtree.
    pub(crate) b22: Vec<M3>,
    /// Articulated-body inertia `I^A` of each body, body frame (ABA).
    pub(crate) ia: Vec<ArtInertia>,
    /// Articulated bias force `p^A` of each body, body frame (ABA).
    pub(crate) pa: Vec<Force>,
    /// `U = I^A S` of each body (ABA).
    pub(crate) u: Vec<Force>,
    /// `D⁻¹ = (Sᵀ I^A S)⁻¹` of each body (ABA).
    pub(crate) dinv: Vec<f64>,
    /// Per body: `u = τ − Sᵀ p^A` in ABA; the joint torque `Sᵀ f` in RNEA and `gravity`.
    pub(crate) uu: Vec<f64>,
    /// Velocity-product acceleration `c = v × S q̇` of each body (ABA).
    pub(crate) c: Vec<Motion>,
    /// Output of `rnea`: τ (nv).
    pub(crate) tau: DVector<f64>,
    /// Output of `gravity`: g(q) (nv).
    pub(crate) g: DVector<f64>,
    /// Output of `nonlinear_effects`: C(q, q̇) q̇ + g(q) (nv).
    pub(crate) nle: DVector<f64>,
    /// Output of `aba`: q̈ (nv); also the right-hand side during the coupled-mimic ABA.
    pub(crate) qdd: DVector<f64>,
    /// Output of `crba`: M(q), full symmetric (nv × nv).
    pub(crate) m: DMatrix<f64>,
    /// Output of `coriolis_matrix`: C(q, q̇) (nv × nv).
    pub(crate) cor: DMatrix<f64>,
    /// Output of `mass_matrix_inverse`: M⁻¹ (nv × nv).
    pub(crate) minv: DMatrix<f64>,
    /// Cholesky factor `L` of M (lower triangle; `mass_matrix_*`, coupled ABA).
    pub(crate) chol: DMatrix<f64>,
    /// nv × nv scratch of `mass_matrix_inverse` (coupled mimic joints: dense path).
    pub(crate) scratch: DMatrix<f64>,
    /// Recursive `M⁻¹`, backward pass: the articulated bias forces `F[:, k]` (world frame)
    /// for a unit torque at coordinate `k` (nv columns, one 6 × nv matrix).
    pub(crate) minv_f: Vec<Force>,
    /// Recursive `M⁻¹`, forward pass: the accelerations `A_i[:, k]` (world frame) of each body
    /// with children and of the floating base (last), for a unit torque at `k`
    /// ((bodies + 1) × nv, body-major).
    pub(crate) minv_a: Vec<Motion>,

    /// Output of `frame_jacobian`: 6 × nv, rows `[linear; angular]`, LOCAL_WORLD_ALIGNED.
    pub(crate) jac: DMatrix<f64>,
    /// Output of `mass_matrix_solve`: x with M x = b (nv).
    pub(crate) tmp: DVector<f64>,
    /// Body-sized scratch of a model with coupled mimic joints.
    pub(crate) full: Option<Box<Full>>,
    /// Floating base (unused for a fixed base): world placement, and in the base frame its
    /// velocity, force, composite and articulated inertia, bias force, Coriolis terms.
    pub(crate) base_o: Pose,
    /// Spatial force on the floating base (RNEA, gravity), base frame.
    pub(crate) base_f: Force,
    /// Composite inertia of the whole robot about the base (CRBA), base frame.
    pub(crate) base_ic: Inertia,
    /// Articulated inertia of the floating base (ABA), base frame.
    pub(crate) base_ia: ArtInertia,
    /// Articulated bias force of the floating base (ABA), base frame.
    pub(crate) base_pa: Force,
    /// Linear momentum of the floating base (the force part of its `B`, Coriolis).
    pub(crate) base_bf: V3,
    /// Coriolis recursion block `B22` of the base.
    pub(crate) base_b22: M3,
    /// `v_base × e_c` for the six base columns `e_c` (linear x, y, z, angular x, y, z).
    pub(crate) base_sdw: [Motion; 6],
}

/// Body-indexed arguments and results of a model with coupled mimic joints (`nb` bodies).
#[derive(Clone, Debug)]
pub(crate) struct Full {
    /// Body coordinates `G q + offset`.
    pub q: Vec<f64>,
    /// Body velocities `G q̇`.
    pub qd: Vec<f64>,
    /// Body accelerations `G q̈`.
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
            minv_f: vec![Force::ZERO; nv],
            minv_a: vec![Motion::ZERO; (n + 1) * nv],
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

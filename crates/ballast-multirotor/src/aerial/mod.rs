//! A multirotor as a multibody: airframe and arm from one URDF on a floating base, rotors from a
//! list ([`RotorSpec`]), and the plant [`AerialManipulator`] the gravity-compensated SDRE flies.
//!
//! **Coordinates.** q = [p; η; θ] with p = (x, y, z) the base origin in the world (m), η = (φ, θ,
//! ψ) the ZYX Euler angles of the base (R = Rz(ψ) Ry(θ) Rx(φ), body → world, as the paper's
//! hexacopter) and θ the arm's joint coordinates; state x = [q; q̇] (n = 2(6 + n_j)). Unlike the
//! hexacopter's state (body velocities), the rates are the time derivatives q̇ = [ṗ; η̇; θ̇].
//!
//! **Map to the floating base.** `ballast-dynamics` (Pinocchio's convention) uses the quaternion
//! configuration and the base twist in the base frame, v = [ν; ω; θ̇]. With ν = Rᵀ ṗ and ω = W(η) η̇
//! (`kinematics::w_matrix`):
//!
//! ```text
//!   v = S q̇,   S = blockdiag(Rᵀ, W, I),   Ṡ = blockdiag(−[ω]× Rᵀ, Ẇ, 0),   S⁻¹ = blockdiag(R, T, I)
//!   M_e = Sᵀ M S,   C_e = Sᵀ (M Ṡ + C S) + blockdiag(0, 0, D),   g_e = Sᵀ g
//! ```
//!
//! (premultiply M v̇ + C v + g = τ by Sᵀ and use v̇ = S q̈ + Ṡ q̇), so M_e q̈ + C_e q̇ + g_e = Sᵀ τ;
//! C is `coriolis_matrix` at v, D the URDF joint damping.
//!
//! **Input.** u = [F_B; τ_η; τ_θ]: body force (N, base frame), generalized Euler torque (N m,
//! τ_η = Wᵀ τ_B) and joint torques — the hexacopter's reading (eq. 39) extended by the joints.
//! The generalized force is Sᵀ [F_B; τ_B; τ_θ] = G u with G = blockdiag(R, I₃, I). The SDC
//! (gravity excluded, paper eq. 7):
//!
//! ```text
//!   A(x) = [[0, I], [0, −M_e⁻¹ C_e]],   B(x) = [[0], [M_e⁻¹ G]],
//!   g(x) = [g_B; Wᵀ g_ω; g_θ]   (g = [g_B; g_ω; g_θ] of the floating base, so G g(x) = g_e)
//! ```
//!
//! so ẋ = A x + B u − B g(x) exactly; a law u = −R⁻¹BᵀK e + g(x) holds the weight of the whole
//! multibody, whose centre of mass moves with the arm.
//!
//! **Rotors.** Rotor i at position r_i (base frame, m) with unit thrust axis z_i, lift k_i
//! (N s²/rad²), drag k_ψ,i (N m s²/rad²) and spin s_i (+1 `cw`: reaction torque +k_ψ ω² z_i, as
//! `Spin`) gives the base wrench column [k_i z_i; k_i r_i × z_i + s_i k_ψ,i z_i] per unit ω_i² (the
//! paper's M_X, eq. 40–42, for any layout). The wrench part [F_B; Tᵀ τ_η] of u goes through the
//! [`Mixer`] (per-rotor bands ω_min,i ≤ ω_i ≤ ω_max,i); the joint torques are clipped at the URDF
//! effort limits by the caller. The true dynamics ([`AerialManipulator::dynamics_with_rotor_speeds`])
//! apply M_X ω² and the joint torques through the articulated-body algorithm:
//! v̇ = aba(q, v, τ), q̈ = S⁻¹ (v̇ − Ṡ q̇). No airframe drag is modelled.
//!
//! No evaluation allocates after construction (the dynamics algorithms do not).
//!
//! Files: [`rotor`] (rotor list → resolved rotors and M_X), `coords` (the map S, M_e, C_e and the
//! body wrench), `dynamics` (allocation and the true dynamics through ABA), `plant` (the SDC and
//! g(x) as a `ballast_control::Plant`). Reading a vehicle file is `ballast-sim`'s
//! (`ballast_sim::setup::vehicle_file`); this module takes typed [`RotorSpec`]s.

mod coords;
mod dynamics;
mod plant;
pub mod rotor;

use std::sync::Arc;

use ballast_control::ControlError;
use ballast_dynamics::{Data, DynamicsError, Model};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::mixer::{AllocationStrategy, AllocationWeights, Mixer};
use crate::MultirotorError;
use rotor::rotor_err;
pub use rotor::{resolve_rotors, rotor_allocation_matrix, Rotor, RotorSpec, MAX_ROTORS};

fn dyn_err(x: &DVector<f64>, source: DynamicsError) -> ControlError {
    ControlError::Dynamics {
        t: None,
        state: x.as_slice().to_vec(),
        source,
    }
}

fn gimbal(x: &DVector<f64>) -> ControlError {
    ControlError::NonFinite {
        what: "T(eta): ZYX Euler-rate map at gimbal lock (cos theta = 0)",
        t: None,
        state: x.as_slice().to_vec(),
    }
}

/// The aerial manipulator as a `ballast_control` plant (module docs: coordinates, SDC, rotors).
#[derive(Debug, Clone)]
pub struct AerialManipulator {
    model: Arc<Model>,
    data: Data,
    nv: usize,
    nj: usize,
    rotors: Vec<Rotor>,
    mixer: Mixer,
    damping: DVector<f64>,
    effort_lo: DVector<f64>,
    effort_hi: DVector<f64>,
    total_mass: f64,
    gravity: f64,
    // workspace
    q: DVector<f64>,
    v: DVector<f64>,
    tau: DVector<f64>,
    r: Matrix3<f64>,
    w: Matrix3<f64>,
    t: Matrix3<f64>,
    wdot: Matrix3<f64>,
    omega: Vector3<f64>,
    s: DMatrix<f64>,
    sd: DMatrix<f64>,
    m: DMatrix<f64>,
    tmp: DMatrix<f64>,
    me: DMatrix<f64>,
    ce: DMatrix<f64>,
    minv: DMatrix<f64>,
    chol: DMatrix<f64>,
    tj: Vec<f64>,
}

impl AerialManipulator {
    /// Wrap a floating-base model (at least one rotor, any number of 1-DoF joints) with its rotors.
    pub fn new(
        model: Arc<Model>,
        rotors: Vec<Rotor>,
        strategy: AllocationStrategy,
        gravity: f64,
    ) -> Result<Self, MultirotorError> {
        if !model.is_floating() || model.nq() != model.nv() + 1 {
            return Err(rotor_err(
                0,
                "urdf",
                "the model must be loaded with a floating base (and no mimic coupling of the base)",
            ));
        }
        if rotors.is_empty() {
            return Err(rotor_err(0, "rotor", "no rotors"));
        }
        let nv = model.nv();
        let nj = nv - 6;
        let lo: Vec<f64> = rotors.iter().map(|r| r.omega_min * r.omega_min).collect();
        let hi: Vec<f64> = rotors.iter().map(|r| r.omega_max * r.omega_max).collect();
        let mixer = Mixer::from_matrix(
            rotor_allocation_matrix(&rotors),
            &lo,
            &hi,
            strategy,
            AllocationWeights::default(),
        )?;
        let eff = model.effort_limits();
        let effort_hi = DVector::from_iterator(
            nj,
            (0..nj).map(|i| {
                let e = eff[eff.len() - nj + i];
                if e > 0.0 {
                    e
                } else {
                    f64::INFINITY
                }
            }),
        );
        let damp = model.damping();
        let damping = DVector::from_iterator(nj, (0..nj).map(|i| damp[damp.len() - nj + i]));
        let total_mass = model.moving_mass();
        let data = Data::new(&model);
        Ok(AerialManipulator {
            nv,
            nj,
            mixer,
            rotors,
            damping,
            effort_lo: -&effort_hi,
            effort_hi,
            total_mass,
            gravity,
            q: DVector::zeros(nv + 1),
            v: DVector::zeros(nv),
            tau: DVector::zeros(nv),
            r: Matrix3::identity(),
            w: Matrix3::identity(),
            t: Matrix3::identity(),
            wdot: Matrix3::zeros(),
            omega: Vector3::zeros(),
            s: DMatrix::identity(nv, nv),
            sd: DMatrix::zeros(nv, nv),
            m: DMatrix::zeros(nv, nv),
            tmp: DMatrix::zeros(nv, nv),
            me: DMatrix::zeros(nv, nv),
            ce: DMatrix::zeros(nv, nv),
            minv: DMatrix::zeros(nv, nv),
            chol: DMatrix::zeros(nv, nv),
            tj: vec![0.0; nj],
            data,
            model,
        })
    }

    /// The floating-base model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Number of arm joints n_j (state n = 2(6 + n_j)).
    pub fn joint_count(&self) -> usize {
        self.nj
    }

    /// The rotors.
    pub fn rotors(&self) -> &[Rotor] {
        &self.rotors
    }

    /// The mixer (allocation matrix M_X, bands, strategy).
    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }

    /// Mass of the whole multibody, kg.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Gravity constant, m/s².
    pub fn gravity_constant(&self) -> f64 {
        self.gravity
    }

    /// Joint effort limits (lo, hi), N m or N (±∞ where the URDF gives none).
    pub fn joint_effort_limits(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.effort_lo, &self.effort_hi)
    }

    /// The joint damping D the plant applies (from the URDF), one per arm joint.
    pub fn damping(&self) -> &DVector<f64> {
        &self.damping
    }

    fn check_x(&self, x: &DVector<f64>) -> Result<(), ControlError> {
        if x.len() != 2 * self.nv {
            return Err(ControlError::DimensionMismatch {
                what: "x",
                expected: (2 * self.nv, 1),
                got: (x.len(), 1),
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "x",
                t: None,
                state: x.as_slice().to_vec(),
            });
        }
        Ok(())
    }

    fn check_u(&self, u: &DVector<f64>) -> Result<(), ControlError> {
        if u.len() != self.nv {
            return Err(ControlError::DimensionMismatch {
                what: "u",
                expected: (self.nv, 1),
                got: (u.len(), 1),
            });
        }
        Ok(())
    }
}

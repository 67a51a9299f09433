//! Vehicle models on the state x = [ξ1, ξ2, υ1, υ2] = [x, y, z, φ, θ, ψ, u, v, w, p, q, r]:
//! world position (m), ZYX Euler angles (rad), body linear velocity (m/s), body rates (rad/s).
//!
//! * [`RigidBodyModel`]: full Newton–Euler in the body frame (no hover assumption), input the body
//!   wrench [F_B; τ_B]:
//!   ```text
//!   ξ̇1 = R υ1,   ξ̇2 = T υ2,
//!   υ̇1 = F_B/m − υ2 × υ1 − g Rᵀ e3 − Rᵀ D_f R υ1 / m,     (drag on the world velocity ξ̇1 = R υ1)
//!   υ̇2 = I⁻¹ (τ_B − υ2 × I υ2).
//!   ```
//! * [`HoverModel`]: the paper's eq. 38 with the hover approximations ξ̇1 ≃ υ1 (in the drag) and
//!   ξ̇2 ≃ υ2 (in the rotational dynamics), input u = [F_B; τ_η] (body force, generalized Euler
//!   torque):
//!   ```text
//!   ξ̇1 = R υ1,   ξ̇2 = T υ2,
//!   υ̇1 = (R F_B − m g e3 − D_f υ1) / m,
//!   υ̇2 = J⁻¹(ξ2) (τ_η − C(ξ2, υ2) υ2),     J = Wᵀ I W.
//!   ```
//!   Its SDC (eq. 39, gravity excluded) is exact: ẋ = A(x) x + B(x) u + g_r(x), g_r = −B(x) g(x),
//!   g(x) = [m g Rᵀ e3; 0] (the body force that holds the weight; [0, 0, m g, 0, 0, 0] at R = I).
//! * [`ActuatedVehicle`]: u (hover-model reading) → body wrench [F_B; τ_B = W⁻ᵀ τ_η] → mixer with
//!   saturation → achieved wrench M_X ω² → [`RigidBodyModel`]. What force the mixer receives is
//!   the vehicle's [`MixerForceInput`]: the body force F_B (default, physical) or, to reproduce
//!   the paper's Fig. 12, the world force R F_B fed without rotating it back to the body frame.

use crate::geometry::r_zyx;
use crate::kinematics::{t_matrix, EulerTrig};
use crate::mixer::{AllocationReport, AllocationStrategy, Mixer};
use crate::{MultirotorError, VehicleParams};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

/// The 12-dimensional state [x, y, z, φ, θ, ψ, u, v, w, p, q, r].
pub type State = SVector<f64, 12>;
/// SDC matrix A(x), 12 × 12.
pub type SdcA = SMatrix<f64, 12, 12>;
/// SDC matrix B(x), 12 × 6.
pub type SdcB = SMatrix<f64, 12, 6>;

/// Names of the state components (for errors and output).
pub const STATE_NAMES: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
];

fn check_state(x: &State) -> Result<(), MultirotorError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(MultirotorError::NonFinite {
            what: "state x",
            index,
        }),
        None => Ok(()),
    }
}

fn check6(what: &'static str, u: &Vector6<f64>) -> Result<(), MultirotorError> {
    match u.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(MultirotorError::NonFinite { what, index }),
        None => Ok(()),
    }
}

fn parts(x: &State) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    (
        x.fixed_rows::<3>(3).into_owned(),
        x.fixed_rows::<3>(6).into_owned(),
        x.fixed_rows::<3>(9).into_owned(),
    )
}

/// Full rigid-body model (Newton–Euler, body frame). Cheap to copy; no workspace needed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyModel {
    mass: f64,
    inertia: Vector3<f64>,
    drag: Vector3<f64>,
    gravity: f64,
}

impl RigidBodyModel {
    /// Model of `p` (validated).
    pub fn new(p: &VehicleParams) -> Result<Self, MultirotorError> {
        p.validate()?;
        Ok(RigidBodyModel {
            mass: p.mass,
            inertia: Vector3::from(p.inertia),
            drag: Vector3::from(p.drag_f),
            gravity: p.gravity,
        })
    }

    /// ẋ for the body wrench `wrench` = [F_B; τ_B] (N, N m).
    pub fn derivative(
        &self,
        x: &State,
        wrench: &Vector6<f64>,
        xdot: &mut State,
    ) -> Result<(), MultirotorError> {
        check_state(x)?;
        check6("wrench", wrench)?;
        let (eta, v, om) = parts(x);
        let r = r_zyx(eta.x, eta.y, eta.z);
        let t = t_matrix(eta.x, eta.y)?;
        let f = wrench.fixed_rows::<3>(0).into_owned();
        let tau = wrench.fixed_rows::<3>(3).into_owned();
        let vw = r * v;
        let drag_body = r.transpose() * self.drag.component_mul(&vw);
        let g_body = r.transpose() * Vector3::new(0.0, 0.0, self.gravity);
        let vd = f / self.mass - om.cross(&v) - g_body - drag_body / self.mass;
        let iom = self.inertia.component_mul(&om);
        let omd = (tau - om.cross(&iom)).component_div(&self.inertia);
        xdot.fixed_rows_mut::<3>(0).copy_from(&vw);
        xdot.fixed_rows_mut::<3>(3).copy_from(&(t * om));
        xdot.fixed_rows_mut::<3>(6).copy_from(&vd);
        xdot.fixed_rows_mut::<3>(9).copy_from(&omd);
        Ok(())
    }
}

/// The paper's hover-approximated model (eq. 38) and its unified SDC (eq. 39).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoverModel {
    mass: f64,
    inertia: Vector3<f64>,
    drag: Vector3<f64>,
    gravity: f64,
}

impl HoverModel {
    /// Model of `p` (validated).
    pub fn new(p: &VehicleParams) -> Result<Self, MultirotorError> {
        p.validate()?;
        Ok(HoverModel {
            mass: p.mass,
            inertia: Vector3::from(p.inertia),
            drag: Vector3::from(p.drag_f),
            gravity: p.gravity,
        })
    }

    /// Mass, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// ẋ of eq. 38 for u = [F_B; τ_η] (evaluated directly, not through the SDC).
    pub fn derivative(
        &self,
        x: &State,
        u: &Vector6<f64>,
        xdot: &mut State,
    ) -> Result<(), MultirotorError> {
        check_state(x)?;
        check6("u", u)?;
        let (eta, v, om) = parts(x);
        let r = r_zyx(eta.x, eta.y, eta.z);
        let trig = EulerTrig::new(eta.x, eta.y);
        let t = trig.t()?;
        let f = u.fixed_rows::<3>(0).into_owned();
        let tau = u.fixed_rows::<3>(3).into_owned();
        let vd = (r * f
            - Vector3::new(0.0, 0.0, self.mass * self.gravity)
            - self.drag.component_mul(&v))
            / self.mass;
        let j = trig.inertia(&self.inertia);
        let c = trig.coriolis(&self.inertia, &om);
        let rhs = tau - c * om;
        // J is symmetric positive definite away from gimbal lock (checked by t_matrix above).
        let omd = j
            .cholesky()
            .ok_or(MultirotorError::SingularEulerMap { theta: eta.y })?
            .solve(&rhs);
        xdot.fixed_rows_mut::<3>(0).copy_from(&(r * v));
        xdot.fixed_rows_mut::<3>(3).copy_from(&(t * om));
        xdot.fixed_rows_mut::<3>(6).copy_from(&vd);
        xdot.fixed_rows_mut::<3>(9).copy_from(&omd);
        Ok(())
    }

    /// The SDC of eq. 39: A = [[0, W1], [0, W2]], B = [\[0\], \[W3\]] with W1 = diag(R, T),
    /// W2 = diag(−D_f/m, −J⁻¹ C(ξ2, υ2)), W3 = diag(R/m, J⁻¹), J⁻¹ = T I⁻¹ Tᵀ.
    pub fn sdc(&self, x: &State, a: &mut SdcA, b: &mut SdcB) -> Result<(), MultirotorError> {
        check_state(x)?;
        let (eta, _, om) = parts(x);
        let r = r_zyx(eta.x, eta.y, eta.z);
        let trig = EulerTrig::new(eta.x, eta.y);
        let t = trig.t()?;
        let jinv = t * Matrix3::from_diagonal(&self.inertia.map(|v| 1.0 / v)) * t.transpose();
        let c = trig.coriolis(&self.inertia, &om);
        a.fill(0.0);
        b.fill(0.0);
        a.fixed_view_mut::<3, 3>(0, 6).copy_from(&r);
        a.fixed_view_mut::<3, 3>(3, 9).copy_from(&t);
        a.fixed_view_mut::<3, 3>(6, 6)
            .copy_from(&Matrix3::from_diagonal(&(-self.drag / self.mass)));
        a.fixed_view_mut::<3, 3>(9, 9).copy_from(&(-jinv * c));
        b.fixed_view_mut::<3, 3>(6, 0).copy_from(&(r / self.mass));
        b.fixed_view_mut::<3, 3>(9, 3).copy_from(&jinv);
        Ok(())
    }

    /// Gravity in input space g(x) = [m g Rᵀ e3; 0, 0, 0] (so that g_r = −B g = [0; 0; −g e3; 0]).
    pub fn gravity_input(&self, x: &State) -> Result<Vector6<f64>, MultirotorError> {
        check_state(x)?;
        let r = r_zyx(x[3], x[4], x[5]);
        let f = r.transpose() * Vector3::new(0.0, 0.0, self.mass * self.gravity);
        Ok(Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0))
    }

    /// Convert the hover-model input u = [F_B; τ_η] to the body wrench [F_B; τ_B], τ_B = W⁻ᵀ τ_η = Tᵀ τ_η.
    pub fn body_wrench(
        &self,
        x: &State,
        u: &Vector6<f64>,
    ) -> Result<Vector6<f64>, MultirotorError> {
        check_state(x)?;
        check6("u", u)?;
        let t = t_matrix(x[3], x[4])?;
        let tau = t.transpose() * u.fixed_rows::<3>(3);
        Ok(Vector6::new(u[0], u[1], u[2], tau.x, tau.y, tau.z))
    }
}

/// Counters of the allocations made by an [`ActuatedVehicle`] (every [`ActuatedVehicle::allocate`],
/// including those inside `Plant::dynamics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AllocationStats {
    /// Allocations made.
    pub calls: u64,
    /// Allocations with at least one saturated rotor.
    pub saturated_calls: u64,
    /// Allocations with at least one negative unconstrained ω².
    pub negative_calls: u64,
    /// Index (0-based call count) of the first allocation with a negative ω², if any.
    pub first_negative_call: Option<u64>,
}

/// Which force the mixer receives from the controller's u = [F_B; τ_η] (the torque part is
/// always the body torque τ_B = Tᵀ τ_η).
///
/// With the `serde` feature it deserializes from `"body"` / `"world_unrotated"` (a scenario's
/// `plant.mixer_force`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
pub enum MixerForceInput {
    /// The body force F_B = u[0..3]: the wrench the rotors must produce (physical; default).
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "body"))]
    Body,
    /// The world force F = R F_B fed to the mixer as if it were a body force, i.e. eq. 43 applied
    /// to the paper's u = [F (global); τ] without the rotation F_B = Rᵀ F. Not physical: the
    /// rotor speeds it gives do not produce the commanded wrench at a tilted attitude (at the
    /// paper's target they stay near the level-hover speed). This is the reading that
    /// reproduces the paper's Fig. 12 band (docs/reproduction.md); use it only to report speeds
    /// from a command, never to fly the rigid body.
    #[cfg_attr(feature = "serde", serde(rename = "world_unrotated"))]
    WorldUnrotated,
}

/// The hexacopter as the simulator flies it: hover-model SDC for the controller, mixer with
/// saturation and the full rigid-body model for the truth.
#[derive(Debug, Clone)]
pub struct ActuatedVehicle {
    hover: HoverModel,
    body: RigidBodyModel,
    mixer: Mixer,
    stats: AllocationStats,
    force_input: MixerForceInput,
}

impl ActuatedVehicle {
    /// Build from parameters with a saturation strategy (default weights).
    pub fn new(p: &VehicleParams, strategy: AllocationStrategy) -> Result<Self, MultirotorError> {
        Self::from_mixer(p, Mixer::new(p, strategy)?)
    }

    /// Build around an already configured mixer (e.g. custom weights).
    pub fn from_mixer(p: &VehicleParams, mixer: Mixer) -> Result<Self, MultirotorError> {
        Ok(ActuatedVehicle {
            hover: HoverModel::new(p)?,
            body: RigidBodyModel::new(p)?,
            mixer,
            stats: AllocationStats::default(),
            force_input: MixerForceInput::Body,
        })
    }

    /// The same vehicle with the mixer fed `input` (see [`MixerForceInput`]).
    pub fn with_force_input(mut self, input: MixerForceInput) -> Self {
        self.force_input = input;
        self
    }

    /// Which force the mixer receives.
    pub fn force_input(&self) -> MixerForceInput {
        self.force_input
    }

    /// The hover model (SDC, gravity).
    pub fn hover_model(&self) -> &HoverModel {
        &self.hover
    }

    /// The rigid-body model (truth).
    pub fn rigid_body(&self) -> &RigidBodyModel {
        &self.body
    }

    /// The mixer.
    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }

    /// The mixer, mutable (to change the strategy).
    pub fn mixer_mut(&mut self) -> &mut Mixer {
        &mut self.mixer
    }

    /// Allocation counters since construction or [`ActuatedVehicle::reset_stats`].
    pub fn stats(&self) -> &AllocationStats {
        &self.stats
    }

    /// Zero the counters.
    pub fn reset_stats(&mut self) {
        self.stats = AllocationStats::default();
    }

    /// The report of the last allocation.
    pub fn last_allocation(&self) -> &AllocationReport {
        self.mixer.report()
    }

    /// Controller input u = [F_B; τ_η] at state x → body wrench → rotor speeds (saturated). Call
    /// once per control step and then integrate with
    /// [`ActuatedVehicle::dynamics_with_rotor_speeds`] to hold the rotor speeds (ZOH). With
    /// [`MixerForceInput::WorldUnrotated`] the force rows of the mixer's wrench are R F_B.
    pub fn allocate(
        &mut self,
        x: &State,
        u: &Vector6<f64>,
    ) -> Result<&AllocationReport, MultirotorError> {
        let mut w = self.hover.body_wrench(x, u)?;
        if self.force_input == MixerForceInput::WorldUnrotated {
            let f = r_zyx(x[3], x[4], x[5]) * Vector3::new(u[0], u[1], u[2]);
            w.fixed_rows_mut::<3>(0).copy_from(&f);
        }
        let call = self.stats.calls;
        let rep = self.mixer.allocate(&w)?;
        self.stats.calls += 1;
        self.stats.saturated_calls += u64::from(rep.saturated());
        if rep.negative_count > 0 {
            self.stats.negative_calls += 1;
            self.stats.first_negative_call.get_or_insert(call);
        }
        Ok(self.mixer.report())
    }

    /// ẋ of the rigid body under the wrench M_X ω² of the given squared rotor speeds (rad²/s²).
    pub fn dynamics_with_rotor_speeds(
        &self,
        x: &State,
        omega_sq: &[f64],
        xdot: &mut State,
    ) -> Result<(), MultirotorError> {
        let m = self.mixer.matrix();
        if omega_sq.len() != m.ncols() {
            return Err(MultirotorError::DimensionMismatch {
                what: "omega_sq",
                expected: m.ncols(),
                got: omega_sq.len(),
            });
        }
        if let Some(index) = omega_sq.iter().position(|v| !v.is_finite()) {
            return Err(MultirotorError::NonFinite {
                what: "omega_sq",
                index,
            });
        }
        let mut w = Vector6::zeros();
        for (i, &y) in omega_sq.iter().enumerate() {
            for r in 0..6 {
                w[r] += m[(r, i)] * y;
            }
        }
        self.body.derivative(x, &w, xdot)
    }

    /// ẋ with continuous allocation: allocate u at x, then the rigid body under the achieved wrench.
    pub fn derivative(
        &mut self,
        x: &State,
        u: &Vector6<f64>,
        xdot: &mut State,
    ) -> Result<(), MultirotorError> {
        let achieved = self.allocate(x, u)?.achieved;
        self.body.derivative(x, &achieved, xdot)
    }
}

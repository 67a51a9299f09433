//! The true dynamics of the aerial manipulator: the rotor speeds (or a wrench) and the joint
//! torques through the articulated-body algorithm, and the allocation of a controller input.
//!
//! Contract: with the base wrench w = [F_B; τ_B] (base frame, about the base origin; from the
//! rotors w = M_X ω²) and joint torques τ_θ, the generalized force of the floating base is
//! τ = [w; τ_θ − D θ̇] and
//!
//! ```text
//!   v̇ = aba(q, v, τ),   q̈ = S⁻¹ (v̇ − Ṡ q̇)
//! ```
//!
//! ([`AerialManipulator::dynamics_with_wrench`]). The controller input goes through the mixer
//! (per-rotor bands, saturation) in [`AerialManipulator::allocate`]; a mixer failure is a
//! `ControlError::Plant` carrying the `MultirotorError`. No airframe drag is modelled.

use ballast_control::ControlError;
use ballast_dynamics as dynamics;
use nalgebra::{DVector, Vector3, Vector6};

use super::{dyn_err, AerialManipulator};
use crate::mixer::AllocationReport;

impl AerialManipulator {
    /// Allocate the wrench part of u at x through the mixer (saturation on the rotor speeds).
    pub fn allocate(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<&AllocationReport, ControlError> {
        self.check_x(x)?;
        self.check_u(u)?;
        let w = self.body_wrench(x, u)?;
        self.mixer
            .allocate(&w)
            .map_err(|e| ControlError::Plant(Box::new(e)))
    }

    /// ẋ under a base wrench `wrench` = [F_B; τ_B] (base frame, about the base origin) and joint
    /// torques `tau_joints` (the damping D θ̇ is subtracted here): ABA, then q̈ = S⁻¹(v̇ − Ṡ q̇).
    pub fn dynamics_with_wrench(
        &mut self,
        x: &DVector<f64>,
        wrench: &Vector6<f64>,
        tau_joints: &[f64],
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        self.check_x(x)?;
        if tau_joints.len() != self.nj || xdot.len() != 2 * self.nv {
            return Err(ControlError::DimensionMismatch {
                what: "tau_joints / xdot",
                expected: (self.nj, 2 * self.nv),
                got: (tau_joints.len(), xdot.len()),
            });
        }
        self.kinematics(x)?;
        let nv = self.nv;
        for k in 0..6 {
            self.tau[k] = wrench[k];
        }
        for j in 0..self.nj {
            self.tau[6 + j] = tau_joints[j] - self.damping[j] * x[nv + 6 + j];
        }
        let vd = dynamics::aba(
            &self.model,
            &mut self.data,
            self.q.as_slice(),
            self.v.as_slice(),
            self.tau.as_slice(),
        )
        .map_err(|e| dyn_err(x, e))?;
        let nu = Vector3::new(self.v[0], self.v[1], self.v[2]);
        let a_lin = Vector3::new(vd[0], vd[1], vd[2]) + self.omega.cross(&nu);
        let etad = Vector3::new(x[nv + 3], x[nv + 4], x[nv + 5]);
        let a_ang = Vector3::new(vd[3], vd[4], vd[5]) - self.wdot * etad;
        let pdd = self.r * a_lin;
        let etadd = self.t * a_ang;
        for k in 0..nv {
            xdot[k] = x[nv + k];
        }
        for k in 0..3 {
            xdot[nv + k] = pdd[k];
            xdot[nv + 3 + k] = etadd[k];
        }
        for j in 0..self.nj {
            xdot[nv + 6 + j] = vd[6 + j];
        }
        Ok(())
    }

    /// ẋ with the rotors at squared speeds `omega_sq` (base wrench M_X ω²) and joint torques.
    pub fn dynamics_with_rotor_speeds(
        &mut self,
        x: &DVector<f64>,
        omega_sq: &[f64],
        tau_joints: &[f64],
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        let n = self.rotors.len();
        if omega_sq.len() != n {
            return Err(ControlError::DimensionMismatch {
                what: "omega_sq",
                expected: (n, 1),
                got: (omega_sq.len(), 1),
            });
        }
        let mx = self.mixer.matrix();
        let mut w = Vector6::zeros();
        for (i, &y) in omega_sq.iter().enumerate() {
            for r in 0..6 {
                w[r] += mx[(r, i)] * y;
            }
        }
        self.dynamics_with_wrench(x, &w, tau_joints, xdot)
    }

    /// ẋ under the controller input u applied exactly (no rotors, no saturation): the wrench
    /// [F_B; Tᵀ τ_η] and the joint torques u[6..].
    pub fn ideal_dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        self.check_x(x)?;
        self.check_u(u)?;
        let w = self.body_wrench(x, u)?;
        let mut tj = std::mem::take(&mut self.tj);
        tj.copy_from_slice(&u.as_slice()[6..]);
        let r = self.dynamics_with_wrench(x, &w, &tj, xdot);
        self.tj = tj;
        r
    }
}

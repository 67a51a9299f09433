//! The Euler coordinates of the aerial manipulator against the floating base of
//! `ballast-dynamics`: the kinematic map and the mass and Coriolis matrices in q = [p; η; θ].
//!
//! Contract (R = Rz(ψ) Ry(θ) Rx(φ) body → world, W(η) the ZYX rate map, T = W⁻¹, ω = W η̇):
//!
//! ```text
//!   v = S q̇,   S = blockdiag(Rᵀ, W, I),   Ṡ = blockdiag(−[ω]× Rᵀ, Ẇ, 0),   S⁻¹ = blockdiag(R, T, I)
//!   M_e = Sᵀ M S,   C_e = Sᵀ (M Ṡ + C S) + blockdiag(0, 0, D)
//! ```
//!
//! and the body wrench of a controller input u = [F_B; τ_η; τ_θ] is [F_B; Tᵀ τ_η]. At gimbal
//! lock (cos θ = 0) T does not exist: `ControlError::NonFinite` naming T(η).

use ballast_control::ControlError;
use ballast_dynamics as dynamics;
use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3, Vector6};

use super::{dyn_err, gimbal, AerialManipulator};
use crate::kinematics::{t_matrix, EulerTrig};

impl AerialManipulator {
    /// The floating-base configuration of x: [p; quaternion (x, y, z, w) of R_ZYX(η); θ], length
    /// nv + 1 (for `ballast-dynamics` and Pinocchio).
    pub fn configuration(&mut self, x: &DVector<f64>) -> Result<&DVector<f64>, ControlError> {
        self.check_x(x)?;
        self.kinematics(x)?;
        Ok(&self.q)
    }

    /// q, v, R, W, T, Ẇ, ω, S and Ṡ at x.
    pub(super) fn kinematics(&mut self, x: &DVector<f64>) -> Result<(), ControlError> {
        let nv = self.nv;
        let (phi, theta, psi) = (x[3], x[4], x[5]);
        let quat = UnitQuaternion::from_euler_angles(phi, theta, psi);
        self.r = quat.to_rotation_matrix().into_inner();
        let trig = EulerTrig::new(phi, theta);
        self.w = trig.w();
        self.t = trig.t().map_err(|_| gimbal(x))?;
        let [dp, dt] = trig.w_partials();
        let etad = Vector3::new(x[nv + 3], x[nv + 4], x[nv + 5]);
        self.wdot = dp * etad.x + dt * etad.y;
        self.omega = self.w * etad;
        let pd = Vector3::new(x[nv], x[nv + 1], x[nv + 2]);
        let nu = self.r.transpose() * pd;
        for k in 0..3 {
            self.q[k] = x[k];
            self.v[k] = nu[k];
            self.v[3 + k] = self.omega[k];
        }
        let c = quat.as_ref().coords; // (x, y, z, w)
        for k in 0..4 {
            self.q[3 + k] = c[k];
        }
        for j in 0..self.nj {
            self.q[7 + j] = x[6 + j];
            self.v[6 + j] = x[nv + 6 + j];
        }
        // S and Ṡ (the joint blocks stay I and 0).
        let wx = Matrix3::new(
            0.0,
            -self.omega.z,
            self.omega.y,
            self.omega.z,
            0.0,
            -self.omega.x,
            -self.omega.y,
            self.omega.x,
            0.0,
        );
        let rtd = -wx * self.r.transpose();
        for i in 0..3 {
            for j in 0..3 {
                self.s[(i, j)] = self.r[(j, i)];
                self.s[(3 + i, 3 + j)] = self.w[(i, j)];
                self.sd[(i, j)] = rtd[(i, j)];
                self.sd[(3 + i, 3 + j)] = self.wdot[(i, j)];
            }
        }
        Ok(())
    }

    /// M_e(q) = Sᵀ M S and C_e(q, q̇) = Sᵀ(M Ṡ + C S) + D in the Euler coordinates (module docs),
    /// written into the plant's buffers and returned.
    pub fn euler_mass_coriolis(
        &mut self,
        x: &DVector<f64>,
    ) -> Result<(&DMatrix<f64>, &DMatrix<f64>), ControlError> {
        self.check_x(x)?;
        self.kinematics(x)?;
        let mm = dynamics::crba(&self.model, &mut self.data, self.q.as_slice())
            .map_err(|e| dyn_err(x, e))?;
        self.m.copy_from(mm);
        // me = Sᵀ (M S)
        ballast_linalg::mul(&mut self.tmp, 1.0, &self.m, false, &self.s, 0.0);
        ballast_linalg::mul(&mut self.me, 1.0, &self.s, true, &self.tmp, 0.0);
        let c = dynamics::coriolis_matrix(
            &self.model,
            &mut self.data,
            self.q.as_slice(),
            self.v.as_slice(),
        )
        .map_err(|e| dyn_err(x, e))?;
        // tmp = M Ṡ + C S; ce = Sᵀ tmp
        ballast_linalg::mul(&mut self.tmp, 1.0, c, false, &self.s, 0.0);
        ballast_linalg::mul(&mut self.tmp, 1.0, &self.m, false, &self.sd, 1.0);
        ballast_linalg::mul(&mut self.ce, 1.0, &self.s, true, &self.tmp, 0.0);
        for j in 0..self.nj {
            self.ce[(6 + j, 6 + j)] += self.damping[j];
        }
        Ok((&self.me, &self.ce))
    }

    /// Body wrench [F_B; τ_B] = [u₀..₃; Tᵀ u₃..₆] of a controller input at x.
    pub fn body_wrench(
        &self,
        x: &DVector<f64>,
        u: &DVector<f64>,
    ) -> Result<Vector6<f64>, ControlError> {
        let t = t_matrix(x[3], x[4]).map_err(|_| gimbal(x))?;
        let tau = t.transpose() * Vector3::new(u[3], u[4], u[5]);
        Ok(Vector6::new(u[0], u[1], u[2], tau.x, tau.y, tau.z))
    }
}

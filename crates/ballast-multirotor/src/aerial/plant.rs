//! The aerial manipulator as a `ballast_control::Plant`: the SDC of the Euler coordinates, the
//! gravity in input space, and the saturated true dynamics.
//!
//! Contract (gravity excluded, paper eq. 7; G = blockdiag(R, I₃, I) maps u to Sᵀ τ):
//!
//! ```text
//!   A(x) = [[0, I], [0, −M_e⁻¹ C_e]],   B(x) = [[0], [M_e⁻¹ G]],
//!   g(x) = [g_B; Wᵀ g_ω; g_θ]   (g = [g_B; g_ω; g_θ] of the floating base, so G g(x) = g_e)
//! ```
//!
//! so ẋ = A x + B u − B g(x) exactly. A singular M_e is `DynamicsError::SingularMassMatrix`
//! naming the joint (or the root joint for the base block).

use ballast_control::{ControlError, Plant};
use ballast_dynamics::{self as dynamics, DynamicsError};
use nalgebra::{DMatrix, DVector, Vector3};

use super::{dyn_err, AerialManipulator};

impl Plant for AerialManipulator {
    fn state_dim(&self) -> usize {
        2 * self.nv
    }
    fn input_dim(&self) -> usize {
        self.nv
    }
    fn dof(&self) -> usize {
        self.nv
    }
    fn sdc(
        &mut self,
        x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        let nv = self.nv;
        if a.shape() != (2 * nv, 2 * nv) || b.shape() != (2 * nv, nv) {
            return Err(ControlError::DimensionMismatch {
                what: "A / B",
                expected: (2 * nv, nv),
                got: (a.nrows(), b.ncols()),
            });
        }
        self.euler_mass_coriolis(x)?;
        self.chol.copy_from(&self.me);
        if let Err(e) = ballast_linalg::cholesky_checked(nv, self.chol.as_mut_slice(), 1e-14) {
            let joint = if e.index < 6 {
                "root_joint (Euler-coordinate mass matrix S^T M S)".to_string()
            } else {
                self.model.joint_names()[e.index - 6].clone()
            };
            return Err(dyn_err(
                x,
                DynamicsError::SingularMassMatrix {
                    joint,
                    pivot: e.pivot,
                },
            ));
        }
        self.minv.fill(0.0);
        self.minv.fill_diagonal(1.0);
        ballast_linalg::chol_solve(nv, self.chol.as_slice(), self.minv.as_mut_slice(), nv);
        a.fill(0.0);
        for i in 0..nv {
            a[(i, nv + i)] = 1.0;
        }
        // −M_e⁻¹ C_e
        ballast_linalg::mul(&mut self.tmp, -1.0, &self.minv, false, &self.ce, 0.0);
        a.view_mut((nv, nv), (nv, nv)).copy_from(&self.tmp);
        // M_e⁻¹ G, G = blockdiag(R, I, I)
        b.fill(0.0);
        for i in 0..nv {
            for j in 0..3 {
                let mut s = 0.0;
                for k in 0..3 {
                    s += self.minv[(i, k)] * self.r[(k, j)];
                }
                b[(nv + i, j)] = s;
            }
            for j in 3..nv {
                b[(nv + i, j)] = self.minv[(i, j)];
            }
        }
        Ok(())
    }
    fn gravity(&mut self, x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        self.check_x(x)?;
        if g.len() != self.nv {
            return Err(ControlError::DimensionMismatch {
                what: "g",
                expected: (self.nv, 1),
                got: (g.len(), 1),
            });
        }
        self.kinematics(x)?;
        let gp = dynamics::gravity(&self.model, &mut self.data, self.q.as_slice())
            .map_err(|e| dyn_err(x, e))?;
        let ge = self.w.transpose() * Vector3::new(gp[3], gp[4], gp[5]);
        for k in 0..3 {
            g[k] = gp[k];
            g[3 + k] = ge[k];
        }
        for j in 0..self.nj {
            g[6 + j] = gp[6 + j];
        }
        Ok(())
    }
    /// Mixer with saturation for the wrench, the joint torques clipped at the effort limits,
    /// then [`AerialManipulator::dynamics_with_rotor_speeds`] (no hold: allocates per call).
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        self.check_u(u)?;
        let w = self.allocate(x, u)?.achieved;
        let mut tj = std::mem::take(&mut self.tj);
        for (j, t) in tj.iter_mut().enumerate() {
            *t = u[6 + j].clamp(self.effort_lo[j], self.effort_hi[j]);
        }
        let r = self.dynamics_with_wrench(x, &w, &tj, xdot);
        self.tj = tj;
        r
    }
}

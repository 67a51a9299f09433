//! ZYX Euler-angle kinematics and the Euler-coordinate inertia J(ξ2) = Wᵀ I W with its Coriolis
//! matrix (Christoffel symbols), all fixed-size and allocation-free.
//!
//! ξ2 = (φ, θ, ψ), R_ZYX = Rz(ψ) Ry(θ) Rx(φ) maps body to world. Body rates ω = W(ξ2) ξ̇2 with
//!
//! ```text
//!       | 1    0        −sin θ       |            | 1   sin φ tan θ   cos φ tan θ |
//!   W = | 0    cos φ    sin φ cos θ  |,  T = W⁻¹ = | 0   cos φ         −sin φ      |
//!       | 0   −sin φ    cos φ cos θ  |            | 0   sin φ / cos θ cos φ / cos θ |
//! ```
//!
//! Lagrange with kinetic energy ½ ξ̇2ᵀ J ξ̇2 gives J ξ̈2 + C(ξ2, ξ̇2) ξ̇2 = τ_η (paper eq. 37), where the
//! generalized torque is τ_η = Wᵀ τ_body (power balance τ_bodyᵀ ω = τ_ηᵀ ξ̇2), i.e.
//! τ_body = W⁻ᵀ τ_η, and C_ij = Σ_k Γ_ijk ξ̇2_k with Γ_ijk = ½(∂J_ij/∂ξ_k + ∂J_ik/∂ξ_j − ∂J_jk/∂ξ_i).

use crate::MultirotorError;
use nalgebra::{Matrix3, Vector3};

/// Smallest |cos θ| accepted by [`t_matrix`].
pub const GIMBAL_EPS: f64 = 1e-9;

/// sin and cos of roll φ and pitch θ, computed once and shared by W, ∂W, T, J and C of one
/// evaluation (each of those needs the same four values; the free functions below build one
/// per call).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerTrig {
    /// Pitch θ, rad (kept for the gimbal-lock error).
    pub theta: f64,
    /// sin φ.
    pub sp: f64,
    /// cos φ.
    pub cp: f64,
    /// sin θ.
    pub st: f64,
    /// cos θ.
    pub ct: f64,
}

impl EulerTrig {
    /// The four values for roll `phi` and pitch `theta` (rad).
    pub fn new(phi: f64, theta: f64) -> Self {
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        EulerTrig {
            theta,
            sp,
            cp,
            st,
            ct,
        }
    }

    /// W(φ, θ): body rates = W ξ̇2.
    pub fn w(&self) -> Matrix3<f64> {
        let EulerTrig { sp, cp, st, ct, .. } = *self;
        Matrix3::new(1.0, 0.0, -st, 0.0, cp, sp * ct, 0.0, -sp, cp * ct)
    }

    /// ∂W/∂φ and ∂W/∂θ (W does not depend on ψ).
    pub fn w_partials(&self) -> [Matrix3<f64>; 2] {
        let EulerTrig { sp, cp, st, ct, .. } = *self;
        [
            Matrix3::new(0.0, 0.0, 0.0, 0.0, -sp, cp * ct, 0.0, -cp, -sp * ct),
            Matrix3::new(0.0, 0.0, -ct, 0.0, 0.0, -sp * st, 0.0, 0.0, -cp * st),
        ]
    }

    /// T = W⁻¹: ξ̇2 = T ω. Errors at gimbal lock (|cos θ| < [`GIMBAL_EPS`]).
    pub fn t(&self) -> Result<Matrix3<f64>, MultirotorError> {
        let EulerTrig { sp, cp, st, ct, .. } = *self;
        if ct.abs() < GIMBAL_EPS || !ct.is_finite() {
            return Err(MultirotorError::SingularEulerMap { theta: self.theta });
        }
        let tt = st / ct;
        Ok(Matrix3::new(
            1.0,
            sp * tt,
            cp * tt,
            0.0,
            cp,
            -sp,
            0.0,
            sp / ct,
            cp / ct,
        ))
    }

    /// J(ξ2) = Wᵀ I W for the diagonal body inertia `inertia`.
    pub fn inertia(&self, inertia: &Vector3<f64>) -> Matrix3<f64> {
        let w = self.w();
        w.transpose() * Matrix3::from_diagonal(inertia) * w
    }

    /// C(ξ2, ξ̇2) of J by Christoffel symbols of the first kind.
    pub fn coriolis(&self, inertia: &Vector3<f64>, eta_dot: &Vector3<f64>) -> Matrix3<f64> {
        let w = self.w();
        let i = Matrix3::from_diagonal(inertia);
        let iw = i * w;
        let [dwp, dwt] = self.w_partials();
        // ∂J/∂ξ_k = dWᵀ I W + Wᵀ I dW; ∂J/∂ψ = 0.
        let dj0 = dwp.transpose() * iw + iw.transpose() * dwp;
        let dj1 = dwt.transpose() * iw + iw.transpose() * dwt;
        let dj = |k: usize, r: usize, c: usize| -> f64 {
            match k {
                0 => dj0[(r, c)],
                1 => dj1[(r, c)],
                _ => 0.0,
            }
        };
        let mut cm = Matrix3::zeros();
        for r in 0..3 {
            for c in 0..3 {
                let mut s = 0.0;
                for k in 0..3 {
                    s += 0.5 * (dj(k, r, c) + dj(c, r, k) - dj(r, c, k)) * eta_dot[k];
                }
                cm[(r, c)] = s;
            }
        }
        cm
    }
}

/// W(φ, θ): body rates = W ξ̇2.
pub fn w_matrix(phi: f64, theta: f64) -> Matrix3<f64> {
    EulerTrig::new(phi, theta).w()
}

/// ∂W/∂φ and ∂W/∂θ (W does not depend on ψ).
pub fn w_partials(phi: f64, theta: f64) -> [Matrix3<f64>; 2] {
    EulerTrig::new(phi, theta).w_partials()
}

/// T(φ, θ) = W⁻¹: ξ̇2 = T ω. Errors at gimbal lock (|cos θ| < [`GIMBAL_EPS`]).
pub fn t_matrix(phi: f64, theta: f64) -> Result<Matrix3<f64>, MultirotorError> {
    EulerTrig::new(phi, theta).t()
}

/// J(ξ2) = Wᵀ I W for the diagonal body inertia `inertia`.
pub fn euler_inertia(inertia: &Vector3<f64>, phi: f64, theta: f64) -> Matrix3<f64> {
    EulerTrig::new(phi, theta).inertia(inertia)
}

/// C(ξ2, ξ̇2) of J by Christoffel symbols of the first kind.
pub fn euler_coriolis(
    inertia: &Vector3<f64>,
    phi: f64,
    theta: f64,
    eta_dot: &Vector3<f64>,
) -> Matrix3<f64> {
    EulerTrig::new(phi, theta).coriolis(inertia, eta_dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_inverts_w() {
        for &(p, t) in &[(0.3, -0.4), (-1.0, 1.2), (0.0, 0.0)] {
            let e = (w_matrix(p, t) * t_matrix(p, t).unwrap() - Matrix3::identity())
                .abs()
                .max();
            assert!(e < 1e-14);
        }
        assert_eq!(
            t_matrix(0.1, std::f64::consts::FRAC_PI_2)
                .unwrap_err()
                .variant_name(),
            "SingularEulerMap"
        );
    }

    #[test]
    fn w_is_the_body_rate_map() {
        // Independent: ω^ = Rᵀ Ṙ by central differences of R_ZYX along a trajectory.
        let eta = Vector3::new(0.3, -0.5, 0.8);
        let etad = Vector3::new(0.7, -0.2, 0.4);
        let h = 1e-6;
        let r = |t: f64| {
            let e = eta + etad * t;
            crate::geometry::r_zyx(e.x, e.y, e.z)
        };
        let rd = (r(h) - r(-h)) / (2.0 * h);
        let om = r(0.0).transpose() * rd;
        let omega = Vector3::new(om[(2, 1)], om[(0, 2)], om[(1, 0)]);
        // Central difference error ~h² |R'''| ≈ 1e-12, rounding ~1e-16/h = 1e-10.
        assert!((omega - w_matrix(eta.x, eta.y) * etad).norm() < 1e-8);
    }

    #[test]
    fn lagrange_form_equals_euler_equations() {
        // Reference: Euler's equations I ω̇ + ω × I ω = τ_body with ω = W η̇, ω̇ = Ẇ η̇ + W η̈.
        // Then J η̈ + C η̇ must equal Wᵀ τ_body exactly (up to rounding).
        let inertia = Vector3::new(7e-3, 7.3e-3, 3.3e-3);
        let i = Matrix3::from_diagonal(&inertia);
        for &(phi, theta, pd, td, sd, pdd, tdd, sdd) in &[
            (0.3, -0.4, 0.5, -0.3, 0.8, 1.0, 2.0, -1.0),
            (-0.9, 1.1, -2.0, 1.5, 0.1, -0.5, 0.3, 0.7),
        ] {
            let etad = Vector3::new(pd, td, sd);
            let etadd = Vector3::new(pdd, tdd, sdd);
            let w = w_matrix(phi, theta);
            let [dwp, dwt] = w_partials(phi, theta);
            let wdot = dwp * pd + dwt * td;
            let omega = w * etad;
            let omegad = wdot * etad + w * etadd;
            let tau_body = i * omegad + omega.cross(&(i * omega));
            let lhs = euler_inertia(&inertia, phi, theta) * etadd
                + euler_coriolis(&inertia, phi, theta, &etad) * etad;
            let rhs = w.transpose() * tau_body;
            assert!((lhs - rhs).norm() < 1e-15, "{lhs} vs {rhs}");
        }
    }

    #[test]
    fn jdot_minus_2c_is_skew() {
        let inertia = Vector3::new(7e-3, 7.3e-3, 3.3e-3);
        let (phi, theta) = (0.4, -0.7);
        let etad = Vector3::new(0.9, -0.6, 0.3);
        let [dwp, dwt] = w_partials(phi, theta);
        let w = w_matrix(phi, theta);
        let i = Matrix3::from_diagonal(&inertia);
        let wdot = dwp * etad.x + dwt * etad.y;
        let jdot = wdot.transpose() * i * w + w.transpose() * i * wdot;
        let n = jdot - 2.0 * euler_coriolis(&inertia, phi, theta, &etad);
        assert!((n + n.transpose()).abs().max() < 1e-17);
    }
}

//! The arm plant: any `ballast-dynamics` model as a [`Plant`].
//!
//! The adapter lives in this crate (not in `ballast-dynamics`) so that the dynamics crate stays
//! free of control concepts: it knows M, C, g, ABA, nothing of SDC factorizations or plants. The
//! control crate depends on dynamics only through this module.
//!
//! With x = [q; q̇] and M q̈ + C(q, q̇) q̇ + D q̇ + g(q) = τ (Pinocchio's sign convention, D the
//! URDF joint damping):
//!
//! ```text
//!   A(x) = [[0, I], [0, −M⁻¹(C + D)]],   B(x) = [[0], [M⁻¹]],   g(x) = g(q)  (input space)
//!   ẋ = [q̇; aba(q, q̇, τ − D q̇)]          (true dynamics, gravity included)
//! ```
//!
//! so that ẋ = A(x)x + B(x)τ − B(x)g(q) exactly (paper eq. 7 with g_r = −B g). The pair is
//! controllable at every state (`[B, AB]` is nonsingular because M is), so the controllers skip
//! their per-step rank test on arms ([`Plant::controllable_by_structure`]).
//!
//! D is the model's damping (`LoadOptions::damping`: the URDF's by default, or none, or given
//! values) unless replaced with [`ArmPlant::set_damping`]. Note that Pinocchio's `aba` ignores
//! URDF damping: to compare a run with Pinocchio's dynamics, load with `Damping::None`.
//! [`Plant::stiff_jacobian`] returns the damping block `[[0, I], [0, −M⁻¹D]]`, which holds the
//! stiff modes of a lightly-built, heavily-damped joint (eigenvalues −eig(M⁻¹D), up to
//! 1.5e4 rad/s on the xArm7 wrist).

use std::path::Path;
use std::sync::Arc;

use ballast_dynamics::{self as dynamics, Data, DynamicsError, LoadOptions, Model};
use nalgebra::{DMatrix, DVector};

use crate::error::ControlError;
use crate::plant::Plant;

/// A rigid-body arm as a plant (state [q; q̇], input τ). Holds its own `Data` workspace and
/// buffers; no evaluation allocates (provided the dynamics algorithms do not).
#[derive(Clone, Debug)]
pub struct ArmPlant {
    model: Arc<Model>,
    data: Data,
    nv: usize,
    minv: DMatrix<f64>,
    cd: DMatrix<f64>,
    prod: DMatrix<f64>,
    tau: DVector<f64>,
    lo: DVector<f64>,
    hi: DVector<f64>,
    bounded: bool,
    damping: DVector<f64>,
    warnings: Vec<String>,
}

fn dyn_err(x: &DVector<f64>, source: DynamicsError) -> ControlError {
    ControlError::Dynamics {
        t: None,
        state: x.as_slice().to_vec(),
        source,
    }
}

impl ArmPlant {
    /// Wrap a model. Input bounds are the URDF effort limits (±limit; none if all infinite).
    pub fn new(model: Arc<Model>) -> Result<Self, ControlError> {
        let nv = model.nv();
        if nv == 0 {
            return Err(crate::error::invalid("model", "has no moving joints"));
        }
        let data = Data::new(&model);
        let eff = model.effort_limits().clone();
        let bounded = eff.iter().any(|v| v.is_finite());
        let hi = eff.map(|v| if v > 0.0 { v } else { f64::INFINITY });
        let lo = -&hi;
        Ok(ArmPlant {
            model: model.clone(),
            data,
            nv,
            minv: DMatrix::zeros(nv, nv),
            cd: DMatrix::zeros(nv, nv),
            prod: DMatrix::zeros(nv, nv),
            tau: DVector::zeros(nv),
            lo,
            hi,
            bounded,
            damping: model.damping().clone(),
            warnings: Vec::new(),
        })
    }

    /// Load a URDF and wrap it; loader warnings are kept in [`ArmPlant::warnings`].
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        opts: &LoadOptions,
    ) -> Result<Self, ControlError> {
        let loaded =
            Model::from_urdf_file(path, opts).map_err(|source| ControlError::Dynamics {
                t: None,
                state: Vec::new(),
                source,
            })?;
        let mut plant = ArmPlant::new(Arc::new(loaded.model))?;
        plant.warnings = loaded.warnings.iter().map(|w| w.to_string()).collect();
        Ok(plant)
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The dynamics workspace (for extra queries such as forward kinematics).
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// Loader warnings (only for [`ArmPlant::from_urdf_file`]).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Number of joints N (n = 2N).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Replace the input bounds (e.g. scale the URDF limits).
    pub fn set_input_bounds(
        &mut self,
        lo: DVector<f64>,
        hi: DVector<f64>,
    ) -> Result<(), ControlError> {
        crate::plant::check_vec("lo", &lo, self.nv)?;
        crate::plant::check_vec("hi", &hi, self.nv)?;
        self.lo = lo;
        self.hi = hi;
        self.bounded = true;
        Ok(())
    }

    /// The joint damping D the plant applies (N m s/rad or N s/m per joint).
    pub fn damping(&self) -> &DVector<f64> {
        &self.damping
    }

    /// Replace the joint damping D (one finite value ≥ 0 per joint); the model is unchanged.
    pub fn set_damping(&mut self, d: DVector<f64>) -> Result<(), ControlError> {
        crate::plant::check_vec("damping", &d, self.nv)?;
        if let Some(i) = d.iter().position(|v| !(*v >= 0.0)) {
            return Err(crate::error::invalid(
                "damping",
                format!(
                    "joint '{}': damping {} must be >= 0",
                    self.model.joint_names()[i],
                    d[i]
                ),
            ));
        }
        self.damping = d;
        Ok(())
    }

    /// Remove the input bounds.
    pub fn clear_input_bounds(&mut self) {
        self.bounded = false;
    }

    fn split(&self, x: &DVector<f64>) -> Result<(), ControlError> {
        crate::plant::check_vec("x", x, 2 * self.nv)
    }
}

impl Plant for ArmPlant {
    fn state_dim(&self) -> usize {
        2 * self.nv
    }
    fn input_dim(&self) -> usize {
        self.nv
    }
    fn dof(&self) -> usize {
        self.nv
    }
    // A = [[0, I], [0, −M⁻¹(C + D)]], B = [[0], [M⁻¹]] with M ≻ 0: [B, AB] =
    // [[0, M⁻¹], [M⁻¹, −M⁻¹(C + D)M⁻¹]] has determinant ±det(M)⁻² ≠ 0, so the pair is
    // controllable at every state (already by its first two Krylov blocks)
    fn controllable_by_structure(&self) -> bool {
        true
    }
    fn sdc(
        &mut self,
        x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        self.split(x)?;
        let nv = self.nv;
        crate::plant::check_mat("A", a, 2 * nv, 2 * nv)?;
        crate::plant::check_mat("B", b, 2 * nv, nv)?;
        let (q, qd) = x.as_slice().split_at(nv);
        let minv = dynamics::mass_matrix_inverse(&self.model, &mut self.data, q)
            .map_err(|e| dyn_err(x, e))?;
        self.minv.copy_from(minv);
        let c = dynamics::coriolis_matrix(&self.model, &mut self.data, q, qd)
            .map_err(|e| dyn_err(x, e))?;
        self.cd.copy_from(c);
        let damping = &self.damping;
        for i in 0..nv {
            self.cd[(i, i)] += damping[i];
        }
        ballast_linalg::mul(&mut self.prod, -1.0, &self.minv, false, &self.cd, 0.0);
        // column-major fill: A = [[0, I], [0, −M⁻¹(C + D)]], B = [[0], [M⁻¹]]
        let n = 2 * nv;
        let av = a.as_mut_slice();
        av.fill(0.0);
        for (j, col) in av.chunks_exact_mut(n).enumerate() {
            if j < nv {
                continue;
            }
            let k = j - nv;
            col[k] = 1.0;
            col[nv..].copy_from_slice(&self.prod.as_slice()[k * nv..(k + 1) * nv]);
        }
        let bv = b.as_mut_slice();
        bv.fill(0.0);
        for (col, m) in bv
            .chunks_exact_mut(n)
            .zip(self.minv.as_slice().chunks_exact(nv))
        {
            col[nv..].copy_from_slice(m);
        }
        Ok(())
    }
    fn gravity(&mut self, x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        self.split(x)?;
        let q = &x.as_slice()[..self.nv];
        let gv = dynamics::gravity(&self.model, &mut self.data, q).map_err(|e| dyn_err(x, e))?;
        g.copy_from(gv);
        Ok(())
    }
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        self.split(x)?;
        crate::plant::check_vec("u", u, self.nv)?;
        crate::plant::check_vec("xdot", xdot, 2 * self.nv)?;
        let nv = self.nv;
        let (q, qd) = x.as_slice().split_at(nv);
        let tau = self.tau.as_mut_slice();
        for ((t, (&ui, &di)), &vi) in tau
            .iter_mut()
            .zip(u.as_slice().iter().zip(self.damping.as_slice()))
            .zip(qd)
        {
            *t = ui - di * vi;
        }
        let qdd =
            dynamics::aba(&self.model, &mut self.data, q, qd, tau).map_err(|e| dyn_err(x, e))?;
        let (xq, xv) = xdot.as_mut_slice().split_at_mut(nv);
        xq.copy_from_slice(qd);
        xv.copy_from_slice(&qdd.as_slice()[..nv]);
        Ok(())
    }
    fn input_bounds(&self) -> Option<(&DVector<f64>, &DVector<f64>)> {
        if self.bounded {
            Some((&self.lo, &self.hi))
        } else {
            None
        }
    }
    fn stiff_jacobian(
        &mut self,
        x: &DVector<f64>,
        _u: &DVector<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Result<bool, ControlError> {
        self.split(x)?;
        let nv = self.nv;
        let q = &x.as_slice()[..nv];
        jac.fill(0.0);
        for i in 0..nv {
            jac[(i, nv + i)] = 1.0;
        }
        if self.damping.iter().all(|d| *d == 0.0) {
            return Ok(true);
        }
        let minv = dynamics::mass_matrix_inverse(&self.model, &mut self.data, q)
            .map_err(|e| dyn_err(x, e))?;
        for j in 0..nv {
            let d = self.damping[j];
            for i in 0..nv {
                jac[(nv + i, nv + j)] = -minv[(i, j)] * d;
            }
        }
        Ok(true)
    }
    fn mechanical(
        &mut self,
        x: &DVector<f64>,
        m: &mut DMatrix<f64>,
        bias: &mut DVector<f64>,
    ) -> Result<bool, ControlError> {
        self.split(x)?;
        let nv = self.nv;
        let (q, qd) = x.as_slice().split_at(nv);
        let mm = dynamics::crba(&self.model, &mut self.data, q).map_err(|e| dyn_err(x, e))?;
        m.copy_from(mm);
        let h = dynamics::nonlinear_effects(&self.model, &mut self.data, q, qd)
            .map_err(|e| dyn_err(x, e))?;
        bias.copy_from(h);
        let damping = &self.damping;
        for i in 0..nv {
            bias[i] += damping[i] * qd[i];
        }
        Ok(true)
    }
}

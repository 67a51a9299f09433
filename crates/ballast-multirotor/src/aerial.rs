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

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ballast_control::{ControlError, Plant};
use ballast_dynamics::{self as dynamics, Data, DynamicsError, LoadOptions, Model};
use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3, Vector6};
use serde::Deserialize;

use crate::kinematics::{t_matrix, w_matrix, w_partials};
use crate::mixer::{AllocationReport, AllocationStrategy, AllocationWeights, Mixer};
use crate::{MultirotorError, Spin, MAX_TOML_LINES};

/// One `[[rotor]]` entry of a multibody vehicle file. Give `frame` (a URDF link or joint frame
/// welded to the base: position its origin, axis its z axis unless `axis` is given) or
/// `position` (base frame, m) with `axis`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// URDF frame of the rotor (welded to the base link).
    #[serde(default)]
    pub frame: Option<String>,
    /// Rotor centre in the base frame, m.
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// Thrust direction in the base frame (normalised here); default with `frame`: its z axis.
    #[serde(default)]
    pub axis: Option<[f64; 3]>,
    /// Spin seen along the thrust axis (`"cw"`: reaction torque +k_ψ ω² z).
    pub spin: Spin,
    /// Lift constant k, N s²/rad².
    pub lift_k: f64,
    /// Drag (reaction torque) constant k_ψ, N m s²/rad².
    pub drag_k: f64,
    /// Lowest rotor speed, rad/s (≥ 0).
    pub omega_min: f64,
    /// Highest rotor speed, rad/s (> omega_min).
    pub omega_max: f64,
}

/// A multibody vehicle file: `urdf = "…"` (airframe + arm, loaded on a floating base; relative to
/// the file) and `[[rotor]]` entries. Unknown keys are errors.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultibodyVehicleFile {
    /// Free text name.
    #[serde(default)]
    pub name: String,
    /// URDF path (relative to the vehicle file).
    pub urdf: String,
    /// Gravity constant g > 0, m/s² along −Z (default 9.81).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// The rotors.
    pub rotor: Vec<RotorSpec>,
}

fn default_gravity() -> f64 {
    9.81
}

/// Largest number of rotors accepted in a vehicle file.
pub const MAX_ROTORS: usize = 64;

/// True if the TOML text is a multibody vehicle (has a top-level `urdf` key), false for the
/// parametric format of [`crate::VehicleParams`] (or text that is not TOML).
pub fn is_multibody_vehicle(text: &str) -> bool {
    let text = text.trim_end();
    if text.matches('\n').count() + 1 > MAX_TOML_LINES {
        return false;
    }
    text.parse::<toml::Table>()
        .map(|t| t.contains_key("urdf"))
        .unwrap_or(false)
}

impl MultibodyVehicleFile {
    /// Parse and check the keys (ranges of the rotors are checked by [`resolve_rotors`]).
    pub fn from_toml_str(s: &str, path: &str) -> Result<Self, MultirotorError> {
        let s = s.trim_end();
        let lines = s.matches('\n').count() + 1;
        if lines > MAX_TOML_LINES {
            return Err(MultirotorError::Toml {
                path: path.to_string(),
                message: format!("{lines} lines; a TOML file may have at most {MAX_TOML_LINES}"),
            });
        }
        let f: MultibodyVehicleFile = toml::from_str(s).map_err(|e| MultirotorError::Toml {
            path: path.to_string(),
            message: e.message().replace('\n', " "),
        })?;
        if f.rotor.is_empty() || f.rotor.len() > MAX_ROTORS {
            return Err(MultirotorError::InvalidRotor {
                index: 0,
                key: "rotor",
                reason: format!(
                    "{} [[rotor]] entries; give 1 to {MAX_ROTORS}",
                    f.rotor.len()
                ),
            });
        }
        if !(f.gravity.is_finite() && f.gravity > 0.0) {
            return Err(MultirotorError::InvalidParam {
                key: "gravity",
                value: format!("{}", f.gravity),
                reason: "must be > 0 m/s^2",
            });
        }
        Ok(f)
    }

    /// Read a file (see [`MultibodyVehicleFile::from_toml_str`]).
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self, MultirotorError> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|e| MultirotorError::Io {
            path: p.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &p.display().to_string())
    }

    /// The URDF path resolved against the directory of the vehicle file `file`.
    pub fn urdf_path(&self, file: &Path) -> PathBuf {
        file.parent().unwrap_or(Path::new(".")).join(&self.urdf)
    }
}

/// A resolved rotor: position and unit thrust axis in the base frame, constants, band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotor {
    /// Centre in the base frame, m.
    pub position: Vector3<f64>,
    /// Unit thrust axis in the base frame.
    pub axis: Vector3<f64>,
    /// +1 for `cw` (reaction torque +k_ψ ω² z), −1 for `ccw`.
    pub spin_sign: f64,
    /// Lift constant, N s²/rad².
    pub lift_k: f64,
    /// Drag constant, N m s²/rad².
    pub drag_k: f64,
    /// Speed band, rad/s.
    pub omega_min: f64,
    /// Speed band, rad/s.
    pub omega_max: f64,
}

impl Rotor {
    /// Base wrench [force; moment about the base origin] per unit ω², base frame.
    pub fn wrench_per_omega_sq(&self) -> Vector6<f64> {
        let f = self.axis * self.lift_k;
        let n = self.position.cross(&f) + self.axis * (self.spin_sign * self.drag_k);
        Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
    }
}

fn rotor_err(index: usize, key: &'static str, reason: impl Into<String>) -> MultirotorError {
    MultirotorError::InvalidRotor {
        index,
        key,
        reason: reason.into(),
    }
}

/// Resolve the rotor entries against a floating-base model (frames must be welded to the base:
/// their placement relative to the base may not depend on the joints). `index` in errors is
/// 1-based.
pub fn resolve_rotors(model: &Model, specs: &[RotorSpec]) -> Result<Vec<Rotor>, MultirotorError> {
    if !model.is_floating() {
        return Err(rotor_err(
            0,
            "urdf",
            "the model must be loaded with a floating base",
        ));
    }
    let mut d = Data::new(model);
    let q0 = model.neutral_configuration();
    let mut q1 = q0.clone();
    for i in 7..q1.len() {
        q1[i] = 0.3 + 0.1 * i as f64;
    }
    let mut out = Vec::with_capacity(specs.len());
    for (k, s) in specs.iter().enumerate() {
        let i = k + 1;
        let (mut pos, mut axis) = (None, None);
        if let Some(f) = &s.frame {
            let id = model
                .frame_id(f)
                .ok_or_else(|| rotor_err(i, "frame", format!("no frame `{f}` in the URDF")))?;
            let p0 = dynamics::frame_placement(model, &mut d, q0.as_slice(), id)
                .map_err(|e| rotor_err(i, "frame", e.to_string()))?;
            let (r0, t0) = (p0.rotation, p0.translation);
            let p1 = dynamics::frame_placement(model, &mut d, q1.as_slice(), id)
                .map_err(|e| rotor_err(i, "frame", e.to_string()))?;
            let (r1, t1) = (p1.rotation, p1.translation);
            if (t1 - t0).norm() > 1e-12 || (r1 - r0).norm() > 1e-12 {
                return Err(rotor_err(
                    i,
                    "frame",
                    format!("frame `{f}` moves with the arm's joints; a rotor must be welded to the base"),
                ));
            }
            pos = Some(t0);
            axis = Some(r0.column(2).into_owned());
        }
        if let Some(p) = s.position {
            if s.frame.is_some() {
                return Err(rotor_err(
                    i,
                    "position",
                    "give `frame` or `position`, not both",
                ));
            }
            pos = Some(Vector3::from(p));
        }
        if let Some(a) = s.axis {
            axis = Some(Vector3::from(a));
        }
        let pos =
            pos.ok_or_else(|| rotor_err(i, "position", "missing: give `frame` or `position`"))?;
        let axis = axis.ok_or_else(|| rotor_err(i, "axis", "missing (needed with `position`)"))?;
        if pos.iter().any(|v| !v.is_finite()) {
            return Err(rotor_err(i, "position", "must be finite"));
        }
        let an = axis.norm();
        if !(an.is_finite() && an > 1e-9) {
            return Err(rotor_err(i, "axis", "must be a finite non-zero vector"));
        }
        for (key, v, ok) in [
            ("lift_k", s.lift_k, s.lift_k > 0.0),
            ("drag_k", s.drag_k, s.drag_k >= 0.0),
            ("omega_min", s.omega_min, s.omega_min >= 0.0),
            ("omega_max", s.omega_max, s.omega_max > s.omega_min),
        ] {
            if !(v.is_finite() && ok) {
                return Err(rotor_err(
                    i,
                    key,
                    format!(
                        "{v}: need lift_k > 0, drag_k >= 0, 0 <= omega_min < omega_max (finite)"
                    ),
                ));
            }
        }
        out.push(Rotor {
            position: pos,
            axis: axis / an,
            spin_sign: if s.spin == Spin::Cw { 1.0 } else { -1.0 },
            lift_k: s.lift_k,
            drag_k: s.drag_k,
            omega_min: s.omega_min,
            omega_max: s.omega_max,
        });
    }
    Ok(out)
}

/// The allocation matrix M_X (6 × n) of a rotor list: column i = [`Rotor::wrench_per_omega_sq`].
pub fn rotor_allocation_matrix(rotors: &[Rotor]) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(6, rotors.len());
    for (i, r) in rotors.iter().enumerate() {
        m.set_column(i, &r.wrench_per_omega_sq());
    }
    m
}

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

    /// Load a multibody vehicle file: its URDF on a floating base with gravity (0, 0, −g), then
    /// the rotors. Loader warnings are returned alongside.
    pub fn from_file(
        path: impl AsRef<Path>,
        strategy: AllocationStrategy,
    ) -> Result<(Self, MultibodyVehicleFile, Vec<String>), MultirotorError> {
        let path = path.as_ref();
        let file = MultibodyVehicleFile::from_toml_file(path)?;
        let urdf = file.urdf_path(path);
        let opts = LoadOptions {
            floating_base: true,
            gravity: Vector3::new(0.0, 0.0, -file.gravity),
            ..Default::default()
        };
        let loaded = Model::from_urdf_file(&urdf, &opts).map_err(|e| MultirotorError::Urdf {
            path: urdf.display().to_string(),
            message: e.to_string(),
        })?;
        let warnings = loaded.warnings.iter().map(|w| w.to_string()).collect();
        let model = Arc::new(loaded.model);
        let rotors = resolve_rotors(&model, &file.rotor)?;
        let plant = Self::new(model, rotors, strategy, file.gravity)?;
        Ok((plant, file, warnings))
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

    /// The floating-base configuration of x: [p; quaternion (x, y, z, w) of R_ZYX(η); θ], length
    /// nv + 1 (for `ballast-dynamics` and Pinocchio).
    pub fn configuration(&mut self, x: &DVector<f64>) -> Result<&DVector<f64>, ControlError> {
        self.check_x(x)?;
        self.kinematics(x)?;
        Ok(&self.q)
    }

    /// q, v, R, W, T, Ẇ, ω, S and Ṡ at x.
    fn kinematics(&mut self, x: &DVector<f64>) -> Result<(), ControlError> {
        let nv = self.nv;
        let (phi, theta, psi) = (x[3], x[4], x[5]);
        let quat = UnitQuaternion::from_euler_angles(phi, theta, psi);
        self.r = quat.to_rotation_matrix().into_inner();
        self.w = w_matrix(phi, theta);
        self.t = t_matrix(phi, theta).map_err(|_| gimbal(x))?;
        let [dp, dt] = w_partials(phi, theta);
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

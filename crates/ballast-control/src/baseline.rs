//! Classical baselines the paper cites: PD plus gravity and computed torque.

use nalgebra::{DMatrix, DVector};

use crate::core::{CommonOptions, Core, Diagnostics};
use crate::error::{invalid, ControlError};
use crate::plant::{check_vec, Plant};
use crate::Controller;

/// Configuration of [`PdGravity`] and [`ComputedTorque`] (diagonal gains per coordinate).
#[derive(Clone, Debug)]
pub struct PdConfig {
    /// Proportional gains Kp (length N = dof), N m/rad (PD) or 1/s² (computed torque).
    pub kp: DVector<f64>,
    /// Derivative gains Kd (length N), N m s/rad (PD) or 1/s (computed torque).
    pub kd: DVector<f64>,
    /// Target state [q_des; q̇_des].
    pub x_des: DVector<f64>,
    /// Add g(q) (PD: the "plus gravity"; computed torque: include g in the bias). Default true.
    pub gravity_compensation: bool,
    /// Saturation and diagnostics (the failure policy is unused: nothing is solved).
    pub common: CommonOptions,
}

impl PdConfig {
    /// Gains and target with gravity compensation on.
    pub fn new(kp: DVector<f64>, kd: DVector<f64>, x_des: DVector<f64>) -> Self {
        PdConfig {
            kp,
            kd,
            x_des,
            gravity_compensation: true,
            common: CommonOptions::default(),
        }
    }
}

fn check_pd(cfg: &PdConfig, plant: &dyn Plant) -> Result<usize, ControlError> {
    let nq = plant.dof();
    if plant.state_dim() != 2 * nq || plant.input_dim() != nq {
        return Err(invalid(
            "plant",
            format!(
                "PD / computed torque need state [q; qd] (n = 2N) and m = N inputs, got n = {}, m = {}, N = {nq}",
                plant.state_dim(),
                plant.input_dim()
            ),
        ));
    }
    check_vec("kp", &cfg.kp, nq)?;
    check_vec("kd", &cfg.kd, nq)?;
    if cfg
        .kp
        .iter()
        .chain(cfg.kd.iter())
        .any(|v| !(*v >= 0.0) || !v.is_finite())
    {
        return Err(invalid("kp/kd", "gains must be finite and >= 0"));
    }
    Ok(nq)
}

/// PD plus gravity: u = −Kp (q − q_des) − Kd (q̇ − q̇_des) + g(q).
///
/// Diagnostics: `feedback` = [Kp Kd]; V and the Riccati residual are NaN; the controllability
/// rank and fastest pole refer to A(x) − B(x)[Kp Kd] with the SDC at the current state (the test
/// never fails the step).
#[derive(Clone, Debug)]
pub struct PdGravity {
    core: Core,
}

impl PdGravity {
    /// Build the controller.
    pub fn new(cfg: PdConfig, plant: &mut dyn Plant) -> Result<Self, ControlError> {
        let nq = check_pd(&cfg, plant)?;
        let mut core = Core::new(plant, &cfg.x_des, cfg.gravity_compensation, &cfg.common)?;
        for i in 0..nq {
            core.diag.feedback[(i, i)] = cfg.kp[i];
            core.diag.feedback[(i, nq + i)] = cfg.kd[i];
        }
        core.l_valid = true;
        Ok(PdGravity { core })
    }
}

impl Controller for PdGravity {
    fn control(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<&Diagnostics, ControlError> {
        let c = &mut self.core;
        c.begin(t, x, u)?;
        if c.opts.compute_poles || c.opts.check_controllability {
            if let Err(e) = c.sdc(t, x, plant) {
                if !matches!(e, ControlError::Uncontrollable { .. }) {
                    return Err(e);
                }
            }
        }
        c.apply_law(t, x, plant, u, false, true)
    }
    fn name(&self) -> &str {
        self.core.label("pd", "pd+g")
    }
    fn reset(&mut self) {}
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

/// Computed torque (feedback linearization):
/// u = M(q) (−Kp (q − q_des) − Kd (q̇ − q̇_des)) + h(q, q̇),  h = C q̇ + D q̇ + g
/// (without gravity compensation g is left out of h). Needs [`Plant::mechanical`].
///
/// Diagnostics: `feedback` = M(q)[Kp Kd]; the fastest pole is that of the exact linear error
/// dynamics ë = −Kp e − Kd ė (computed once); V and the Riccati residual are NaN.
#[derive(Clone, Debug)]
pub struct ComputedTorque {
    core: Core,
    kp: DVector<f64>,
    kd: DVector<f64>,
    mass: DMatrix<f64>,
    bias: DVector<f64>,
    v: DVector<f64>,
    nq: usize,
    pole: f64,
}

impl ComputedTorque {
    /// Build the controller.
    pub fn new(cfg: PdConfig, plant: &mut dyn Plant) -> Result<Self, ControlError> {
        let nq = check_pd(&cfg, plant)?;
        let mut core = Core::new(plant, &cfg.x_des, cfg.gravity_compensation, &cfg.common)?;
        // Fastest pole of s² + kd s + kp = 0 per joint.
        let mut pole: f64 = 0.0;
        for i in 0..nq {
            let (kp, kd) = (cfg.kp[i], cfg.kd[i]);
            let disc = kd * kd - 4.0 * kp;
            let re = if disc >= 0.0 {
                0.5 * (kd + disc.sqrt())
            } else {
                0.5 * kd
            };
            pole = pole.max(re);
        }
        core.l_valid = true;
        let m = core.m;
        // Refuse a plant without M(q) and h(q, q̇) now rather than at the first step.
        let mut mass = DMatrix::zeros(nq, nq);
        let mut bias = DVector::zeros(nq);
        if !plant.mechanical(&cfg.x_des, &mut mass, &mut bias)? {
            return Err(invalid(
                "plant",
                "computed torque needs M(q) and the bias h(q, qd) (a mechanical plant such as \
                 ArmPlant); this plant does not provide them (use pd-gravity or a Riccati law)",
            ));
        }
        Ok(ComputedTorque {
            core,
            kp: cfg.kp,
            kd: cfg.kd,
            mass,
            bias,
            v: DVector::zeros(m),
            nq,
            pole,
        })
    }
}

impl Controller for ComputedTorque {
    fn control(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        plant: &mut dyn Plant,
        u: &mut DVector<f64>,
    ) -> Result<&Diagnostics, ControlError> {
        let c = &mut self.core;
        c.begin(t, x, u)?;
        let nq = self.nq;
        if !plant
            .mechanical(x, &mut self.mass, &mut self.bias)
            .map_err(|e| e.at_time(t))?
        {
            return Err(ControlError::NotMechanical {
                controller: "ComputedTorque",
            });
        }
        for i in 0..nq {
            self.v[i] = -self.kp[i] * c.e[i] - self.kd[i] * c.e[nq + i];
        }
        u.gemv(1.0, &self.mass, &self.v, 0.0);
        *u += &self.bias;
        if !c.gravity_compensation {
            plant.gravity(x, &mut c.g).map_err(|e| e.at_time(t))?;
            *u -= &c.g;
        }
        for i in 0..nq {
            for j in 0..nq {
                c.diag.feedback[(i, j)] = self.mass[(i, j)] * self.kp[j];
                c.diag.feedback[(i, nq + j)] = self.mass[(i, j)] * self.kd[j];
            }
        }
        if c.opts.check_controllability {
            if let Err(e) = c.sdc(t, x, plant) {
                if !matches!(e, ControlError::Uncontrollable { .. }) {
                    return Err(e);
                }
            }
        }
        c.saturate(t, x, u)?;
        c.diag.fastest_closed_loop_pole = if c.opts.compute_poles {
            self.pole
        } else {
            f64::NAN
        };
        Ok(&c.diag)
    }
    fn name(&self) -> &str {
        self.core.label("computed-torque-no-g", "computed-torque")
    }
    fn reset(&mut self) {}
    fn diagnostics(&self) -> &Diagnostics {
        &self.core.diag
    }
}

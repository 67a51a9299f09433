//! Classical baselines the paper cites: PD plus gravity and computed torque.

use nalgebra::{DMatrix, DVector};

use crate::error::{invalid, ControlError};
use crate::law::{CommonOptions, Core, Diagnostics};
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

/// Closed-loop bandwidth ω of the model-derived PD gains ([`PdConfig::model_gains`]), rad/s.
pub const PD_BANDWIDTH: f64 = 10.0;

/// Damping ratio ζ of the model-derived PD gains (critically damped).
pub const PD_DAMPING_RATIO: f64 = 1.0;

/// A pair (kp, kd) of diagonal PD gains, one entry per coordinate.
pub type PdGains = (DVector<f64>, DVector<f64>);

impl PdConfig {
    /// PD gains scaled to the model. With m_i = M_ii(q_des) (the joint's own inertia at the
    /// target) and d_i its viscous damping (read from the bias h(q, q̇) = C q̇ + D q̇ + g as
    /// (h(q_des, e_i) − h(q_des, −e_i))_i / 2, where the Coriolis part, quadratic in q̇, cancels):
    /// kd_i = max(2ζω m_i − d_i, 0), and kp_i = m_i ω² or, when the joint's own damping already
    /// exceeds 2ζω m_i, kp_i = max(m_i ω², ω d_i − m_i ω²). Each joint taken alone,
    /// m_i s² + (kd_i + d_i) s + kp_i, then has natural frequency ω and damping ratio ζ, or, if
    /// overdamped by its URDF damping, its slow root at −ω ((s + ω)(m_i s + d_i − m_i ω)) — never
    /// the crawl at −kp/d_i that gains blind to d_i give. Fixed gains suit one size only:
    /// kp = 50, kd = 10 put a 1e-3 kg m² wrist's pole near 1e4 rad/s, beyond a 1 ms hold. Left
    /// out: the off-diagonal M (the coupled poles are those of λ s² + 2ζω s + ω² for the
    /// eigenvalues λ ∈ (0, N) of diag(M)^{-1/2} M diag(M)^{-1/2}: within 1/√λ_min of ω). Units:
    /// N m/rad, N m s/rad (revolute), N/m, N s/m (prismatic). `Ok(None)` when the plant does
    /// not provide M(q) ([`Plant::mechanical`]). Allocates (setup only).
    pub fn model_gains(
        plant: &mut dyn Plant,
        x_des: &DVector<f64>,
        omega: f64,
        zeta: f64,
    ) -> Result<Option<PdGains>, ControlError> {
        if !(omega > 0.0 && omega.is_finite() && zeta >= 0.0 && zeta.is_finite()) {
            return Err(invalid(
                "kp/kd",
                format!("bandwidth {omega} must be finite and > 0, damping ratio {zeta} >= 0"),
            ));
        }
        let nq = plant.dof();
        check_vec("x_des", x_des, plant.state_dim())?;
        let mut mass = DMatrix::zeros(nq, nq);
        let (mut hp, mut hm) = (DVector::zeros(nq), DVector::zeros(nq));
        if !plant.mechanical(x_des, &mut mass, &mut hp)? {
            return Ok(None);
        }
        let mut x = x_des.clone();
        let (mut kp, mut kd) = (DVector::zeros(nq), DVector::zeros(nq));
        for i in 0..nq {
            let m = mass[(i, i)];
            if !(m > 0.0) || !m.is_finite() {
                return Err(invalid(
                    "plant",
                    format!("M(q_des)[{i}][{i}] = {m}: not finite and > 0"),
                ));
            }
            x.rows_mut(nq, nq).fill(0.0);
            x[nq + i] = 1.0;
            plant.mechanical(&x, &mut mass, &mut hp)?;
            x[nq + i] = -1.0;
            plant.mechanical(&x, &mut mass, &mut hm)?;
            let d = (0.5 * (hp[i] - hm[i])).max(0.0);
            let c = 2.0 * zeta * omega * m;
            kd[i] = (c - d).max(0.0);
            kp[i] = if d <= c {
                m * omega * omega
            } else {
                (m * omega * omega).max(omega * d - m * omega * omega)
            };
        }
        Ok(Some((kp, kd)))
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
/// Gains: explicit, or scaled to the model by [`PdConfig::model_gains`] (the scenario default:
/// bandwidth [`PD_BANDWIDTH`], damping ratio [`PD_DAMPING_RATIO`]).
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
            if let Err(e) = c.sdc(Some(t), x, plant) {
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
            .map_err(|e| e.with_time(t))?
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
            plant.gravity(x, &mut c.g).map_err(|e| e.with_time(t))?;
            *u -= &c.g;
        }
        for i in 0..nq {
            for j in 0..nq {
                c.diag.feedback[(i, j)] = self.mass[(i, j)] * self.kp[j];
                c.diag.feedback[(i, nq + j)] = self.mass[(i, j)] * self.kd[j];
            }
        }
        if c.opts.check_controllability {
            if let Err(e) = c.sdc(Some(t), x, plant) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{LinearPlant, Pendulum};

    #[test]
    fn model_gains_give_the_stated_bandwidth_and_damping() {
        // Pendulum m l² = 0.2 · 0.05² = 5e-4 kg m²: kp = I ω², kd = 2 ζ ω I, and the joint's
        // characteristic polynomial I s² + kd s + kp has the double root −ω for ζ = 1.
        let mut p = Pendulum {
            mass: 0.2,
            length: 0.05,
            damping: 0.0,
            g0: 9.81,
        };
        let x_des = DVector::from_vec(vec![0.3, 0.0]);
        let (kp, kd) = PdConfig::model_gains(&mut p, &x_des, 10.0, 1.0)
            .unwrap()
            .unwrap();
        let i = 0.2 * 0.05 * 0.05;
        assert!((kp[0] - i * 100.0).abs() < 1e-15, "{kp}");
        assert!((kd[0] - i * 20.0).abs() < 1e-15, "{kd}");
        // discriminant kd² − 4 I kp = 0: critically damped
        assert!((kd[0] * kd[0] - 4.0 * i * kp[0]).abs() < 1e-18);
        let (kp2, _) = PdConfig::model_gains(&mut p, &x_des, 20.0, 0.7)
            .unwrap()
            .unwrap();
        assert!((kp2[0] / kp[0] - 4.0).abs() < 1e-12);
        // Damped below 2ζωI: kd takes the rest, the joint is still critically damped at ω.
        p.damping = 0.004;
        let (kp3, kd3) = PdConfig::model_gains(&mut p, &x_des, 10.0, 1.0)
            .unwrap()
            .unwrap();
        assert!((kp3[0] - kp[0]).abs() < 1e-15 && (kd3[0] - (i * 20.0 - 0.004)).abs() < 1e-15);
        // Overdamped by its own damping d = 0.1 ≫ 2ωI = 0.01: kd = 0, and the slow root of
        // I s² + d s + kp is −ω: I ω² − d ω + kp = 0.
        p.damping = 0.1;
        let (kp4, kd4) = PdConfig::model_gains(&mut p, &x_des, 10.0, 1.0)
            .unwrap()
            .unwrap();
        assert_eq!(kd4[0], 0.0);
        assert!((i * 100.0 - 0.1 * 10.0 + kp4[0]).abs() < 1e-14, "{kp4}");
        // Refused: a bad bandwidth or ratio; no gains for a plant without M(q).
        assert!(PdConfig::model_gains(&mut p, &x_des, 0.0, 1.0).is_err());
        assert!(PdConfig::model_gains(&mut p, &x_des, 10.0, f64::NAN).is_err());
        let mut lin = LinearPlant::double_integrator_chain(1);
        assert!(PdConfig::model_gains(&mut lin, &x_des, 10.0, 1.0)
            .unwrap()
            .is_none());
    }
}

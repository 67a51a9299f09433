//! The truth arm's actuator: τ_true = k ∘ sat(u(t − delay)) + τ_c(q̇) − D_add q̇ with
//! τ_c = −c tanh(q̇/ε), flying the truth arm's dynamics M_t q̈ + C_t q̇ + D_urdf q̇ + g_t(q) = τ_true.

use crate::actuator::Actuator;
use crate::SimError;
use ballast_control::arm::ArmPlant;
use ballast_control::Plant;
use ballast_dynamics::Model;
use nalgebra::DVector;

/// Width of the smooth Coulomb sign, rad/s (or m/s).
pub const COULOMB_EPS: f64 = 0.01;
/// Between the controller and the truth arm: the nominal saturation, then input gain, delay and
/// added friction, then the truth arm's dynamics. Allocation-free after construction (the delay
/// line is a preallocated ring).
pub struct ArmTruthActuator {
    inner: Box<dyn Actuator + Send>,
    truth: ArmPlant,
    gain: DVector<f64>,
    viscous: DVector<f64>,
    coulomb: DVector<f64>,
    delay: f64,
    ring_t: Vec<f64>,
    ring_u: Vec<DVector<f64>>,
    head: usize,
    len: usize,
    tau: DVector<f64>,
    tau_eff: DVector<f64>,
}

impl ArmTruthActuator {
    /// Wraps `inner` (the nominal saturation) around the truth arm. `max_latches` bounds the
    /// commands that can be pending within one delay (the ring's size).
    pub fn new(
        inner: Box<dyn Actuator + Send>,
        truth: ArmPlant,
        gain: DVector<f64>,
        viscous: DVector<f64>,
        coulomb: DVector<f64>,
        delay: f64,
        max_latches: usize,
    ) -> Self {
        let n = truth.nv();
        let cap = if delay > 0.0 { max_latches.max(2) } else { 0 };
        ArmTruthActuator {
            inner,
            truth,
            gain,
            viscous,
            coulomb,
            delay,
            ring_t: vec![f64::NEG_INFINITY; cap],
            ring_u: vec![DVector::zeros(n); cap],
            head: 0,
            len: 0,
            tau: DVector::zeros(n),
            tau_eff: DVector::zeros(n),
        }
    }

    /// The truth arm's model.
    pub fn model(&self) -> &std::sync::Arc<Model> {
        self.truth.model()
    }
}

impl Actuator for ArmTruthActuator {
    fn latch(&mut self, t: f64, x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError> {
        let sat = self.inner.latch(t, x, u)?;
        let applied = self.inner.applied();
        if self.delay > 0.0 {
            let cap = self.ring_t.len();
            // Push (t, applied); when full the oldest pending command is dropped.
            let slot = (self.head + self.len) % cap;
            self.ring_t[slot] = t;
            self.ring_u[slot].copy_from(applied);
            if self.len < cap {
                self.len += 1;
            } else {
                self.head = (self.head + 1) % cap;
            }
            // The command in force: the newest with t_j <= t - delay (+ rounding).
            let due = t - self.delay + 1e-9 * self.delay.max(1e-3);
            while self.len >= 2 && self.ring_t[(self.head + 1) % cap] <= due {
                self.head = (self.head + 1) % cap;
                self.len -= 1;
            }
            if self.ring_t[self.head] <= due {
                self.tau.copy_from(&self.ring_u[self.head]);
            } else {
                self.tau.fill(0.0);
            }
        } else {
            self.tau.copy_from(applied);
        }
        self.tau.component_mul_assign(&self.gain);
        Ok(sat)
    }

    fn dynamics(
        &mut self,
        t: f64,
        _plant: &mut dyn Plant,
        x: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        let n = self.tau.len();
        // τ_eff = k ∘ u(t − delay) − D_add q̇ − c tanh(q̇/ε).
        for i in 0..n {
            let qd = x[n + i];
            self.tau_eff[i] =
                self.tau[i] - self.viscous[i] * qd - self.coulomb[i] * (qd / COULOMB_EPS).tanh();
        }
        self.truth
            .dynamics(x, &self.tau_eff, xdot)
            .map_err(|e| SimError::Control {
                time: t,
                source: Box::new(e),
            })
    }

    fn applied(&self) -> &DVector<f64> {
        self.inner.applied()
    }

    fn holds_commands(&self) -> bool {
        self.inner.holds_commands()
    }

    fn extra_names(&self) -> Vec<String> {
        self.inner.extra_names()
    }

    fn extras(&self, out: &mut [f64]) {
        self.inner.extras(out)
    }
}

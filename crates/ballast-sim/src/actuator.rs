//! Actuators of a multirotor run: between the controller's u = [F_B; τ_η] and the integrated
//! truth. [`RotorActuator`] allocates u once per control update (mixer with saturation, eq. 43),
//! holds the rotor speeds ω (zero-order hold) and flies the rigid body under M_X ω² (or, with
//! `plant.dynamics = "hover"`, the hover/SDC model of eq. 38 under the held u).
//!
//! Record columns of a rotor actuator: `rotor1_rpm` … `rotorN_rpm` (rpm, 1-based), then
//! `negative_omega_sq` (rotors whose latest unconstrained allocation asked for ω² < 0).

use crate::sim::Actuator;
use crate::SimError;
use ballast_control::Plant;
use ballast_multirotor::model::State;
use ballast_multirotor::{rad_s_to_rpm, ActuatedVehicle};
use nalgebra::{DVector, Vector3, Vector6};

/// Rotor-speed actuator of a multirotor: at each control update the controller's u = [F_B; τ_η]
/// is allocated once (mixer with saturation) and the rotor speeds are held until the next update
/// (zero-order hold on ω); between updates the full rigid-body model flies under M_X ω².
/// With [`RotorActuator::hover_truth`] the hover/SDC model (eq. 38) flies the held command u
/// instead, and the rotor speeds are only computed and reported (the paper's simulation).
pub struct RotorActuator {
    vehicle: ActuatedVehicle,
    /// `[truth]`: the vehicle the integrator flies and the per-rotor efficiency (the mixer
    /// allocates with `vehicle`).
    truth: Option<(ActuatedVehicle, Vec<f64>)>,
    omega_sq_eff: Vec<f64>,
    hover_truth: bool,
    u_held: Vector6<f64>,
    omega_sq: Vec<f64>,
    rpm: Vec<f64>,
    applied: DVector<f64>,
    xs: State,
    xd: State,
    neg: usize,
    /// First time a negative unconstrained ω² was asked for, s.
    pub first_negative_time: Option<f64>,
    /// Rotors (1-based) with negative ω² at that first time.
    pub first_negative_rotors: Vec<usize>,
    /// Control updates with at least one negative ω².
    pub negative_steps: usize,
    /// Smallest / largest commanded rotor speed after saturation over all updates, rpm.
    pub rpm_range: (f64, f64),
}

impl RotorActuator {
    /// Wrap a vehicle.
    pub fn new(vehicle: ActuatedVehicle) -> Self {
        let n = vehicle.mixer().rotor_count();
        RotorActuator {
            vehicle,
            truth: None,
            omega_sq_eff: vec![0.0; n],
            hover_truth: false,
            u_held: Vector6::zeros(),
            omega_sq: vec![0.0; n],
            rpm: vec![0.0; n],
            applied: DVector::zeros(6),
            xs: State::zeros(),
            xd: State::zeros(),
            neg: 0,
            first_negative_time: None,
            first_negative_rotors: Vec::new(),
            negative_steps: 0,
            rpm_range: (f64::INFINITY, f64::NEG_INFINITY),
        }
    }

    /// Fly the hover model under the held command u instead of the rigid body under the rotor
    /// speeds (`plant.dynamics = "hover"`): applied input = commanded, rotors reported only.
    pub fn hover_truth(mut self) -> Self {
        self.hover_truth = true;
        self
    }

    /// Fly `truth` (its mass, inertia, rotor constants) with the rotor wrench columns scaled by
    /// `efficiency` (one per rotor), while allocating with the nominal vehicle.
    pub fn with_truth(mut self, truth: (ActuatedVehicle, Vec<f64>)) -> Self {
        self.truth = Some(truth);
        self
    }

    /// Rotor speeds of the latched command, rpm.
    pub fn rpm(&self) -> &[f64] {
        &self.rpm
    }
}

/// The per-rotor record columns of a rotor actuator: `rotor1_rpm` … `rotorN_rpm` (1-based, as
/// the paper numbers rotors), then `negative_omega_sq`.
pub(crate) fn rotor_extra_names(rotors: usize) -> Vec<String> {
    let mut v: Vec<String> = (1..=rotors).map(|i| format!("rotor{i}_rpm")).collect();
    v.push("negative_omega_sq".into());
    v
}

/// Writes the values of [`rotor_extra_names`]' columns: the applied rotor speeds (rpm) and the
/// number of rotors whose latest allocation asked for ω² < 0.
pub(crate) fn write_rotor_extras(rpm: &[f64], negative_omega_sq: usize, out: &mut [f64]) {
    out[..rpm.len()].copy_from_slice(rpm);
    out[rpm.len()] = negative_omega_sq as f64;
}

fn mr_err(e: ballast_multirotor::MultirotorError) -> SimError {
    SimError::Multirotor(e.to_string())
}

impl Actuator for RotorActuator {
    fn latch(&mut self, t: f64, x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError> {
        self.xs.copy_from_slice(x.as_slice());
        let u6 = Vector6::from_column_slice(u.as_slice());
        self.u_held = u6;
        let rep = self.vehicle.allocate(&self.xs, &u6).map_err(mr_err)?;
        for i in 0..self.omega_sq.len() {
            self.omega_sq[i] = rep.omega_sq[i];
            self.rpm[i] = rad_s_to_rpm(rep.omega[i]);
            self.rpm_range.0 = self.rpm_range.0.min(self.rpm[i]);
            self.rpm_range.1 = self.rpm_range.1.max(self.rpm[i]);
        }
        self.neg = rep.negative_count;
        if rep.negative_count > 0 {
            self.negative_steps += 1;
            if self.first_negative_time.is_none() {
                self.first_negative_time = Some(t);
                self.first_negative_rotors = rep.negative_rotors().map(|i| i + 1).collect();
            }
        }
        // Applied input in controller coordinates: F_B as achieved, τ_η = Wᵀ τ_B.
        let a = rep.achieved;
        let w = ballast_multirotor::kinematics::w_matrix(x[3], x[4]);
        let tau = w.transpose() * Vector3::new(a[3], a[4], a[5]);
        let sat = rep.saturated_count;
        if self.hover_truth {
            self.applied.copy_from(u);
        } else {
            self.applied
                .copy_from_slice(&[a[0], a[1], a[2], tau.x, tau.y, tau.z]);
        }
        Ok(sat)
    }

    fn dynamics(
        &mut self,
        _plant: &mut dyn Plant,
        x: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        self.xs.copy_from_slice(x.as_slice());
        let r = match (&self.truth, self.hover_truth) {
            (None, true) => {
                self.vehicle
                    .hover_model()
                    .derivative(&self.xs, &self.u_held, &mut self.xd)
            }
            (None, false) => {
                self.vehicle
                    .dynamics_with_rotor_speeds(&self.xs, &self.omega_sq, &mut self.xd)
            }
            (Some((t, _)), true) => {
                t.hover_model()
                    .derivative(&self.xs, &self.u_held, &mut self.xd)
            }
            (Some((t, eff)), false) => {
                for (i, e) in eff.iter().enumerate() {
                    self.omega_sq_eff[i] = self.omega_sq[i] * e;
                }
                t.dynamics_with_rotor_speeds(&self.xs, &self.omega_sq_eff, &mut self.xd)
            }
        };
        r.map_err(mr_err)?;
        xdot.copy_from_slice(self.xd.as_slice());
        Ok(())
    }

    fn applied(&self) -> &DVector<f64> {
        &self.applied
    }

    fn holds_commands(&self) -> bool {
        true
    }

    fn extra_names(&self) -> Vec<String> {
        rotor_extra_names(self.rpm.len())
    }

    fn extras(&self, out: &mut [f64]) {
        write_rotor_extras(&self.rpm, self.neg, out);
    }

    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }
}

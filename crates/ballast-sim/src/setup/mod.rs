//! From a [`Scenario`] to runnable pieces: plant, controller, actuator, initial and target state,
//! settings — and from a finished run to its [`RunSummary`].
//!
//! Composition only: the arm plant is `ballast_control::arm::ArmPlant`, the vehicle's SDC is
//! `ballast_multirotor::HoverModel`, rotor allocation is `ballast_multirotor::ActuatedVehicle`,
//! controllers are `ballast_control`'s; this module maps scenario keys onto their configs.
//!
//! Files: `pieces` (the [`Setup`] and [`PlantInfo`]), `arm` and `vehicle` (one plant kind
//! each; `aerial` (multibody vehicles), `vehicle_file` (vehicle TOML → typed models), `controller` (the `[controller]` table →
//! a controller, and the sampled-loop spectral radius). The summary is `crate::report`'s.

mod aerial;
mod arm;
pub(crate) mod controller;
pub(crate) mod pieces;
mod vehicle;
pub mod vehicle_file;

use crate::report::summarize;
use crate::reuse::Reuse;
use crate::scenario::{PlantSpec, Scenario};
use crate::sim::SimOutcome;
use crate::SimError;

pub use crate::actuator::RotorActuator;
pub use crate::report::{tip_position, RotorSummary, RunSummary};
pub use crate::warnings::{
    arm_warnings, hover_warning, pole_hold_warning, saturation_warning, POLE_HOLD_LIMIT,
    SAMPLED_RADIUS_LIMIT,
};
pub use controller::{build_controller, sampled_loop_spectral_radius};
pub use pieces::{PlantInfo, Setup};
pub use vehicle::hover_rpm;

/// Builds the run described by a scenario (loads the URDF or vehicle file, solves the IK target,
/// checks every size against the plant).
pub fn build(s: &Scenario) -> Result<Setup, SimError> {
    build_with(s, &mut Reuse::fresh())
}

/// [`build`] with a sweep worker's caches (`crate::reuse`): the URDF parsed and the model built
/// once per worker, the controller reused (reset) when its key is unchanged. The same setup
/// as [`build`]'s, bit for bit.
pub fn build_with(s: &Scenario, reuse: &mut Reuse) -> Result<Setup, SimError> {
    reuse.clear_lent();
    let mut setup = build_parts(s, reuse)?;
    let vehicle = matches!(setup.info, PlantInfo::Vehicle { .. } | PlantInfo::Aerial(_));
    setup.sampled_loop_spectral_radius = controller::loop_radius(
        &s.file,
        &s.controller,
        &mut setup,
        s.sim.duration,
        vehicle,
        reuse,
    );
    Ok(setup)
}

fn build_parts(s: &Scenario, reuse: &mut Reuse) -> Result<Setup, SimError> {
    let settings = s.sim;
    match &s.plant {
        PlantSpec::Arm { .. } => arm::build(s, settings, reuse),
        PlantSpec::Vehicle { .. } => vehicle::build(s, settings, reuse),
    }
}

/// Builds and runs a scenario; returns the setup (for plots), the outcome and the summary.
pub fn run_scenario(s: &Scenario) -> Result<(Setup, SimOutcome, RunSummary), SimError> {
    let mut setup = build(s)?;
    let (out, sum) = run_setup(&mut setup)?;
    Ok((setup, out, sum))
}

impl Reuse {
    /// Takes back the controller of a finished run's setup.
    pub fn recycle(&mut self, setup: Setup) {
        if let Some(key) = self.take_lent() {
            self.give_back(key, setup.controller);
        }
    }

    /// Builds and runs `s` with this worker's caches (its summary is the fresh run's,
    /// `crate::reuse`), then takes the controller back.
    pub fn run(&mut self, s: &Scenario) -> Result<RunSummary, SimError> {
        let mut setup = build_with(s, self)?;
        let (_, summary) = run_setup(&mut setup)?;
        self.recycle(setup);
        Ok(summary)
    }
}

/// Simulates a built setup; returns the outcome and its summary.
pub fn run_setup(setup: &mut Setup) -> Result<(SimOutcome, RunSummary), SimError> {
    let t0 = std::time::Instant::now();
    let out = crate::sim::simulate(
        setup.plant.as_mut(),
        setup.controller.as_mut(),
        setup.actuator.as_mut(),
        &setup.x0,
        &setup.state_names,
        &setup.settings,
    )?;
    let wall = t0.elapsed().as_secs_f64();
    let sum = summarize(setup, &out, wall);
    Ok((out, sum))
}

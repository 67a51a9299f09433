//! `ballast_control::Plant` for [`HoverModel`] and [`ActuatedVehicle`].
//!
//! Input u = [F_B; τ_η] (body force N, generalized Euler-angle torque N m); gravity in input space
//! g(x) = [m g Rᵀ e3; 0]; the SDC is eq. 39 (gravity excluded). `dynamics` is eq. 38 for the hover
//! model and mixer + saturation + rigid body for the actuated vehicle. Errors map to
//! `ControlError` with the state and no time (`t: None`; the controller's step attaches its
//! time): shapes and non-finite values to the matching variants, the rest (the mixer's) to
//! `ControlError::Plant` with the `MultirotorError` kept as its typed source.

use crate::model::{SdcA, SdcB, State};
use crate::{ActuatedVehicle, HoverModel, MultirotorError};
use ballast_control::{ControlError, Plant};
use nalgebra::{DMatrix, DVector, Vector6};

fn to_control(e: MultirotorError, x: &DVector<f64>) -> ControlError {
    match e {
        MultirotorError::DimensionMismatch {
            what,
            expected,
            got,
        } => ControlError::DimensionMismatch {
            what,
            expected: (expected, 1),
            got: (got, 1),
        },
        MultirotorError::NonFinite { what, .. } => ControlError::NonFinite {
            what,
            t: None,
            state: x.iter().copied().collect(),
        },
        MultirotorError::SingularEulerMap { .. } => ControlError::NonFinite {
            what: "T(xi2): ZYX Euler-rate map at gimbal lock (cos theta = 0)",
            t: None,
            state: x.iter().copied().collect(),
        },
        other => ControlError::Plant(Box::new(other)),
    }
}

fn dims(
    what: &'static str,
    rows: usize,
    cols: usize,
    got: (usize, usize),
) -> Result<(), ControlError> {
    if got == (rows, cols) {
        Ok(())
    } else {
        Err(ControlError::DimensionMismatch {
            what,
            expected: (rows, cols),
            got,
        })
    }
}

fn state_of(x: &DVector<f64>) -> Result<State, ControlError> {
    dims("x", 12, 1, (x.len(), 1))?;
    Ok(State::from_column_slice(x.as_slice()))
}

fn input_of(u: &DVector<f64>) -> Result<Vector6<f64>, ControlError> {
    dims("u", 6, 1, (u.len(), 1))?;
    Ok(Vector6::from_column_slice(u.as_slice()))
}

fn hover_sdc(
    h: &HoverModel,
    x: &DVector<f64>,
    a: &mut DMatrix<f64>,
    b: &mut DMatrix<f64>,
) -> Result<(), ControlError> {
    let xs = state_of(x)?;
    dims("A", 12, 12, a.shape())?;
    dims("B", 12, 6, b.shape())?;
    let (mut sa, mut sb) = (SdcA::zeros(), SdcB::zeros());
    h.sdc(&xs, &mut sa, &mut sb).map_err(|e| to_control(e, x))?;
    a.copy_from(&sa);
    b.copy_from(&sb);
    Ok(())
}

fn hover_gravity(
    h: &HoverModel,
    x: &DVector<f64>,
    g: &mut DVector<f64>,
) -> Result<(), ControlError> {
    let xs = state_of(x)?;
    dims("g", 6, 1, (g.len(), 1))?;
    let gv = h.gravity_input(&xs).map_err(|e| to_control(e, x))?;
    g.copy_from(&gv);
    Ok(())
}

impl Plant for HoverModel {
    fn state_dim(&self) -> usize {
        12
    }
    fn input_dim(&self) -> usize {
        6
    }
    fn sdc(
        &mut self,
        x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        hover_sdc(self, x, a, b)
    }
    fn gravity(&mut self, x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        hover_gravity(self, x, g)
    }
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        let xs = state_of(x)?;
        let us = input_of(u)?;
        dims("xdot", 12, 1, (xdot.len(), 1))?;
        let mut xd = State::zeros();
        self.derivative(&xs, &us, &mut xd)
            .map_err(|e| to_control(e, x))?;
        xdot.copy_from(&xd);
        Ok(())
    }
}

impl Plant for ActuatedVehicle {
    fn state_dim(&self) -> usize {
        12
    }
    fn input_dim(&self) -> usize {
        6
    }
    fn sdc(
        &mut self,
        x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        hover_sdc(self.hover_model(), x, a, b)
    }
    fn gravity(&mut self, x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        hover_gravity(self.hover_model(), x, g)
    }
    /// Allocates u at x (mixer, saturation; see [`ActuatedVehicle::last_allocation`]) and
    /// integrates the rigid body under the achieved wrench.
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        let xs = state_of(x)?;
        let us = input_of(u)?;
        dims("xdot", 12, 1, (xdot.len(), 1))?;
        let mut xd = State::zeros();
        self.derivative(&xs, &us, &mut xd)
            .map_err(|e| to_control(e, x))?;
        xdot.copy_from(&xd);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AllocationStrategy, VehicleParams};

    #[test]
    fn plant_interface_matches_inherent_methods() {
        let p = VehicleParams::default();
        let mut v = ActuatedVehicle::new(&p, AllocationStrategy::Clip).unwrap();
        let mut h = HoverModel::new(&p).unwrap();
        let x = DVector::from_fn(12, |i, _| 0.05 * (i as f64 + 1.0).sin());
        let (mut a, mut b) = (DMatrix::zeros(12, 12), DMatrix::zeros(12, 6));
        let mut g = DVector::zeros(6);
        Plant::sdc(&mut h, &x, &mut a, &mut b).unwrap();
        Plant::gravity(&mut v, &x, &mut g).unwrap();
        let mut xd_h = DVector::zeros(12);
        Plant::dynamics(&mut h, &x, &g, &mut xd_h).unwrap();
        // gravity-compensated input, zero velocity part of A x aside: ẋ = A x + B g − B g = A x
        let ax = &a * &x;
        assert!((xd_h - ax).norm() < 1e-12);
        let mut xd_v = DVector::zeros(12);
        Plant::dynamics(&mut v, &x, &g, &mut xd_v).unwrap();
        assert!(xd_v.iter().all(|v| v.is_finite()));
        let e = Plant::dynamics(&mut v, &DVector::zeros(11), &g, &mut xd_v).unwrap_err();
        assert_eq!(e.variant_name(), "DimensionMismatch");
        let mut xs = x.clone();
        xs[4] = std::f64::consts::FRAC_PI_2;
        let e = Plant::sdc(&mut h, &xs, &mut a, &mut b).unwrap_err();
        assert_eq!(e.variant_name(), "NonFinite");
        assert!(e.to_string().contains("gimbal"));
    }
}

//! Controllers from Python: `ballast.Lqr`, `Dlqr`, `Sdre`, `Sddre`, `Dsdre`, `PdGravity`,
//! `ComputedTorque` around a `ballast.Model` (an `ArmPlant` of `ballast-control`: x = [q; q̇],
//! u = τ) or a `ballast.Vehicle` (the hover model `ballast_multirotor::HoverModel` of eq. 38–39:
//! x = [x, y, z, φ, θ, ψ, u, v, w, p, q, r], u = [F_B; τ_η], gravity term
//! g(x) = [m g Rᵀ e3; 0]), built by `ballast_sim::setup::build_controller` from keyword
//! arguments named like the scenario's `[controller]` keys, so that a Python controller is the
//! one `ballast run` would fly. `step(t, x)` returns the law's u (not clipped, not allocated to
//! rotors: limits and the mixer are the simulator's business).
use std::sync::{Arc, Mutex};

use ballast_control::arm::ArmPlant;
use ballast_control::{Diagnostics, Plant};
use ballast_multirotor::{HoverModel, VehicleParams};
use ballast_sim::scenario::{ControllerKind, ControllerSpec, InputLimits, MatrixSpec};
use ballast_sim::SimError;
use nalgebra::DVector;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{f64_array, mat_out, vec_out, vector};
use crate::dynamics::Model;
use crate::errors::{invalid, make, Class, PyResultExt};

struct Inner {
    plant: Box<dyn Plant + Send>,
    ctrl: Box<dyn ballast_control::Controller + Send>,
    x: DVector<f64>,
    u: DVector<f64>,
}

/// A multirotor read from a vehicle TOML file (`ballast_multirotor::VehicleParams`), the plant
/// of the vehicle controllers (its hover model).
#[pyclass(module = "ballast", frozen)]
pub struct Vehicle {
    params: VehicleParams,
    path: Option<String>,
}

#[pymethods]
impl Vehicle {
    /// Load and validate a vehicle TOML file (the ``plant.vehicle`` of a scenario; unknown keys
    /// are errors naming the key).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Vehicle> {
        let params = py
            .detach(|| {
                ballast_sim::setup::vehicle_file::read_vehicle_params(
                    &path,
                    ballast_sim::input::DEFAULT_INPUT_BYTES,
                )
            })
            .map_err(|e| match e {
                SimError::Multirotor(m) => m.to_py(),
                // reading or parsing the vehicle file: a MultirotorError to Python, as before
                // the reader moved to ballast-sim
                other => make(Class::Multirotor, other.variant_name(), other.to_string()),
            })?;
        Ok(Vehicle {
            params,
            path: Some(path.display().to_string()),
        })
    }
    /// Vehicle name from the file.
    #[getter]
    fn name(&self) -> String {
        self.params.name.clone()
    }
    /// Mass, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.params.mass
    }
    /// Principal inertia (Ixx, Iyy, Izz), kg m².
    #[getter]
    fn inertia(&self) -> (f64, f64, f64) {
        let i = self.params.inertia;
        (i[0], i[1], i[2])
    }
    /// Number of rotors.
    #[getter]
    fn rotor_count(&self) -> usize {
        self.params.rotor_count
    }
    /// Gravity, m/s² (along −Z world).
    #[getter]
    fn gravity(&self) -> f64 {
        self.params.gravity
    }
    /// Names of the 12 states of the hover model, in order.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        ballast_multirotor::model::STATE_NAMES.to_vec()
    }
    /// The file it was loaded from.
    #[getter]
    fn path(&self) -> Option<String> {
        self.path.clone()
    }
    fn __repr__(&self) -> String {
        format!(
            "Vehicle(name={:?}, mass={}, rotors={})",
            self.params.name, self.params.mass, self.params.rotor_count
        )
    }
}

/// A feedback law u = law(t, x) around a model (see the subclasses).
#[pyclass(module = "ballast", subclass, frozen)]
pub struct Controller {
    inner: Mutex<Inner>,
    kind: &'static str,
    n: usize,
    m: usize,
}

/// A weight as the scenario writes it: scalar (× I), 1-D (diagonal) or 2-D.
fn weight(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<MatrixSpec>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let a = f64_array(obj, name)?;
    // SAFETY: read under the GIL and copied at once.
    let v = unsafe { numpy::PyArrayMethods::as_array(&a) };
    if v.iter().any(|x| !x.is_finite()) {
        return Err(invalid(
            "NonFinite",
            format!("NonFinite: {name} has a non-finite entry"),
        ));
    }
    Ok(Some(match v.ndim() {
        0 => MatrixSpec::Scalar(v.iter().copied().next().unwrap_or(f64::NAN)),
        1 => MatrixSpec::Diag(v.iter().copied().collect()),
        2 => MatrixSpec::Rows(
            v.outer_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
        ),
        _ => {
            return Err(invalid(
                "DimensionMismatch",
                format!(
                    "DimensionMismatch: {name} must be a scalar, a 1-D diagonal or a 2-D matrix"
                ),
            ))
        }
    }))
}

/// Scenario-key errors of `build_controller` are argument errors here.
fn as_input_error(e: SimError) -> PyErr {
    match &e {
        SimError::Scenario { key, reason, .. } => make(
            Class::ControlInput,
            "InvalidConfig",
            format!(
                "InvalidConfig: {}: {reason}",
                key.trim_start_matches("controller.")
            ),
        ),
        _ => e.to_py(),
    }
}

fn diag_dict<'py>(py: Python<'py>, d: &Diagnostics) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("t", d.t)?;
    out.set_item("V", d.v)?;
    out.set_item("riccati_residual", d.riccati_residual)?;
    out.set_item("controllable", d.controllable)?;
    out.set_item("controllable_rank", d.controllable_rank)?;
    out.set_item("fastest_closed_loop_pole", d.fastest_closed_loop_pole)?;
    out.set_item("saturated", d.saturated)?;
    out.set_item("saturated_inputs", d.saturated_inputs)?;
    out.set_item("held_gain", d.held_gain)?;
    out.set_item("failure", d.failure)?;
    out.set_item("K", mat_out(py, &d.gain))?;
    out.set_item("L", mat_out(py, &d.feedback))?;
    out.set_item("u_unsaturated", vec_out(py, d.u_unsaturated.as_slice()))?;
    Ok(out)
}

use crate::errors::ToPyErr;

#[pymethods]
impl Controller {
    /// ``kind``: a scenario ``controller.kind`` (``"lqr"``, ``"dlqr"``, ``"sdre"``, ``"sddre"``,
    /// ``"dsdre"``, ``"pd-gravity"``, ``"computed-torque"``); ``model`` a ``ballast.Model`` (an
    /// arm) or a ``ballast.Vehicle``; the keywords are the scenario keys. ``gravity_at_sample``
    /// (sampled laws): g taken at the sample instant; default False for arms, True for vehicles,
    /// as ``ballast run`` builds them.
    #[new]
    #[pyo3(signature = (kind, model, *, x_des, Q=None, R=None, F=None, horizon=None, sample_time=None, steps=None, kp=None, kd=None, gravity_compensation=true, on_failure="stop", route="closed-form", after_horizon="receding", gravity_at_sample=None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        kind: &str,
        model: &Bound<'_, PyAny>,
        x_des: &Bound<'_, PyAny>,
        Q: Option<&Bound<'_, PyAny>>,
        R: Option<&Bound<'_, PyAny>>,
        F: Option<&Bound<'_, PyAny>>,
        horizon: Option<f64>,
        sample_time: Option<f64>,
        steps: Option<usize>,
        kp: Option<&Bound<'_, PyAny>>,
        kd: Option<&Bound<'_, PyAny>>,
        gravity_compensation: bool,
        on_failure: &str,
        route: &str,
        after_horizon: &str,
        gravity_at_sample: Option<bool>,
    ) -> PyResult<Self> {
        let k = ControllerKind::parse(kind).ok_or_else(|| {
            let all: Vec<&str> = ControllerKind::ALL.iter().map(|(n, _)| *n).collect();
            invalid(
                "InvalidOption",
                format!("InvalidOption: kind: {kind:?}, expected one of {all:?}"),
            )
        })?;
        for (key, val, ok) in [
            ("on_failure", on_failure, &["stop", "hold"][..]),
            ("route", route, &["closed-form", "integration"][..]),
            ("after_horizon", after_horizon, &["receding", "hold"][..]),
        ] {
            if !ok.contains(&val) {
                return Err(invalid(
                    "InvalidOption",
                    format!("InvalidOption: {key}: {val:?}, expected one of {ok:?}"),
                ));
            }
        }
        let finite_horizon = matches!(k, ControllerKind::Sddre | ControllerKind::Dsdre);
        if finite_horizon && horizon.is_none() {
            return Err(invalid(
                "InvalidOption",
                format!("InvalidOption: horizon: {kind} needs a horizon (s)"),
            ));
        }
        // The plant, its position-part size, the words for x_des, and where gravity is
        // taken by sampled laws by default (arms: every step; vehicles: at the sample, as
        // `ballast run` flies them).
        let (mut plant, nv, parts, gas): (Box<dyn Plant + Send>, usize, &str, bool) =
            if let Ok(m) = model.cast::<Model>() {
                let m = m.get();
                let p = ArmPlant::new(Arc::clone(&m.model)).py()?;
                (
                    Box::new(p),
                    m.model.nv(),
                    "([q; qd]) or {nv} (q, at rest)",
                    false,
                )
            } else if let Ok(v) = model.cast::<Vehicle>() {
                let p = HoverModel::new(&v.get().params).py()?;
                (
                    Box::new(p),
                    6,
                    "([x, y, z, phi, theta, psi, u, v, w, p, q, r]) or {nv} (the pose, at rest)",
                    true,
                )
            } else {
                return Err(invalid(
                    "InvalidOption",
                    "InvalidOption: model: expected a ballast.Model or a ballast.Vehicle",
                ));
            };
        let n = plant.state_dim();
        let xd = vector(x_des, "x_des", None)?;
        let xd = match xd.len() {
            l if l == n => xd,
            l if l == nv => {
                let mut full = DVector::zeros(n);
                full.rows_mut(0, nv).copy_from(&xd);
                full
            }
            l => {
                return Err(invalid(
                    "DimensionMismatch",
                    format!(
                        "DimensionMismatch: x_des has length {l}, expected {n} {}",
                        parts.replace("{nv}", &nv.to_string())
                    ),
                ))
            }
        };
        let spec = ControllerSpec {
            kind: k,
            gravity_compensation,
            q: weight(Q, "Q")?,
            r: weight(R, "R")?,
            f: weight(F, "F")?,
            horizon,
            sample_time,
            steps,
            input_limits: InputLimits::None,
            kp: weight(kp, "kp")?,
            kd: weight(kd, "kd")?,
            // the names were checked above
            on_failure: if on_failure == "hold" {
                ballast_control::FailurePolicy::HoldLastGain
            } else {
                ballast_control::FailurePolicy::Stop
            },
            route: ballast_control::SddreRoute::from_name(route).unwrap_or_default(),
            after_horizon: if after_horizon == "hold" {
                ballast_control::AfterHorizon::HoldTerminal
            } else {
                ballast_control::AfterHorizon::Receding
            },
        };
        let ctrl = ballast_sim::setup::build_controller(
            "<python>",
            &spec,
            plant.as_mut(),
            &xd,
            horizon.unwrap_or(f64::NAN),
            gravity_at_sample.unwrap_or(gas),
        )
        .map_err(as_input_error)?;
        let m = plant.input_dim();
        Ok(Controller {
            inner: Mutex::new(Inner {
                plant,
                ctrl,
                x: DVector::zeros(n),
                u: DVector::zeros(m),
            }),
            kind: k.name(),
            n,
            m,
        })
    }

    /// The input u (m,) at time t (s) for the state x = [q; qd] (n,). Sampled controllers
    /// (``dlqr``, ``dsdre``) are meant to be stepped at their sample instants.
    fn step<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        if !t.is_finite() {
            return Err(invalid("NonFinite", "NonFinite: t is not finite"));
        }
        let xv = vector(x, "x", Some(self.n))?;
        let mut g = self
            .inner
            .lock()
            .map_err(|_| invalid("Poisoned", "Poisoned: controller state"))?;
        let inner = &mut *g;
        inner.x.copy_from(&xv);
        let Inner { plant, ctrl, x, u } = inner;
        let r = if self.n >= 12 {
            py.detach(|| ctrl.control(t, x, plant.as_mut(), u).map(|_| ()))
        } else {
            ctrl.control(t, x, plant.as_mut(), u).map(|_| ())
        };
        r.py()?;
        Ok(vec_out(py, inner.u.as_slice()))
    }

    /// Diagnostics of the last step: ``t``, ``V`` (= eᵀKe), ``riccati_residual``,
    /// ``controllable``, ``controllable_rank``, ``fastest_closed_loop_pole`` (rad/s),
    /// ``saturated``, ``saturated_inputs``, ``held_gain``, ``failure``, ``K`` (n, n), ``L``
    /// (m, n) and ``u_unsaturated`` (m,).
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self
            .inner
            .lock()
            .map_err(|_| invalid("Poisoned", "Poisoned: controller state"))?;
        diag_dict(py, g.ctrl.diagnostics())
    }

    /// Forget warm starts and held gains.
    fn reset(&self) -> PyResult<()> {
        let mut g = self
            .inner
            .lock()
            .map_err(|_| invalid("Poisoned", "Poisoned: controller state"))?;
        g.ctrl.reset();
        Ok(())
    }

    /// Controller name, e.g. ``"sdre+gc"``.
    #[getter]
    fn name(&self) -> PyResult<String> {
        let g = self
            .inner
            .lock()
            .map_err(|_| invalid("Poisoned", "Poisoned: controller state"))?;
        Ok(g.ctrl.name().to_string())
    }
    /// Scenario kind, e.g. ``"sdre"``.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind
    }
    /// Sample time (s) of sampled controllers, else None.
    #[getter]
    fn sample_time(&self) -> PyResult<Option<f64>> {
        let g = self
            .inner
            .lock()
            .map_err(|_| invalid("Poisoned", "Poisoned: controller state"))?;
        Ok(g.ctrl.sample_time())
    }
    /// State dimension (arms n = 2 nv, vehicles 12).
    #[getter]
    fn n(&self) -> usize {
        self.n
    }
    /// Input dimension (arms m = nv, vehicles 6).
    #[getter]
    fn m(&self) -> usize {
        self.m
    }
    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "<ballast controller {} n={} m={}>",
            self.name()?,
            self.n,
            self.m
        ))
    }
}

//! `ballast.Model`: a URDF model and its rigid-body algorithms (Pinocchio's conventions and
//! argument order; every number from `ballast-dynamics`).
use std::sync::{Arc, Mutex};

use ballast_dynamics::{self as dynamics, Data, DynamicsError, IkOptions, LoadOptions};
use nalgebra::{DMatrix, Vector3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rayon::prelude::*;

use crate::convert::{array_out, batch_out, rows, same_batch, vec_out, vector, Rows};
use crate::errors::{invalid, PyResultExt};

/// A rigid-body model loaded from a URDF (immutable) with its workspace.
#[pyclass(module = "ballast", frozen)]
pub struct Model {
    pub(crate) model: Arc<dynamics::Model>,
    data: Mutex<Data>,
    warnings: Vec<String>,
    pub(crate) tip: Option<String>,
    pub(crate) path: Option<String>,
}

impl Model {
    /// Run `f` on the shared workspace, or a fresh one if another thread holds it.
    fn with_data<T>(&self, f: impl FnOnce(&dynamics::Model, &mut Data) -> T) -> T {
        match self.data.try_lock() {
            Ok(mut d) => f(&self.model, &mut d),
            Err(_) => {
                let mut d = Data::new(&self.model);
                f(&self.model, &mut d)
            }
        }
    }

    fn frame_id(&self, frame: Option<&str>) -> PyResult<dynamics::FrameId> {
        match frame.or(self.tip.as_deref()) {
            Some(name) => self.model.frame(name).py(),
            None => self.model.default_tip_frame().py(),
        }
    }
}

/// Batches at least this long are split over the rayon threads.
const PARALLEL_BATCH: usize = 256;
/// Samples per rayon task of a parallel batch (each task reuses one workspace per thread).
const TASK_SAMPLES: usize = 64;
/// Samples per rayon task of a batched `rnea` (the vector kernel is ~4x cheaper per sample, so
/// larger tasks keep the scheduling share small; 10 000 samples are still 20 tasks).
const RNEA_TASK_SAMPLES: usize = 512;

/// Per-sample kernel: inputs (rows), output slice.
type Kernel<'a> = dyn Fn(&dynamics::Model, &mut Data, &[&[f64]], &mut [f64]) -> Result<(), DynamicsError>
    + Sync
    + 'a;

/// At most this many array arguments per kernel.
const MAX_ARGS: usize = 3;

impl Model {
    /// Evaluate `k` on one sample or on each of a batch, writing the row-major results into
    /// `out` (`width` values per sample). The rows are read in place; one sample runs with the
    /// GIL held (it takes less than a release), batches without it, split over the rayon
    /// threads when long, each thread reusing one workspace.
    fn eval_into(
        &self,
        py: Python<'_>,
        batch: Option<usize>,
        args: &[(&str, &Rows<'_>, usize)],
        width: usize,
        out: &mut [f64],
        k: &Kernel<'_>,
    ) -> PyResult<()> {
        let mut ins: [(&[f64], usize); MAX_ARGS] = [(&[], 0); MAX_ARGS];
        for (slot, (_, r, w)) in ins.iter_mut().zip(args) {
            *slot = (r.data(), *w);
        }
        let ins = &ins[..args.len()];
        // samples [start, start + out.len() / width) into `out` with workspace `d`
        let run = |m: &dynamics::Model,
                   d: &mut Data,
                   start: usize,
                   out: &mut [f64]|
         -> Result<(), DynamicsError> {
            let mut x: [&[f64]; MAX_ARGS] = [&[]; MAX_ARGS];
            for (j, o) in out.chunks_mut(width.max(1)).enumerate() {
                let i = start + j;
                for (xs, (data, w)) in x.iter_mut().zip(ins) {
                    *xs = &data[i * w..(i + 1) * w];
                }
                k(m, d, &x[..ins.len()], o)?;
            }
            Ok(())
        };
        match batch {
            None => self.with_data(|m, d| run(m, d, 0, out)).py(),
            Some(n) if n >= PARALLEL_BATCH && width > 0 => py
                .detach(|| {
                    out.par_chunks_mut(TASK_SAMPLES * width)
                        .enumerate()
                        .try_for_each_init(
                            || Data::new(&self.model),
                            |d, (c, o)| run(&self.model, d, c * TASK_SAMPLES, o),
                        )
                })
                .py(),
            Some(_) => py.detach(|| self.with_data(|m, d| run(m, d, 0, out))).py(),
        }
    }

    /// [`Model::eval_into`] into a fresh array shaped `inner` (with a leading N for batches).
    fn eval<'py>(
        &self,
        py: Python<'py>,
        args: &[(&str, &Rows<'py>, usize)],
        inner: &[usize],
        k: &Kernel<'_>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let batch = same_batch(args)?;
        let width = inner.iter().product();
        array_out(py, batch, inner, |out| {
            self.eval_into(py, batch, args, width, out, k)
        })
    }
}

fn copy_mat(m: &DMatrix<f64>, out: &mut [f64]) {
    let c = m.ncols();
    for i in 0..m.nrows() {
        for j in 0..c {
            out[i * c + j] = m[(i, j)];
        }
    }
}

#[pymethods]
impl Model {
    /// Load a URDF file.
    ///
    /// ``lock``: dict joint name → coordinate (rad or m) of joints treated as fixed.
    /// ``base``, ``tip``: keep the chain between these links (both needed for a chain); ``tip``
    /// alone only names the default frame of ``frame_placement``/``frame_jacobian``/IK (without
    /// it, the model's single leaf; ``tip=None`` never raises on a tree).
    /// ``gravity``: world gravity (m/s²). ``damping``: ``"urdf"`` (the URDF joint damping),
    /// ``"none"`` (zeros, as Pinocchio's ``aba`` sees the robot) or one value per moving joint
    /// (N m s/rad or N s/m); used by the controllers' plant, never by the rigid-body algorithms.
    /// ``enforce_mimic``: couple ``<mimic>`` joints (nv shrinks). ``strict``: physically
    /// questionable inertias are errors instead of warnings. ``floating_base``: a free-flyer
    /// joint between the world and the root (or ``base``) link, as Pinocchio's
    /// ``JointModelFreeFlyer``: q = [x, y, z, qx, qy, qz, qw, joints…] (nq = nv + 1),
    /// v = [linear, angular (base frame), joint rates…].
    #[staticmethod]
    #[pyo3(signature = (path, *, lock=None, base=None, tip=None, gravity=None, damping=None, enforce_mimic=false, strict=false, floating_base=false))]
    #[allow(clippy::too_many_arguments)]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        lock: Option<&Bound<'_, PyDict>>,
        base: Option<String>,
        tip: Option<String>,
        gravity: Option<&Bound<'_, PyAny>>,
        damping: Option<&Bound<'_, PyAny>>,
        enforce_mimic: bool,
        strict: bool,
        floating_base: bool,
    ) -> PyResult<Model> {
        let mut opts = LoadOptions {
            strict,
            enforce_mimic,
            floating_base,
            ..LoadOptions::default()
        };
        if let Some(g) = gravity {
            let g = vector(g, "gravity", Some(3))?;
            opts.gravity = Vector3::new(g[0], g[1], g[2]);
        }
        if let Some(l) = lock {
            for (k, v) in l.iter() {
                let name: String = k.extract().map_err(|_| {
                    invalid(
                        "InvalidOption",
                        "InvalidOption: lock: keys must be joint names (str)",
                    )
                })?;
                let val: f64 = v.extract().map_err(|_| {
                    invalid(
                        "InvalidOption",
                        format!("InvalidOption: lock: value of '{name}' must be a number"),
                    )
                })?;
                if !val.is_finite() {
                    return Err(invalid(
                        "NonFinite",
                        format!("NonFinite: lock['{name}'] is not finite"),
                    ));
                }
                opts.lock.push((name, val));
            }
        }
        match (&base, &tip) {
            (Some(b), Some(t)) => opts.chain = Some((b.clone(), t.clone())),
            (Some(_), None) => {
                return Err(invalid(
                    "InvalidOption",
                    "InvalidOption: base: a base->tip chain needs tip as well",
                ))
            }
            _ => {}
        }
        opts.damping = match damping {
            None => dynamics::Damping::Urdf,
            Some(d) => match d.extract::<String>() {
                Ok(s) if s == "urdf" => dynamics::Damping::Urdf,
                Ok(s) if s == "none" => dynamics::Damping::None,
                Ok(s) => {
                    return Err(invalid(
                        "InvalidOption",
                        format!(
                            "InvalidOption: damping: expected \"urdf\", \"none\" or one value per moving joint, got {s:?}"
                        ),
                    ))
                }
                Err(_) => dynamics::Damping::Values(vector(d, "damping", None)?.as_slice().to_vec()),
            },
        };
        let loaded = py
            .detach(|| dynamics::Model::from_urdf_file(&path, &opts))
            .py()?;
        let model = loaded.model;
        if let Some(t) = &tip {
            model.frame(t).py()?;
        }
        let data = Data::new(&model);
        Ok(Model {
            warnings: loaded.warnings.iter().map(|w| w.to_string()).collect(),
            model: Arc::new(model),
            data: Mutex::new(data),
            tip,
            path: Some(path.display().to_string()),
        })
    }

    /// Number of position coordinates.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }
    /// Number of velocity coordinates.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }
    /// Whether the model has a free-flyer base.
    #[getter]
    fn is_floating(&self) -> bool {
        self.model.is_floating()
    }
    /// The neutral configuration (nq,): zeros, identity base quaternion.
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, self.model.neutral_configuration().as_slice())
    }
    /// Robot name from the URDF.
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }
    /// Names of the moving joints, in coordinate order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().to_vec()
    }
    /// Names of all frames (links and joints).
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model
            .frame_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
    /// URDF effort limits (nv,), N m or N (inf where none).
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, self.model.effort_limits().as_slice())
    }
    /// URDF velocity limits (nv,).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, self.model.velocity_limits().as_slice())
    }
    /// Lower position limits (nv,) (-inf where none).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, self.model.lower_limits().as_slice())
    }
    /// Upper position limits (nv,) (inf where none).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, self.model.upper_limits().as_slice())
    }
    /// URDF joint damping (nv,), N m s/rad or N s/m.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, self.model.damping().as_slice())
    }
    /// World gravity (3,), m/s².
    #[getter]
    fn gravity_vector<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, self.model.gravity_vector().as_slice())
    }
    /// The loader's warnings (one line each).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }
    /// The URDF file it was loaded from.
    #[getter]
    fn path(&self) -> Option<String> {
        self.path.clone()
    }
    /// The default frame (``tip`` given at loading, else None).
    #[getter]
    fn tip(&self) -> Option<String> {
        self.tip.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(name={:?}, nq={}, nv={}, joints={:?})",
            self.model.name(),
            self.model.nq(),
            self.model.nv(),
            self.model.joint_names()
        )
    }

    /// Inverse dynamics τ = M(q) a + C(q, v) v + g(q). q (nq,) or (N, nq); v, a (nv,) or (N, nv).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let (q, v, a) = (rows(q, "q", nq)?, rows(v, "v", nv)?, rows(a, "a", nv)?);
        let args = [("q", &q, nq), ("v", &v, nv), ("a", &a, nv)];
        if let Some(n) = same_batch(&args)? {
            // batches: the vectorised kernel (four samples in lockstep), RNEA_TASK_SAMPLES rows per
            // rayon task, one workspace per thread
            let (qs, vs, as_) = (q.data(), v.data(), a.data());
            let m = &self.model;
            return array_out(py, Some(n), &[nv], |out| {
                py.detach(|| {
                    let task = |ws: &mut dynamics::RneaBatch, (c, o): (usize, &mut [f64])| {
                        let rows = o.len() / nv.max(1);
                        let (r0, r1) = (c * RNEA_TASK_SAMPLES, c * RNEA_TASK_SAMPLES + rows);
                        dynamics::rnea_batch(
                            m,
                            ws,
                            &qs[r0 * nq..r1 * nq],
                            &vs[r0 * nv..r1 * nv],
                            &as_[r0 * nv..r1 * nv],
                            o,
                        )
                    };
                    if nv == 0 {
                        Ok(())
                    } else if n >= PARALLEL_BATCH {
                        out.par_chunks_mut(RNEA_TASK_SAMPLES * nv)
                            .enumerate()
                            .try_for_each_init(|| dynamics::RneaBatch::new(m), task)
                    } else {
                        let mut ws = dynamics::RneaBatch::new(m);
                        out.chunks_mut(RNEA_TASK_SAMPLES * nv)
                            .enumerate()
                            .try_for_each(|co| task(&mut ws, co))
                    }
                })
                .py()
            });
        }
        self.eval(py, &args, &[nv], &|m, d, x, o| {
            o.copy_from_slice(dynamics::rnea(m, d, x[0], x[1], x[2])?.as_slice());
            Ok(())
        })
    }

    /// Joint-space mass matrix M(q), full and symmetric: (nv, nv) or (N, nv, nv).
    fn crba<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let q = rows(q, "q", nq)?;
        self.eval(py, &[("q", &q, nq)], &[nv, nv], &|m, d, x, o| {
            copy_mat(dynamics::crba(m, d, x[0])?, o);
            Ok(())
        })
    }

    /// Generalized gravity g(q) (the torque that holds the robot): (nv,) or (N, nv).
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let q = rows(q, "q", nq)?;
        self.eval(py, &[("q", &q, nq)], &[nv], &|m, d, x, o| {
            o.copy_from_slice(dynamics::gravity(m, d, x[0])?.as_slice());
            Ok(())
        })
    }

    /// Nonlinear effects C(q, v) v + g(q): (nv,) or (N, nv).
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let (q, v) = (rows(q, "q", nq)?, rows(v, "v", nv)?);
        self.eval(py, &[("q", &q, nq), ("v", &v, nv)], &[nv], &|m, d, x, o| {
            o.copy_from_slice(dynamics::nonlinear_effects(m, d, x[0], x[1])?.as_slice());
            Ok(())
        })
    }

    /// Coriolis matrix C(q, v) (Pinocchio's, Ṁ − 2C skew): (nv, nv) or (N, nv, nv).
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let (q, v) = (rows(q, "q", nq)?, rows(v, "v", nv)?);
        self.eval(
            py,
            &[("q", &q, nq), ("v", &v, nv)],
            &[nv, nv],
            &|m, d, x, o| {
                copy_mat(dynamics::coriolis_matrix(m, d, x[0], x[1])?, o);
                Ok(())
            },
        )
    }

    /// Forward dynamics a = M⁻¹(τ − C v − g) (rigid body only): (nv,) or (N, nv).
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let (q, v, t) = (rows(q, "q", nq)?, rows(v, "v", nv)?, rows(tau, "tau", nv)?);
        self.eval(
            py,
            &[("q", &q, nq), ("v", &v, nv), ("tau", &t, nv)],
            &[nv],
            &|m, d, x, o| {
                o.copy_from_slice(dynamics::aba(m, d, x[0], x[1], x[2])?.as_slice());
                Ok(())
            },
        )
    }

    /// q ⊕ v·dt on the configuration space (the base on SE(3), as ``pin.integrate`` for
    /// dt = 1): (nq,) or (N, nq).
    #[pyo3(signature = (q, v, dt=1.0))]
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let (q, v) = (rows(q, "q", nq)?, rows(v, "v", nv)?);
        self.eval(
            py,
            &[("q", &q, nq), ("v", &v, nv)],
            &[nq],
            &|m, _d, x, o| dynamics::integrate(m, x[0], x[1], dt, o),
        )
    }

    /// The velocity v (nv,) with q1 = q0 ⊕ v (``pin.difference``): (nv,) or (N, nv).
    fn difference<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        q1: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let (a, b) = (rows(q0, "q0", nq)?, rows(q1, "q1", nq)?);
        self.eval(
            py,
            &[("q0", &a, nq), ("q1", &b, nq)],
            &[nv],
            &|m, _d, x, o| dynamics::difference(m, x[0], x[1], o),
        )
    }

    /// World placement of a frame: (R (3, 3), p (3,)) or batches (N, 3, 3), (N, 3).
    /// ``frame`` a link or joint name (default: ``tip``, else the single leaf).
    #[pyo3(signature = (q, frame=None))]
    fn frame_placement<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let nq = self.model.nq();
        let f = self.frame_id(frame)?;
        let q = rows(q, "q", nq)?;
        let args = [("q", &q, nq)];
        let batch = same_batch(&args)?;
        let mut all = vec![0.0; 12 * batch.unwrap_or(1)];
        self.eval_into(py, batch, &args, 12, &mut all, &|m, d, x, o| {
            let pl = dynamics::frame_placement(m, d, x[0], f)?;
            let (r, p) = (pl.rotation, pl.translation);
            for i in 0..3 {
                for j in 0..3 {
                    o[3 * i + j] = r[(i, j)];
                }
                o[9 + i] = p[i];
            }
            Ok(())
        })?;
        let rs: Vec<f64> = all
            .chunks(12)
            .flat_map(|c| c[..9].iter().copied())
            .collect();
        let ps: Vec<f64> = all
            .chunks(12)
            .flat_map(|c| c[9..].iter().copied())
            .collect();
        let r = batch_out(py, batch, &[3, 3], &rs)?;
        let p = batch_out(py, batch, &[3], &ps)?;
        PyTuple::new(py, [r, p])
    }

    /// Frame Jacobian (6, nv) or (N, 6, nv): rows [linear; angular], LOCAL_WORLD_ALIGNED
    /// (origin velocity and angular velocity in world axes).
    #[pyo3(signature = (q, frame=None))]
    fn frame_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let f = self.frame_id(frame)?;
        let q = rows(q, "q", nq)?;
        self.eval(py, &[("q", &q, nq)], &[6, nv], &|m, d, x, o| {
            copy_mat(dynamics::frame_jacobian(m, d, x[0], f)?, o);
            Ok(())
        })
    }

    /// Joint coordinates (nq,) putting the origin of ``frame`` at ``target`` (3,) (world, m),
    /// by damped least squares from ``q0`` (default zeros, clamped to the limits). Raises
    /// ``DynamicsError`` (``Unreachable``) when the distance stays above ``tolerance``.
    #[pyo3(signature = (target, frame=None, q0=None, *, tolerance=1e-9, max_iterations=500, damping=1e-3, max_step=0.2))]
    #[allow(clippy::too_many_arguments)]
    fn inverse_kinematics<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        frame: Option<&str>,
        q0: Option<&Bound<'py, PyAny>>,
        tolerance: f64,
        max_iterations: usize,
        damping: f64,
        max_step: f64,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let nq = self.model.nq();
        let f = self.frame_id(frame)?;
        let t = vector(target, "target", Some(3))?;
        let q0 = match q0 {
            Some(q) => vector(q, "q0", Some(nq))?,
            None => self.model.neutral_configuration(),
        };
        let opts = IkOptions {
            tolerance,
            max_iterations,
            damping,
            max_step,
        };
        let t = Vector3::new(t[0], t[1], t[2]);
        let q = py
            .detach(|| {
                self.with_data(|m, d| {
                    dynamics::inverse_kinematics(m, d, f, &t, q0.as_slice(), &opts)
                })
            })
            .py()?;
        Ok(vec_out(py, q.as_slice()))
    }
}

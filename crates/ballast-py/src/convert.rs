//! NumPy ↔ nalgebra conversion with the binding's argument checks.
//!
//! Accepted: float64 arrays in any memory order (the fast path), and integer or floating arrays,
//! nested sequences and scalars of those (converted to float64, which is exact for them). Refused
//! with `InvalidInput` (`.variant` `InvalidDtype`): bool, complex, object, string and other
//! dtypes. Non-finite entries are refused (`NonFinite`), wrong shapes too (`DimensionMismatch`).
//! Results are fresh C-ordered float64 arrays.
use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array3, ArrayViewD, Dimension, IxDyn};
use numpy::{
    Complex64, PyArray1, PyArray2, PyArray3, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyAny;

use crate::errors::invalid;

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

fn dtype_ok(kind: u8) -> bool {
    matches!(kind, b'i' | b'u' | b'f')
}

/// `obj` as a float64 NumPy array (no copy when it already is one).
pub fn f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let py = obj.py();
    let arr: Bound<'py, PyAny> = if obj.cast::<PyUntypedArray>().is_ok() {
        obj.clone()
    } else {
        let asarray = ASARRAY.import(py, "numpy", "asarray")?;
        match asarray.call1((obj,)) {
            Ok(a) => a,
            Err(_) => {
                return Err(invalid(
                    "InvalidDtype",
                    format!("InvalidDtype: {name} is not an array of numbers"),
                ))
            }
        }
    };
    let un = arr.cast::<PyUntypedArray>().map_err(|_| {
        invalid(
            "InvalidDtype",
            format!("InvalidDtype: {name} is not an array of numbers"),
        )
    })?;
    let dt = un.dtype();
    if !dtype_ok(dt.kind()) {
        return Err(invalid(
            "InvalidDtype",
            format!("InvalidDtype: {name} has dtype {dt}, expected float64 (or integer/float)"),
        ));
    }
    let conv = un.call_method1("astype", ("float64",))?;
    Ok(conv.cast_into::<PyArrayDyn<f64>>()?)
}

fn check_finite(name: &str, v: &ArrayViewD<'_, f64>) -> PyResult<()> {
    let all_finite = match v.as_slice_memory_order() {
        Some(s) => s.iter().all(|x| x.is_finite()),
        None => v.iter().all(|x| x.is_finite()),
    };
    if all_finite {
        return Ok(());
    }
    if let Some((idx, _)) = v.indexed_iter().find(|(_, x)| !x.is_finite()) {
        return Err(invalid(
            "NonFinite",
            format!("NonFinite: {name}{:?} is not finite", idx.slice()),
        ));
    }
    Ok(())
}

fn shape_str(s: &[usize]) -> String {
    let v: Vec<String> = s.iter().map(|d| d.to_string()).collect();
    format!("({})", v.join(", "))
}

/// A 2-D matrix (a 0-d scalar is 1×1), finite. `shape` (rows, cols) is checked when given.
pub fn matrix(
    obj: &Bound<'_, PyAny>,
    name: &str,
    shape: Option<(usize, usize)>,
) -> PyResult<DMatrix<f64>> {
    let a = f64_array(obj, name)?;
    // SAFETY: read under the GIL and copied before any Python code runs (no aliasing `&mut`).
    let v = unsafe { a.as_array() };
    let m = match v.ndim() {
        0 => DMatrix::from_element(1, 1, v[IxDyn(&[])]),
        2 => {
            let (r, c) = (v.shape()[0], v.shape()[1]);
            DMatrix::from_fn(r, c, |i, j| v[[i, j]])
        }
        _ => {
            return Err(invalid(
                "DimensionMismatch",
                format!(
                    "DimensionMismatch: {name} has shape {}, expected a 2-D matrix",
                    shape_str(v.shape())
                ),
            ))
        }
    };
    check_finite(name, &v)?;
    if let Some((r, c)) = shape {
        if m.nrows() != r || m.ncols() != c {
            return Err(invalid(
                "DimensionMismatch",
                format!(
                    "DimensionMismatch: {name} has shape ({}, {}), expected ({r}, {c})",
                    m.nrows(),
                    m.ncols()
                ),
            ));
        }
    }
    Ok(m)
}

/// A square matrix; its order.
pub fn square(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<DMatrix<f64>> {
    let m = matrix(obj, name, None)?;
    if m.nrows() != m.ncols() {
        return Err(invalid(
            "DimensionMismatch",
            format!(
                "DimensionMismatch: {name} has shape ({}, {}), expected a square matrix",
                m.nrows(),
                m.ncols()
            ),
        ));
    }
    Ok(m)
}

/// A finite 1-D vector of length `len` (when given).
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, len: Option<usize>) -> PyResult<DVector<f64>> {
    let a = f64_array(obj, name)?;
    // SAFETY: as in `matrix`.
    let v = unsafe { a.as_array() };
    if v.ndim() != 1 || len.is_some_and(|n| v.len() != n) {
        let want = len.map_or("a 1-D vector".to_string(), |n| format!("({n},)"));
        return Err(invalid(
            "DimensionMismatch",
            format!(
                "DimensionMismatch: {name} has shape {}, expected {want}",
                shape_str(v.shape())
            ),
        ));
    }
    check_finite(name, &v)?;
    Ok(DVector::from_iterator(v.len(), v.iter().copied()))
}

/// Rows of width `width` of a 1-D `(width,)` or 2-D `(N, width)` array, row-major and finite;
/// `None` for a single 1-D argument, `Some(N)` for a batch.
pub struct Rows {
    pub batch: Option<usize>,
    pub data: Vec<f64>,
}

impl Rows {
    pub fn row(&self, i: usize, width: usize) -> &[f64] {
        &self.data[i * width..(i + 1) * width]
    }
}

pub fn rows(obj: &Bound<'_, PyAny>, name: &str, width: usize) -> PyResult<Rows> {
    let a = f64_array(obj, name)?;
    // SAFETY: as in `matrix`.
    let v = unsafe { a.as_array() };
    let bad = || {
        invalid(
            "DimensionMismatch",
            format!(
                "DimensionMismatch: {name} has shape {}, expected ({width},) or (N, {width})",
                shape_str(v.shape())
            ),
        )
    };
    let batch = match v.ndim() {
        1 if v.len() == width => None,
        2 if v.shape()[1] == width => Some(v.shape()[0]),
        _ => return Err(bad()),
    };
    check_finite(name, &v)?;
    let data = match v.as_slice() {
        Some(s) => s.to_vec(),
        None => v.iter().copied().collect(),
    };
    Ok(Rows { batch, data })
}

/// All batch arguments single, or batches of one length.
pub fn same_batch(args: &[(&str, &Rows)]) -> PyResult<Option<usize>> {
    let first = args[0].1.batch;
    for (name, r) in &args[1..] {
        if r.batch != first {
            let d = |b: Option<usize>| {
                b.map_or("a single 1-D sample".to_string(), |n| {
                    format!("a batch of {n}")
                })
            };
            return Err(invalid(
                "DimensionMismatch",
                format!(
                    "DimensionMismatch: {name} is {} but {} is {}",
                    d(r.batch),
                    args[0].0,
                    d(first)
                ),
            ));
        }
    }
    Ok(first)
}

/// A C-ordered copy of `m`.
pub fn mat_out<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = (m.nrows(), m.ncols());
    // SAFETY: a fresh C-ordered array, every element written before it is handed out.
    unsafe {
        let a = PyArray2::<f64>::new(py, [r, c], false);
        let out = a.as_slice_mut().expect("fresh array is contiguous");
        for i in 0..r {
            for j in 0..c {
                out[i * c + j] = m[(i, j)];
            }
        }
        a
    }
}

/// A stack `(len, rows, cols)` of matrices of one shape.
pub fn stack_out<'py>(
    py: Python<'py>,
    ms: &[DMatrix<f64>],
    rows: usize,
    cols: usize,
) -> Bound<'py, PyArray3<f64>> {
    let a = Array3::from_shape_fn((ms.len(), rows, cols), |(k, i, j)| ms[k][(i, j)]);
    PyArray3::from_owned_array(py, a)
}

pub fn vec_out<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// Complex eigenvalues `re + i im` as a complex128 vector.
pub fn eig_out<'py>(py: Python<'py>, re: &[f64], im: &[f64]) -> Bound<'py, PyArray1<Complex64>> {
    let v: Vec<Complex64> = re
        .iter()
        .zip(im)
        .map(|(a, b)| Complex64::new(*a, *b))
        .collect();
    PyArray1::from_vec(py, v)
}

/// Row-major `data` of `n` rows of shape `inner` as `(n, *inner)` (or `inner` when single).
pub fn batch_out<'py>(
    py: Python<'py>,
    batch: Option<usize>,
    inner: &[usize],
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape: Vec<usize> = Vec::with_capacity(inner.len() + 1);
    if let Some(n) = batch {
        shape.push(n);
    }
    shape.extend_from_slice(inner);
    if shape.len() == 1 {
        return Ok(PyArray1::from_vec(py, data).into_any());
    }
    // SAFETY: a fresh C-ordered array of exactly data.len() elements, filled before use.
    unsafe {
        let a = PyArrayDyn::<f64>::new(py, IxDyn(&shape), false);
        a.as_slice_mut()
            .expect("fresh array is contiguous")
            .copy_from_slice(&data);
        Ok(a.into_any())
    }
}

//! NumPy ↔ nalgebra conversion with the binding's argument checks.
//!
//! Accepted: float64 arrays in any memory order (the fast path), and integer or floating arrays,
//! nested sequences and scalars of those (converted to float64, which is exact for them). Refused
//! with `InvalidInput` (`.variant` `InvalidDtype`): bool, complex, object, string and other
//! dtypes. Non-finite entries are refused (`NonFinite`), wrong shapes too (`DimensionMismatch`).
//! Results are fresh C-ordered float64 arrays, written in place by the callers.
//!
//! Reading: a float64 array is read in place through its base pointer and byte strides (any
//! memory order, unaligned allowed); a C-contiguous aligned one as a plain slice, without a copy
//! (the fast path for batches: the rows of an `(N, n)` array are used where NumPy keeps them).
use nalgebra::{DMatrix, DVector};
use numpy::ndarray::IxDyn;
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

/// A float64 array read in place: its base pointer, shape and byte strides (any memory order,
/// any alignment: elements are read unaligned through the strides).
struct View<'a> {
    base: *const u8,
    shape: &'a [usize],
    strides: &'a [isize],
}

impl<'a> View<'a> {
    fn of(a: &'a Bound<'_, PyArrayDyn<f64>>) -> Self {
        View {
            base: a.data().cast_const().cast::<u8>(),
            shape: a.shape(),
            strides: a.strides(),
        }
    }

    /// Element at the multi-index `idx` (one entry per axis, each below its extent).
    fn at(&self, idx: &[usize]) -> f64 {
        let off: isize = idx
            .iter()
            .zip(self.strides)
            .map(|(i, s)| *i as isize * s)
            .sum();
        // SAFETY: `idx` is within the shape (callers), so the offset stays inside the array's
        // buffer, which the array object keeps alive while the view is borrowed from it.
        unsafe { self.base.offset(off).cast::<f64>().read_unaligned() }
    }
}

/// `a`'s elements as one row-major slice when it is C-contiguous and aligned (then no copy is
/// needed), else `None`.
fn c_slice<'a>(a: &'a Bound<'_, PyArrayDyn<f64>>) -> Option<&'a [f64]> {
    let len = a.len();
    if len == 0 {
        return Some(&[]);
    }
    let p = a.data().cast_const();
    if !a.is_c_contiguous() || !p.is_aligned() {
        return None;
    }
    // SAFETY: a C-contiguous, aligned buffer of `len` float64 values owned by `a`. It is only
    // read; Python code could write it concurrently once the GIL is released (as with NumPy's
    // own GIL-releasing functions), which can change the numbers but not the memory in use.
    Some(unsafe { std::slice::from_raw_parts(p, len) })
}

/// Whether every value is finite (a count of all-ones exponents, which vectorizes).
fn all_finite(s: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    s.chunks(1024)
        .all(|c| c.iter().filter(|x| x.to_bits() & EXP == EXP).count() == 0)
}

/// `NonFinite` naming the first non-finite entry of the row-major `data` of `shape`.
fn non_finite(name: &str, shape: &[usize], data: &[f64]) -> PyResult<()> {
    if all_finite(data) {
        return Ok(());
    }
    let flat = data.iter().position(|x| !x.is_finite()).unwrap_or(0);
    let mut idx = vec![0usize; shape.len()];
    let mut rest = flat;
    for (k, n) in shape.iter().enumerate().rev() {
        idx[k] = rest % n.max(&1);
        rest /= n.max(&1);
    }
    Err(invalid(
        "NonFinite",
        format!("NonFinite: {name}{idx:?} is not finite"),
    ))
}

fn shape_str(s: &[usize]) -> String {
    let v: Vec<String> = s.iter().map(|d| d.to_string()).collect();
    format!("({})", v.join(", "))
}

/// `DimensionMismatch: {name} has shape (..), expected {want}`.
fn bad_shape(name: &str, shape: &[usize], want: &str) -> PyErr {
    invalid(
        "DimensionMismatch",
        format!(
            "DimensionMismatch: {name} has shape {}, expected {want}",
            shape_str(shape)
        ),
    )
}

/// A 2-D matrix (a 0-d scalar is 1×1), finite. `shape` (rows, cols) is checked when given.
pub fn matrix(
    obj: &Bound<'_, PyAny>,
    name: &str,
    shape: Option<(usize, usize)>,
) -> PyResult<DMatrix<f64>> {
    let a = f64_array(obj, name)?;
    let v = View::of(&a);
    let (r, c) = match *v.shape {
        [] => (1, 1),
        [r, c] => (r, c),
        _ => return Err(bad_shape(name, v.shape, "a 2-D matrix")),
    };
    let m = match (v.shape.len(), c_slice(&a)) {
        (0, _) => DMatrix::from_element(1, 1, v.at(&[])),
        (_, Some(s)) => DMatrix::from_row_slice(r, c, s),
        _ => DMatrix::from_fn(r, c, |i, j| v.at(&[i, j])),
    };
    if !all_finite(m.as_slice()) {
        let t = m.transpose();
        non_finite(name, v.shape, t.as_slice())?;
    }
    if let Some((er, ec)) = shape {
        if r != er || c != ec {
            return Err(invalid(
                "DimensionMismatch",
                format!("DimensionMismatch: {name} has shape ({r}, {c}), expected ({er}, {ec})"),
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
    let v = View::of(&a);
    if v.shape.len() != 1 || len.is_some_and(|n| v.shape[0] != n) {
        let want = len.map_or("a 1-D vector".to_string(), |n| format!("({n},)"));
        return Err(bad_shape(name, v.shape, &want));
    }
    let out = match c_slice(&a) {
        Some(s) => DVector::from_column_slice(s),
        None => DVector::from_fn(v.shape[0], |i, _| v.at(&[i])),
    };
    non_finite(name, v.shape, out.as_slice())?;
    Ok(out)
}

/// Rows of width `width` of a 1-D `(width,)` or 2-D `(N, width)` float64 array, finite:
/// read in place when the array is C-contiguous float64 (no copy), else copied row-major.
pub struct Rows<'py> {
    /// `None` for a single 1-D argument, `Some(N)` for a batch.
    pub batch: Option<usize>,
    /// Keeps the buffer read in place alive.
    arr: Bound<'py, PyArrayDyn<f64>>,
    copied: Option<Vec<f64>>,
}

impl Rows<'_> {
    /// All rows, row-major (`batch.unwrap_or(1) * width` values).
    pub fn data(&self) -> &[f64] {
        match &self.copied {
            Some(v) => v,
            // `rows` copied whenever this is None
            None => c_slice(&self.arr).unwrap_or(&[]),
        }
    }
}

/// The argument `name` as [`Rows`] of `width`.
pub fn rows<'py>(obj: &Bound<'py, PyAny>, name: &str, width: usize) -> PyResult<Rows<'py>> {
    let arr = f64_array(obj, name)?;
    let v = View::of(&arr);
    let batch = match *v.shape {
        [w] if w == width => None,
        [n, w] if w == width => Some(n),
        _ => {
            let want = format!("({width},) or (N, {width})");
            return Err(bad_shape(name, v.shape, &want));
        }
    };
    let copied = match c_slice(&arr) {
        Some(s) => {
            non_finite(name, v.shape, s)?;
            None
        }
        None => {
            let n = batch.unwrap_or(1);
            let mut out = Vec::with_capacity(n * width);
            match batch {
                None => out.extend((0..width).map(|j| v.at(&[j]))),
                Some(_) => {
                    for i in 0..n {
                        out.extend((0..width).map(|j| v.at(&[i, j])));
                    }
                }
            }
            non_finite(name, v.shape, &out)?;
            Some(out)
        }
    };
    Ok(Rows { batch, arr, copied })
}

/// All batch arguments single, or batches of one length.
pub fn same_batch(args: &[(&str, &Rows<'_>, usize)]) -> PyResult<Option<usize>> {
    let (first_name, first) = (args[0].0, args[0].1.batch);
    for (name, r, _) in &args[1..] {
        if r.batch != first {
            let d = |b: Option<usize>| {
                b.map_or("a single 1-D sample".to_string(), |n| {
                    format!("a batch of {n}")
                })
            };
            return Err(invalid(
                "DimensionMismatch",
                format!(
                    "DimensionMismatch: {name} is {} but {first_name} is {}",
                    d(r.batch),
                    d(first)
                ),
            ));
        }
    }
    Ok(first)
}

/// A fresh C-ordered float64 array of shape `(N, *inner)` (or `inner` when `batch` is None),
/// filled by `fill` with its row-major values (every element must be written).
pub fn array_out<'py>(
    py: Python<'py>,
    batch: Option<usize>,
    inner: &[usize],
    fill: impl FnOnce(&mut [f64]) -> PyResult<()>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape: [usize; 4] = [0; 4];
    let mut nd = 0;
    for d in batch.iter().chain(inner) {
        shape[nd] = *d;
        nd += 1;
    }
    // SAFETY: a fresh, C-ordered (hence contiguous) array, not yet visible to Python; `fill`
    // writes every element before it is handed out (on error it is dropped unseen).
    unsafe {
        let a = PyArrayDyn::<f64>::new(py, IxDyn(&shape[..nd]), false);
        fill(a.as_slice_mut().expect("fresh array is contiguous"))?;
        Ok(a.into_any())
    }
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
    // SAFETY: a fresh C-ordered array, every element written before it is handed out.
    unsafe {
        let a = PyArray3::<f64>::new(py, [ms.len(), rows, cols], false);
        let out = a.as_slice_mut().expect("fresh array is contiguous");
        for (k, m) in ms.iter().enumerate() {
            for i in 0..rows {
                for j in 0..cols {
                    out[(k * rows + i) * cols + j] = m[(i, j)];
                }
            }
        }
        a
    }
}

/// A copy of `v` as a 1-D array.
pub fn vec_out<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// Complex eigenvalues `re + i im` as a complex128 vector.
pub fn eig_out<'py>(py: Python<'py>, re: &[f64], im: &[f64]) -> Bound<'py, PyArray1<Complex64>> {
    // SAFETY: a fresh contiguous array, every element written before it is handed out.
    unsafe {
        let a = PyArray1::<Complex64>::new(py, re.len(), false);
        let out = a.as_slice_mut().expect("fresh array is contiguous");
        for (o, (r, i)) in out.iter_mut().zip(re.iter().zip(im)) {
            *o = Complex64::new(*r, *i);
        }
        a
    }
}

/// Row-major `data` of `n` rows of shape `inner` as `(n, *inner)` (or `inner` when single).
pub fn batch_out<'py>(
    py: Python<'py>,
    batch: Option<usize>,
    inner: &[usize],
    data: &[f64],
) -> PyResult<Bound<'py, PyAny>> {
    array_out(py, batch, inner, |out| {
        out.copy_from_slice(data);
        Ok(())
    })
}

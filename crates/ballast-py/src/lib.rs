//! # ballast-py
//!
//! The `ballast` Python package (distribution `ballast-control`): NumPy in and out, errors as
//! Python exceptions, the conventions of python-control (Riccati, LQR) and Pinocchio (dynamics).
//! This crate only converts and checks arguments; every number comes from the Ballast crates.
//! Built by maturin (`pyproject.toml` beside this file turns on the `extension-module`
//! feature); its tests are the pytest suite in `python/tests/` (`bash python/test.sh`).
//! See `docs/python.md`.
#![allow(clippy::useless_conversion)] // PyO3's macro expansion of PyResult returns

mod control;
mod convert;
mod dynamics;
mod errors;
mod riccati;
mod sim;

use pyo3::prelude::*;

/// The native part of the `ballast` package (`ballast._ballast`); import `ballast` instead.
#[pymodule]
fn _ballast(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // the columns of sweep.csv after the parameter (and sampled) columns, from the simulator
    m.add("SWEEP_COLUMNS", ballast_sim::sweep::COLUMNS.to_vec())?;
    m.add_class::<dynamics::Model>()?;
    m.add_class::<control::Controller>()?;
    m.add_class::<control::Vehicle>()?;
    m.add_function(wrap_pyfunction!(sim::_run, m)?)?;
    m.add_function(wrap_pyfunction!(sim::_check, m)?)?;
    m.add_function(wrap_pyfunction!(sim::_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sim::_shard_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(sim::_sweep_shard, m)?)?;
    m.add_function(wrap_pyfunction!(sim::_sweep_merge, m)?)?;
    m.add_function(wrap_pyfunction!(sim::_samples, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::care, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::dare, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::lqr, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::dlqr, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::lyap, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::dlyap, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::expm, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::c2d, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::dre_c, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::dre_d, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::_bench_care, m)?)?;
    Ok(())
}

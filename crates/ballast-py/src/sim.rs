//! Scenarios from Python: the native halves of `ballast.run`, `compare` and `sweep` (the
//! Python halves in `ballast/_sim.py` turn dicts into scenario text and overrides, and rows
//! into `RunResult`s and tables). Each run is `ballast_sim::setup::run_scenario`, as for
//! `ballast run`; runs release the GIL, sweeps run in parallel on a rayon pool.
use std::path::{Path, PathBuf};

use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{run_scenario, RunSummary};
use ballast_sim::SimError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rayon::prelude::*;

use crate::errors::{invalid, PyResultExt};

/// Where a scenario comes from: a file, or TOML text (relative paths from `base`).
enum Source {
    File(PathBuf),
    Text(String, PathBuf),
}

impl Source {
    fn load(&self, overrides: &[String]) -> Result<Scenario, SimError> {
        match self {
            Source::File(p) => Scenario::from_file(p, overrides),
            Source::Text(t, base) => {
                let mut s = Scenario::parse_str(t, "<dict>", base, overrides)?;
                if s.name.is_empty() {
                    s.name = "scenario".into();
                }
                Ok(s)
            }
        }
    }
}

fn source(scenario: &Bound<'_, PyAny>, is_text: bool) -> PyResult<Source> {
    if is_text {
        let text: String = scenario.extract()?;
        let base = std::env::current_dir().unwrap_or_else(|_| Path::new(".").to_path_buf());
        Ok(Source::Text(text, base))
    } else {
        let p: PathBuf = scenario.extract().map_err(|_| {
            invalid(
                "InvalidOption",
                "InvalidOption: scenario: expected a path or a dict",
            )
        })?;
        Ok(Source::File(p))
    }
}

fn summary_json(s: &RunSummary) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "{}".into())
}

/// One run: `(columns, data (T, W), n, m, summary JSON)`.
#[pyfunction]
#[pyo3(signature = (scenario, is_text, overrides))]
pub fn _run<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    is_text: bool,
    overrides: Vec<String>,
) -> PyResult<Bound<'py, PyTuple>> {
    let src = source(scenario, is_text)?;
    let (names, data, n, m, summary) = py
        .detach(|| -> Result<_, SimError> {
            let s = src.load(&overrides)?;
            let (setup, out, sum) = run_scenario(&s)?;
            let rec = &out.record;
            let mut data = Vec::with_capacity(rec.rows() * rec.width());
            for i in 0..rec.rows() {
                data.extend_from_slice(rec.row(i));
            }
            Ok((
                rec.names().to_vec(),
                data,
                setup.x0.len(),
                setup.plant.input_dim(),
                summary_json(&sum),
            ))
        })
        .py()?;
    let width = names.len();
    let arr = crate::convert::batch_out(py, Some(data.len() / width.max(1)), &[width], data)?;
    (names, arr, n, m, summary).into_pyobject(py)
}

/// Check that every point of a grid parses (nothing runs when one does not).
#[pyfunction]
pub fn _check(
    scenario: &Bound<'_, PyAny>,
    is_text: bool,
    points: Vec<Vec<String>>,
) -> PyResult<()> {
    let src = source(scenario, is_text)?;
    for p in &points {
        src.load(p).py()?;
    }
    Ok(())
}

/// Runs of the grid points (each a list of overrides) on `jobs` threads (0 = all cores):
/// per point `(summary JSON, None)` or `(None, error line)`, in grid order.
#[pyfunction]
#[pyo3(signature = (scenario, is_text, points, jobs=0))]
pub fn _sweep(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    is_text: bool,
    points: Vec<Vec<String>>,
    jobs: usize,
) -> PyResult<Vec<(Option<String>, Option<String>)>> {
    let src = source(scenario, is_text)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| invalid("InvalidOption", format!("InvalidOption: jobs: {e}")))?;
    Ok(py.detach(|| {
        pool.install(|| {
            points
                .par_iter()
                .map(|p| match src.load(p).and_then(|s| run_scenario(&s)) {
                    Ok((_, _, sum)) => (Some(summary_json(&sum)), None),
                    Err(e) => (None, Some(e.to_string())),
                })
                .collect()
        })
    }))
}

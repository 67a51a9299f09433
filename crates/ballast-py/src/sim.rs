//! Scenarios from Python: the native halves of `ballast.run`, `compare` and `sweep` (the
//! Python halves in `ballast/_sim.py` turn dicts into scenario text and overrides, and rows
//! into `RunResult`s and tables). Each run is `ballast_sim::setup::run_scenario`, as for
//! `ballast run`; runs release the GIL, sweeps run in parallel on a rayon pool.
use std::path::{Path, PathBuf};

use ballast_sim::reuse::Reuse;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{run_scenario, RunSummary};
use ballast_sim::sweep;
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
    let arr = crate::convert::batch_out(py, Some(data.len() / width.max(1)), &[width], &data)?;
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
    // one cache per pool thread, as `ballast sweep`'s workers (`ballast_sim::reuse`: the URDF
    // parsed once, models and controllers kept, rows identical to fresh builds)
    let n = pool.current_num_threads().max(1);
    let workers: Vec<std::sync::Mutex<Reuse>> = (0..n)
        .map(|_| std::sync::Mutex::new(Reuse::new()))
        .collect();
    Ok(py.detach(|| {
        pool.install(|| {
            points
                .par_iter()
                .map(|p| {
                    let worker = &workers[rayon::current_thread_index().unwrap_or(0) % n];
                    let res = src.load(p).and_then(|s| match worker.lock() {
                        Ok(mut w) => w.run(&s),
                        // a run that panicked poisoned it: build this one fresh
                        Err(_) => Reuse::fresh().run(&s),
                    });
                    match res {
                        Ok(sum) => (Some(summary_json(&sum)), None),
                        Err(e) => (None, Some(e.to_string())),
                    }
                })
                .collect()
        })
    }))
}

/// The definition of a Python sweep for `ballast_sim::sweep` parts: the scenario (hash of its
/// file's bytes or of its text) and the override lists of every point (hashed), one row per
/// point with the columns `summary` (JSON) and `error`.
fn py_definition(src: &Source, points: &[Vec<String>]) -> PyResult<sweep::Definition> {
    let (name, bytes) = match src {
        Source::File(p) => (
            p.display().to_string(),
            std::fs::read(p).map_err(|e| {
                invalid(
                    "InvalidOption",
                    format!("InvalidOption: scenario {}: {e}", p.display()),
                )
            })?,
        ),
        Source::Text(t, _) => ("<dict>".to_string(), t.as_bytes().to_vec()),
    };
    let grid: String = points.iter().map(|p| p.join("\u{1f}") + "\u{1e}").collect();
    Ok(sweep::Definition {
        ballast: env!("CARGO_PKG_VERSION").into(),
        scenario: name,
        scenario_hash: sweep::fnv64(&bytes),
        set: Vec::new(),
        params: vec![format!("python grid {}", sweep::fnv64(grid.as_bytes()))],
        sample: Vec::new(),
        samples: 1,
        seed: None,
        runs: points.len(),
        columns: vec!["summary".into(), "error".into()],
    })
}

/// `[start, end)` of shard `index` of `count` over `total` runs (`ballast_sim::sweep::shard_bounds`,
/// the slicing of `ballast sweep --shard I/N`).
#[pyfunction]
pub fn _shard_bounds(total: usize, index: usize, count: usize) -> PyResult<(usize, usize)> {
    let r = sweep::shard_bounds(total, index, count)
        .map_err(|e| invalid("InvalidOption", format!("InvalidOption: {e}")))?;
    Ok((r.start, r.end))
}

/// Shard `index` of `count` of the grid (`points`, as for `_sweep`) on `jobs` threads: the text
/// of its part (`ballast_sim::sweep::part_text`; rows: summary JSON, error line).
#[pyfunction]
#[pyo3(signature = (scenario, is_text, points, index, count, jobs=0))]
pub fn _sweep_shard(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    is_text: bool,
    points: Vec<Vec<String>>,
    index: usize,
    count: usize,
    jobs: usize,
) -> PyResult<String> {
    let (start, end) = _shard_bounds(points.len(), index, count)?;
    let src = source(scenario, is_text)?;
    let definition = py_definition(&src, &points)?;
    let t0 = std::time::Instant::now();
    let results = _sweep(py, scenario, is_text, points[start..end].to_vec(), jobs)?;
    let rows: Vec<Vec<String>> = results
        .into_iter()
        .map(|(s, e)| vec![s.unwrap_or_default(), e.unwrap_or_default()])
        .collect();
    let header = sweep::PartHeader {
        format: sweep::PART_FORMAT,
        definition,
        shard: index,
        shards: count,
        start,
        end,
        jobs,
        wall_s: t0.elapsed().as_secs_f64(),
    };
    sweep::part_text(&header, &rows).py()
}

/// Merges the parts of `_sweep_shard` (any order; `ballast_sim::sweep::merge` refuses parts of
/// other grids, duplicate and missing shards): per point `(summary JSON, None)` or
/// `(None, error line)`, in grid order.
#[pyfunction]
pub fn _sweep_merge(parts: Vec<String>) -> PyResult<Vec<(Option<String>, Option<String>)>> {
    let parts = parts
        .iter()
        .enumerate()
        .map(|(i, t)| sweep::parse_part(t, &format!("part {i}")))
        .collect::<Result<Vec<_>, _>>()
        .py()?;
    let merged = sweep::merge(parts).py()?;
    let some = |s: String| (!s.is_empty()).then_some(s);
    Ok(merged
        .rows
        .into_iter()
        .map(|mut r| {
            let e = r.pop().unwrap_or_default();
            let s = r.pop().unwrap_or_default();
            (some(s), some(e))
        })
        .collect())
}

/// The Monte Carlo draws of `ballast sweep --sample KEY=DIST --samples N --seed S`
/// (`ballast_sim::sample`): the sampled keys, and per sample k < `count` its seed, its values
/// and its overrides `KEY=value` (the exact TOML text the CLI applies).
#[pyfunction]
pub fn _samples(specs: Vec<String>, seed: u64, count: usize) -> PyResult<SampleDraws> {
    let keys: Vec<(String, ballast_sim::sample::Dist)> = specs
        .iter()
        .map(|s| ballast_sim::sample::parse_sample(s))
        .collect::<Result<_, _>>()
        .py()?;
    let draws = (0..count as u64)
        .map(|k| {
            let (s, v) = ballast_sim::sample::draw(&keys, seed, k);
            let kv = keys
                .iter()
                .zip(&v)
                .map(|((key, _), x)| format!("{key}={}", ballast_sim::sample::toml_number(*x)))
                .collect();
            (s, v, kv)
        })
        .collect();
    Ok((keys.into_iter().map(|(k, _)| k).collect(), draws))
}

/// What [`_samples`] returns: the keys, and per sample (seed, values, overrides).
type SampleDraws = (Vec<String>, Vec<(u64, Vec<f64>, Vec<String>)>);

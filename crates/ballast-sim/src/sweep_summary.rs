//! The rows of `sweep.csv` ([`record`]) and `sweep_summary.json` of a sweep (`ballast sweep`,
//! `ballast sweep-merge`), accumulated row by row from them ([`Summary`]; see [`crate::sweep`]).
use crate::setup::RunSummary;

/// The columns of `sweep.csv` after the `--param` columns (and, with `--sample`, the sampled
/// keys, `run` and `seed`).
pub const COLUMNS: [&str; 12] = [
    "max_abs_joint_error_rad",
    "final_tip_error_mm",
    "position_error_mm",
    "peak_input_max",
    "saturated_steps",
    "control_steps",
    "fastest_closed_loop_pole",
    "wall_s",
    "failure",
    "failure_time_s",
    "pole_hold_product",
    "warnings",
];

/// The values of [`COLUMNS`] for one run: its summary, or the error that kept it from running
/// (in `failure`, the other columns empty).
pub fn record(res: &Result<RunSummary, String>) -> Vec<String> {
    let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    match res {
        Ok(s) => vec![
            format!("{}", s.max_abs_joint_error_rad),
            o(s.final_tip_error_mm),
            o(s.position_error_mm),
            format!("{}", s.peak_input.iter().fold(0.0f64, |a, b| a.max(*b))),
            s.saturated_steps.to_string(),
            s.control_steps.to_string(),
            o(s.fastest_closed_loop_pole),
            format!("{}", s.wall_s),
            s.failure.clone().unwrap_or_default(),
            o(s.failure_time_s),
            o(s.pole_hold_product),
            s.warnings.join(" | "),
        ],
        Err(e) => {
            let mut v = vec![String::new(); COLUMNS.len()];
            v[8] = e.clone();
            v
        }
    }
}

/// Error columns summarised per grid point in `sweep_summary.json`.
pub const ERROR_COLUMNS: [&str; 3] = [
    "max_abs_joint_error_rad",
    "final_tip_error_mm",
    "position_error_mm",
];

/// Per grid point: its parameter values, runs, failed runs, error values per column.
type PointAcc = (Vec<String>, usize, usize, Vec<Vec<f64>>);

/// `sweep_summary.json`, accumulated row by row (so a sweep need not keep its rows): per grid
/// point (`samples` consecutive rows; its values of the first `n_axes` columns) the runs, the
/// failed runs (a non-empty `failure`) and the p50, p95, p99 and max of every [`ERROR_COLUMNS`]
/// column over the runs that did not fail ([`crate::sample::quantile`]); then the timing fields.
/// Keeps 3 numbers per run and the `--param` values per grid point.
#[derive(Debug, Clone)]
pub struct Summary {
    n_axes: usize,
    samples: usize,
    fail: Option<usize>,
    cols: Vec<Option<usize>>,
    points: Vec<PointAcc>,
    runs: usize,
}

impl Summary {
    /// An empty summary of a sweep with these columns, `n_axes` grid axes first and `samples`
    /// runs per grid point.
    pub fn new(columns: &[String], n_axes: usize, samples: usize) -> Summary {
        let col = |c: &str| columns.iter().position(|x| x == c);
        Summary {
            n_axes,
            samples: samples.max(1),
            fail: col("failure"),
            cols: ERROR_COLUMNS.iter().map(|c| col(c)).collect(),
            points: Vec::new(),
            runs: 0,
        }
    }

    /// Adds the next row (rows come in run order).
    pub fn push(&mut self, row: &[String]) {
        if self.runs.is_multiple_of(self.samples) {
            self.points.push((
                row[..self.n_axes.min(row.len())].to_vec(),
                0,
                0,
                vec![Vec::new(); ERROR_COLUMNS.len()],
            ));
        }
        self.runs += 1;
        let Some(p) = self.points.last_mut() else {
            return;
        };
        p.1 += 1;
        if self.fail.is_some_and(|c| !row[c].is_empty()) {
            p.2 += 1;
            return;
        }
        for (v, c) in p.3.iter_mut().zip(&self.cols) {
            if let Some(x) = c.and_then(|c| row[c].parse::<f64>().ok()) {
                if x.is_finite() {
                    v.push(x);
                }
            }
        }
    }

    /// The JSON, with the timing fields.
    pub fn finish(self, columns: &[String], jobs: usize, wall_s: f64) -> serde_json::Value {
        use crate::sample::quantile;
        let mut groups = Vec::with_capacity(self.points.len());
        for (vals, runs, failed, mut errs) in self.points {
            let params: serde_json::Map<String, serde_json::Value> = columns[..self.n_axes]
                .iter()
                .zip(vals)
                .map(|(k, v)| (k.clone(), serde_json::Value::String(v)))
                .collect();
            let mut cols = serde_json::Map::new();
            for (c, v) in ERROR_COLUMNS.iter().zip(errs.iter_mut()) {
                if v.is_empty() {
                    continue;
                }
                v.sort_by(|a, b| a.total_cmp(b));
                cols.insert(
                    c.to_string(),
                    serde_json::json!({
                        "n": v.len(),
                        "p50": quantile(v, 0.5),
                        "p95": quantile(v, 0.95),
                        "p99": quantile(v, 0.99),
                        "max": v.last(),
                    }),
                );
            }
            groups.push(serde_json::json!({
                "params": params,
                "runs": runs,
                "failed": failed,
                "quantiles": cols,
            }));
        }
        serde_json::json!({
            "samples_per_point": self.samples,
            "jobs": jobs,
            "wall_s": wall_s,
            "runs_per_s": self.runs as f64 / wall_s.max(1e-12),
            "points": groups,
        })
    }

    /// Per grid point, the sorted values of error column `c` (an [`ERROR_COLUMNS`] index)
    /// over the runs that did not fail, with the point's parameter values (for figures).
    pub fn values(&self, c: usize) -> Vec<(Vec<String>, Vec<f64>)> {
        self.points
            .iter()
            .map(|(p, _, _, e)| {
                let mut v = e[c].clone();
                v.sort_by(|a, b| a.total_cmp(b));
                (p.clone(), v)
            })
            .collect()
    }
}

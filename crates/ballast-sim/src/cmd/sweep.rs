//! `ballast sweep SCENARIO.toml --param KEY=V1,V2,... [--jobs N]`
use super::{failed, limits, refused};
use ballast_sim::limits::Work;
use ballast_sim::output::OutDir;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{build, run_scenario};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Run a scenario over a parameter grid in parallel (rayon), with a progress bar on stderr and a
/// CSV of the summaries.
#[derive(clap::Args)]
#[command(
    after_help = "Each --param KEY=V1,V2,... adds a grid axis (the grid is the cartesian \
product). Values are TOML values; separate them with ';' instead of ',' when a value itself \
contains commas, e.g. --param 'controller.R=[0.1,0.1,0.1];[1,1,1]'. Writes <DIR>/sweep.csv. \
Every grid point is validated (keys, budgets, plant, controller) before the first run, with \
progress on stderr (`validating: K/N points`, then `progress: K/N runs` every 10 % off a \
terminal, a bar on one; --quiet silences it). The file is staged in <DIR>/.partial-<pid>/ and \
moved in at the end. Exit status: 0 when the runs were made (diverged runs are results, in the \
failure column), 1 when none could be made, 2 when the input was refused before computing."
)]
pub struct Args {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Grid axis KEY=V1,V2,... (repeatable; optional with --sample).
    #[arg(long, value_name = "KEY=V1,V2,...", required_unless_present = "sample")]
    pub param: Vec<String>,
    /// Monte Carlo: sample KEY from DIST = uniform(a,b) | normal(mu,sigma) | loguniform(a,b)
    /// (repeatable); every grid point gets --samples draws.
    #[arg(long, value_name = "KEY=DIST")]
    pub sample: Vec<String>,
    /// Samples per grid point (with --sample).
    #[arg(long, default_value_t = 100)]
    pub samples: usize,
    /// Seed of the sampling (sample k depends only on the seed and k).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Parallel jobs (default: all cores; capped at the available cores with a warning).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress output on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Output directory (default: results/<scenario>-sweep).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Extra fixed override (applied to every run).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

fn axis(p: &str) -> anyhow::Result<(String, Vec<String>)> {
    let (k, vals) = p
        .split_once('=')
        .ok_or_else(|| anyhow::anyhow!("--param {p:?}: expected KEY=V1,V2,..."))?;
    let sep = if vals.contains(';') { ';' } else { ',' };
    let v: Vec<String> = vals
        .split(sep)
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    if v.is_empty() {
        anyhow::bail!("--param {p:?}: no values");
    }
    Ok((k.trim().to_string(), v))
}

/// The keys that change the work of a run ([`Work::of`]).
const WORK_KEYS: [&str; 9] = [
    "sim.duration",
    "sim.step",
    "sim.control_period",
    "sim.record_period",
    "sim.integrator",
    "controller.kind",
    "controller.sample_time",
    "controller.steps",
    "controller.horizon",
];

/// The overrides of grid point `i` (the last axis varies fastest).
fn point(axes: &[(String, Vec<String>)], mut i: usize) -> Vec<String> {
    let mut kv = vec![String::new(); axes.len()];
    for (a, (k, vals)) in axes.iter().enumerate().rev() {
        kv[a] = format!("{k}={}", vals[i % vals.len()]);
        i /= vals.len();
    }
    kv
}

/// Progress on stderr: a bar on a terminal, else `<what>: K/N <unit>` every 10 %.
struct Progress {
    bar: Option<ProgressBar>,
    done: AtomicUsize,
    total: usize,
    what: &'static str,
    unit: &'static str,
    quiet: bool,
    /// Lines are printed only after this much time (quick phases stay silent, so that an
    /// error is the first stderr line).
    after: Option<Instant>,
}

impl Progress {
    fn new(
        total: usize,
        what: &'static str,
        unit: &'static str,
        quiet: bool,
        delay: Duration,
    ) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let pb = ProgressBar::new(total as u64);
            if let Ok(st) = ProgressStyle::with_template(&format!(
                "{what}: {{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} elapsed, eta {{eta}}"
            )) {
                pb.set_style(st);
            }
            pb
        });
        Progress {
            bar,
            done: AtomicUsize::new(0),
            total,
            what,
            unit,
            quiet,
            after: (!delay.is_zero()).then(|| Instant::now() + delay),
        }
    }

    fn inc(&self) {
        let k = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(pb) = &self.bar {
            pb.inc(1);
        } else if !self.quiet && self.after.is_none_or(|t| Instant::now() >= t) {
            // every 10 %: when k crosses a multiple of total / 10
            let tenth = |k: usize| k * 10 / self.total.max(1);
            if tenth(k) != tenth(k - 1) || k == self.total {
                eprintln!("{}: {k}/{} {}", self.what, self.total, self.unit);
            }
        }
    }

    fn finish(&self) {
        if let Some(pb) = &self.bar {
            pb.finish_and_clear();
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let lim = limits();
    let table = Scenario::read_table(&args.scenario, &lim).map_err(refused)?;
    let base = Scenario::from_table(&table, &args.scenario, &args.set, &lim).map_err(refused)?;
    let axes: Vec<(String, Vec<String>)> = args
        .param
        .iter()
        .map(|p| axis(p))
        .collect::<Result<_, _>>()
        .map_err(refused)?;
    let n_points = axes
        .iter()
        .fold(1u128, |n, (_, v)| n.saturating_mul(v.len() as u128));
    lim.check(
        "grid_points",
        "--param",
        &format!(
            "the grid ({})",
            axes.iter()
                .map(|(k, v)| format!("{} {k}", v.len()))
                .collect::<Vec<_>>()
                .join(" x ")
        ),
        n_points,
    )
    .map_err(refused)?;
    // When no axis changes the work of a run, the total is known now.
    if !axes.iter().any(|(k, _)| WORK_KEYS.contains(&k.as_str())) {
        let w = Work::of(&base);
        lim.check(
            "steps",
            "--param",
            &format!("all {n_points} runs of the sweep"),
            w.steps.saturating_mul(n_points),
        )
        .map_err(refused)?;
    }
    let sampled: Vec<(String, ballast_sim::sample::Dist)> = args
        .sample
        .iter()
        .map(|a| ballast_sim::sample::parse_sample(a))
        .collect::<Result<_, _>>()
        .map_err(refused)?;
    let n_samples = if sampled.is_empty() {
        1
    } else {
        if args.samples == 0 {
            return Err(refused("--samples: must be >= 1"));
        }
        args.samples
    };
    lim.check(
        "grid_points",
        "--samples",
        &format!("{n_points} grid points x {n_samples} samples"),
        n_points.saturating_mul(n_samples as u128),
    )
    .map_err(refused)?;
    let n_points = n_points as usize;
    let n_runs = n_points * n_samples;
    // Run r = point (r / n_samples), sample k = r % n_samples.
    let draw = |r: usize| ballast_sim::sample::draw(&sampled, args.seed, (r % n_samples) as u64);
    let sample_kv = |r: usize| -> Vec<String> {
        if sampled.is_empty() {
            return Vec::new();
        }
        let (_, v) = draw(r);
        sampled
            .iter()
            .zip(v)
            .map(|((k, _), x)| format!("{k}={}", ballast_sim::sample::toml_number(x)))
            .collect()
    };
    let (jobs, jobs_warning) = super::jobs(args.jobs)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(failed)?;
    let overrides = |i: usize| {
        let mut ov = args.set.clone();
        ov.extend(point(&axes, i));
        ov
    };
    // Overrides of run r (its grid point, then its sample's values).
    let run_overrides = |r: usize| {
        let mut ov = overrides(r / n_samples);
        ov.extend(sample_kv(r));
        ov
    };
    // Validate every point (keys, budgets, plant, controller) before the first run.
    let total_steps = AtomicU64::new(0);
    let progress = Progress::new(
        n_points,
        "validating",
        "points",
        args.quiet,
        Duration::from_secs(1),
    );
    let checked: Result<(), anyhow::Error> = pool.install(|| {
        (0..n_points).into_par_iter().try_for_each(|i| {
            // Each grid point is validated with its first sample.
            let ov = run_overrides(i * n_samples);
            let label = || format!("grid point {} ({})", i + 1, point(&axes, i).join(", "));
            let s = Scenario::from_table(&table, &args.scenario, &ov, &lim)
                .map_err(|e| refused(format!("{}: {e}", label())))?;
            let w = Work::of(&s);
            w.check(&s, &lim)
                .map_err(|e| refused(format!("{}: {e}", label())))?;
            let add = u64::try_from(w.steps)
                .unwrap_or(u64::MAX)
                .saturating_mul(n_samples as u64);
            let sum = total_steps
                .fetch_add(add, Ordering::Relaxed)
                .saturating_add(add);
            lim.check("steps", "--param", "all runs of the sweep", sum as u128)
                .map_err(refused)?;
            build(&s).map_err(|e| refused(format!("{}: {e}", label())))?;
            progress.inc();
            Ok(())
        })
    });
    progress.finish();
    checked?;
    if let Some(w) = jobs_warning {
        eprintln!("{w}");
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}-sweep", base.name)));
    let out_dir = OutDir::prepare(&dir).map_err(refused)?;
    let progress = Progress::new(n_runs, "progress", "runs", args.quiet, Duration::ZERO);
    let t_runs = std::time::Instant::now();
    let results: Vec<(Vec<String>, Result<ballast_sim::setup::RunSummary, String>)> =
        pool.install(|| {
            (0..n_runs)
                .into_par_iter()
                .map(|r| {
                    let res = Scenario::from_table(&table, &args.scenario, &run_overrides(r), &lim)
                        .and_then(|s| run_scenario(&s))
                        .map(|(_, _, s)| s)
                        .map_err(|e| e.to_string());
                    progress.inc();
                    (point(&axes, r / n_samples), res)
                })
                .collect()
        });
    let runs_wall = t_runs.elapsed().as_secs_f64();
    progress.finish();
    let path = out_dir.path("sweep.csv");
    let csv_err = |e: csv::Error| failed(format!("Io: {}: {e}", path.display()));
    let mut w = csv::Writer::from_path(&path).map_err(csv_err)?;
    let mut header: Vec<String> = axes.iter().map(|a| a.0.clone()).collect();
    if !sampled.is_empty() {
        header.extend(sampled.iter().map(|(k, _)| k.clone()));
        header.push("run".into());
        header.push("seed".into());
    }
    for h in [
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
    ] {
        header.push(h.into());
    }
    w.write_record(&header).map_err(csv_err)?;
    let (mut n_failed, mut n_error) = (0, 0);
    for (run, (g, r)) in results.iter().enumerate() {
        let mut rec: Vec<String> = g
            .iter()
            .map(|kv| {
                kv.split_once('=')
                    .map(|x| x.1.to_string())
                    .unwrap_or_default()
            })
            .collect();
        if !sampled.is_empty() {
            let (seed, v) = draw(run);
            rec.extend(v.iter().map(|x| ballast_sim::sample::toml_number(*x)));
            rec.push(run.to_string());
            rec.push(seed.to_string());
        }
        let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        match r {
            Ok(s) => {
                if s.failure.is_some() {
                    n_failed += 1;
                }
                rec.extend([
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
                ]);
            }
            Err(e) => {
                n_failed += 1;
                n_error += 1;
                rec.extend(std::iter::repeat_n(String::new(), 8));
                rec.push(e.clone());
                rec.extend(std::iter::repeat_n(String::new(), 3));
            }
        }
        w.write_record(&rec).map_err(csv_err)?;
    }
    w.flush()
        .map_err(|e| failed(format!("Io: {}: {e}", path.display())))?;
    drop(w);
    if !sampled.is_empty() {
        let summary = summary_json(&axes, n_samples, &results, jobs, runs_wall);
        let sp = out_dir.path("sweep_summary.json");
        std::fs::write(&sp, serde_json::to_string_pretty(&summary).map_err(failed)?)
            .map_err(|e| failed(format!("Io: {}: {e}", sp.display())))?;
    }
    let final_path = out_dir.dir().join("sweep.csv");
    out_dir.commit().map_err(failed)?;
    println!(
        "{} runs ({} failed), summaries in {}",
        results.len(),
        n_failed,
        final_path.display()
    );
    if n_error == results.len() {
        return Err(failed(format!(
            "none of the {} runs could be made (see the failure column of {})",
            results.len(),
            final_path.display()
        )));
    }
    Ok(ExitCode::SUCCESS)
}

/// Error columns summarised per grid point (controller) in `sweep_summary.json`.
const ERROR_COLUMNS: [&str; 3] = [
    "max_abs_joint_error_rad",
    "final_tip_error_mm",
    "position_error_mm",
];

/// `sweep_summary.json`: per grid point its `--param` values, runs, failed runs and the p50,
/// p95, p99 and max of every error column over the runs that have it (`ballast_sim::sample`).
fn summary_json(
    axes: &[(String, Vec<String>)],
    n_samples: usize,
    results: &[(Vec<String>, Result<ballast_sim::setup::RunSummary, String>)],
    jobs: usize,
    wall_s: f64,
) -> serde_json::Value {
    use ballast_sim::sample::quantile;
    let mut groups = Vec::new();
    for (i, chunk) in results.chunks(n_samples).enumerate() {
        let params: serde_json::Map<String, serde_json::Value> = point(axes, i)
            .iter()
            .filter_map(|kv| kv.split_once('='))
            .map(|(k, v)| (k.to_string(), serde_json::Value::String(v.to_string())))
            .collect();
        let failed = chunk
            .iter()
            .filter(|(_, r)| r.as_ref().map_or(true, |s| s.failure.is_some()))
            .count();
        let mut cols = serde_json::Map::new();
        for c in ERROR_COLUMNS {
            let mut v: Vec<f64> = chunk
                .iter()
                .filter_map(|(_, r)| r.as_ref().ok())
                .filter(|s| s.failure.is_none())
                .filter_map(|s| match c {
                    "max_abs_joint_error_rad" => Some(s.max_abs_joint_error_rad),
                    "final_tip_error_mm" => s.final_tip_error_mm,
                    _ => s.position_error_mm,
                })
                .filter(|x| x.is_finite())
                .collect();
            if v.is_empty() {
                continue;
            }
            v.sort_by(|a, b| a.total_cmp(b));
            cols.insert(
                c.into(),
                serde_json::json!({
                    "n": v.len(),
                    "p50": quantile(&v, 0.5),
                    "p95": quantile(&v, 0.95),
                    "p99": quantile(&v, 0.99),
                    "max": v.last(),
                }),
            );
        }
        groups.push(serde_json::json!({
            "params": params,
            "runs": chunk.len(),
            "failed": failed,
            "quantiles": cols,
        }));
    }
    serde_json::json!({
        "samples_per_point": n_samples,
        "jobs": jobs,
        "wall_s": wall_s,
        "runs_per_s": results.len() as f64 / wall_s.max(1e-12),
        "points": groups,
    })
}

//! `ballast sweep SCENARIO.toml --param KEY=V1,V2,... [--jobs N]`
use super::progress::Progress;
use super::{failed, limits, refused};
use ballast_sim::limits::Work;
use ballast_sim::output::OutDir;
use ballast_sim::reuse::Reuse;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::build;
use ballast_sim::sweep;
use rayon::prelude::*;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Run a scenario over a parameter grid in parallel (rayon), with a progress bar on stderr and a
/// CSV of the summaries.
#[derive(clap::Args)]
#[command(
    after_help = "Each --param KEY=V1,V2,... adds a grid axis (the grid is the cartesian \
product). Values are TOML values; separate them with ';' instead of ',' when a value itself \
contains commas, e.g. --param 'controller.R=[0.1,0.1,0.1];[1,1,1]'. Writes <DIR>/sweep.csv \
and <DIR>/sweep_summary.json (per grid point: runs, failed runs, p50/p95/p99/max of the error \
columns). With --shard I/N only the I-th of N contiguous slices of the runs (by run index; sizes \
differ by at most one) is made and written to <DIR>/sweep.part-I-of-N.csv; `ballast sweep-merge` \
combines the N parts into what the unsharded sweep writes. Every grid point is validated (keys, budgets, plant, controller) before the first run, with \
progress on stderr (`validating: K/N points`, then `progress: K/N runs` every 10 % off a \
terminal, a bar on one; --quiet silences it). The files are staged in <DIR>/.partial-<pid>/ and \
moved in at the end (a part: written to a temporary file and renamed). Exit status: 0 when the runs were made (diverged runs are results, in the \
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
    /// Build every run from scratch (parse the URDF, build the model and the controller for
    /// each run) instead of reusing them per worker thread; the rows are the same (for checks).
    #[arg(long)]
    pub no_reuse: bool,
    /// Run only the I-th of N deterministic slices of the runs (I from 0) and write
    /// <DIR>/sweep.part-I-of-N.csv; combine the parts with `ballast sweep-merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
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

/// Grid points whose runs meet `runs` (run r is point r / samples), each with its run count there.
fn points_in(runs: &std::ops::Range<usize>, samples: usize) -> Vec<(usize, usize)> {
    if runs.is_empty() {
        return Vec::new();
    }
    (runs.start / samples..=(runs.end - 1) / samples)
        .map(|p| {
            let (a, b) = (p * samples, (p + 1) * samples);
            (p, b.min(runs.end) - a.max(runs.start))
        })
        .collect()
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let lim = limits();
    let shard = args
        .shard
        .as_deref()
        .map(sweep::parse_shard)
        .transpose()
        .map_err(refused)?;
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
    // The runs this invocation makes: all, or the shard's slice.
    let runs = match shard {
        Some((i, n)) => sweep::shard_bounds(n_runs, i, n).map_err(refused)?,
        None => 0..n_runs,
    };
    // When no axis changes the work of a run, the total is known now.
    if !axes.iter().any(|(k, _)| WORK_KEYS.contains(&k.as_str())) {
        let w = Work::of(&base);
        lim.check(
            "steps",
            "--param",
            &format!("all {} runs of the sweep", runs.len()),
            w.steps.saturating_mul(runs.len() as u128),
        )
        .map_err(refused)?;
    }
    let mut columns: Vec<String> = axes.iter().map(|a| a.0.clone()).collect();
    if !sampled.is_empty() {
        columns.extend(sampled.iter().map(|(k, _)| k.clone()));
        columns.push("run".into());
        columns.push("seed".into());
    }
    columns.extend(sweep::COLUMNS.iter().map(|c| c.to_string()));
    let scenario_bytes = std::fs::read(&args.scenario)
        .map_err(|e| refused(format!("Io: {}: {e}", args.scenario.display())))?;
    let definition = sweep::Definition {
        ballast: env!("CARGO_PKG_VERSION").into(),
        scenario: args.scenario.display().to_string(),
        scenario_hash: sweep::fnv64(&scenario_bytes),
        set: args.set.clone(),
        params: axes
            .iter()
            .map(|(k, v)| format!("{k}={}", v.join(";")))
            .collect(),
        sample: sampled.iter().map(|(k, d)| format!("{k}={d}")).collect(),
        samples: n_samples,
        seed: (!sampled.is_empty()).then_some(args.seed),
        runs: n_runs,
        columns: columns.clone(),
    };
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
    // Validate every point the runs meet (keys, budgets, plant, controller) before the first run.
    let total_steps = AtomicU64::new(0);
    let touched = points_in(&runs, n_samples);
    let progress = Progress::new(
        touched.len(),
        "validating",
        "points",
        args.quiet,
        Duration::from_secs(1),
    );
    let checked: Result<(), anyhow::Error> = pool.install(|| {
        touched.par_iter().try_for_each(|&(i, count)| {
            // Each grid point is validated with its first sample in the runs.
            let ov = run_overrides((i * n_samples).max(runs.start));
            let label = || format!("grid point {} ({})", i + 1, point(&axes, i).join(", "));
            let s = Scenario::from_table(&table, &args.scenario, &ov, &lim)
                .map_err(|e| refused(format!("{}: {e}", label())))?;
            let w = Work::of(&s);
            w.check(&s, &lim)
                .map_err(|e| refused(format!("{}: {e}", label())))?;
            let add = u64::try_from(w.steps)
                .unwrap_or(u64::MAX)
                .saturating_mul(count as u64);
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
    // A shard writes its part through a rename of its own (parts of one array share --out);
    // an unsharded sweep stages its files in an OutDir.
    let out_dir = if shard.is_some() {
        std::fs::create_dir_all(&dir)
            .map_err(|e| refused(format!("Io: {} (--out): {e}", dir.display())))?;
        None
    } else {
        Some(OutDir::prepare(&dir).map_err(refused)?)
    };
    let progress = Progress::new(runs.len(), "progress", "runs", args.quiet, Duration::ZERO);
    // Rows are streamed to the CSV in run order, a block of runs at a time (memory stays flat
    // however many runs: only 3 numbers per run are kept, for the summary).
    let body = match (&shard, &out_dir) {
        (Some((i, n)), _) => dir.join(format!(
            ".{}.body-{}-{}",
            sweep::part_name(*i, *n),
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
        )),
        (None, Some(o)) => o.path("sweep.csv"),
        (None, None) => unreachable!("an unsharded sweep has its OutDir"),
    };
    let mut sink = Sink::new(&body, &definition).inspect_err(|_| {
        let _ = std::fs::remove_file(&body);
    })?;
    let t_runs = std::time::Instant::now();
    let (mut n_rows, mut n_failed, mut n_error) = (0usize, 0usize, 0usize);
    let block = jobs * 64;
    // One cache per pool thread (crate `reuse`: the URDF parsed once, models and controllers
    // kept; rows identical to fresh builds). A thread only ever locks its own.
    let workers: Vec<std::sync::Mutex<Reuse>> = (0..jobs)
        .map(|_| {
            std::sync::Mutex::new(if args.no_reuse {
                Reuse::fresh()
            } else {
                Reuse::new()
            })
        })
        .collect();
    let mut start = runs.start;
    while start < runs.end {
        let end = (start + block).min(runs.end);
        let recs: Vec<(Vec<String>, bool, bool)> = pool.install(|| {
            (start..end)
                .into_par_iter()
                .map(|r| {
                    let worker = &workers[rayon::current_thread_index().unwrap_or(0) % jobs];
                    let res = Scenario::from_table(&table, &args.scenario, &run_overrides(r), &lim)
                        .and_then(|s| match worker.lock() {
                            Ok(mut w) => w.run(&s),
                            // a run that panicked poisoned it: build this one fresh
                            Err(_) => Reuse::fresh().run(&s),
                        })
                        .map_err(|e| e.to_string());
                    progress.inc();
                    let mut rec: Vec<String> = point(&axes, r / n_samples)
                        .iter()
                        .map(|kv| {
                            kv.split_once('=')
                                .map(|x| x.1.to_string())
                                .unwrap_or_default()
                        })
                        .collect();
                    if !sampled.is_empty() {
                        let (seed, v) = draw(r);
                        rec.extend(v.iter().map(|x| ballast_sim::sample::toml_number(*x)));
                        rec.push(r.to_string());
                        rec.push(seed.to_string());
                    }
                    let diverged = res.as_ref().is_ok_and(|s| s.failure.is_some());
                    let error = res.is_err();
                    rec.extend(sweep::record(&res));
                    (rec, diverged, error)
                })
                .collect()
        });
        for (rec, diverged, error) in recs {
            n_rows += 1;
            n_failed += usize::from(diverged || error);
            n_error += usize::from(error);
            if let Err(e) = sink.push(&rec) {
                let _ = std::fs::remove_file(&body);
                return Err(e);
            }
        }
        start = end;
    }
    let runs_wall = t_runs.elapsed().as_secs_f64();
    progress.finish();
    let summary = sink.finish().inspect_err(|_| {
        let _ = std::fs::remove_file(&body);
    })?;
    let final_path = match (shard, out_dir) {
        (Some((i, n)), _) => {
            let header = sweep::PartHeader {
                format: sweep::PART_FORMAT,
                definition,
                shard: i,
                shards: n,
                start: runs.start,
                end: runs.end,
                jobs,
                wall_s: runs_wall,
            };
            let r = sweep::finish_part(&dir, &header, &body);
            let _ = std::fs::remove_file(&body);
            r.map_err(failed)?
        }
        (None, Some(out_dir)) => {
            write_summary(&out_dir, &definition, summary, jobs, runs_wall)?;
            let p = out_dir.dir().join("sweep.csv");
            out_dir.commit().map_err(failed)?;
            p
        }
        (None, None) => unreachable!("an unsharded sweep has its OutDir"),
    };
    match shard {
        Some((i, n)) => println!(
            "{n_rows} runs ({n_failed} failed) of shard {i}/{n} (runs {}..{} of {n_runs}), in {}",
            runs.start,
            runs.end,
            final_path.display()
        ),
        None => println!(
            "{n_rows} runs ({n_failed} failed), summaries in {}",
            final_path.display()
        ),
    }
    if n_rows > 0 && n_error == n_rows {
        return Err(failed(format!(
            "none of the {n_rows} runs could be made (see the failure column of {})",
            final_path.display()
        )));
    }
    Ok(ExitCode::SUCCESS)
}

/// The CSV of a sweep written row by row (header first), with its [`sweep::Summary`].
pub struct Sink {
    w: csv::Writer<std::io::BufWriter<std::fs::File>>,
    summary: sweep::Summary,
    path: PathBuf,
}

impl Sink {
    /// Creates `path` and writes the header row of `def`'s columns.
    pub fn new(path: &std::path::Path, def: &sweep::Definition) -> anyhow::Result<Sink> {
        let f = std::fs::File::create(path)
            .map_err(|e| failed(format!("Io: {}: {e}", path.display())))?;
        let mut s = Sink {
            w: csv::Writer::from_writer(std::io::BufWriter::new(f)),
            summary: sweep::Summary::new(&def.columns, def.params.len(), def.samples),
            path: path.to_path_buf(),
        };
        s.w.write_record(&def.columns).map_err(|e| s.err(e))?;
        Ok(s)
    }

    fn err(&self, e: impl std::fmt::Display) -> anyhow::Error {
        failed(format!("Io: {}: {e}", self.path.display()))
    }

    /// Writes the next row (run order).
    pub fn push(&mut self, row: &[String]) -> anyhow::Result<()> {
        self.summary.push(row);
        let r = self.w.write_record(row);
        r.map_err(|e| self.err(e))
    }

    /// Flushes the file; returns the summary.
    pub fn finish(mut self) -> anyhow::Result<sweep::Summary> {
        let r = self.w.flush();
        r.map_err(|e| self.err(e))?;
        Ok(self.summary)
    }
}

/// Writes `sweep.csv` and `sweep_summary.json` of the whole sweep (its rows in run order) into
/// the staging directory: what `sweep-merge` writes (through the same [`Sink`] and
/// [`write_summary`] as the unsharded sweep).
pub fn write_outputs(
    out_dir: &OutDir,
    def: &sweep::Definition,
    rows: &[Vec<String>],
    jobs: usize,
    wall_s: f64,
) -> anyhow::Result<()> {
    let mut sink = Sink::new(&out_dir.path("sweep.csv"), def)?;
    for r in rows {
        sink.push(r)?;
    }
    let summary = sink.finish()?;
    write_summary(out_dir, def, summary, jobs, wall_s)
}

/// Writes `sweep_summary.json` and, for a sampled sweep, the error-distribution figure
/// `sweep_errors.png`/`.svg` (one box per grid point, of `final_tip_error_mm` when the runs
/// have it, else `position_error_mm`, else `max_abs_joint_error_rad`).
pub fn write_summary(
    out_dir: &OutDir,
    def: &sweep::Definition,
    summary: sweep::Summary,
    jobs: usize,
    wall_s: f64,
) -> anyhow::Result<()> {
    if def.samples > 1 {
        let order = [
            (1, "final tip error, mm"),
            (2, "position error, mm"),
            (0, "largest joint error, rad"),
        ];
        if let Some((c, vals, ylabel)) = order.iter().find_map(|&(c, label)| {
            let v = summary.values(c);
            v.iter()
                .any(|(_, x)| !x.is_empty())
                .then_some((c, v, label))
        }) {
            let fig = ballast_sim::sweep_plot::BoxFigure {
                title: format!(
                    "{} per grid point ({} samples each)",
                    sweep::ERROR_COLUMNS[c],
                    def.samples
                ),
                ylabel: ylabel.into(),
                boxes: vals
                    .into_iter()
                    .map(|(p, values)| ballast_sim::sweep_plot::BoxData {
                        label: box_label(&def.columns[..p.len()], &p),
                        values,
                    })
                    .collect(),
            };
            ballast_sim::sweep_plot::box_chart(&out_dir.path("sweep_errors"), &fig)
                .map_err(failed)?;
        }
    }
    let json = summary.finish(&def.columns, jobs, wall_s);
    let sp = out_dir.path("sweep_summary.json");
    std::fs::write(&sp, serde_json::to_string_pretty(&json).map_err(failed)?)
        .map_err(|e| failed(format!("Io: {}: {e}", sp.display())))?;
    Ok(())
}

/// A short label of a grid point: its values, `controller.kind` unquoted and
/// `controller.gravity_compensation` as `+GC` / `no GC`.
fn box_label(keys: &[String], vals: &[String]) -> String {
    if vals.is_empty() {
        return "all runs".into();
    }
    keys.iter()
        .zip(vals)
        .map(|(k, v)| match k.as_str() {
            "controller.gravity_compensation" if v == "true" => "+GC".to_string(),
            "controller.gravity_compensation" if v == "false" => "no GC".to_string(),
            _ => v.trim_matches('"').to_string(),
        })
        .collect::<Vec<_>>()
        .join(" ")
}

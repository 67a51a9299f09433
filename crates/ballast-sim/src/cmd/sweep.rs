//! `ballast sweep SCENARIO.toml --param KEY=V1,V2,... [--jobs N]`
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::run_scenario;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::PathBuf;
use std::process::ExitCode;

/// Run a scenario over a parameter grid in parallel (rayon), with a progress bar on stderr and a
/// CSV of the summaries.
#[derive(clap::Args)]
#[command(
    after_help = "Each --param KEY=V1,V2,... adds a grid axis (the grid is the cartesian \
product). Values are TOML values; separate them with ';' instead of ',' when a value itself \
contains commas, e.g. --param 'controller.R=[0.1,0.1,0.1];[1,1,1]'. Writes <DIR>/sweep.csv."
)]
pub struct Args {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Grid axis KEY=V1,V2,... (repeatable).
    #[arg(long, value_name = "KEY=V1,V2,...", required = true)]
    pub param: Vec<String>,
    /// Parallel jobs (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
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

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let base =
        Scenario::from_file(&args.scenario, &args.set).map_err(|e| anyhow::anyhow!("{e}"))?;
    let axes: Vec<(String, Vec<String>)> = args
        .param
        .iter()
        .map(|p| axis(p))
        .collect::<Result<_, _>>()?;
    let mut grid: Vec<Vec<String>> = vec![vec![]];
    for (k, vals) in &axes {
        grid = grid
            .into_iter()
            .flat_map(|g| {
                vals.iter().map(move |v| {
                    let mut g2 = g.clone();
                    g2.push(format!("{k}={v}"));
                    g2
                })
            })
            .collect();
    }
    // Check every point parses before running anything.
    for g in &grid {
        let mut ov = args.set.clone();
        ov.extend(g.iter().cloned());
        Scenario::from_file(&args.scenario, &ov).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}-sweep", base.name)));
    std::fs::create_dir_all(&dir)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()?;
    let pb = ProgressBar::new(grid.len() as u64);
    pb.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} runs, {elapsed} elapsed, eta {eta}",
    )?);
    let results: Vec<(Vec<String>, Result<ballast_sim::setup::RunSummary, String>)> =
        pool.install(|| {
            grid.par_iter()
                .map(|g| {
                    let mut ov = args.set.clone();
                    ov.extend(g.iter().cloned());
                    let r = Scenario::from_file(&args.scenario, &ov)
                        .and_then(|s| run_scenario(&s))
                        .map(|(_, _, s)| s)
                        .map_err(|e| e.to_string());
                    pb.inc(1);
                    (g.clone(), r)
                })
                .collect()
        });
    pb.finish_and_clear();
    let path = dir.join("sweep.csv");
    let mut w = csv::Writer::from_path(&path)?;
    let mut header: Vec<String> = axes.iter().map(|a| a.0.clone()).collect();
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
    w.write_record(&header)?;
    let mut failed = 0;
    for (g, r) in &results {
        let mut rec: Vec<String> = g
            .iter()
            .map(|kv| {
                kv.split_once('=')
                    .map(|x| x.1.to_string())
                    .unwrap_or_default()
            })
            .collect();
        let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        match r {
            Ok(s) => {
                if s.failure.is_some() {
                    failed += 1;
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
                failed += 1;
                rec.extend(std::iter::repeat_n(String::new(), 8));
                rec.push(e.clone());
                rec.extend(std::iter::repeat_n(String::new(), 3));
            }
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    println!(
        "{} runs ({} failed), summaries in {}",
        results.len(),
        failed,
        path.display()
    );
    Ok(ExitCode::SUCCESS)
}

//! `ballast run SCENARIO.toml [--out DIR] [--json] [--set KEY=VALUE]...`
//!
//! Order: the scenario is read (bounded), validated, checked against the budgets and built (URDF,
//! IK, controller); then the output directory is prepared (created, staging directory); only then
//! the simulation runs. The files are written into `<out>/.partial-<pid>/` and renamed into
//! `<out>` at the end, so a refused or failed command leaves `<out>` as it was.
use super::{failed, limits, refused};
use ballast_sim::limits::Work;
use ballast_sim::output::OutDir;
use ballast_sim::report::{csv_names, run_title, write_run, RunReport};
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{build, run_setup};
use std::path::PathBuf;
use std::process::ExitCode;

/// Run one scenario file: CSV, figures and a summary.
#[derive(clap::Args)]
#[command(
    after_help = "Scenario keys: docs/scenarios.md. Exit status: 0 when the run \
completed, 1 when it failed (diverged, controller failure: the files and the summary are still \
written and report `failure` and `failure_time_s`), 2 when the scenario or the output directory \
was refused before computing (nothing is written). With --json the files are still written."
)]
pub struct Args {
    /// Scenario file (TOML); relative paths inside it are relative to the file.
    pub scenario: PathBuf,
    /// Output directory for CSV, figures and summary.json (default: results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print only the JSON summary on stdout (the content of summary.json); the CSV, the
    /// figures and summary.json are still written to the output directory.
    #[arg(long)]
    pub json: bool,
    /// Override a scenario key, e.g. `--set sim.duration=1 --set controller.kind=lqr`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Skip the figures (CSV and summary only).
    #[arg(long)]
    pub no_figures: bool,
    /// Replay one run of a sampled sweep: `sweep.csv:RUN` applies the `--param` and `--sample`
    /// values of the row whose `run` column is RUN (before any --set).
    #[arg(long, value_name = "SWEEP.CSV:RUN")]
    pub replay: Option<String>,
}

/// The overrides of run `RUN` of a `sweep.csv` (the columns before `run` are scenario keys).
fn replay_overrides(arg: &str) -> anyhow::Result<Vec<String>> {
    let (path, run) = arg
        .rsplit_once(':')
        .ok_or_else(|| refused(format!("--replay {arg:?}: expected SWEEP.CSV:RUN")))?;
    let run: usize = run
        .trim()
        .parse()
        .map_err(|_| refused(format!("--replay {arg:?}: RUN must be a run index")))?;
    let mut rd =
        csv::Reader::from_path(path).map_err(|e| refused(format!("--replay: {path}: {e}")))?;
    let header = rd
        .headers()
        .map_err(|e| refused(format!("--replay: {path}: {e}")))?
        .clone();
    let idx = header.iter().position(|h| h == "run").ok_or_else(|| {
        refused(format!(
            "--replay: {path} has no `run` column (only sampled sweeps can be replayed)"
        ))
    })?;
    for rec in rd.records() {
        let rec = rec.map_err(|e| refused(format!("--replay: {path}: {e}")))?;
        if rec.get(idx).and_then(|v| v.parse::<usize>().ok()) == Some(run) {
            return Ok(header
                .iter()
                .zip(rec.iter())
                .take(idx)
                .map(|(k, v)| format!("{k}={v}"))
                .collect());
        }
    }
    Err(refused(format!("--replay: {path} has no run {run}")))
}

/// Reads, validates and budget-checks a scenario (everything that needs no plant).
pub fn load(path: &std::path::Path, set: &[String]) -> anyhow::Result<Scenario> {
    let scen = Scenario::from_file_limited(path, set, &limits()).map_err(refused)?;
    Work::of(&scen)
        .check(&scen, &scen.limits)
        .map_err(refused)?;
    Ok(scen)
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut set = match &args.replay {
        Some(r) => replay_overrides(r)?,
        None => Vec::new(),
    };
    set.extend(args.set.iter().cloned());
    let scen = load(&args.scenario, &set)?;
    let mut setup = build(&scen).map_err(refused)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&scen.name));
    let out_dir = OutDir::prepare(&dir).map_err(refused)?;
    let (out, summary) = run_setup(&mut setup).map_err(failed)?;
    write_run(
        out_dir.staging(),
        "run",
        &run_title(&scen.name, &scen.controller),
        &setup,
        &out,
        !args.no_figures,
    )
    .map_err(failed)?;
    let names = csv_names(&setup, &out);
    let report = RunReport::new(&setup, &summary, &names);
    let json = serde_json::to_string_pretty(&report).map_err(failed)?;
    out_dir
        .write("summary.json", json.as_bytes())
        .map_err(failed)?;
    let files = out_dir.commit().map_err(failed)?;
    if let Some(f) = &summary.failure {
        eprintln!("error: run failed: {f}");
    }
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    if args.json {
        println!("{json}");
    } else {
        println!("scenario   {} ({})", scen.name, summary.controller);
        println!(
            "time       {:.3} s simulated in {:.3} s",
            summary.final_time_s, summary.wall_s
        );
        println!("max |e_q|  {:.3e}", summary.max_abs_joint_error_rad);
        if let Some(v) = summary.final_tip_error_mm {
            println!("tip error  {v:.4} mm");
        }
        if let Some(v) = summary.position_error_mm {
            println!("pos error  {v:.3} mm");
        }
        println!(
            "saturated  {} of {} control steps",
            summary.saturated_steps, summary.control_steps
        );
        println!("files      {} in {}", files.len(), dir.display());
    }
    if summary.failure.is_some() {
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

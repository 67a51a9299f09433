//! `ballast run SCENARIO.toml [--out DIR] [--json] [--set KEY=VALUE]...`
use anyhow::Context;
use ballast_sim::report::write_run;
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::run_scenario;
use std::path::PathBuf;
use std::process::ExitCode;

/// Run one scenario file: CSV, figures and a summary.
#[derive(clap::Args)]
#[command(
    after_help = "Scenario keys: docs/scenarios.md. Exit status: 0 when the run completed, 1 when \
it failed (the summary still reports `failure` and `failure_time_s`), 2 on a bad scenario."
)]
pub struct Args {
    /// Scenario file (TOML); relative paths inside it are relative to the file.
    pub scenario: PathBuf,
    /// Output directory for CSV, figures and summary.json (default: results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print only the JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Override a scenario key, e.g. `--set sim.duration=1 --set controller.kind=lqr`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Skip the figures (CSV and summary only).
    #[arg(long)]
    pub no_figures: bool,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let scen =
        Scenario::from_file(&args.scenario, &args.set).map_err(|e| anyhow::anyhow!("{e}"))?;
    let (setup, out, summary) = run_scenario(&scen).map_err(|e| anyhow::anyhow!("{e}"))?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&scen.name));
    let files = write_run(&dir, "run", &scen.name, &setup, &out, !args.no_figures)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let json = serde_json::to_string_pretty(&summary)?;
    std::fs::write(dir.join("summary.json"), &json)
        .with_context(|| format!("writing {}", dir.join("summary.json").display()))?;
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
    if let Some(f) = &summary.failure {
        eprintln!("error: run failed: {f}");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

//! `ballast compare SCENARIO.toml --controllers sdre,sddre,lqr,pd-gravity [--out DIR]`
use ballast_sim::plot::{line_chart, LineFigure, Series};
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{run_scenario, RunSummary};
use std::path::PathBuf;
use std::process::ExitCode;

/// Run one scenario under several controllers, each with and without gravity compensation; an
/// overlay figure per signal and a table.
#[derive(clap::Args)]
#[command(
    after_help = "Controller kinds: lqr, dlqr, sdre, sddre, dsdre, pd-gravity, \
computed-torque. Keys a kind needs and the scenario lacks take defaults (F = Q, horizon = \
sim.duration; dlqr/dsdre need controller.sample_time or steps). Writes <DIR>/<kind>_<gc|nogc>.csv, \
<DIR>/compare_<signal>.{png,svg}, <DIR>/compare.csv and <DIR>/compare.json."
)]
pub struct Args {
    /// Scenario file.
    pub scenario: PathBuf,
    /// Comma-separated controller kinds.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "sdre,sddre,lqr,pd-gravity"
    )]
    pub controllers: Vec<String>,
    /// Output directory (default: results/<scenario>-compare).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scenario key (applied to every run).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print the summaries as JSON on stdout (table to stderr).
    #[arg(long)]
    pub json: bool,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let base =
        Scenario::from_file(&args.scenario, &args.set).map_err(|e| anyhow::anyhow!("{e}"))?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}-compare", base.name)));
    std::fs::create_dir_all(&dir)?;
    let mut runs: Vec<(String, RunSummary, ballast_sim::sim::SimOutcome)> = Vec::new();
    let mut names_sig: Vec<String> = Vec::new();
    for kind in &args.controllers {
        for gc in [true, false] {
            let mut ov = args.set.clone();
            ov.push(format!("controller.kind=\"{kind}\""));
            ov.push(format!("controller.gravity_compensation={gc}"));
            let s = Scenario::from_file(&args.scenario, &ov).map_err(|e| anyhow::anyhow!("{e}"))?;
            let label = format!("{kind}{}", if gc { "+gc" } else { " no-gc" });
            let (setup, out, sum) =
                run_scenario(&s).map_err(|e| anyhow::anyhow!("{label}: {e}"))?;
            // Keys meant for other kinds are expected here (one file, several kinds).
            for w in sum
                .warnings
                .iter()
                .filter(|w| !w.contains("has no effect with kind"))
            {
                eprintln!("warning: {label}: {w}");
            }
            let file = dir.join(format!("{kind}_{}.csv", if gc { "gc" } else { "nogc" }));
            out.record
                .write_csv(&file)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            if names_sig.is_empty() {
                names_sig = setup
                    .state_names
                    .iter()
                    .take(setup.x0.len() / 2)
                    .cloned()
                    .collect();
                names_sig.extend((0..setup.plant.input_dim()).map(|i| format!("u{i}")));
            }
            runs.push((label, sum, out));
        }
    }
    if !args.no_figures {
        for sig in &names_sig {
            let mut fig = LineFigure {
                title: format!("{}: {sig}", base.name),
                xlabel: "t [s]".into(),
                ylabel: sig.clone(),
                ..Default::default()
            };
            for (label, _, out) in &runs {
                let t = out.record.column_by_name("t");
                let y = out.record.column_by_name(sig);
                fig.series.push(if label.contains("no-gc") {
                    Series::dashed(label.clone(), t, y)
                } else {
                    Series::new(label.clone(), t, y)
                });
            }
            line_chart(&dir.join(format!("compare_{sig}")), &fig)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
    }
    let mut table = String::new();
    table += &format!(
        "{:<22} {:>14} {:>14} {:>12} {:>10} {:>10}  failure\n",
        "controller", "max|e_q|", "tip/pos [mm]", "peak |u|", "sat steps", "wall [s]"
    );
    let mut w = csv::Writer::from_path(dir.join("compare.csv"))?;
    w.write_record([
        "controller",
        "max_abs_joint_error_rad",
        "tip_or_position_error_mm",
        "peak_input_max",
        "saturated_steps",
        "control_steps",
        "fastest_closed_loop_pole",
        "wall_s",
        "failure",
    ])?;
    for (label, s, _) in &runs {
        let tip = s.final_tip_error_mm.or(s.position_error_mm);
        let peak = s.peak_input.iter().fold(0.0f64, |a, b| a.max(*b));
        table += &format!(
            "{:<22} {:>14.3e} {:>14} {:>12.3} {:>10} {:>10.3}  {}\n",
            label,
            s.max_abs_joint_error_rad,
            tip.map_or("-".into(), |v| format!("{v:.3}")),
            peak,
            s.saturated_steps,
            s.wall_s,
            s.failure.as_deref().unwrap_or("-")
        );
        w.write_record([
            label.clone(),
            format!("{}", s.max_abs_joint_error_rad),
            tip.map_or(String::new(), |v| format!("{v}")),
            format!("{peak}"),
            s.saturated_steps.to_string(),
            s.control_steps.to_string(),
            s.fastest_closed_loop_pole
                .map_or(String::new(), |v| format!("{v}")),
            format!("{}", s.wall_s),
            s.failure.clone().unwrap_or_default(),
        ])?;
    }
    w.flush()?;
    let sums: Vec<&RunSummary> = runs.iter().map(|r| &r.1).collect();
    let json = serde_json::to_string_pretty(&sums)?;
    std::fs::write(dir.join("compare.json"), &json)?;
    if args.json {
        eprint!("{table}");
        println!("{json}");
    } else {
        print!("{table}");
        println!("files in {}", dir.display());
    }
    Ok(ExitCode::SUCCESS)
}

//! `ballast compare SCENARIO.toml --controllers sdre,sddre,lqr,pd-gravity [--out DIR]`
use super::{failed, limits, refused};
use ballast_sim::limits::Work;
use ballast_sim::output::OutDir;
use ballast_sim::plot::{line_chart, robust_limits, LineFigure, Series};
use ballast_sim::report::{csv_table, error_norm};
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::{build, run_setup, PlantInfo, RunSummary};
use std::path::PathBuf;
use std::process::ExitCode;

/// Run one scenario under several controllers, each with and without gravity compensation; an
/// overlay figure per signal and a table.
#[derive(clap::Args)]
#[command(
    after_help = "Controller kinds: lqr, dlqr, sdre, sddre, dsdre, pd-gravity, \
computed-torque. Keys a kind needs and the scenario lacks take defaults (F = Q, horizon = \
sim.duration; dlqr/dsdre need controller.sample_time or steps). Writes <DIR>/<kind>_<gc|nogc>.csv, \
<DIR>/compare_<signal>.{png,svg} (q_i, u_i, error_norm), <DIR>/compare.csv and <DIR>/compare.json. Every controller \
is validated and built before the first run; the files are staged in <DIR>/.partial-<pid>/ and \
moved in at the end, so a refused or failed comparison leaves <DIR> as it was. Each distinct \
warning is printed once, naming the runs it applies to when not all. Exit status: 0 when the runs \
were made (a diverged run is a result, also when every run diverged: reported in the table and \
marked in the figures, whose y-limits come from the runs that did not diverge), 1 when a run \
could not be made or the files not written, 2 when the input was refused before computing. With \
--json the files are still written."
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
    let lim = limits();
    let table = Scenario::read_table(&args.scenario, &lim).map_err(refused)?;
    let base = Scenario::from_table(&table, &args.scenario, &args.set, &lim).map_err(refused)?;
    // Validate and build every run before the first simulation; the budgets count them all.
    let mut seen = std::collections::BTreeSet::new();
    let mut planned = Vec::new();
    let (mut steps, mut rows) = (0u128, 0u128);
    for kind in &args.controllers {
        if !seen.insert(kind.as_str()) {
            return Err(refused(format!("--controllers: {kind:?} is listed twice")));
        }
        for gc in [true, false] {
            let mut ov = args.set.clone();
            ov.push(format!("controller.kind={}", toml_string(kind)));
            ov.push(format!("controller.gravity_compensation={gc}"));
            let label = format!("{kind}{}", if gc { "+gc" } else { " no-gc" });
            let s = Scenario::from_table(&table, &args.scenario, &ov, &lim)
                .map_err(|e| refused(format!("--controllers {kind}: {e}")))?;
            let w = Work::of(&s);
            w.check(&s, &lim)
                .map_err(|e| refused(format!("{label}: {e}")))?;
            steps = steps.saturating_add(w.steps);
            rows = rows.saturating_add(w.rows);
            lim.check(
                "steps",
                "--controllers",
                "all runs of the comparison",
                steps,
            )
            .map_err(refused)?;
            lim.check(
                "rows",
                "--controllers",
                "recording all runs of the comparison",
                rows,
            )
            .map_err(refused)?;
            let setup = build(&s).map_err(|e| refused(format!("{label}: {e}")))?;
            planned.push((kind.clone(), gc, label, setup));
        }
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}-compare", base.name)));
    let out_dir = OutDir::prepare(&dir).map_err(refused)?;
    let mut runs: Vec<(String, RunSummary, ballast_sim::sim::SimOutcome)> = Vec::new();
    let (mut errs, mut err_label) = (Vec::new(), "");
    let mut names_sig: Vec<String> = Vec::new();
    // Each distinct warning once, with the runs it was raised in (in order).
    let mut warnings: Vec<(String, Vec<String>)> = Vec::new();
    let mut first_setup = None;
    for (kind, gc, label, mut setup) in planned {
        let (out, sum) = run_setup(&mut setup).map_err(|e| failed(format!("{label}: {e}")))?;
        // Keys meant for other kinds are expected here (one file, several kinds).
        for w in sum
            .warnings
            .iter()
            .filter(|w| !w.contains("has no effect with kind"))
        {
            match warnings.iter_mut().find(|(t, _)| t == w) {
                Some((_, labels)) => labels.push(label.clone()),
                None => warnings.push((w.clone(), vec![label.clone()])),
            }
        }
        let file = out_dir.path(&format!("{kind}_{}.csv", if gc { "gc" } else { "nogc" }));
        csv_table(&setup, &out).write_csv(&file).map_err(failed)?;
        if names_sig.is_empty() {
            names_sig = setup
                .state_names
                .iter()
                .take(setup.x0.len() / 2)
                .cloned()
                .collect();
            names_sig.extend((0..setup.plant.input_dim()).map(|i| format!("u{i}")));
        }
        let err = error_norm(&setup, &out);
        runs.push((label, sum, out));
        errs.push(err.0);
        if first_setup.is_none() {
            err_label = err.1;
            first_setup = Some(setup);
        }
    }
    let dir = out_dir.staging().to_path_buf();
    if !args.no_figures {
        let kinds = args.controllers.join(", ");
        let title = format!("{} \u{2014} {kinds}, each + GC and no GC", base.name);
        // A diverged run's curve leaves the plot: its values are drawn on the limit.
        let legend = |label: &str, s: &RunSummary| match &s.failure {
            None => label.to_string(),
            Some(f) => {
                let what = if f.to_lowercase().contains("diverge") {
                    "diverged"
                } else {
                    "failed"
                };
                match s.failure_time_s {
                    Some(t) => format!("{label} ({what} at {t:.3} s)"),
                    None => format!("{label} ({what})"),
                }
            }
        };
        let joint_names = first_setup.as_ref().and_then(|s| match &s.info {
            PlantInfo::Arm { model, .. } => Some(model.joint_names().to_vec()),
            PlantInfo::Vehicle { .. } | PlantInfo::Aerial(_) => None,
        });
        for sig in &names_sig {
            let ys: Vec<Vec<f64>> = runs
                .iter()
                .map(|(_, _, out)| out.record.column_by_name(sig))
                .collect();
            let kept: Vec<&[f64]> = runs
                .iter()
                .zip(&ys)
                .filter(|((_, s, _), _)| s.failure.is_none())
                .map(|(_, y)| y.as_slice())
                .collect();
            let all: Vec<&[f64]> = ys.iter().map(|y| y.as_slice()).collect();
            let joint = sig
                .strip_prefix('q')
                .or_else(|| sig.strip_prefix('u'))
                .and_then(|i| i.parse::<usize>().ok())
                .and_then(|i| joint_names.as_ref()?.get(i).cloned());
            let what = match joint {
                Some(j) => format!("{sig} ({j})"),
                None => sig.clone(),
            };
            let mut fig = LineFigure {
                title: format!("{title}: {what}"),
                xlabel: "t [s]".into(),
                ylabel: sig.clone(),
                y_limits: robust_limits(&kept, &all),
                ..Default::default()
            };
            for ((label, s, out), y) in runs.iter().zip(ys) {
                let t = out.record.column_by_name("t");
                let l = legend(label, s);
                fig.series.push(if label.contains("no-gc") {
                    Series::dashed(l, t, y)
                } else {
                    Series::new(l, t, y)
                });
            }
            line_chart(&dir.join(format!("compare_{sig}")), &fig).map_err(failed)?;
        }
        // The error norms on a log axis; diverged runs clipped a decade above the others.
        let kept_max = runs
            .iter()
            .zip(&errs)
            .filter(|((_, s, _), _)| s.failure.is_none())
            .flat_map(|(_, e)| e.iter().copied())
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold(None, |m: Option<(f64, f64)>, v| {
                Some(m.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))))
            });
        let any_failed = runs.iter().any(|r| r.1.failure.is_some());
        let mut fig = LineFigure {
            title: format!("{title}: error norm"),
            xlabel: "t [s]".into(),
            ylabel: err_label.into(),
            log_y: true,
            y_limits: kept_max.filter(|_| any_failed).map(|(lo, hi)| {
                let hi = 10f64.powf((hi * 10.0).log10().ceil());
                let lo = 10f64.powf(lo.max(hi * 1e-15).log10().floor());
                (lo * 0.999, hi * 1.001)
            }),
            ..Default::default()
        };
        for ((label, s, out), e) in runs.iter().zip(&errs) {
            let t = out.record.column_by_name("t");
            let l = legend(label, s);
            fig.series.push(if label.contains("no-gc") {
                Series::dashed(l, t, e.clone())
            } else {
                Series::new(l, t, e.clone())
            });
        }
        line_chart(&dir.join("compare_error_norm"), &fig).map_err(failed)?;
    }
    let mut table = String::new();
    table += &format!(
        "{:<22} {:>14} {:>14} {:>12} {:>10} {:>10}  failure\n",
        "controller", "max|e_q|", "tip/pos [mm]", "peak |u|", "sat steps", "wall [s]"
    );
    let csv_path = dir.join("compare.csv");
    let csv_err = |e: csv::Error| failed(format!("Io: {}: {e}", csv_path.display()));
    let mut w = csv::Writer::from_path(&csv_path).map_err(csv_err)?;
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
    ])
    .map_err(csv_err)?;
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
        ])
        .map_err(csv_err)?;
    }
    w.flush()
        .map_err(|e| failed(format!("Io: {}: {e}", csv_path.display())))?;
    drop(w);
    let sums: Vec<&RunSummary> = runs.iter().map(|r| &r.1).collect();
    let json = serde_json::to_string_pretty(&sums).map_err(failed)?;
    out_dir
        .write("compare.json", json.as_bytes())
        .map_err(failed)?;
    let dir = out_dir.dir().to_path_buf();
    let files = out_dir.commit().map_err(failed)?;
    for (w, labels) in &warnings {
        if labels.len() == runs.len() {
            eprintln!("warning: {w}");
        } else {
            eprintln!("warning ({}): {w}", labels.join(", "));
        }
    }
    if args.json {
        eprint!("{table}");
        println!("{json}");
    } else {
        print!("{table}");
        println!("files {} in {}", files.len(), dir.display());
    }
    // A diverged run is a result (also when every run diverged, as in `sweep`): exit 0; a run
    // that could not be made exits 1 above.
    Ok(ExitCode::SUCCESS)
}

/// `kind` as a TOML string literal (for the override).
fn toml_string(kind: &str) -> String {
    toml::Value::String(kind.to_string()).to_string()
}

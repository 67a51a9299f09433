//! The `ballast` command: thin clap front end over the Ballast crates.
//!
//! Each subcommand lives in `cmd/<name>.rs` and owns its `Args`; numerical work stays in the
//! library crates, I/O helpers in `ballast_sim`. Exit status: 0 done, 1 the computation failed,
//! 2 the input was refused before computing (see `cmd`).
// The `///` comments on clap arguments are `--help` text, written for a terminal
// (`<scenario>`, `[sim]`), not rustdoc markup.
#![allow(rustdoc::invalid_html_tags, rustdoc::broken_intra_doc_links)]

mod cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ballast",
    version,
    about = "Gravity-compensated optimal control of multibody systems",
    after_help = concat!(
        "Exit status: 0 done (compare/sweep: also when some runs diverged), 1 the computation \
failed, 2 the input was refused before computing.\n\n",
        "Budgets (--limit NAME=VALUE, any subcommand, checked before any work): steps = 1e8 \
(integration steps + control updates, + N per dsdre update, summed over all runs), rows = 1e7 \
(recorded rows; riccati gain matrices; dynamics samples), grid_points = 1e6 (sweep runs), horizon \
= 1e6 (discrete horizon N), matrix_size = 2000 (largest matrix dimension: 2 x dof, Riccati n), \
input_bytes = 256MiB (per input file or stdin; JSON inputs at most input_bytes/16 values). \
VALUE: an integer, 1e8, or a size such as 64MiB."
    )
)]
struct Cli {
    /// Work budget NAME=VALUE (steps, rows, grid_points, horizon, matrix_size, input_bytes;
    /// repeatable; see below).
    #[arg(long = "limit", value_name = "NAME=VALUE", global = true)]
    limit: Vec<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Rigid-body dynamics (M, g, C, nle, rnea, aba, tip placement) of a URDF model on JSON samples.
    Dynamics(cmd::dynamics::Args),
    /// Solve one Riccati / Lyapunov / expm / finite-horizon case given as JSON.
    Riccati(cmd::riccati::Args),
    /// Run one scenario file.
    Run(cmd::run::Args),
    /// Reproduce the paper's two simulations, with figures and a table.
    Repro(cmd::repro::Args),
    /// Run one scenario under several controllers and both gravity settings.
    Compare(cmd::compare::Args),
    /// Run a scenario over a parameter grid in parallel.
    Sweep(cmd::sweep::Args),
    /// Merge the parts of a sharded sweep (`sweep --shard I/N`) into its CSV and summary.
    SweepMerge(cmd::sweep_merge::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let mut limits = ballast_sim::limits::Limits::default();
    for l in &cli.limit {
        if let Err(e) = limits.set(l) {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    cmd::set_limits(limits);
    let result = match cli.command {
        Command::Dynamics(a) => cmd::dynamics::run(a),
        Command::Riccati(a) => cmd::riccati::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Repro(a) => cmd::repro::run(a),
        Command::Compare(a) => cmd::compare::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::SweepMerge(a) => cmd::sweep_merge::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            // The first stderr line is `error: ...`; a message may continue on the lines below
            // (a TOML caret diagram).
            let code = e.downcast_ref::<cmd::Coded>().map_or(2, |c| c.code);
            let msg = format!("{e:#}");
            let msg = msg.trim_end();
            if msg.starts_with("error: ") {
                eprintln!("{msg}");
            } else {
                eprintln!("error: {msg}");
            }
            ExitCode::from(code)
        }
    }
}

//! The `ballast` command: thin clap front end over the Ballast crates.
//!
//! Each subcommand lives in `cmd/<name>.rs` and owns its `Args`; numerical work stays in the
//! library crates, I/O helpers in `ballast_sim`.

mod cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ballast",
    version,
    about = "Gravity-compensated optimal control of multibody systems"
)]
struct Cli {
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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Dynamics(a) => cmd::dynamics::run(a),
        Command::Riccati(a) => cmd::riccati::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Repro(a) => cmd::repro::run(a),
        Command::Compare(a) => cmd::compare::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            // One line on stderr; each subcommand formats its own `error: ...` line
            // (see the issue formats), so print the chain flattened on one line.
            let msg = format!("{e:#}").replace('\n', " ");
            if msg.starts_with("error: ") {
                eprintln!("{msg}");
            } else {
                eprintln!("error: {msg}");
            }
            ExitCode::FAILURE
        }
    }
}

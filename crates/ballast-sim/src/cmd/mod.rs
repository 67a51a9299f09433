//! One module per subcommand. Each exposes `Args` (clap) and `run(Args) -> anyhow::Result<ExitCode>`.
pub mod compare;
pub mod dynamics;
pub mod repro;
pub mod riccati;
pub mod run;
pub mod sweep;

//! One module per subcommand. Each exposes `Args` (clap) and `run(Args) -> anyhow::Result<ExitCode>`.
//!
//! Exit status (every subcommand): 0 = done (for `compare`/`sweep` also when some runs diverged:
//! a divergence is a result), 1 = the computation failed (a run failed, a solver failed, a result
//! was not finite, an output could not be written), 2 = the input was refused before computing
//! (command line, files, keys, budgets, output directory). An error returned by `run` exits 2
//! unless it was made by [`failed`].
pub mod compare;
pub mod dynamics;
pub mod progress;
pub mod repro;
pub mod riccati;
pub mod run;
pub mod sweep;
pub mod sweep_merge;

use ballast_sim::limits::Limits;
use std::sync::OnceLock;

static LIMITS: OnceLock<Limits> = OnceLock::new();

/// Installs the `--limit` budgets (once, from `main`).
pub fn set_limits(l: Limits) {
    let _ = LIMITS.set(l);
}

/// The budgets of this invocation.
pub fn limits() -> Limits {
    LIMITS.get().copied().unwrap_or_default()
}

/// An error with its exit status.
#[derive(Debug)]
pub struct Coded {
    /// 1 or 2.
    pub code: u8,
    /// The message (its first line is printed after `error: `).
    pub msg: String,
}

impl std::fmt::Display for Coded {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(&self.msg)
    }
}

impl std::error::Error for Coded {}

/// The computation failed: exit 1.
pub fn failed(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::Error::new(Coded {
        code: 1,
        msg: e.to_string(),
    })
}

/// The input was refused: exit 2.
pub fn refused(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::Error::new(Coded {
        code: 2,
        msg: e.to_string(),
    })
}

/// Caps `--jobs` at the available cores; `None` = all cores. Returns the count and, when capped,
/// the warning to print (after validation, so that an error stays the first stderr line).
pub fn jobs(requested: Option<usize>) -> anyhow::Result<(usize, Option<String>)> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match requested {
        None => Ok((cores, None)),
        Some(0) => Err(refused("--jobs: expected at least 1, got 0")),
        Some(j) if j > cores => Ok((
            cores,
            Some(format!(
                "warning: --jobs {j} is more than the {cores} available cores; using {cores}"
            )),
        )),
        Some(j) => Ok((j, None)),
    }
}

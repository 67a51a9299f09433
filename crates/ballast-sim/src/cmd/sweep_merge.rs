//! `ballast sweep-merge PART... --out DIR`: the parts of a sharded sweep into its `sweep.csv`
//! and `sweep_summary.json` (`ballast_sim::sweep`).
use super::{limits, refused};
use ballast_sim::output::OutDir;
use ballast_sim::sweep;
use std::path::PathBuf;
use std::process::ExitCode;

/// Merge the parts of `ballast sweep --shard I/N` into the sweep's CSV and summary.
#[derive(clap::Args)]
#[command(
    after_help = "PART... are the sweep.part-I-of-N.csv files of `ballast sweep --shard I/N` \
(any order; a shell glob such as parts/sweep.part-*-of-100.csv). Writes <DIR>/sweep.csv and \
<DIR>/sweep_summary.json, identical to what the unsharded sweep writes but for the timing \
(wall_s per run as each shard measured it; in the summary wall_s is the sum over the parts, jobs \
the largest). Refused (exit 2, nothing written): parts of different sweeps (scenario file, \
--set, --param, --sample, --samples, --seed, Ballast version), of different shard counts, a \
shard given twice, a missing shard, a part whose rows do not fill its range."
)]
pub struct Args {
    /// Part files.
    #[arg(required = true, value_name = "PART")]
    pub parts: Vec<PathBuf>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let lim = limits();
    let mut parts = Vec::with_capacity(args.parts.len());
    for p in &args.parts {
        let text = ballast_sim::input::read_path(p, lim.input_bytes).map_err(refused)?;
        parts.push(sweep::parse_part(&text, &p.display().to_string()).map_err(refused)?);
    }
    let n_parts = parts.len();
    let merged = sweep::merge(parts).map_err(refused)?;
    let out_dir = OutDir::prepare(&args.out).map_err(refused)?;
    super::sweep::write_outputs(
        &out_dir,
        &merged.definition,
        &merged.rows,
        merged.jobs,
        merged.wall_s,
    )?;
    let path = out_dir.dir().join("sweep.csv");
    out_dir.commit().map_err(super::failed)?;
    println!(
        "{} runs from {n_parts} parts, summaries in {}",
        merged.rows.len(),
        path.display()
    );
    Ok(ExitCode::SUCCESS)
}

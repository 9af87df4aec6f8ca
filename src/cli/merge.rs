//! `railsweep merge`: the results of the shards of a sweep put together.

use super::sweep_run::written;
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `railsweep merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The shard folders.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Result folder [default: results/NAME]: new, empty, or an earlier result of this sweep.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace another sweep's result (or a partial one) in --out.
    #[arg(long)]
    pub force: bool,
}

/// `railsweep merge`: merges the shard folders into one result.
pub fn merge(args: MergeArgs) -> Result<ExitCode> {
    let MergeArgs { shards, out, force } = args;
    let m = crate::results::merge::merge(crate::results::merge::MergeRequest {
        shards,
        out,
        force,
        command_line: std::env::args().collect(),
    })?;
    println!(
        "merged {} shards: {} variants, {} unstable",
        m.shards, m.variants, m.unstable
    );
    println!("wrote {}", written(&m.dir));
    Ok(ExitCode::SUCCESS)
}

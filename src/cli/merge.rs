//! `towed-tma merge`: the shards of one study merged into what the unsharded study gives.

use std::path::PathBuf;

use clap::Args;

use towed_tma::montecarlo;

use super::common::LargeArg;
use super::mc::finish_study;

/// The flags of `merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Study directories (shards) to merge.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    large: LargeArg,
}

/// Runs `merge`: the merged study's files into --out and its table on standard output.
pub fn run(a: &MergeArgs) -> anyhow::Result<()> {
    for d in &a.dirs {
        let (f, _) = montecarlo::read_study(d)?;
        a.large.check("merge", &f.scenario.engagement_work())?;
    }
    let (report, _) = montecarlo::merge_dirs(&a.dirs)?;
    finish_study("merge", &a.out, &report)
}

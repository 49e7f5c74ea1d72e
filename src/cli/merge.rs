//! `towed-tma merge`: the shards of one study merged into what the unsharded study gives.

use std::path::PathBuf;

use clap::Args;

use towed_tma::montecarlo;

use super::common::LargeArg;
use super::mc::{finish_cone_study, finish_study};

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
/// Bearing shards merge with bearing shards, line-array shards with line-array shards
/// (each `study.toml` says which it is); a mix is refused, naming the first directory of
/// the other kind.
pub fn run(a: &MergeArgs) -> anyhow::Result<()> {
    use towed_tma::montecarlo::cones;
    let mut line_array = None;
    for d in &a.dirs {
        let this = cones::is_line_array_study(d)?;
        let first = *line_array.get_or_insert(this);
        if this != first {
            let kind = |l: bool| if l { "a line-array" } else { "a bearing" };
            return Err(towed_tma::Error::invalid(
                d.join("study.toml").display().to_string(),
                "study",
                format!(
                    "is {} study and {} is {} study: they cannot be merged",
                    kind(this),
                    a.dirs[0].join("study.toml").display(),
                    kind(first)
                ),
            )
            .into());
        }
    }
    if line_array == Some(true) {
        for d in &a.dirs {
            let (f, _) = cones::read_cone_study(d)?;
            a.large.check("merge", &f.scenario.engagement_work())?;
        }
        let (study, scenario) = cones::merge_cone_dirs(&a.dirs)?;
        return finish_cone_study("merge", &a.out, &study, &scenario);
    }
    for d in &a.dirs {
        let (f, _) = montecarlo::read_study(d)?;
        a.large.check("merge", &f.scenario.engagement_work())?;
    }
    let (report, _) = montecarlo::merge_dirs(&a.dirs)?;
    finish_study("merge", &a.out, &report)
}

//! The readers: a study directory's `study.toml`, and the merge of shard directories into
//! the report of the unsharded study.

use std::ops::Range;
use std::path::{Path, PathBuf};

use super::{StudyFile, StudyReport};
use crate::engagement::Engagement;
use crate::error::{Error, Result};
use crate::montecarlo::StudyAccum;
use crate::scenario::Scenario;

/// Reads a study directory's `study.toml`: a bearing study's (a line-array study's is
/// refused, naming its `study` field: [`crate::montecarlo::cones::read_cone_study`] reads
/// it).
pub fn read_study(dir: &Path) -> Result<(StudyFile, PathBuf)> {
    let (text, path, name) = study_text(dir)?;
    if crate::montecarlo::cones::is_line_array_text(&text) {
        return Err(Error::invalid(
            &name,
            "study",
            "is a line-array study, not a bearing study (towed-tma merge merges line-array \
             shards with each other)",
        ));
    }
    Ok((parse_study(&text, &name)?, path))
}

/// A study directory's `study.toml`: its text, path, and the name errors give.
pub(crate) fn study_text(dir: &Path) -> Result<(String, PathBuf, String)> {
    let path = dir.join("study.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, &e))?;
    let name = path.display().to_string();
    Ok((text, path, name))
}

/// Parses a study file, an error naming the file and the field.
pub(crate) fn parse_study<T: serde::de::DeserializeOwned>(text: &str, name: &str) -> Result<T> {
    let de = toml::Deserializer::parse(text)
        .map_err(|e| Error::invalid(name, "(syntax)", e.to_string()))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        Error::invalid(name, field, e.into_inner().message().to_string())
    })
}

/// The union of shards' run ranges `(start, end, file name)`, which must not overlap and
/// must together be contiguous; an error naming the later file's `run_start` otherwise.
pub(crate) fn contiguous_runs(mut ranges: Vec<(u64, u64, String)>) -> Result<Range<u64>> {
    ranges.sort();
    for w in ranges.windows(2) {
        let problem = if w[1].0 < w[0].1 {
            Some(format!(
                "runs {}..{} overlap runs {}..{} of {}",
                w[1].0, w[1].1, w[0].0, w[0].1, w[0].2
            ))
        } else if w[1].0 > w[0].1 {
            Some(format!(
                "runs {}..{} of {} and {}..{} leave a gap",
                w[0].0, w[0].1, w[0].2, w[1].0, w[1].1
            ))
        } else {
            None
        };
        if let Some(message) = problem {
            return Err(Error::invalid(&w[1].2, "run_start", message));
        }
    }
    match (ranges.first(), ranges.last()) {
        (Some(a), Some(b)) => Ok(a.0..b.1),
        _ => Err(Error::invalid(
            "command line",
            "DIR",
            "merge needs at least one study directory",
        )),
    }
}

/// What the merges compare of a shard's `study.toml`.
pub(crate) struct ShardHeader<'a> {
    pub(crate) scenario: &'a Scenario,
    pub(crate) seed: u64,
    pub(crate) crate_version: &'a str,
    /// `(run_start, run_end)`.
    pub(crate) runs: (u64, u64),
}

/// The checks every merge makes of its shards `(file, directory)`: at least one; each later
/// one's scenario, seed, lists (`same_lists`, named `lists` in the error) and crate
/// version those of the first (in that order; an [`Error::Invalid`] naming the later
/// directory and the field otherwise); then `check` of each file (with its directory's
/// name); then run ranges contiguous ([`contiguous_runs`]).
/// Returns the merged run range, the first directory's name, its scenario (named after
/// it, validated) and the engagement of that scenario.
pub(crate) fn merge_common<F>(
    files: &[(F, PathBuf)],
    header: impl Fn(&F) -> ShardHeader<'_>,
    same_lists: impl Fn(&F, &F) -> bool,
    lists: &str,
    check: impl Fn(&F, &str) -> Result<()>,
) -> Result<(Range<u64>, String, Scenario, Engagement)> {
    let Some(((first, first_path), rest)) = files.split_first() else {
        return Err(Error::invalid(
            "command line",
            "DIR",
            "merge needs at least one study directory",
        ));
    };
    let name0 = first_path.display().to_string();
    let h0 = header(first);
    let scen0 = h0.scenario.to_toml();
    for (f, p) in rest {
        let name = p.display().to_string();
        let differ = |what: &str| {
            Error::invalid(
                &name,
                what,
                format!("differs from {name0}: studies of different {what}s cannot be merged"),
            )
        };
        let h = header(f);
        if h.scenario.to_toml() != scen0 {
            return Err(differ("scenario"));
        }
        if h.seed != h0.seed {
            return Err(differ("seed"));
        }
        if !same_lists(f, first) {
            return Err(differ(lists));
        }
        if h.crate_version != h0.crate_version {
            return Err(differ("crate_version"));
        }
    }
    for (f, p) in files {
        check(f, &p.display().to_string())?;
    }
    let ranges: Vec<(u64, u64, String)> = files
        .iter()
        .map(|(f, p)| {
            let (a, b) = header(f).runs;
            (a, b, p.display().to_string())
        })
        .collect();
    let runs = contiguous_runs(ranges)?;
    let mut scenario = h0.scenario.clone();
    scenario.source.name = name0.clone();
    scenario.validate()?;
    let e = Engagement::from_scenario(&scenario)?;
    Ok((runs, name0, scenario, e))
}

/// Merges shard directories into the report the unsharded study gives. The studies must
/// share scenario, seed, filters, sensors and crate version, and their run ranges must not
/// overlap and must together be contiguous.
pub fn merge_dirs(dirs: &[PathBuf]) -> Result<(StudyReport, Engagement)> {
    let mut files = Vec::new();
    for d in dirs {
        files.push(read_study(d)?);
    }
    let (runs, name0, scenario, e) = merge_common(
        &files,
        |f: &StudyFile| ShardHeader {
            scenario: &f.scenario,
            seed: f.seed,
            crate_version: &f.crate_version,
            runs: (f.run_start, f.run_end),
        },
        |a, b| a.filters == b.filters && a.sensors == b.sensors && a.plan == b.plan,
        "filter/sensor list",
        |_, _| Ok(()),
    )?;
    let first = &files[0].0;
    let mut spec = first.spec(&name0)?;
    spec.runs = runs;
    let mut total = StudyAccum::new(spec.pairs().len(), e.samples());
    for (f, p) in &files {
        let a = f.accum(&p.display().to_string(), e.samples())?;
        if a.runs != f.run_end - f.run_start {
            return Err(Error::invalid(
                p.display().to_string(),
                "sums.runs",
                "does not match the run range",
            ));
        }
        total.merge(&a);
    }
    let report = StudyReport::new(&e, &scenario, &spec, total)?;
    Ok((report, e))
}

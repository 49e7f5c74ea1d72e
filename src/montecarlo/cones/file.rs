//! The line-array study's file `study.toml` (the resolved scenario, seed, run range, crate
//! version and the exact sums of [`ConeStudy`], as the bearing study's is), and the merge
//! of shard directories into the study the unsharded run gives.
//!
//! A line-array study's file says `study = "line-array"` (a bearing study's has no `study`
//! key), so that `merge` tells the two apart and refuses to mix them.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{ConePair, ConeStudy, ConeStudySpec};
use crate::engagement::Engagement;
use crate::engagement::line_array::CONE_FILTERS;
use crate::error::{Error, Result};
use crate::montecarlo::output::{ShardHeader, merge_common, parse_study, study_text};
use crate::montecarlo::{FixedSum, PairedAccum};
use crate::scenario::Scenario;
use crate::sensor::ArrayPoseModel;

/// The value of a line-array study file's `study` key.
pub const LINE_ARRAY_STUDY: &str = "line-array";

/// A line-array study's `study.toml` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConeStudyFile {
    /// The kind of study: [`LINE_ARRAY_STUDY`].
    pub study: String,
    /// Crate version that wrote it.
    pub crate_version: String,
    /// Seed.
    pub seed: u64,
    /// First run (inclusive).
    pub run_start: u64,
    /// Last run (exclusive).
    pub run_end: u64,
    /// Tracker names, in table order.
    pub filters: Vec<String>,
    /// Array-pose models, in table order.
    pub models: Vec<String>,
    /// The exact sums.
    pub sums: ConeSumsFile,
    /// The resolved scenario (every default filled in).
    pub scenario: Scenario,
}

/// A line-array study's exact sums: counts as integers, fixed-point sums as strings of
/// integers ([`crate::montecarlo::accum`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConeSumsFile {
    /// Runs.
    pub runs: u64,
    /// Per pair, filter-major then model.
    pub pairs: Vec<ConePairFile>,
    /// Paired sums `[d, d^2, a_only_lost, b_only_lost]` of every two pairs `a < b`, in
    /// lexicographic order.
    pub paired: Vec<Vec<String>>,
}

/// One pair's counts and sums ([`ConePair`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConePairFile {
    /// Runs.
    pub runs: u64,
    /// Non-failed runs.
    pub ran: u64,
    /// Failed runs.
    pub failed: u64,
    /// Runs that kept track.
    pub kept: u64,
    /// Correct verdicts at the end.
    pub correct: u64,
    /// Wrong verdicts.
    pub wrong: u64,
    /// Unresolved (or failed).
    pub unresolved: u64,
    /// Per sample index: the runs resolved from it.
    pub resolved_from: Vec<u64>,
    /// Sum over kept runs of the capped final squared error.
    pub final_sq: String,
    /// Sum over kept runs of its square.
    pub final_quad: String,
    /// Per sample sums, in order sq_pos, nees (over kept runs), p_true (over runs that ran).
    pub sums: Vec<Vec<String>>,
}

/// The `study` key of a study file's text (bearing studies have none).
#[derive(Deserialize)]
struct Kind {
    study: Option<String>,
}

/// True when `text`, a `study.toml`, is a line-array study's (false for a bearing study's,
/// and for text that is not TOML: the reader of either kind then names the syntax error).
pub fn is_line_array_text(text: &str) -> bool {
    toml::from_str::<Kind>(text).is_ok_and(|k| k.study.is_some_and(|s| s == LINE_ARRAY_STUDY))
}

/// True when the study directory `dir` holds a line-array study (its `study.toml` says
/// `study = "line-array"`); an error if the file cannot be read.
pub fn is_line_array_study(dir: &Path) -> Result<bool> {
    let (text, _, _) = study_text(dir)?;
    Ok(is_line_array_text(&text))
}

/// Reads a line-array study directory's `study.toml` (a bearing study's is refused, naming
/// the `study` field).
pub fn read_cone_study(dir: &Path) -> Result<(ConeStudyFile, PathBuf)> {
    let (text, path, name) = study_text(dir)?;
    if !is_line_array_text(&text) && toml::from_str::<Kind>(&text).is_ok() {
        return Err(Error::invalid(
            &name,
            "study",
            "is a bearing study (no `study = \"line-array\"`), not a line-array study",
        ));
    }
    let file: ConeStudyFile = parse_study(&text, &name)?;
    if file.study != LINE_ARRAY_STUDY {
        return Err(Error::invalid(
            &name,
            "study",
            format!("must be \"{LINE_ARRAY_STUDY}\""),
        ));
    }
    Ok((file, path))
}

impl ConeStudyFile {
    /// The file of `s`, a study of the resolved scenario `scenario`.
    pub fn from_study(s: &ConeStudy, scenario: &Scenario) -> ConeStudyFile {
        let runs = s.pairs.first().map_or(0, |p| p.runs);
        let strings = |v: &[&dyn ToString]| v.iter().map(|x| x.to_string()).collect();
        ConeStudyFile {
            study: LINE_ARRAY_STUDY.to_string(),
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            seed: s.spec.seed,
            run_start: s.spec.runs.start,
            run_end: s.spec.runs.end,
            filters: s.spec.filters.clone(),
            models: s.spec.models.iter().map(|m| m.name().to_string()).collect(),
            sums: ConeSumsFile {
                runs,
                pairs: s
                    .pairs
                    .iter()
                    .map(|p| ConePairFile {
                        runs: p.runs,
                        ran: p.ran,
                        failed: p.failed,
                        kept: p.kept_runs,
                        correct: p.correct,
                        wrong: p.wrong,
                        unresolved: p.unresolved,
                        resolved_from: p.resolved_from.clone(),
                        final_sq: p.final_sq_kept.to_string(),
                        final_quad: p.final_quad_kept.to_string(),
                        sums: (0..p.sq_pos_kept.len())
                            .map(|k| strings(&[&p.sq_pos_kept[k], &p.nees_kept[k], &p.p_true[k]]))
                            .collect(),
                    })
                    .collect(),
                paired: s
                    .paired_sums
                    .iter()
                    .map(|p| strings(&[&p.d, &p.d2, &p.a_only_lost, &p.b_only_lost]))
                    .collect(),
            },
            scenario: scenario.clone(),
        }
    }

    /// The study's spec; `name` (the file) names the field in errors.
    pub fn spec(&self, name: &str) -> Result<ConeStudySpec> {
        for (i, f) in self.filters.iter().enumerate() {
            if !CONE_FILTERS.contains(&f.as_str()) || self.filters[..i].contains(f) {
                return Err(Error::invalid(
                    name,
                    "filters",
                    format!(
                        "'{f}' is listed twice or is not a line-array tracker ({})",
                        CONE_FILTERS.join(", ")
                    ),
                ));
            }
        }
        let models = self
            .models
            .iter()
            .map(|m| {
                ArrayPoseModel::from_name(m).ok_or_else(|| {
                    Error::invalid(name, "models", format!("unknown array-pose model '{m}'"))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        if self.run_end <= self.run_start {
            return Err(Error::invalid(name, "run_end", "must exceed run_start"));
        }
        Ok(ConeStudySpec {
            seed: self.seed,
            runs: self.run_start..self.run_end,
            filters: self.filters.clone(),
            models,
        })
    }

    /// The study of the file's sums, on engagement `e` (its scenario's), checked for
    /// consistency: every count adds up, every pair has `e`'s samples and the file's runs.
    pub fn study(&self, name: &str, e: &Engagement) -> Result<ConeStudy> {
        let spec = self.spec(name)?;
        let bad = |field: String| Error::invalid(name, field, "malformed or inconsistent sums");
        let samples = e.samples();
        let pcrlb = e.nominal_cone_pcrlb()?;
        let mut s = ConeStudy::empty(&spec, &e.times, pcrlb.last().map_or(f64::NAN, |p| p.pos_m));
        let sums = &self.sums;
        if sums.runs != self.run_end - self.run_start {
            return Err(Error::invalid(
                name,
                "sums.runs",
                "does not match the run range",
            ));
        }
        if sums.pairs.len() != s.pairs.len() {
            return Err(bad("sums.pairs".into()));
        }
        if sums.paired.len() != s.paired_sums.len() {
            return Err(bad("sums.paired".into()));
        }
        for (i, (p, f)) in s.pairs.iter_mut().zip(&sums.pairs).enumerate() {
            let field = |what: &str| format!("sums.pairs[{i}].{what}");
            let fixed =
                |t: &str, what: &str| t.parse::<FixedSum<_>>().map_err(|_| bad(field(what)));
            let consistent = f.runs == sums.runs
                && f.ran.checked_add(f.failed) == Some(f.runs)
                && f.kept <= f.ran
                && f.correct
                    .checked_add(f.wrong)
                    .and_then(|x| x.checked_add(f.unresolved))
                    == Some(f.runs)
                && f.unresolved >= f.failed
                && f.resolved_from.len() == samples
                && f.resolved_from
                    .iter()
                    .try_fold(0u64, |a, &c| a.checked_add(c))
                    .is_some_and(|r| r <= f.ran);
            if !consistent {
                return Err(bad(field("runs")));
            }
            if f.sums.len() != samples {
                return Err(bad(field("sums")));
            }
            *p = ConePair {
                runs: f.runs,
                ran: f.ran,
                failed: f.failed,
                kept_runs: f.kept,
                correct: f.correct,
                wrong: f.wrong,
                unresolved: f.unresolved,
                resolved_from: f.resolved_from.clone(),
                final_sq_kept: fixed(&f.final_sq, "final_sq")?,
                final_quad_kept: fixed(&f.final_quad, "final_quad")?,
                ..ConePair::new(&p.filter, p.model, 0)
            };
            for row in &f.sums {
                let [a, b, c] = row.as_slice() else {
                    return Err(bad(field("sums")));
                };
                p.sq_pos_kept.push(fixed(a, "sums")?);
                p.nees_kept.push(fixed(b, "sums")?);
                p.p_true.push(c.parse().map_err(|_| bad(field("sums")))?);
            }
            // Sums of squares, NEES and probabilities are never negative (the square roots of
            // their means would be NaN).
            let negative = |v: &[super::ErrSum]| v.iter().any(|x| x.0 < 0);
            if negative(&p.sq_pos_kept)
                || negative(&p.nees_kept)
                || p.p_true.iter().any(|x| x.0 < 0)
                || negative(&[p.final_sq_kept, p.final_quad_kept])
            {
                return Err(bad(field("sums")));
            }
        }
        for (i, (p, row)) in s.paired_sums.iter_mut().zip(&sums.paired).enumerate() {
            let bad = || bad(format!("sums.paired[{i}]"));
            let [d, d2, a, b] = row.as_slice() else {
                return Err(bad());
            };
            let count = |t: &String| t.parse::<u64>().map_err(|_| bad());
            *p = PairedAccum {
                d: d.parse().map_err(|_| bad())?,
                d2: d2.parse().map_err(|_| bad())?,
                a_only_lost: count(a)?,
                b_only_lost: count(b)?,
            };
            if p.d2.0 < 0
                || p.a_only_lost
                    .checked_add(p.b_only_lost)
                    .is_none_or(|x| x > sums.runs)
            {
                return Err(bad());
            }
        }
        Ok(s)
    }
}

/// Writes the study's CSVs ([`super::write_cone_study`]) and then `study.toml` (its
/// [`ConeStudyFile`], which `merge` reads) into `dir`, each whole or not at all: what `mc`
/// writes for a line-array study or a shard of one, and `merge` for the merged shards.
pub fn write_cone_outputs(dir: &Path, s: &ConeStudy, scenario: &Scenario) -> Result<()> {
    let study = toml::to_string(&ConeStudyFile::from_study(s, scenario))
        .map_err(|e| Error::invalid("study", "study.toml", e.to_string()))?;
    super::write_cone_study(dir, s)?;
    crate::csvio::write_atomic(&dir.join("study.toml"), study.as_bytes())?;
    Ok(())
}

/// Merges line-array shard directories into the study the unsharded run gives, with its
/// resolved scenario. The studies must be line-array studies sharing scenario, seed,
/// filters, models and crate version, and their run ranges must not overlap and must
/// together be contiguous; anything else is an [`Error::Invalid`] naming the directory's
/// file and the field.
pub fn merge_cone_dirs(dirs: &[PathBuf]) -> Result<(ConeStudy, Scenario)> {
    let mut files = Vec::new();
    for d in dirs {
        files.push(read_cone_study(d)?);
    }
    let (runs, name0, scenario, e) = merge_common(
        &files,
        |f: &ConeStudyFile| ShardHeader {
            scenario: &f.scenario,
            seed: f.seed,
            crate_version: &f.crate_version,
            runs: (f.run_start, f.run_end),
        },
        |a, b| a.filters == b.filters && a.models == b.models,
        "filter/model list",
        |f, name| f.spec(name).map(|_| ()),
    )?;
    let (first, rest) = (&files[0].0, &files[1..]);
    e.line_array_setup()?;
    super::run::check_sums_fit(e.loss.threshold_m, runs.end - runs.start)?;
    let mut total = first.study(&name0, &e)?;
    for (f, p) in rest {
        total.merge(&f.study(&p.display().to_string(), &e)?);
    }
    total.spec.runs = runs;
    Ok((total, scenario))
}

//! A study's outputs: the table, `per_step.csv`, `summary.csv` and `study.toml` (the resolved
//! scenario, seed, run range, crate version and the exact sums, enough to reproduce the
//! study or merge its shards), and the merge of shard directories.
//!
//! This module derives the report and holds the study file's schema; the writers are in
//! `write`, the readers (and the merge) in `read`.

mod read;
mod write;

pub(crate) use self::read::{ShardHeader, merge_common, parse_study, study_text};
pub use self::read::{merge_dirs, read_study};
pub use self::write::{
    PER_STEP_COLUMNS, SUMMARY_COLUMNS, p_value, prepare_out_dir, summary_table, write_study,
};

use serde::{Deserialize, Serialize};

use super::{FixedSum, PairAccum, PairedAccum, StepAccum, StudyAccum, StudySpec};
use crate::engagement::Engagement;
use crate::error::{Error, Result};
use crate::metrics;
use crate::scenario::Scenario;
use crate::sensor::SensorModel;

/// One sample of one pair.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRow {
    /// Sample index.
    pub step: usize,
    /// Time, s.
    pub t_s: f64,
    /// Runs that kept track.
    pub runs_kept: u64,
    /// Position RMSE over kept runs, m (None when no run kept track).
    pub rmse_pos_m: Option<f64>,
    /// Velocity RMSE, m/s.
    pub rmse_vel_mps: Option<f64>,
    /// Mean squared position error, m^2.
    pub mse_pos_m2: Option<f64>,
    /// Sample standard deviation of the squared position error, m^2.
    pub sd_sq_pos_m2: Option<f64>,
    /// PCRLB position bound, m.
    pub pcrlb_pos_m: f64,
    /// PCRLB velocity bound, m/s.
    pub pcrlb_vel_mps: f64,
    /// Average NEES over kept runs.
    pub anees: Option<f64>,
    /// Average NIS over kept runs (None at the first sample).
    pub anis: Option<f64>,
}

/// One pair's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct PairSummary {
    /// The tracker's name.
    pub filter: String,
    /// Sensor model.
    pub sensor: SensorModel,
    /// True for the closed-loop row (the ship flew the tracker's plan).
    pub planned: bool,
    /// Planned rows: runs that kept the scenario's manoeuvre (no feasible plan).
    pub plan_fallbacks: u64,
    /// Runs.
    pub runs: u64,
    /// Runs lost.
    pub runs_lost: u64,
    /// Runs whose filter failed numerically.
    pub runs_failed: u64,
    /// Final position RMSE over kept runs, m.
    pub final_rmse_pos_m: Option<f64>,
    /// Its Monte Carlo standard error (delta method), m.
    pub se_final_rmse_pos_m: Option<f64>,
    /// Time average of the per-sample RMSE, m.
    pub mean_rmse_pos_m: Option<f64>,
    /// Final PCRLB, m.
    pub final_pcrlb_pos_m: f64,
    /// NEES averaged over kept runs and samples.
    pub anees: Option<f64>,
    /// Its two-sided 95 % chi-square interval (4 dof x kept runs x samples).
    pub anees_interval: Option<(f64, f64)>,
    /// Per-sample rows.
    pub steps: Vec<StepRow>,
}

impl PairSummary {
    /// Track loss, %.
    pub fn track_loss_pct(&self) -> f64 {
        100.0 * self.runs_lost as f64 / self.runs.max(1) as f64
    }
}

/// A study's results, ready to print and write.
#[derive(Debug, Clone)]
pub struct StudyReport {
    /// What ran.
    pub spec: StudySpec,
    /// The resolved scenario.
    pub scenario: Scenario,
    /// The exact sums.
    pub accum: StudyAccum,
    /// Per pair.
    pub pairs: Vec<PairSummary>,
}

impl StudyReport {
    /// Derives the report from the sums (RMSE, bounds, consistency).
    pub fn new(
        e: &Engagement,
        scenario: &Scenario,
        spec: &StudySpec,
        accum: StudyAccum,
    ) -> Result<StudyReport> {
        let mean_info = accum.mean_information();
        let nominal =
            crate::tracking::truth::nominal_trajectory(&e.truth_motion, &e.target0, &e.times);
        let bound = metrics::pcrlb_recursion(
            &e.initial_information()?,
            &e.truth_motion,
            &e.times,
            &nominal,
            &mean_info,
        )?;
        let samples = e.times.len();
        let pairs = spec
            .pairs()
            .iter()
            .zip(&accum.pairs)
            .map(|(key, pa)| {
                let sensor = key.sensor;
                let steps: Vec<StepRow> = pa
                    .steps
                    .iter()
                    .enumerate()
                    .map(|(k, st)| {
                        let n = st.kept as f64;
                        let some = |v: f64| (st.kept > 0).then_some(v);
                        let mse = st.sq_pos.value() / n;
                        let var = if st.kept > 1 {
                            ((st.quad_pos.value() - n * mse * mse) / (n - 1.0)).max(0.0)
                        } else {
                            0.0
                        };
                        StepRow {
                            step: k,
                            t_s: e.times[k],
                            runs_kept: st.kept,
                            rmse_pos_m: some(mse.sqrt()),
                            rmse_vel_mps: some((st.sq_vel.value() / n).sqrt()),
                            mse_pos_m2: some(mse),
                            sd_sq_pos_m2: some(var.sqrt()),
                            pcrlb_pos_m: bound[k].pos_m,
                            pcrlb_vel_mps: bound[k].vel_mps,
                            anees: some(st.nees.value() / n),
                            anis: (k > 0).then_some(()).and(some(st.nis.value() / n)),
                        }
                    })
                    .collect();
                let last = steps.last().expect("at least two samples");
                let kept_all: u64 = pa.steps.iter().map(|s| s.kept).sum();
                let anees = (kept_all > 0).then(|| {
                    pa.steps.iter().map(|s| s.nees.value()).sum::<f64>() / kept_all as f64
                });
                let kept_final = last.runs_kept;
                let anees_interval = if kept_final > 0 && kept_all <= u64::from(u32::MAX) {
                    metrics::chi2_average_bounds(4, kept_all as u32, 0.95).ok()
                } else {
                    None
                };
                let se = match (last.rmse_pos_m, last.sd_sq_pos_m2) {
                    (Some(r), Some(sd)) if r > 0.0 && kept_final > 1 => {
                        Some(sd / (2.0 * (kept_final as f64).sqrt() * r))
                    }
                    _ => None,
                };
                let mean_rmse = steps
                    .iter()
                    .map(|s| s.rmse_pos_m)
                    .collect::<Option<Vec<f64>>>()
                    .map(|v| v.iter().sum::<f64>() / samples as f64);
                PairSummary {
                    filter: key.filter.clone(),
                    sensor,
                    planned: key.planned,
                    plan_fallbacks: pa.plan_fallbacks,
                    runs: pa.runs,
                    runs_lost: pa.lost,
                    runs_failed: pa.failed,
                    final_rmse_pos_m: last.rmse_pos_m,
                    se_final_rmse_pos_m: se,
                    mean_rmse_pos_m: mean_rmse,
                    final_pcrlb_pos_m: last.pcrlb_pos_m,
                    anees,
                    anees_interval,
                    steps,
                }
            })
            .collect();
        Ok(StudyReport {
            spec: spec.clone(),
            scenario: scenario.clone(),
            accum,
            pairs,
        })
    }

    /// The paired comparison of pairs `a` and `b` (indices into `pairs`) over all runs:
    /// see [`PairedComparison`].
    pub fn paired(&self, a: usize, b: usize) -> Option<PairedComparison> {
        let (lo, hi, swap) = if a < b { (a, b, false) } else { (b, a, true) };
        if lo == hi || hi >= self.pairs.len() || self.accum.runs < 2 {
            return None;
        }
        let pa = &self.accum.paired[self.accum.paired_index(lo, hi)];
        let n = self.accum.runs as f64;
        let sign = if swap { -1.0 } else { 1.0 };
        let mean = sign * pa.d.value() / n;
        let var = ((pa.d2.value() - n * mean * mean) / (n - 1.0)).max(0.0);
        let se = (var / n).sqrt();
        let z = if se > 0.0 { mean / se } else { 0.0 };
        let (a_only, b_only) = if swap {
            (pa.b_only_lost, pa.a_only_lost)
        } else {
            (pa.a_only_lost, pa.b_only_lost)
        };
        Some(PairedComparison {
            runs: self.accum.runs,
            mean_d_m2: mean,
            se_d_m2: se,
            p_error: 0.5 * statrs_erfc(-z / std::f64::consts::SQRT_2),
            a_only_lost: a_only,
            b_only_lost: b_only,
            p_loss: mcnemar_one_sided(a_only, b_only),
        })
    }
}

/// A paired comparison of configuration A against B on the same runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedComparison {
    /// Runs compared.
    pub runs: u64,
    /// Mean over runs of `d = e_A^2 - e_B^2`, with `e` the final position error capped at
    /// the track-loss threshold (lost or failed tracks count as the threshold), m^2.
    pub mean_d_m2: f64,
    /// Its standard error, m^2.
    pub se_d_m2: f64,
    /// One-sided p-value of "A is no better than B" in squared error (normal approximation
    /// to the paired t-test: hundreds of runs), small when A is better.
    pub p_error: f64,
    /// Runs where only A lost track.
    pub a_only_lost: u64,
    /// Runs where only B lost track.
    pub b_only_lost: u64,
    /// One-sided exact McNemar p-value of "A loses no fewer tracks than B":
    /// `P(X <= a_only)` with `X ~ Bin(a_only + b_only, 1/2)`.
    pub p_loss: f64,
}

/// `P(X <= a)` for `X ~ Bin(a + b, 1/2)`: McNemar's exact test, one-sided.
pub fn mcnemar_one_sided(a: u64, b: u64) -> f64 {
    use statrs::distribution::{Binomial, DiscreteCDF};
    let n = a + b;
    if n == 0 {
        return 1.0;
    }
    Binomial::new(0.5, n).map_or(1.0, |d| d.cdf(a))
}

impl StudyReport {
    /// Index of a pair (its fixed-manoeuvre row) by the tracker's name and the sensor model.
    pub fn pair_index(&self, filter: &str, sensor: SensorModel) -> Option<usize> {
        self.pair_index_plan(filter, sensor, false)
    }

    /// Index of a pair's fixed (`planned = false`) or closed-loop row.
    pub fn pair_index_plan(
        &self,
        filter: &str,
        sensor: SensorModel,
        planned: bool,
    ) -> Option<usize> {
        self.pairs
            .iter()
            .position(|p| p.filter == filter && p.sensor == sensor && p.planned == planned)
    }
}

fn statrs_erfc(x: f64) -> f64 {
    statrs::function::erf::erfc(x)
}

/// `study.toml` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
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
    /// Sensor models, in table order.
    pub sensors: Vec<String>,
    /// Closed-loop planned rows included.
    #[serde(default)]
    pub plan: bool,
    /// The exact sums.
    pub sums: SumsFile,
    /// The resolved scenario (every default filled in).
    pub scenario: Scenario,
}

/// The exact sums as strings of integers (fixed point, see [`super::accum`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SumsFile {
    /// Runs.
    pub runs: u64,
    /// Per pair.
    pub pairs: Vec<PairFile>,
    /// Per sample, the 10 information entries.
    pub info: Vec<Vec<String>>,
    /// Paired sums `[d, d^2, a_only_lost, b_only_lost]`.
    pub paired: Vec<Vec<String>>,
}

/// One pair's sums.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairFile {
    /// Runs.
    pub runs: u64,
    /// Lost.
    pub lost: u64,
    /// Failed.
    pub failed: u64,
    /// Planned rows that kept the scenario's manoeuvre.
    #[serde(default)]
    pub plan_fallbacks: u64,
    /// Per sample: kept.
    pub kept: Vec<u64>,
    /// Per sample sums, in order sq_pos, quad_pos, sq_vel, nees, nis.
    pub sums: Vec<Vec<String>>,
}

impl StudyFile {
    pub(super) fn from_report(r: &StudyReport) -> StudyFile {
        let a = &r.accum;
        StudyFile {
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            seed: r.spec.seed,
            run_start: r.spec.runs.start,
            run_end: r.spec.runs.end,
            filters: r.spec.filters.clone(),
            sensors: r
                .spec
                .sensors
                .iter()
                .map(|s| s.name().to_string())
                .collect(),
            plan: r.spec.plan,
            sums: SumsFile {
                runs: a.runs,
                pairs: a
                    .pairs
                    .iter()
                    .map(|p| PairFile {
                        runs: p.runs,
                        lost: p.lost,
                        failed: p.failed,
                        plan_fallbacks: p.plan_fallbacks,
                        kept: p.steps.iter().map(|s| s.kept).collect(),
                        sums: p
                            .steps
                            .iter()
                            .map(|s| {
                                [s.sq_pos, s.quad_pos, s.sq_vel, s.nees, s.nis]
                                    .iter()
                                    .map(ToString::to_string)
                                    .collect()
                            })
                            .collect(),
                    })
                    .collect(),
                info: a
                    .info
                    .iter()
                    .map(|e| e.iter().map(ToString::to_string).collect())
                    .collect(),
                paired: a
                    .paired
                    .iter()
                    .map(|p| {
                        vec![
                            p.d.to_string(),
                            p.d2.to_string(),
                            p.a_only_lost.to_string(),
                            p.b_only_lost.to_string(),
                        ]
                    })
                    .collect(),
            },
            scenario: r.scenario.clone(),
        }
    }

    pub(super) fn spec(&self, name: &str) -> Result<StudySpec> {
        // Any tracker's name (a user's too): the names are the keys, read back as written.
        for (i, f) in self.filters.iter().enumerate() {
            if f.is_empty() || self.filters[..i].contains(f) {
                return Err(Error::invalid(
                    name,
                    "filters",
                    format!("tracker name '{f}' is empty or listed twice"),
                ));
            }
        }
        let filters = self.filters.clone();
        let sensors = self
            .sensors
            .iter()
            .map(|s| {
                SensorModel::from_name(s)
                    .ok_or_else(|| Error::invalid(name, "sensors", format!("unknown sensor '{s}'")))
            })
            .collect::<Result<Vec<_>>>()?;
        if self.run_end <= self.run_start {
            return Err(Error::invalid(name, "run_end", "must exceed run_start"));
        }
        Ok(StudySpec {
            seed: self.seed,
            runs: self.run_start..self.run_end,
            filters,
            sensors,
            plan: self.plan,
        })
    }

    pub(super) fn accum(&self, name: &str, samples: usize) -> Result<StudyAccum> {
        let bad = |field: &str| {
            Error::invalid(
                name,
                format!("sums.{field}"),
                "malformed or inconsistent sums",
            )
        };
        let int = |s: &String, field: &str| s.parse::<i128>().map_err(|_| bad(field));
        let npairs = self.filters.len() * self.sensors.len() * if self.plan { 2 } else { 1 };
        let s = &self.sums;
        if s.pairs.len() != npairs
            || s.info.len() != samples
            || s.paired.len() != npairs * npairs.saturating_sub(1) / 2
        {
            return Err(bad("pairs"));
        }
        let mut acc = StudyAccum::new(npairs, samples);
        acc.runs = s.runs;
        for (pa, pf) in acc.pairs.iter_mut().zip(&s.pairs) {
            if pf.kept.len() != samples || pf.sums.len() != samples {
                return Err(bad("pairs.kept"));
            }
            pa.runs = pf.runs;
            pa.lost = pf.lost;
            pa.failed = pf.failed;
            pa.plan_fallbacks = pf.plan_fallbacks;
            for ((st, &kept), sums) in pa.steps.iter_mut().zip(&pf.kept).zip(&pf.sums) {
                if sums.len() != 5 {
                    return Err(bad("pairs.sums"));
                }
                *st = StepAccum {
                    kept,
                    sq_pos: FixedSum(int(&sums[0], "pairs.sums")?),
                    quad_pos: FixedSum(int(&sums[1], "pairs.sums")?),
                    sq_vel: FixedSum(int(&sums[2], "pairs.sums")?),
                    nees: FixedSum(int(&sums[3], "pairs.sums")?),
                    nis: FixedSum(int(&sums[4], "pairs.sums")?),
                };
            }
        }
        for (e, row) in acc.info.iter_mut().zip(&s.info) {
            if row.len() != 10 {
                return Err(bad("info"));
            }
            for (v, txt) in e.iter_mut().zip(row) {
                *v = FixedSum(int(txt, "info")?);
            }
        }
        for (p, row) in acc.paired.iter_mut().zip(&s.paired) {
            if row.len() != 4 {
                return Err(bad("paired"));
            }
            let count = |t: &String| t.parse::<u64>().map_err(|_| bad("paired"));
            *p = PairedAccum {
                d: FixedSum(int(&row[0], "paired")?),
                d2: FixedSum(int(&row[1], "paired")?),
                a_only_lost: count(&row[2])?,
                b_only_lost: count(&row[3])?,
            };
        }
        Ok(acc)
    }
}

impl PairAccum {
    /// Total kept runs at the final sample.
    pub fn kept_final(&self) -> u64 {
        self.steps.last().map_or(0, |s| s.kept)
    }
}

//! A study's outputs: the table, `per_step.csv`, `summary.csv` and `study.toml` (the resolved
//! scenario, seed, run range, crate version and the exact sums, enough to reproduce the
//! study or merge its shards), and the merge of shard directories.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{FixedSum, PairAccum, PairedAccum, StepAccum, StudyAccum, StudySpec};
use crate::csvio::{fmt_f64, write_atomic};
use crate::engagement::{Engagement, FilterKind};
use crate::error::{Error, Result};
use crate::metrics;
use crate::scenario::Scenario;
use crate::sensor::SensorModel;

/// The contract columns of `per_step.csv`, then extras (`mse_pos_m2`, `sd_sq_pos_m2`: mean
/// and standard deviation over kept runs of the squared position error, from which the
/// Monte Carlo standard error of the RMSE follows; `pcrlb_vel_mps`).
pub const PER_STEP_COLUMNS: [&str; 10] = [
    "filter",
    "sensor",
    "step",
    "t_s",
    "runs_kept",
    "rmse_pos_m",
    "rmse_vel_mps",
    "pcrlb_pos_m",
    "anees",
    "anis",
];

/// The contract columns of `summary.csv`, then extras (`anees_lo`, `anees_hi`: its
/// two-sided 95 % chi-square interval; `rmse_over_pcrlb`; `se_final_rmse_pos_m`;
/// `runs_failed`).
pub const SUMMARY_COLUMNS: [&str; 9] = [
    "filter",
    "sensor",
    "runs",
    "runs_lost",
    "track_loss_pct",
    "final_rmse_pos_m",
    "mean_rmse_pos_m",
    "final_pcrlb_pos_m",
    "anees",
];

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
    /// Filter.
    pub filter: FilterKind,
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

fn plan_name(planned: bool) -> &'static str {
    if planned { "planned" } else { "fixed" }
}

fn opt(v: Option<f64>) -> String {
    v.map(fmt_f64).unwrap_or_default()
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
                let (filter, sensor) = (key.filter, key.sensor);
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
                    filter,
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

    /// `per_step.csv`.
    pub fn per_step_csv(&self) -> String {
        let mut o = PER_STEP_COLUMNS.join(",");
        o.push_str(",mse_pos_m2,sd_sq_pos_m2,pcrlb_vel_mps,plan\n");
        for p in &self.pairs {
            for s in &p.steps {
                let _ = writeln!(
                    o,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    p.filter.name(),
                    p.sensor.name(),
                    s.step,
                    fmt_f64(s.t_s),
                    s.runs_kept,
                    opt(s.rmse_pos_m),
                    opt(s.rmse_vel_mps),
                    fmt_f64(s.pcrlb_pos_m),
                    opt(s.anees),
                    opt(s.anis),
                    opt(s.mse_pos_m2),
                    opt(s.sd_sq_pos_m2),
                    fmt_f64(s.pcrlb_vel_mps),
                    plan_name(p.planned),
                );
            }
        }
        o
    }

    /// `summary.csv`.
    pub fn summary_csv(&self) -> String {
        let mut o = SUMMARY_COLUMNS.join(",");
        o.push_str(
            ",anees_lo,anees_hi,rmse_over_pcrlb,se_final_rmse_pos_m,runs_failed,plan,plan_fallbacks\n",
        );
        for p in &self.pairs {
            let ratio = p.final_rmse_pos_m.map(|r| r / p.final_pcrlb_pos_m);
            let _ = writeln!(
                o,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                p.filter.name(),
                p.sensor.name(),
                p.runs,
                p.runs_lost,
                fmt_f64(p.track_loss_pct()),
                opt(p.final_rmse_pos_m),
                opt(p.mean_rmse_pos_m),
                fmt_f64(p.final_pcrlb_pos_m),
                opt(p.anees),
                opt(p.anees_interval.map(|i| i.0)),
                opt(p.anees_interval.map(|i| i.1)),
                opt(ratio),
                opt(p.se_final_rmse_pos_m),
                p.runs_failed,
                plan_name(p.planned),
                p.plan_fallbacks,
            );
        }
        o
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
    /// Index of a pair (its fixed-manoeuvre row) by names.
    pub fn pair_index(&self, filter: FilterKind, sensor: SensorModel) -> Option<usize> {
        self.pair_index_plan(filter, sensor, false)
    }

    /// Index of a pair's fixed (`planned = false`) or closed-loop row.
    pub fn pair_index_plan(
        &self,
        filter: FilterKind,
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

/// The table printed by `mc`.
pub fn summary_table(r: &StudyReport) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{} runs (runs {}..{} of seed {}), scenario {}; RMSE over runs that kept track (final error <= {} m)",
        r.accum.runs,
        r.spec.runs.start,
        r.spec.runs.end,
        r.spec.seed,
        r.scenario.name.as_deref().unwrap_or("(unnamed)"),
        r.scenario.tracker.track_loss_m
    );
    let _ = writeln!(
        o,
        "{:<6} {:<6} {:>7} {:>7} {:>12} {:>11} {:>12} {:>11} {:>25}",
        "filter",
        "sensor",
        "runs",
        "loss %",
        "final RMSE",
        "mean RMSE",
        "final PCRLB",
        "RMSE/PCRLB",
        "ANEES [95% interval]"
    );
    for p in &r.pairs {
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.1} m"));
        let sensor = if p.planned {
            format!("{}+plan", p.sensor.name())
        } else {
            p.sensor.name().to_string()
        };
        let _ = writeln!(
            o,
            "{:<6} {:<6} {:>7} {:>7.1} {:>12} {:>11} {:>10.1} m {:>11} {:>25}",
            p.filter.name(),
            sensor,
            p.runs,
            p.track_loss_pct(),
            f(p.final_rmse_pos_m),
            f(p.mean_rmse_pos_m),
            p.final_pcrlb_pos_m,
            p.final_rmse_pos_m.map_or("-".to_string(), |x| format!(
                "{:.2}",
                x / p.final_pcrlb_pos_m
            )),
            match (p.anees, p.anees_interval) {
                (Some(a), Some((lo, hi))) => format!("{a:.2} [{lo:.3}, {hi:.3}]"),
                (Some(a), None) => format!("{a:.2}"),
                _ => "-".to_string(),
            }
        );
    }
    // Paired comparisons of the sensor models, per filter, on the same runs.
    let mut lines = Vec::new();
    for &f in &r.spec.filters {
        for (i, &sa) in r.spec.sensors.iter().enumerate() {
            for &sb in &r.spec.sensors[..i] {
                let (Some(ia), Some(ib)) = (r.pair_index(f, sa), r.pair_index(f, sb)) else {
                    continue;
                };
                if let Some(c) = r.paired(ia, ib) {
                    lines.push(format!(
                        "  {}: {} vs {}: mean(e^2 - e^2) = {:.0} m^2 +/- {:.0} (p = {:.1e}); lost \
                         only by {}: {}, only by {}: {} (McNemar p = {:.1e})",
                        f.name(),
                        sa.name(),
                        sb.name(),
                        c.mean_d_m2,
                        c.se_d_m2,
                        c.p_error,
                        sa.name(),
                        c.a_only_lost,
                        sb.name(),
                        c.b_only_lost,
                        c.p_loss
                    ));
                }
            }
        }
    }
    // Planned against fixed manoeuvre, per filter and sensor model.
    for &f in &r.spec.filters {
        for &sn in &r.spec.sensors {
            let (Some(ip), Some(ix)) = (
                r.pair_index_plan(f, sn, true),
                r.pair_index_plan(f, sn, false),
            ) else {
                continue;
            };
            if let Some(c) = r.paired(ip, ix) {
                let rmse = |i: usize| r.pairs[i].final_rmse_pos_m.unwrap_or(f64::NAN);
                lines.push(format!(
                    "  {}/{}: planned vs the scenario's manoeuvre: final RMSE {:.1} m vs {:.1} m \
                     ({:+.1} %), mean(e^2 - e^2) = {:.0} m^2 +/- {:.0} (p = {:.1e}); lost only \
                     when planned: {}, only when fixed: {} (McNemar p = {:.1e}); {} runs kept \
                     the scenario's manoeuvre (no feasible plan)",
                    f.name(),
                    sn.name(),
                    rmse(ip),
                    rmse(ix),
                    100.0 * (rmse(ip) / rmse(ix) - 1.0),
                    c.mean_d_m2,
                    c.se_d_m2,
                    c.p_error,
                    c.a_only_lost,
                    c.b_only_lost,
                    c.p_loss,
                    r.pairs[ip].plan_fallbacks,
                ));
            }
        }
    }
    if !lines.is_empty() {
        let _ = writeln!(
            o,
            "Paired on the same runs (final errors capped at the loss threshold; one-sided p of \
             'the first is no better'):"
        );
        for l in lines {
            let _ = writeln!(o, "{l}");
        }
    }
    o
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
    /// Filters, in table order.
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
    fn from_report(r: &StudyReport) -> StudyFile {
        let a = &r.accum;
        StudyFile {
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            seed: r.spec.seed,
            run_start: r.spec.runs.start,
            run_end: r.spec.runs.end,
            filters: r
                .spec
                .filters
                .iter()
                .map(|f| f.name().to_string())
                .collect(),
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

    fn spec(&self, name: &str) -> Result<StudySpec> {
        let filters = self
            .filters
            .iter()
            .map(|f| {
                FilterKind::from_name(f)
                    .ok_or_else(|| Error::invalid(name, "filters", format!("unknown filter '{f}'")))
            })
            .collect::<Result<Vec<_>>>()?;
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

    fn accum(&self, name: &str, samples: usize) -> Result<StudyAccum> {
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

/// Checks that `dir` can take the outputs (creating it if needed) before a study runs.
pub fn prepare_out_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, &e))?;
    let probe = dir.join(format!(".towed-tma-write-test.{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| Error::io(dir, &e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Writes `per_step.csv`, `summary.csv` and `study.toml` into `dir`, each whole or not at all.
pub fn write_study(dir: &Path, r: &StudyReport) -> Result<()> {
    prepare_out_dir(dir)?;
    let study = toml::to_string(&StudyFile::from_report(r))
        .map_err(|e| Error::invalid("study", "study.toml", e.to_string()))?;
    // The CSVs first, the study file (which merge reads) last.
    write_atomic(&dir.join("per_step.csv"), r.per_step_csv().as_bytes())?;
    write_atomic(&dir.join("summary.csv"), r.summary_csv().as_bytes())?;
    write_atomic(&dir.join("study.toml"), study.as_bytes())?;
    Ok(())
}

/// Reads a study directory's `study.toml`.
pub fn read_study(dir: &Path) -> Result<(StudyFile, PathBuf)> {
    let path = dir.join("study.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, &e))?;
    let name = path.display().to_string();
    let de = toml::Deserializer::parse(&text)
        .map_err(|e| Error::invalid(&name, "(syntax)", e.to_string()))?;
    let file: StudyFile = serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        Error::invalid(&name, field, e.into_inner().message().to_string())
    })?;
    Ok((file, path))
}

/// Merges shard directories into the report the unsharded study gives. The studies must
/// share scenario, seed, filters, sensors and crate version, and their run ranges must not
/// overlap and must together be contiguous.
pub fn merge_dirs(dirs: &[PathBuf]) -> Result<(StudyReport, Engagement)> {
    let mut files = Vec::new();
    for d in dirs {
        files.push(read_study(d)?);
    }
    let Some(((first, first_path), rest)) = files.split_first() else {
        return Err(Error::invalid(
            "command line",
            "DIR",
            "merge needs at least one study directory",
        ));
    };
    let name0 = first_path.display().to_string();
    let scen0 = first.scenario.to_toml();
    for (f, p) in rest {
        let name = p.display().to_string();
        let differ = |what: &str| {
            Error::invalid(
                &name,
                what,
                format!("differs from {name0}: studies of different {what}s cannot be merged"),
            )
        };
        if f.scenario.to_toml() != scen0 {
            return Err(differ("scenario"));
        }
        if f.seed != first.seed {
            return Err(differ("seed"));
        }
        if f.filters != first.filters || f.sensors != first.sensors || f.plan != first.plan {
            return Err(differ("filter/sensor list"));
        }
        if f.crate_version != first.crate_version {
            return Err(differ("crate_version"));
        }
    }
    let mut ranges: Vec<(u64, u64, String)> = files
        .iter()
        .map(|(f, p)| (f.run_start, f.run_end, p.display().to_string()))
        .collect();
    ranges.sort();
    for w in ranges.windows(2) {
        if w[1].0 < w[0].1 {
            return Err(Error::invalid(
                &w[1].2,
                "run_start",
                format!(
                    "runs {}..{} overlap runs {}..{} of {}",
                    w[1].0, w[1].1, w[0].0, w[0].1, w[0].2
                ),
            ));
        }
        if w[1].0 > w[0].1 {
            return Err(Error::invalid(
                &w[1].2,
                "run_start",
                format!(
                    "runs {}..{} of {} and {}..{} leave a gap",
                    w[0].0, w[0].1, w[0].2, w[1].0, w[1].1
                ),
            ));
        }
    }
    let mut scenario = first.scenario.clone();
    scenario.source.name = name0.clone();
    scenario.validate()?;
    let e = Engagement::from_scenario(&scenario)?;
    let mut spec = first.spec(&name0)?;
    spec.runs = ranges[0].0..ranges[ranges.len() - 1].1;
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

impl PairAccum {
    /// Total kept runs at the final sample.
    pub fn kept_final(&self) -> u64 {
        self.steps.last().map_or(0, |s| s.kept)
    }
}

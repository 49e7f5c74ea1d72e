//! Line-array studies: the two-hypothesis trackers on conical angles, per tracker x
//! array-pose model, with the left/right resolution statistics (docs/tracking.md, *Towed
//! line arrays*).
//!
//! Run `i` draws exactly what run `i` of the bearing study draws ([`Engagement::draw_run`]);
//! its cones use the same normals. Runs are computed in parallel and reduced in run order,
//! so the result does not depend on the thread count.
//!
//! Per pair: the fraction of runs whose posterior of the true side at the end is `> 0.5`
//! (correct), `< 0.5` (wrong), or within `1e-9` of `1/2` or failed (unresolved); the median
//! and 90th percentile of the time to resolution (the first sample from which the true
//! side's posterior stays above 0.99, over the runs that reach it); the track loss and the
//! final RMSE of the merged estimate over the runs that kept track; the mean posterior of
//! the true side per sample. Paired comparisons use the final position error capped at the
//! track-loss threshold, as the bearing study does.

use std::ops::Range;

use rayon::prelude::*;

use crate::engagement::Engagement;
use crate::error::{Error, Result};
use crate::sensor::ArrayPoseModel;

/// What a line-array study runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConeStudySpec {
    /// Seed.
    pub seed: u64,
    /// Runs.
    pub runs: Range<u64>,
    /// Filters (`ekf`, `ukf`, `ckf`), in table order.
    pub filters: Vec<String>,
    /// Array-pose models, in table order.
    pub models: Vec<ArrayPoseModel>,
}

/// One run of one pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeRunRecord {
    /// Final position error capped at the track-loss threshold (the threshold for a
    /// failure), m.
    pub final_err_capped_m: f64,
    /// Lost or failed.
    pub lost: bool,
    /// Posterior of the true side at the end (`NaN` for a failure).
    pub p_true_end: f64,
    /// First sample index from which the true side stays above 0.99.
    pub resolved_from: Option<usize>,
}

/// The results of one tracker x array-pose model pair.
#[derive(Debug, Clone, PartialEq)]
pub struct ConePair {
    /// Filter name.
    pub filter: String,
    /// Array-pose model.
    pub model: ArrayPoseModel,
    /// Per run, in run order.
    pub runs: Vec<ConeRunRecord>,
    /// Sum over kept runs of the squared position error, per sample.
    pub sum_sq_pos_kept: Vec<f64>,
    /// Sum over kept runs of the merged estimate's NEES, per sample.
    pub sum_nees_kept: Vec<f64>,
    /// Sum over non-failed runs of the true side's posterior, per sample.
    pub sum_p_true: Vec<f64>,
    /// Non-failed runs (the divisor of `sum_p_true`).
    pub ran: u64,
}

/// Half-width around 1/2 within which a final posterior counts as unresolved.
pub const UNRESOLVED_BAND: f64 = 1e-9;

/// The level the true side's posterior must stay above to count as resolved.
pub const RESOLVED_LEVEL: f64 = 0.99;

impl ConePair {
    /// Number of runs.
    pub fn n(&self) -> usize {
        self.runs.len()
    }

    /// `(correct, wrong, unresolved)` counts at the end.
    pub fn verdicts(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for r in &self.runs {
            let p = r.p_true_end;
            if p.is_nan() || (p - 0.5).abs() <= UNRESOLVED_BAND {
                c.2 += 1;
            } else if p > 0.5 {
                c.0 += 1;
            } else {
                c.1 += 1;
            }
        }
        c
    }

    /// Runs whose filter failed numerically (counted as lost).
    pub fn failed(&self) -> usize {
        self.runs.iter().filter(|r| r.p_true_end.is_nan()).count()
    }

    /// NEES of the merged estimate averaged over kept runs and samples (`NaN` with none
    /// kept), and its two-sided 95 % chi-square interval (4 dof x kept runs x samples).
    pub fn anees(&self) -> (f64, Option<(f64, f64)>) {
        let n = self.kept() as u64 * self.sum_nees_kept.len() as u64;
        if n == 0 {
            return (f64::NAN, None);
        }
        let a = self.sum_nees_kept.iter().sum::<f64>() / n as f64;
        let iv = u32::try_from(n)
            .ok()
            .and_then(|n| crate::metrics::chi2_average_bounds(4, n, 0.95).ok());
        (a, iv)
    }

    /// Time average of the per-sample RMSE over kept runs, m (`NaN` with none kept).
    pub fn mean_rmse_m(&self) -> f64 {
        let k = self.kept();
        if k == 0 || self.sum_sq_pos_kept.is_empty() {
            return f64::NAN;
        }
        self.sum_sq_pos_kept
            .iter()
            .map(|s| (s / k as f64).sqrt())
            .sum::<f64>()
            / self.sum_sq_pos_kept.len() as f64
    }

    /// The Monte Carlo standard error of the final RMSE (delta method,
    /// `sd(e^2) / (2 sqrt(n) RMSE)` over the kept runs), m; `None` with fewer than 2 kept.
    pub fn se_final_rmse_m(&self) -> Option<f64> {
        let sq: Vec<f64> = self
            .runs
            .iter()
            .filter(|r| !r.lost)
            .map(|r| r.final_err_capped_m * r.final_err_capped_m)
            .collect();
        let n = sq.len() as f64;
        let r = self.final_rmse_m();
        if sq.len() < 2 || r.is_nan() || r <= 0.0 {
            return None;
        }
        let mse = sq.iter().sum::<f64>() / n;
        let var = sq.iter().map(|v| (v - mse).powi(2)).sum::<f64>() / (n - 1.0);
        Some(var.sqrt() / (2.0 * n.sqrt() * r))
    }

    /// Kept runs.
    pub fn kept(&self) -> usize {
        self.runs.iter().filter(|r| !r.lost).count()
    }

    /// Final RMSE of the merged estimate over kept runs, m (`NaN` with none kept).
    pub fn final_rmse_m(&self) -> f64 {
        let k = self.kept();
        match self.sum_sq_pos_kept.last() {
            Some(s) if k > 0 => (s / k as f64).sqrt(),
            _ => f64::NAN,
        }
    }

    /// The `q`-quantile (0..1, nearest rank) of the resolution sample index over the runs
    /// that resolved, or `None` if none did.
    pub fn resolution_quantile(&self, q: f64) -> Option<usize> {
        let mut v: Vec<usize> = self.runs.iter().filter_map(|r| r.resolved_from).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_unstable();
        let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
        Some(v[rank - 1])
    }

    /// Mean posterior of the true side per sample, over the runs that ran.
    pub fn mean_p_true(&self) -> Vec<f64> {
        self.sum_p_true
            .iter()
            .map(|s| s / self.ran.max(1) as f64)
            .collect()
    }
}

/// A paired comparison of two pairs on the same runs: `d = e_a^2 - e_b^2` (capped final
/// errors), its mean, standard error and the one-sided p-value of "a is no better" (normal
/// approximation; 1/2 when the differences have no spread).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConePaired {
    /// Runs.
    pub runs: usize,
    /// Mean of `d`, m^2.
    pub mean_d_m2: f64,
    /// Its standard error, m^2.
    pub se_d_m2: f64,
    /// One-sided p-value.
    pub p: f64,
}

/// A line-array study's results.
#[derive(Debug, Clone, PartialEq)]
pub struct ConeStudy {
    /// What was run.
    pub spec: ConeStudySpec,
    /// Sample times, s.
    pub times: Vec<f64>,
    /// Per pair, filter-major then model.
    pub pairs: Vec<ConePair>,
    /// The nominal PCRLB of the cone measurement with the side known, final position, m.
    pub pcrlb_final_pos_m: f64,
}

impl ConeStudy {
    /// The pair of `filter` and `model`.
    pub fn pair(&self, filter: &str, model: ArrayPoseModel) -> Option<&ConePair> {
        self.pairs
            .iter()
            .find(|p| p.filter == filter && p.model == model)
    }

    /// The paired comparison of `a` against `b` (both in the study).
    pub fn paired(&self, a: &ConePair, b: &ConePair) -> ConePaired {
        let d: Vec<f64> = a
            .runs
            .iter()
            .zip(&b.runs)
            .map(|(x, y)| x.final_err_capped_m.powi(2) - y.final_err_capped_m.powi(2))
            .collect();
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let var = d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        let se = (var / n).sqrt();
        // No spread (all differences equal, e.g. both lost in every run): no evidence either
        // way, p = 1/2, as the bearing study's paired comparisons say.
        let z = if se > 0.0 { mean / se } else { 0.0 };
        ConePaired {
            runs: d.len(),
            mean_d_m2: mean,
            se_d_m2: se,
            p: 0.5 * statrs::function::erf::erfc(-z / std::f64::consts::SQRT_2),
        }
    }
}

/// Runs a line-array study on `engagement` (a line-array scenario's).
pub fn run_cone_study(engagement: &Engagement, spec: &ConeStudySpec) -> Result<ConeStudy> {
    run_cone_study_progress(engagement, spec, &|_| {})
}

/// Runs per block of [`run_cone_study_progress`]: the per-run outputs of one block (each
/// pair's per-sample errors, NEES and posteriors) are held at once, about
/// `CONE_BLOCK x pairs x samples x 24` bytes.
pub const CONE_BLOCK: u64 = 512;

/// [`run_cone_study`], calling `progress` with the number of runs done after each block of
/// [`CONE_BLOCK`] runs. The runs of a block are computed in parallel and reduced in run
/// order, block after block, so the sums are those of one pass in run order whatever the
/// thread count; memory is the per-run records ([`ConeRunRecord`], 32 bytes per run and
/// pair, reserved fallibly: [`Error::OutOfMemory`] rather than an abort) plus one block.
pub fn run_cone_study_progress(
    engagement: &Engagement,
    spec: &ConeStudySpec,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<ConeStudy> {
    engagement.line_array_setup()?;
    for f in &spec.filters {
        if !crate::engagement::line_array::CONE_FILTERS.contains(&f.as_str()) {
            return Err(Error::invalid(
                "command line",
                "--filters",
                format!(
                    "'{f}' cannot run on conical angles (line-array trackers: {})",
                    crate::engagement::line_array::CONE_FILTERS.join(", ")
                ),
            ));
        }
    }
    let n_samples = engagement.samples();
    let threshold = engagement.loss.threshold_m;
    type Kept = Option<(Vec<f64>, Vec<f64>)>;
    type RunOut = Vec<(ConeRunRecord, Kept, Option<Vec<f64>>)>;
    let one_run = |run: u64| -> Result<RunOut> {
        let draw = engagement.draw_run(spec.seed, run)?;
        let mut out = Vec::new();
        for f in &spec.filters {
            for &m in &spec.models {
                let o = engagement.evaluate_cones(&draw, f, m)?;
                let rec = match &o.metrics {
                    Ok(met) => ConeRunRecord {
                        final_err_capped_m: met.final_pos_err_m().min(threshold),
                        lost: met.lost,
                        p_true_end: o.p_true().last().copied().unwrap_or(f64::NAN),
                        resolved_from: o.resolved_from(RESOLVED_LEVEL),
                    },
                    Err(_) => ConeRunRecord {
                        final_err_capped_m: threshold,
                        lost: true,
                        p_true_end: f64::NAN,
                        resolved_from: None,
                    },
                };
                let sq = o.metrics.as_ref().ok().filter(|m| !m.lost).map(|m| {
                    let sq = m.samples.iter().map(|s| s.pos_err_m * s.pos_err_m);
                    (sq.collect(), m.samples.iter().map(|s| s.nees).collect())
                });
                let pt = o.metrics.as_ref().ok().map(|_| o.p_true());
                out.push((rec, sq, pt));
            }
        }
        Ok(out)
    };
    let mut pairs: Vec<ConePair> = spec
        .filters
        .iter()
        .flat_map(|f| {
            spec.models.iter().map(move |&m| ConePair {
                filter: f.clone(),
                model: m,
                runs: Vec::new(),
                sum_sq_pos_kept: vec![0.0; n_samples],
                sum_nees_kept: vec![0.0; n_samples],
                sum_p_true: vec![0.0; n_samples],
                ran: 0,
            })
        })
        .collect();
    let total = spec.runs.end.saturating_sub(spec.runs.start);
    let records = usize::try_from(total).unwrap_or(usize::MAX);
    for pair in &mut pairs {
        pair.runs = crate::limits::try_vec(records, "line-array study: per-run records")?;
    }
    let mut start = spec.runs.start;
    while start < spec.runs.end {
        let end = spec.runs.end.min(start.saturating_add(CONE_BLOCK));
        let block: Vec<Result<RunOut>> = (start..end).into_par_iter().map(one_run).collect();
        for run in block {
            for (pair, (rec, sq, pt)) in pairs.iter_mut().zip(run?) {
                pair.runs.push(rec);
                if let Some((sq, nees)) = sq {
                    for (s, v) in pair.sum_sq_pos_kept.iter_mut().zip(sq) {
                        *s += v;
                    }
                    for (s, v) in pair.sum_nees_kept.iter_mut().zip(nees) {
                        *s += v;
                    }
                }
                if let Some(pt) = pt {
                    pair.ran += 1;
                    for (s, v) in pair.sum_p_true.iter_mut().zip(pt) {
                        *s += v;
                    }
                }
            }
        }
        progress(end - spec.runs.start);
        start = end;
    }
    let pcrlb = engagement.nominal_cone_pcrlb()?;
    Ok(ConeStudy {
        spec: spec.clone(),
        times: engagement.times.clone(),
        pairs,
        pcrlb_final_pos_m: pcrlb.last().map_or(f64::NAN, |p| p.pos_m),
    })
}

/// The columns of [`cone_summary_csv`].
pub const CONE_SUMMARY_COLUMNS: &str = "filter,sensor,runs,kept,track_loss_pct,final_rmse_pos_m,\
resolved_correct_frac,resolved_wrong_frac,unresolved_frac,resolution_median_min,\
resolution_p90_min,pcrlb_cone_final_pos_m";

/// The study as CSV: one row per pair ([`CONE_SUMMARY_COLUMNS`]); times to resolution in
/// minutes from the first sample, empty when no run resolved; RMSE empty with no kept run.
pub fn cone_summary_csv(s: &ConeStudy) -> String {
    let mut out = String::from(CONE_SUMMARY_COLUMNS);
    out.push('\n');
    let t0 = s.times.first().copied().unwrap_or(0.0);
    let minutes =
        |k: Option<usize>| k.map_or(String::new(), |k| format!("{}", (s.times[k] - t0) / 60.0));
    for p in &s.pairs {
        let n = p.n().max(1) as f64;
        let (c, w, u) = p.verdicts();
        let rmse = p.final_rmse_m();
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            p.filter,
            p.model.name(),
            p.n(),
            p.kept(),
            100.0 * (p.n() - p.kept()) as f64 / n,
            if rmse.is_finite() {
                format!("{rmse}")
            } else {
                String::new()
            },
            c as f64 / n,
            w as f64 / n,
            u as f64 / n,
            minutes(p.resolution_quantile(0.5)),
            minutes(p.resolution_quantile(0.9)),
            s.pcrlb_final_pos_m,
        ));
    }
    out
}

/// The final RMSE as the table prints it: metres to the unit, `-` when no run kept track.
fn rmse_cell(r: f64) -> String {
    if r.is_finite() {
        format!("{r:.0}")
    } else {
        "-".to_string()
    }
}

/// The study as a text table, with the paired comparisons of each filter's models in
/// table order (`e(a)^2 - e(b)^2` of the capped final errors).
pub fn cone_summary_table(s: &ConeStudy) -> String {
    let mut out = format!(
        "{:<6} {:<8} {:>5} {:>7} {:>11} {:>9} {:>8} {:>11} {:>11} {:>9}\n",
        "filter",
        "sensor",
        "runs",
        "loss %",
        "RMSE end m",
        "right %",
        "wrong %",
        "unresolved %",
        "t_res med",
        "t_res p90"
    );
    let t0 = s.times.first().copied().unwrap_or(0.0);
    let minutes = |k: Option<usize>| {
        k.map_or("-".to_string(), |k| {
            format!("{:.0} min", (s.times[k] - t0) / 60.0)
        })
    };
    for p in &s.pairs {
        let n = p.n().max(1) as f64;
        let (c, w, u) = p.verdicts();
        out.push_str(&format!(
            "{:<6} {:<8} {:>5} {:>7.1} {:>11} {:>9.1} {:>8.1} {:>12.1} {:>11} {:>9}\n",
            p.filter,
            p.model.name(),
            p.n(),
            100.0 * (p.n() - p.kept()) as f64 / n,
            rmse_cell(p.final_rmse_m()),
            100.0 * c as f64 / n,
            100.0 * w as f64 / n,
            100.0 * u as f64 / n,
            minutes(p.resolution_quantile(0.5)),
            minutes(p.resolution_quantile(0.9)),
        ));
    }
    out.push_str(&format!(
        "PCRLB of the cone measurement, side known (nominal truth), final position: {:.0} m\n",
        s.pcrlb_final_pos_m
    ));
    for f in &s.spec.filters {
        let ps: Vec<&ConePair> = s.pairs.iter().filter(|p| &p.filter == f).collect();
        for w in ps.windows(2) {
            let (a, b) = (w[1], w[0]);
            let c = s.paired(a, b);
            if c.runs < 2 {
                continue; // a paired test needs two runs, as in the bearing study
            }
            out.push_str(&format!(
                "paired {f}: e({})^2 - e({})^2 = {:.0} +/- {:.0} m^2 (one-sided {})\n",
                a.model.name(),
                b.model.name(),
                c.mean_d_m2,
                c.se_d_m2,
                super::p_value(c.p)
            ));
        }
    }
    out
}

/// The mean posterior of the true side per sample, per pair: `t_s` then one column
/// `p_true_<filter>_<sensor>` per pair.
pub fn cone_p_true_csv(s: &ConeStudy) -> String {
    let mut out = String::from("t_s");
    for p in &s.pairs {
        out.push_str(&format!(",p_true_{}_{}", p.filter, p.model.name()));
    }
    out.push('\n');
    let means: Vec<Vec<f64>> = s.pairs.iter().map(ConePair::mean_p_true).collect();
    for (k, t) in s.times.iter().enumerate() {
        out.push_str(&format!("{t}"));
        for m in &means {
            out.push_str(&format!(",{}", m[k]));
        }
        out.push('\n');
    }
    out
}

/// The study's `summary.csv`: every column of the bearing study's `summary.csv`
/// ([`super::SUMMARY_COLUMNS`] and its extras, the PCRLB being the cone's with the side
/// known, `plan` always `fixed`), then the resolution columns of [`cone_summary_csv`]
/// (`kept` onwards, `track_loss_pct` and `final_rmse_pos_m` not repeated).
pub fn cone_study_summary_csv(s: &ConeStudy) -> String {
    use crate::csvio::fmt_f64;
    let opt = |v: f64| {
        if v.is_finite() {
            fmt_f64(v)
        } else {
            String::new()
        }
    };
    let mut out = super::SUMMARY_COLUMNS.join(",");
    out.push_str(
        ",anees_lo,anees_hi,rmse_over_pcrlb,se_final_rmse_pos_m,runs_failed,plan,plan_fallbacks,\
kept,resolved_correct_frac,resolved_wrong_frac,unresolved_frac,resolution_median_min,\
resolution_p90_min,pcrlb_cone_final_pos_m\n",
    );
    let t0 = s.times.first().copied().unwrap_or(0.0);
    let minutes = |k: Option<usize>| k.map_or(String::new(), |k| fmt_f64((s.times[k] - t0) / 60.0));
    for p in &s.pairs {
        let n = p.n().max(1) as f64;
        let (c, w, u) = p.verdicts();
        let rmse = p.final_rmse_m();
        let (anees, iv) = p.anees();
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},fixed,0,{},{},{},{},{},{},{}\n",
            p.filter,
            p.model.name(),
            p.n(),
            p.n() - p.kept(),
            fmt_f64(100.0 * (p.n() - p.kept()) as f64 / n),
            opt(rmse),
            opt(p.mean_rmse_m()),
            fmt_f64(s.pcrlb_final_pos_m),
            opt(anees),
            iv.map_or(String::new(), |i| fmt_f64(i.0)),
            iv.map_or(String::new(), |i| fmt_f64(i.1)),
            opt(rmse / s.pcrlb_final_pos_m),
            p.se_final_rmse_m().map_or(String::new(), fmt_f64),
            p.failed(),
            p.kept(),
            fmt_f64(c as f64 / n),
            fmt_f64(w as f64 / n),
            fmt_f64(u as f64 / n),
            minutes(p.resolution_quantile(0.5)),
            minutes(p.resolution_quantile(0.9)),
            fmt_f64(s.pcrlb_final_pos_m),
        ));
    }
    out
}

/// Writes `summary.csv` ([`cone_study_summary_csv`]: the bearing study's columns, then the
/// resolution columns), `line_array_summary.csv` ([`cone_summary_csv`], kept as it was) and
/// `line_array_p_true.csv` ([`cone_p_true_csv`]) into `dir`, each whole or not at all.
pub fn write_cone_study(dir: &std::path::Path, s: &ConeStudy) -> Result<()> {
    super::prepare_out_dir(dir)?;
    crate::csvio::write_atomic(
        &dir.join("summary.csv"),
        cone_study_summary_csv(s).as_bytes(),
    )?;
    crate::csvio::write_atomic(
        &dir.join("line_array_summary.csv"),
        cone_summary_csv(s).as_bytes(),
    )?;
    crate::csvio::write_atomic(
        &dir.join("line_array_p_true.csv"),
        cone_p_true_csv(s).as_bytes(),
    )?;
    Ok(())
}

//! Line-array studies: the two-hypothesis trackers on conical angles, per tracker x
//! array-pose model, with the left/right resolution statistics (docs/tracking.md, *Towed
//! line arrays*).
//!
//! Run `i` draws exactly what run `i` of the bearing study draws ([`Engagement::draw_run`](crate::engagement::Engagement::draw_run));
//! its cones use the same normals.
//!
//! Per pair: the fraction of runs whose posterior of the true side at the end is `> 0.5`
//! (correct), `< 0.5` (wrong), or within `1e-9` of `1/2` or failed (unresolved); the median
//! and 90th percentile of the time to resolution (the first sample from which the true
//! side's posterior stays above 0.99, over the runs that reach it); the track loss and the
//! final RMSE of the merged estimate over the runs that kept track; the mean posterior of
//! the true side per sample. Paired comparisons use the final position error capped at the
//! track-loss threshold, as the bearing study does.
//!
//! # Exact, mergeable sums
//!
//! As in the bearing study ([`super::accum`]), a study keeps sufficient statistics, never
//! runs: integer counts (runs, failed, kept, the three verdicts, and per sample index the
//! number of runs resolved from it), and fixed-point sums ([`FixedSum`](super::FixedSum), `i128`) per sample
//! of the squared position error and the NEES over kept runs ([`ErrSum`], 2^-40) and of
//! the true side's posterior over the runs that ran ([`ProbSum`], 2^-80), with, over kept
//! runs, the capped final squared error `e^2` and its square `e^4`, and, for every two pairs
//! A < B, the sums of `d = e_A^2 - e_B^2` and `d^2` over all runs ([`PairedAccum`]). Integer
//! addition is associative, so any thread count and any split into shards
//! ([`ConeStudy::merge`], `towed-tma merge`) gives the same bits; memory is
//! O(pairs^2 + pairs x samples), flat in the number of runs.
//!
//! The fraction bits are the bearing study's for the same magnitudes: 40 for squared
//! errors, NEES, `e^2`, `e^4` and `d`, `d^2` (rounding 4.5e-13 m^2 per value against errors
//! of tens of metres and more, i.e. below 1e-15 relative; a squared error of 1e10 m^2 is
//! 2^73 at this scale, leaving 2^54 runs of headroom, and `e^4`, `d^2 <= L^4` with the
//! threshold `L` are checked to fit for the study's runs, [`check_sums_fit`]); 80 for
//! the posteriors, which lie in `[0, 1]` ([`ProbSum`]: 2^47 runs of headroom).
//!
//! The statistics that used two passes over the runs use the one-pass forms of these sums:
//! the variance of `n` values `x` is `(sum x^2 - n m^2) / (n - 1)` with `m = sum x / n`
//! (clamped at 0 against rounding), for the squared final errors of
//! [`ConePair::se_final_rmse_m`] and the paired differences of [`ConeStudy::paired`]; the
//! nearest-rank quantile of the resolution sample index is read off its histogram
//! ([`ConePair::resolution_quantile`]).

mod file;
mod output;
mod run;
#[cfg(test)]
mod tests;

pub use self::file::{
    ConePairFile, ConeStudyFile, ConeSumsFile, LINE_ARRAY_STUDY, is_line_array_study,
    is_line_array_text, merge_cone_dirs, read_cone_study, write_cone_outputs,
};
pub use self::output::{
    CONE_SUMMARY_COLUMNS, cone_p_true_csv, cone_study_summary_csv, cone_summary_csv,
    cone_summary_table, write_cone_study,
};
pub use self::run::{CONE_BLOCK, check_sums_fit, run_cone_study, run_cone_study_progress};

use std::ops::Range;

use super::{ErrSum, PairedAccum, ProbSum};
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

/// The results of one tracker x array-pose model pair: counts and exact sums over its runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConePair {
    /// Filter name.
    pub filter: String,
    /// Array-pose model.
    pub model: ArrayPoseModel,
    /// Runs.
    pub runs: u64,
    /// Non-failed runs (the divisor of `p_true`).
    pub ran: u64,
    /// Runs whose filter failed numerically (counted as lost and unresolved).
    pub failed: u64,
    /// Runs that kept track (final error at most the threshold, not failed).
    pub kept_runs: u64,
    /// Runs whose true side's posterior at the end is above 1/2 (outside the band).
    pub correct: u64,
    /// Runs whose true side's posterior at the end is below 1/2 (outside the band).
    pub wrong: u64,
    /// Runs within [`UNRESOLVED_BAND`] of 1/2 at the end, or failed.
    pub unresolved: u64,
    /// Per sample index `k`: the runs resolved from `k` (the true side above
    /// [`RESOLVED_LEVEL`] from `k` to the end).
    pub resolved_from: Vec<u64>,
    /// Per sample: sum over kept runs of the squared position error, m^2.
    pub sq_pos_kept: Vec<ErrSum>,
    /// Per sample: sum over kept runs of the merged estimate's NEES.
    pub nees_kept: Vec<ErrSum>,
    /// Per sample: sum over non-failed runs of the true side's posterior.
    pub p_true: Vec<ProbSum>,
    /// Sum over kept runs of the capped final squared error `e^2`, m^2.
    pub final_sq_kept: ErrSum,
    /// Sum over kept runs of `e^4`, m^4.
    pub final_quad_kept: ErrSum,
}

/// Half-width around 1/2 within which a final posterior counts as unresolved.
pub const UNRESOLVED_BAND: f64 = 1e-9;

/// The level the true side's posterior must stay above to count as resolved.
pub const RESOLVED_LEVEL: f64 = 0.99;

/// The nearest-rank `q`-quantile (0..1) of values given by their histogram
/// (`counts[k]` values equal to `k`): the value of rank `ceil(q n)` (clamped to `1..=n`) in
/// ascending order, as sorting the `n` values and taking element `rank - 1` gives; `None`
/// when the histogram is empty.
pub fn histogram_quantile(counts: &[u64], q: f64) -> Option<usize> {
    let n: u64 = counts.iter().sum();
    if n == 0 {
        return None;
    }
    // `as` saturates: a NaN or negative q gives rank 1, as the sorted form's clamp does.
    let rank = ((q * n as f64).ceil() as u64).clamp(1, n);
    let mut seen = 0;
    counts.iter().position(|&c| {
        seen += c;
        seen >= rank
    })
}

impl ConePair {
    /// Empty sums for `samples` samples.
    pub fn new(filter: &str, model: ArrayPoseModel, samples: usize) -> ConePair {
        ConePair {
            filter: filter.to_string(),
            model,
            runs: 0,
            ran: 0,
            failed: 0,
            kept_runs: 0,
            correct: 0,
            wrong: 0,
            unresolved: 0,
            resolved_from: vec![0; samples],
            sq_pos_kept: vec![ErrSum::ZERO; samples],
            nees_kept: vec![ErrSum::ZERO; samples],
            p_true: vec![ProbSum::ZERO; samples],
            final_sq_kept: ErrSum::ZERO,
            final_quad_kept: ErrSum::ZERO,
        }
    }

    /// Adds another pair's sums (exact, so the order of merging does not matter; both
    /// must have the same number of samples).
    pub fn merge(&mut self, o: &ConePair) {
        self.runs += o.runs;
        self.ran += o.ran;
        self.failed += o.failed;
        self.kept_runs += o.kept_runs;
        self.correct += o.correct;
        self.wrong += o.wrong;
        self.unresolved += o.unresolved;
        for (a, b) in self.resolved_from.iter_mut().zip(&o.resolved_from) {
            *a += b;
        }
        for (a, b) in self.sq_pos_kept.iter_mut().zip(&o.sq_pos_kept) {
            a.merge(b);
        }
        for (a, b) in self.nees_kept.iter_mut().zip(&o.nees_kept) {
            a.merge(b);
        }
        for (a, b) in self.p_true.iter_mut().zip(&o.p_true) {
            a.merge(b);
        }
        self.final_sq_kept.merge(&o.final_sq_kept);
        self.final_quad_kept.merge(&o.final_quad_kept);
    }

    /// Number of runs.
    pub fn n(&self) -> usize {
        self.runs as usize
    }

    /// `(correct, wrong, unresolved)` counts at the end.
    pub fn verdicts(&self) -> (usize, usize, usize) {
        (
            self.correct as usize,
            self.wrong as usize,
            self.unresolved as usize,
        )
    }

    /// Runs whose filter failed numerically (counted as lost).
    pub fn failed(&self) -> usize {
        self.failed as usize
    }

    /// NEES of the merged estimate averaged over kept runs and samples (`NaN` with none
    /// kept), and its two-sided 95 % chi-square interval (4 dof x kept runs x samples). The
    /// sum over samples is the exact sum of the per-sample fixed-point sums.
    pub fn anees(&self) -> (f64, Option<(f64, f64)>) {
        let n = self.kept_runs * self.nees_kept.len() as u64;
        if n == 0 {
            return (f64::NAN, None);
        }
        let total = self
            .nees_kept
            .iter()
            .fold(ErrSum::ZERO, |mut a, s| {
                a.merge(s);
                a
            })
            .value();
        let iv = u32::try_from(n)
            .ok()
            .and_then(|n| crate::metrics::chi2_average_bounds(4, n, 0.95).ok());
        (total / n as f64, iv)
    }

    /// Time average of the per-sample RMSE over kept runs, m (`NaN` with none kept).
    pub fn mean_rmse_m(&self) -> f64 {
        let k = self.kept_runs;
        if k == 0 || self.sq_pos_kept.is_empty() {
            return f64::NAN;
        }
        self.sq_pos_kept
            .iter()
            .map(|s| (s.value() / k as f64).sqrt())
            .sum::<f64>()
            / self.sq_pos_kept.len() as f64
    }

    /// The Monte Carlo standard error of the final RMSE (delta method,
    /// `sd(e^2) / (2 sqrt(n) RMSE)` over the `n` kept runs, with the one-pass variance
    /// `sd(e^2)^2 = (sum e^4 - n mse^2) / (n - 1)`, `mse = sum e^2 / n`, clamped at 0), m;
    /// `None` with fewer than 2 kept.
    pub fn se_final_rmse_m(&self) -> Option<f64> {
        let n = self.kept_runs as f64;
        let r = self.final_rmse_m();
        if self.kept_runs < 2 || r.is_nan() || r <= 0.0 {
            return None;
        }
        let mse = self.final_sq_kept.value() / n;
        let var = ((self.final_quad_kept.value() - n * mse * mse) / (n - 1.0)).max(0.0);
        Some(var.sqrt() / (2.0 * n.sqrt() * r))
    }

    /// Kept runs.
    pub fn kept(&self) -> usize {
        self.kept_runs as usize
    }

    /// Final RMSE of the merged estimate over kept runs, m (`NaN` with none kept).
    pub fn final_rmse_m(&self) -> f64 {
        let k = self.kept_runs;
        match self.sq_pos_kept.last() {
            Some(s) if k > 0 => (s.value() / k as f64).sqrt(),
            _ => f64::NAN,
        }
    }

    /// The `q`-quantile (0..1, nearest rank) of the resolution sample index over the runs
    /// that resolved, or `None` if none did ([`histogram_quantile`] of
    /// [`ConePair::resolved_from`]).
    pub fn resolution_quantile(&self, q: f64) -> Option<usize> {
        histogram_quantile(&self.resolved_from, q)
    }

    /// Mean posterior of the true side per sample, over the runs that ran.
    pub fn mean_p_true(&self) -> Vec<f64> {
        self.p_true
            .iter()
            .map(|s| s.value() / self.ran.max(1) as f64)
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
    /// Paired sums of `d = e_A^2 - e_B^2` and `d^2` over all runs (capped final errors) for
    /// every two pairs `A < B` (indices into `pairs`), in lexicographic order
    /// ([`ConeStudy::paired_index`]), with the discordant track losses.
    pub paired_sums: Vec<PairedAccum>,
    /// The nominal PCRLB of the cone measurement with the side known, final position, m.
    pub pcrlb_final_pos_m: f64,
}

impl ConeStudy {
    /// Empty sums for `spec` on `times` (no run folded in; `spec.runs` is kept as given).
    pub fn empty(spec: &ConeStudySpec, times: &[f64], pcrlb_final_pos_m: f64) -> ConeStudy {
        let pairs: Vec<ConePair> = spec
            .filters
            .iter()
            .flat_map(|f| {
                spec.models
                    .iter()
                    .map(move |&m| ConePair::new(f, m, times.len()))
            })
            .collect();
        let n = pairs.len();
        ConeStudy {
            spec: spec.clone(),
            times: times.to_vec(),
            pairs,
            paired_sums: vec![PairedAccum::default(); n * n.saturating_sub(1) / 2],
            pcrlb_final_pos_m,
        }
    }

    /// Index into `paired_sums` of pairs `a < b`.
    pub fn paired_index(&self, a: usize, b: usize) -> usize {
        let n = self.pairs.len();
        debug_assert!(a < b && b < n);
        a * (2 * n - a - 1) / 2 + (b - a - 1)
    }

    /// Adds the sums of `o`, a study of the same scenario, seed, filters and models on other
    /// runs (exact: any order of merging gives the same bits). The run range is not
    /// touched: the caller sets `spec.runs` to the union.
    pub fn merge(&mut self, o: &ConeStudy) {
        for (a, b) in self.pairs.iter_mut().zip(&o.pairs) {
            a.merge(b);
        }
        for (a, b) in self.paired_sums.iter_mut().zip(&o.paired_sums) {
            a.d.merge(&b.d);
            a.d2.merge(&b.d2);
            a.a_only_lost += b.a_only_lost;
            a.b_only_lost += b.b_only_lost;
        }
    }

    /// The pair of `filter` and `model`.
    pub fn pair(&self, filter: &str, model: ArrayPoseModel) -> Option<&ConePair> {
        self.pairs
            .iter()
            .find(|p| p.filter == filter && p.model == model)
    }

    /// The index of `p` in `pairs` (the pair itself, else the first of its filter and model).
    fn index_of(&self, p: &ConePair) -> Option<usize> {
        self.pairs
            .iter()
            .position(|q| std::ptr::eq(q, p))
            .or_else(|| {
                self.pairs
                    .iter()
                    .position(|q| q.filter == p.filter && q.model == p.model)
            })
    }

    /// The paired comparison of `a` against `b` (both in the study) over all `n` runs:
    /// `mean = sum d / n`, `se^2 = (sum d^2 - n mean^2) / (max(n - 1, 1) n)` (clamped at 0),
    /// `p = Phi(-mean / se)`, 1/2 when `se = 0`. A pair against itself, a pair not in the
    /// study, or a study of no runs gives mean and standard error 0 and p = 1/2.
    pub fn paired(&self, a: &ConePair, b: &ConePair) -> ConePaired {
        let runs = a.n().min(b.n());
        let none = ConePaired {
            runs,
            mean_d_m2: 0.0,
            se_d_m2: 0.0,
            p: 0.5,
        };
        let (Some(ia), Some(ib)) = (self.index_of(a), self.index_of(b)) else {
            return ConePaired { runs: 0, ..none };
        };
        if ia == ib || runs == 0 {
            return none;
        }
        let (lo, hi, sign) = if ia < ib {
            (ia, ib, 1.0)
        } else {
            (ib, ia, -1.0)
        };
        let s = &self.paired_sums[self.paired_index(lo, hi)];
        let n = runs as f64;
        // `+ 0.0`: the mirrored sum of no difference is 0, not -0 (as the sum of the
        // differences in run order gave).
        let mean = sign * s.d.value() / n + 0.0;
        let var = ((s.d2.value() - n * mean * mean) / (n - 1.0).max(1.0)).max(0.0);
        let se = (var / n).sqrt();
        // No spread (all differences equal, e.g. both lost in every run): no evidence either
        // way, p = 1/2, as the bearing study's paired comparisons say.
        let z = if se > 0.0 { mean / se } else { 0.0 };
        ConePaired {
            runs,
            mean_d_m2: mean,
            se_d_m2: se,
            p: 0.5 * statrs::function::erf::erfc(-z / std::f64::consts::SQRT_2),
        }
    }
}

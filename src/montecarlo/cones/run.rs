//! Running a line-array study: each run's outcome per pair, folded into the exact sums of
//! [`ConeStudy`] in parallel.

use rayon::prelude::*;

use super::{ConeStudy, ConeStudySpec, RESOLVED_LEVEL, UNRESOLVED_BAND};
use crate::engagement::Engagement;
use crate::error::{Error, Result};
use crate::montecarlo::{ErrSum, ProbSum};

/// Refuses a study of `runs` runs whose track-loss threshold `L` is too large for the
/// exact sums: the largest per-run terms bounded by `L` are `e^4 <= L^4` and
/// `d^2 <= L^4` (m^4), summed at 2^-40 in an `i128`, so `runs x L^4 x 2^40` must stay
/// below 2^126 (at the shipped 1 km, 2^46 runs; 100,000 runs allow `L` up to about
/// 170 km). Errors above `L` in kept runs' earlier samples are refused per value instead
/// (the run counts as failed).
pub fn check_sums_fit(threshold_m: f64, runs: u64) -> Result<()> {
    let total = runs.max(1) as f64 * threshold_m.powi(4) * 2f64.powi(40);
    if total.is_finite() && total < 2f64.powi(126) {
        return Ok(());
    }
    Err(Error::invalid(
        "scenario",
        "tracker.track_loss_m",
        format!(
            "{threshold_m} m is too large for the exact sums of a line-array study of {runs} \
             runs (runs x track_loss_m^4 must stay below 2^86 m^4)"
        ),
    ))
}

/// Runs a line-array study on `engagement` (a line-array scenario's).
pub fn run_cone_study(engagement: &Engagement, spec: &ConeStudySpec) -> Result<ConeStudy> {
    run_cone_study_progress(engagement, spec, &|_| {})
}

/// Runs per block of [`run_cone_study_progress`]: progress is reported after each block.
pub const CONE_BLOCK: u64 = 512;

/// One run of one pair, ready to fold.
pub(super) struct ConeRun {
    /// `None` when the filter failed (or a statistic cannot be represented exactly).
    pub(super) ran: Option<Ran>,
    /// Final position error capped at the track-loss threshold (the threshold for a
    /// failure), m.
    pub(super) capped: f64,
}

/// A run that did not fail.
pub(super) struct Ran {
    /// The true side's posterior per sample.
    pub(super) p_true: Vec<f64>,
    /// First sample index from which the true side stays above [`RESOLVED_LEVEL`].
    pub(super) resolved_from: Option<usize>,
    /// Per sample (squared position error, NEES) when the track was kept.
    pub(super) kept: Option<Vec<(f64, f64)>>,
}

/// True when every statistic of a non-failed run can be summed exactly (finite and not
/// absurdly large: [`FixedSum::quantize`](crate::montecarlo::FixedSum::quantize)).
pub(super) fn representable(r: &Ran, capped: f64) -> bool {
    r.p_true.iter().all(|&p| ProbSum::quantize(p).is_some())
        && !r.p_true.is_empty()
        && r.resolved_from.is_none_or(|k| k < r.p_true.len())
        && r.kept.as_ref().is_none_or(|k| {
            ErrSum::quantize(capped.powi(4)).is_some()
                && k.iter().all(|&(sq, nees)| {
                    ErrSum::quantize(sq).is_some() && ErrSum::quantize(nees).is_some()
                })
        })
}

/// Folds one run (its pairs in table order) into `acc`.
pub(super) fn fold(acc: &mut ConeStudy, run: Vec<ConeRun>) {
    for (pair, r) in acc.pairs.iter_mut().zip(&run) {
        pair.runs += 1;
        let Some(ran) = &r.ran else {
            pair.failed += 1;
            pair.unresolved += 1;
            continue;
        };
        pair.ran += 1;
        let p_end = ran.p_true.last().copied().unwrap_or(0.5);
        if (p_end - 0.5).abs() <= UNRESOLVED_BAND {
            pair.unresolved += 1;
        } else if p_end > 0.5 {
            pair.correct += 1;
        } else {
            pair.wrong += 1;
        }
        if let Some(c) = ran
            .resolved_from
            .and_then(|k| pair.resolved_from.get_mut(k))
        {
            *c += 1;
        }
        for (s, &p) in pair.p_true.iter_mut().zip(&ran.p_true) {
            s.add(p);
        }
        if let Some(k) = &ran.kept {
            pair.kept_runs += 1;
            for ((s, n), &(sq, nees)) in pair.sq_pos_kept.iter_mut().zip(&mut pair.nees_kept).zip(k)
            {
                s.add(sq);
                n.add(nees);
            }
            let e2 = r.capped * r.capped;
            pair.final_sq_kept.add(e2);
            pair.final_quad_kept.add(e2 * e2);
        }
    }
    let lost: Vec<bool> = run
        .iter()
        .map(|r| r.ran.as_ref().is_none_or(|x| x.kept.is_none()))
        .collect();
    let n = run.len();
    let mut idx = 0;
    for a in 0..n {
        for b in a + 1..n {
            let d = run[a].capped * run[a].capped - run[b].capped * run[b].capped;
            let p = &mut acc.paired_sums[idx];
            p.d.add(d);
            p.d2.add(d * d);
            p.a_only_lost += u64::from(lost[a] && !lost[b]);
            p.b_only_lost += u64::from(lost[b] && !lost[a]);
            idx += 1;
        }
    }
}

/// [`run_cone_study`], calling `progress` with the number of runs done after each block of
/// [`CONE_BLOCK`] runs. Runs are computed in parallel on the current rayon pool and folded
/// into exact sums (see the module docs), so the result is the same bits whatever the
/// thread count; memory is a few copies of the sums (per worker), flat in the runs.
///
/// A run whose posterior or kept-track statistics cannot be summed exactly (not finite, or
/// beyond [`FixedSum::quantize`](crate::montecarlo::FixedSum::quantize)'s range) counts as failed: deterministic, never a NaN. A
/// study whose sums of `L^4` (the track-loss threshold `L`) could overflow is refused
/// ([`check_sums_fit`]).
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
    let threshold = engagement.loss.threshold_m;
    check_sums_fit(threshold, spec.runs.end.saturating_sub(spec.runs.start))?;
    let one_run = |run: u64| -> Result<Vec<ConeRun>> {
        let draw = engagement.draw_run(spec.seed, run)?;
        let mut out = Vec::new();
        for f in &spec.filters {
            for &m in &spec.models {
                let o = engagement.evaluate_cones(&draw, f, m)?;
                let r = match &o.metrics {
                    Ok(met) => {
                        let capped = met.final_pos_err_m().min(threshold);
                        let ran = Ran {
                            p_true: o.p_true(),
                            resolved_from: o.resolved_from(RESOLVED_LEVEL),
                            kept: (!met.lost).then(|| {
                                met.samples
                                    .iter()
                                    .map(|s| (s.pos_err_m * s.pos_err_m, s.nees))
                                    .collect()
                            }),
                        };
                        if representable(&ran, capped) {
                            ConeRun {
                                ran: Some(ran),
                                capped,
                            }
                        } else {
                            ConeRun {
                                ran: None,
                                capped: threshold,
                            }
                        }
                    }
                    Err(_) => ConeRun {
                        ran: None,
                        capped: threshold,
                    },
                };
                out.push(r);
            }
        }
        Ok(out)
    };
    let pcrlb = engagement.nominal_cone_pcrlb()?;
    let pcrlb = pcrlb.last().map_or(f64::NAN, |p| p.pos_m);
    let empty = || ConeStudy::empty(spec, &engagement.times, pcrlb);
    let mut total = empty();
    let mut start = spec.runs.start;
    while start < spec.runs.end {
        let end = spec.runs.end.min(start.saturating_add(CONE_BLOCK));
        let block = (start..end)
            .into_par_iter()
            .try_fold(empty, |mut acc, run| {
                fold(&mut acc, one_run(run)?);
                Ok::<_, Error>(acc)
            })
            .try_reduce(empty, |mut a, b| {
                a.merge(&b);
                Ok(a)
            })?;
        total.merge(&block);
        progress(end - spec.runs.start);
        start = end;
    }
    Ok(total)
}

//! Monte Carlo studies: paired, parallel, deterministic, shardable, streaming.
//!
//! Run `i` of a study with seed `s` draws everything from its own stream
//! ([`crate::engagement::run_rng`]: ChaCha8 keyed by `s`, stream `i`): the truth's process
//! noise, the bearing noise and the prior. Every tracker x sensor-model pair runs on the same
//! draws (a paired comparison).
//!
//! Trackers are [`Tracker`] trait objects keyed by their names: [`run_study`] runs the
//! built-in ones the spec names ([`crate::engagement::registry`]), and [`run_study_with`]
//! runs a user's trackers beside them, on the same draws, with the same sums, tables, files
//! and paired comparisons. Runs are folded into [`StudyAccum`], whose sums are exact
//! fixed-point integers ([`accum`]), so the result does not depend on the order the runs are
//! added in: any thread count and any split into shards gives the same bits, and the memory
//! is flat in the number of runs (the accumulators hold per-sample sums, never runs).
//!
//! Per pair and sample the study keeps, over the runs that kept track (final position error
//! at most the threshold, docs/tracking.md, *Metrics*): the count, the sums of squared position
//! and velocity
//! errors, of the fourth power of the position error (for the Monte Carlo standard error of
//! the RMSE), of NEES and of NIS. Per sample, over all runs, it keeps the sum of the bearing
//! information terms `H^T R^-1 H` at the true sensor, from which the PCRLB's expectation over
//! the truth ensemble follows. For paired tests between configurations it keeps, for every
//! two pairs A and B, the sums of `d = e_A^2 - e_B^2` and `d^2` over all runs, with `e` the
//! final position error capped at the track-loss threshold (a lost or failed track counts as
//! the threshold).
//!
//! The line-array study ([`cones`]) keeps exact sums the same way (counts, a histogram of
//! the resolution times, fixed-point sums per sample and per two pairs), so it too is the
//! same bits for any thread count and shards and merges exactly; its `study.toml` says
//! `study = "line-array"`, and the merges refuse to mix the two kinds.

pub mod accum;
mod closed_loop;
pub mod cones;
mod output;
mod work;

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

pub use self::accum::{ErrSum, FixedSum, InfoSum, ProbSum};
pub use self::closed_loop::ClosedLoop;
use self::closed_loop::Planned;
pub use self::output::{
    PER_STEP_COLUMNS, PairSummary, PairedComparison, SUMMARY_COLUMNS, StepRow, StudyFile,
    StudyReport, mcnemar_one_sided, merge_dirs, p_value, prepare_out_dir, read_study,
    summary_table, write_study,
};

use crate::engagement::Engagement;
use crate::error::{Error, Result};
use crate::sensor::SensorModel;
use crate::tracking::{StateMatrix, Tracker};

/// What a study runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StudySpec {
    /// Seed of the study.
    pub seed: u64,
    /// The runs of this (shard of the) study.
    pub runs: Range<u64>,
    /// Tracker names ([`Tracker::name`]), in table order; unique. [`run_study`] builds the
    /// built-in ones; [`run_study_with`] takes a user's trackers beside them.
    pub filters: Vec<String>,
    /// Sensor-position models, in table order.
    pub sensors: Vec<SensorModel>,
    /// Also run every pair closed loop: its tracker plans the manoeuvre at the decision time
    /// from its own estimate and the ship flies that plan ([`crate::planner`]).
    pub plan: bool,
}

/// One row of a study: a tracker, a sensor-position model, and whether the ship flew the
/// scenario's manoeuvre or the tracker's plan.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct PairKey {
    /// The tracker's name.
    pub filter: String,
    /// Sensor-position model.
    pub sensor: SensorModel,
    /// True for the closed-loop (planned) row.
    pub planned: bool,
}

impl StudySpec {
    /// The rows in table order: tracker-major, then sensor, then fixed before planned.
    pub fn pairs(&self) -> Vec<PairKey> {
        self.pair_slots()
            .map(|p| PairKey {
                filter: self.filters[p.tracker].clone(),
                sensor: p.sensor,
                planned: p.planned,
            })
            .collect()
    }

    /// The rows in table order, the tracker by its index in `filters`.
    fn pair_slots(&self) -> impl Iterator<Item = PairSlot> + '_ {
        (0..self.filters.len()).flat_map(move |tracker| {
            self.sensors.iter().flat_map(move |&sensor| {
                [false, true]
                    .into_iter()
                    .filter(|&planned| !planned || self.plan)
                    .map(move |planned| PairSlot {
                        tracker,
                        sensor,
                        planned,
                    })
            })
        })
    }
}

/// A row of a study with its tracker by index into [`StudySpec::filters`].
#[derive(Debug, Clone, Copy)]
struct PairSlot {
    tracker: usize,
    sensor: SensorModel,
    planned: bool,
}

/// Runs `[floor((i - 1) N / K), floor(i N / K))` of shard `i` of `k` (1-based) of an
/// `n`-run study.
pub fn shard_range(n: u64, i: u64, k: u64) -> Result<Range<u64>> {
    if k == 0 || i == 0 || i > k {
        return Err(Error::invalid(
            "command line",
            "--shard",
            format!("must be I/K with 1 <= I <= K (got {i}/{k})"),
        ));
    }
    if k > n {
        return Err(Error::invalid(
            "command line",
            "--shard",
            format!("{k} shards of {n} runs would leave shards empty"),
        ));
    }
    let lo = ((i - 1) as u128 * n as u128 / k as u128) as u64;
    let hi = (i as u128 * n as u128 / k as u128) as u64;
    Ok(lo..hi)
}

/// Per-sample sums of one pair over the runs that kept track.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct StepAccum {
    /// Runs that kept track.
    pub kept: u64,
    /// Sum of squared position errors, m^2.
    pub sq_pos: ErrSum,
    /// Sum of fourth powers of the position errors, m^4.
    pub quad_pos: ErrSum,
    /// Sum of squared velocity errors, m^2/s^2.
    pub sq_vel: ErrSum,
    /// Sum of NEES.
    pub nees: ErrSum,
    /// Sum of NIS (0 at the first sample, which has no update).
    pub nis: ErrSum,
}

/// One pair's sums.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PairAccum {
    /// Runs.
    pub runs: u64,
    /// Runs that lost track (including failed filters).
    pub lost: u64,
    /// Runs whose filter failed numerically (a subset of `lost`).
    pub failed: u64,
    /// Planned rows: runs where no feasible plan was found (or the tracker failed before the
    /// decision) and the ship kept the scenario's manoeuvre.
    pub plan_fallbacks: u64,
    /// Per sample.
    pub steps: Vec<StepAccum>,
}

/// Paired sums between two pairs A and B.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PairedAccum {
    /// Sum of `d = e_A^2 - e_B^2` (capped final errors), m^2.
    pub d: ErrSum,
    /// Sum of `d^2`, m^4.
    pub d2: ErrSum,
    /// Runs where A lost track and B kept it (the discordant pairs of McNemar's test).
    pub a_only_lost: u64,
    /// Runs where B lost track and A kept it.
    pub b_only_lost: u64,
}

/// The exact sufficient statistics of (a shard of) a study.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StudyAccum {
    /// Runs folded in.
    pub runs: u64,
    /// Per pair, in [`StudySpec::pairs`] order.
    pub pairs: Vec<PairAccum>,
    /// Per sample: the 10 distinct entries of the summed bearing information
    /// (row-major upper triangle of the 4 x 4 matrix).
    pub info: Vec<[InfoSum; 10]>,
    /// Paired sums for every `a < b` of the pairs, in lexicographic order.
    pub paired: Vec<PairedAccum>,
}

const UPPER: [(usize, usize); 10] = [
    (0, 0),
    (0, 1),
    (0, 2),
    (0, 3),
    (1, 1),
    (1, 2),
    (1, 3),
    (2, 2),
    (2, 3),
    (3, 3),
];

impl StudyAccum {
    /// Empty sums for `pairs` pairs and `samples` samples.
    pub fn new(pairs: usize, samples: usize) -> StudyAccum {
        StudyAccum {
            runs: 0,
            pairs: vec![
                PairAccum {
                    runs: 0,
                    lost: 0,
                    failed: 0,
                    plan_fallbacks: 0,
                    steps: vec![StepAccum::default(); samples],
                };
                pairs
            ],
            info: vec![[InfoSum::ZERO; 10]; samples],
            paired: vec![PairedAccum::default(); pairs * pairs.saturating_sub(1) / 2],
        }
    }

    /// Adds another accumulator (exact, so the order of merging does not matter).
    pub fn merge(&mut self, o: &StudyAccum) {
        self.runs += o.runs;
        for (a, b) in self.pairs.iter_mut().zip(&o.pairs) {
            a.runs += b.runs;
            a.lost += b.lost;
            a.failed += b.failed;
            a.plan_fallbacks += b.plan_fallbacks;
            for (x, y) in a.steps.iter_mut().zip(&b.steps) {
                x.kept += y.kept;
                x.sq_pos.merge(&y.sq_pos);
                x.quad_pos.merge(&y.quad_pos);
                x.sq_vel.merge(&y.sq_vel);
                x.nees.merge(&y.nees);
                x.nis.merge(&y.nis);
            }
        }
        for (a, b) in self.info.iter_mut().zip(&o.info) {
            for (x, y) in a.iter_mut().zip(b) {
                x.merge(y);
            }
        }
        for (a, b) in self.paired.iter_mut().zip(&o.paired) {
            a.d.merge(&b.d);
            a.d2.merge(&b.d2);
            a.a_only_lost += b.a_only_lost;
            a.b_only_lost += b.b_only_lost;
        }
    }

    /// The mean bearing information per sample (over all runs).
    pub fn mean_information(&self) -> Vec<StateMatrix> {
        let n = self.runs.max(1) as f64;
        self.info
            .iter()
            .map(|e| {
                let mut m = StateMatrix::zeros();
                for (v, &(i, j)) in e.iter().zip(&UPPER) {
                    m[(i, j)] = v.value() / n;
                    m[(j, i)] = m[(i, j)];
                }
                m
            })
            .collect()
    }

    /// Index into `paired` of pairs `a < b`.
    pub fn paired_index(&self, a: usize, b: usize) -> usize {
        let n = self.pairs.len();
        debug_assert!(a < b && b < n);
        a * (2 * n - a - 1) / 2 + (b - a - 1)
    }
}

/// The per-run outcome of one pair, ready to fold.
struct RunPair {
    /// Per-sample (pos err, vel err, nees, nis) when the track was kept, else None.
    kept: Option<Vec<[f64; 4]>>,
    failed: bool,
    /// Final error capped at the threshold, for paired tests.
    capped: f64,
    /// A planned row that kept the scenario's manoeuvre for want of a plan.
    fallback: bool,
}

fn outcome_pair(out: crate::engagement::PairOutcome, cap: f64, fallback: bool) -> RunPair {
    match out.metrics {
        Err(_) => RunPair {
            kept: None,
            failed: true,
            capped: cap,
            fallback,
        },
        Ok(m) => {
            let fin = m.final_pos_err_m();
            let capped = if fin.is_finite() { fin.min(cap) } else { cap };
            let kept = (!m.lost).then(|| {
                m.samples
                    .iter()
                    .map(|s| [s.pos_err_m, s.vel_err_mps, s.nees, s.nis.unwrap_or(0.0)])
                    .collect()
            });
            RunPair {
                kept,
                failed: false,
                capped,
                fallback,
            }
        }
    }
}

fn run_one(
    e: &Engagement,
    spec: &StudySpec,
    trackers: &[&dyn Tracker],
    closed: Option<&ClosedLoop>,
    run: u64,
) -> Result<(Vec<RunPair>, Vec<StateMatrix>)> {
    let draw = e.draw_run(spec.seed, run)?;
    let info = e.information_terms(&draw)?;
    let cap = e.loss.threshold_m;
    let mut pairs = Vec::new();
    for key in spec.pair_slots() {
        let (tracker, sensor) = (trackers[key.tracker], key.sensor);
        let pair = match (key.planned, closed) {
            (true, Some(cl)) => match cl.plan_for(e, &draw, tracker, sensor) {
                Planned::Flew(ep) => {
                    let d2 = ep.redraw(&draw);
                    outcome_pair(ep.evaluate(&d2, tracker, sensor), cap, false)
                }
                Planned::Fallback => outcome_pair(e.evaluate(&draw, tracker, sensor), cap, true),
            },
            _ => outcome_pair(e.evaluate(&draw, tracker, sensor), cap, false),
        };
        pairs.push(pair);
    }
    Ok((pairs, info))
}

/// Folds one run into `acc`. A kept run whose statistics cannot be represented exactly (an
/// absurd error or NEES beyond 1e21) is counted as a failed track: deterministic, and never
/// a NaN or overflow in the sums.
fn fold(acc: &mut StudyAccum, pairs: Vec<RunPair>, info: &[StateMatrix]) {
    acc.runs += 1;
    let capped: Vec<f64> = pairs.iter().map(|p| p.capped).collect();
    let mut lost = Vec::with_capacity(pairs.len());
    for (pa, rp) in acc.pairs.iter_mut().zip(pairs) {
        pa.runs += 1;
        pa.plan_fallbacks += u64::from(rp.fallback);
        let representable = rp.kept.as_ref().is_some_and(|k| {
            k.iter().all(|v| {
                ErrSum::quantize(v[0] * v[0] * v[0] * v[0]).is_some()
                    && v.iter().all(|x| ErrSum::quantize(x * x).is_some())
            })
        });
        lost.push(!representable);
        match rp.kept {
            Some(k) if representable => {
                for (st, v) in pa.steps.iter_mut().zip(&k) {
                    st.kept += 1;
                    st.sq_pos.add(v[0] * v[0]);
                    st.quad_pos.add(v[0] * v[0] * v[0] * v[0]);
                    st.sq_vel.add(v[1] * v[1]);
                    st.nees.add(v[2]);
                    st.nis.add(v[3]);
                }
            }
            _ => {
                pa.lost += 1;
                if rp.failed || rp.kept.is_some() {
                    pa.failed += 1;
                }
            }
        }
    }
    let n = capped.len();
    let mut idx = 0;
    for a in 0..n {
        for b in a + 1..n {
            let d = capped[a] * capped[a] - capped[b] * capped[b];
            let p = &mut acc.paired[idx];
            p.d.add(d);
            p.d2.add(d * d);
            p.a_only_lost += u64::from(lost[a] && !lost[b]);
            p.b_only_lost += u64::from(lost[b] && !lost[a]);
            idx += 1;
        }
    }
    for (sum, m) in acc.info.iter_mut().zip(info) {
        for (v, &(i, j)) in sum.iter_mut().zip(&UPPER) {
            v.add(m[(i, j)]);
        }
    }
}

/// Runs a study of built-in trackers (every name of `spec.filters` is one of
/// [`crate::engagement::registry::BUILTINS`], configured from the engagement's scenario) on
/// `threads` threads (0: all cores), calling `progress(done)` as runs finish (from worker
/// threads; the count is monotone but calls may interleave).
pub fn run_study(
    e: &Engagement,
    spec: &StudySpec,
    threads: usize,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<StudyAccum> {
    run_study_with(e, spec, &[], None, threads, progress)
}

/// [`run_study`] with the closed loop of the planned rows (`spec.plan`).
pub fn run_study_closed(
    e: &Engagement,
    spec: &StudySpec,
    closed: Option<&ClosedLoop>,
    threads: usize,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<StudyAccum> {
    run_study_with(e, spec, &[], closed, threads, progress)
}

/// The trackers of `spec.filters`, in its order: each name is one of `user` or else a
/// built-in of the engagement. Names must be unique in the study, a user's tracker may not
/// take a built-in's name, and every tracker of `user` must be listed in the spec.
fn resolve_trackers<'a>(
    e: &'a Engagement,
    spec: &StudySpec,
    user: &[&'a dyn Tracker],
) -> Result<Vec<&'a dyn Tracker>> {
    let bad = |message: String| Error::invalid("study", "filters", message);
    for (i, t) in user.iter().enumerate() {
        let name = t.name();
        if user[..i].iter().any(|o| o.name() == name) {
            return Err(bad(format!(
                "two of the trackers supplied are called '{name}': tracker names must be \
                 unique in a study"
            )));
        }
        if e.builtins.get(name).is_some() {
            return Err(bad(format!(
                "the tracker supplied as '{name}' has the name of a built-in tracker: give it \
                 a name of its own (tracker names must be unique in a study)"
            )));
        }
        if !spec.filters.iter().any(|f| f == name) {
            return Err(bad(format!(
                "the tracker supplied as '{name}' is not in the study's filters ({})",
                spec.filters.join(", ")
            )));
        }
    }
    spec.filters
        .iter()
        .enumerate()
        .map(|(i, name)| {
            if name.is_empty()
                || name.trim() != name
                || name.contains([',', '"'])
                || name.contains(char::is_control)
            {
                return Err(bad(format!(
                    "tracker name '{name}' cannot be a CSV field: use a non-empty name \
                     without commas, quotes, control characters or surrounding spaces"
                )));
            }
            if spec.filters[..i].contains(name) {
                return Err(bad(format!(
                    "'{name}' is listed twice: tracker names must be unique in a study"
                )));
            }
            user.iter()
                .copied()
                .find(|t| t.name() == name)
                .or_else(|| e.builtins.get(name))
                .ok_or_else(|| {
                    bad(format!(
                        "no tracker '{name}': neither supplied nor built in (built-in: {})",
                        crate::engagement::registry::builtin_list()
                    ))
                })
        })
        .collect()
}

/// Runs a study of user-supplied trackers beside built-in ones, on the same draws, with the
/// same sums (and so the same tables, files, merges and paired comparisons) as
/// [`run_study`]: each name of `spec.filters` is a tracker of `trackers` (by
/// [`Tracker::name`]) or else a built-in one. Tracker names must be unique in the study (a
/// supplied tracker may not take a built-in's name), and every supplied tracker must be
/// listed in `spec.filters`; anything else is an [`Error::Invalid`] naming the tracker.
/// `closed` is the closed loop of the planned rows (`spec.plan`); see [`run_study`] for
/// `threads` and `progress`.
pub fn run_study_with(
    e: &Engagement,
    spec: &StudySpec,
    trackers: &[&dyn Tracker],
    closed: Option<&ClosedLoop>,
    threads: usize,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<StudyAccum> {
    if spec.runs.is_empty() {
        return Err(Error::invalid(
            "study",
            "runs",
            "a study needs at least one run",
        ));
    }
    if spec.plan && closed.is_none() {
        return Err(Error::invalid(
            "study",
            "plan",
            "planned rows need the closed loop",
        ));
    }
    let trackers = resolve_trackers(e, spec, trackers)?;
    let npairs = spec.pair_slots().count();
    let samples = e.samples();
    let done = AtomicU64::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|err| Error::invalid("command line", "--threads", err.to_string()))?;
    pool.install(|| {
        spec.runs
            .clone()
            .into_par_iter()
            .try_fold(
                || StudyAccum::new(npairs, samples),
                |mut acc, run| {
                    let (pairs, info) = run_one(e, spec, &trackers, closed, run)?;
                    fold(&mut acc, pairs, &info);
                    let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                    if d % 256 == 0 {
                        progress(d);
                    }
                    Ok::<_, Error>(acc)
                },
            )
            .try_reduce(
                || StudyAccum::new(npairs, samples),
                |mut a, b| {
                    a.merge(&b);
                    Ok(a)
                },
            )
    })
}

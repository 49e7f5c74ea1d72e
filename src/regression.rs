//! Statistical regression tests for tracker developers.
//!
//! A Monte Carlo result is a random number; a test on it must allow for that, and say how.
//! The checks here fail with a message that names the configuration, the sample and by how
//! much, and each states its tolerance as a probability:
//!
//! - [`anees_within_interval`]: a filter's average NEES (over M runs, n degrees of freedom)
//!   inside its two-sided chi-square interval `[chi2^-1((1-p)/2; nM), chi2^-1((1+p)/2; nM)]/M`
//!   (Bar-Shalom, Li & Kirubarajan 2001, sec. 5.4.2), sample by sample;
//! - [`rmse_against_golden`]: per-sample RMSE against a stored golden table within `k`
//!   combined Monte Carlo standard errors, `|r - r_g| <= k sqrt(se^2 + se_g^2)` with the
//!   delta-method standard error `se(RMSE) = sd(e^2) / (2 sqrt(M) RMSE)`;
//! - [`paired_better`]: configuration A better than B on the same runs by a one-sided paired
//!   test at a stated significance, in squared final error (normal approximation to the paired
//!   t-test) and, optionally, in track loss (exact McNemar test).
//!
//! Golden tables are `per_step.csv` files of `towed-tma mc` (their extra columns
//! `mse_pos_m2` and `sd_sq_pos_m2` carry what the standard error needs), produced once by a
//! documented command and stored with the tests; a test that regenerates its golden table is
//! not a regression test.
//!
//! # Example
//!
//! A study of built-in trackers checked the way a tracker developer's test checks one (the
//! README's section *Writing your own statistical regression tests* is this text without the
//! hidden lines; `tests/readme_snippets.rs` keeps the two the same):
//!
//! ```rust
//! # use towed_tma::engagement::Engagement;
//! # use towed_tma::montecarlo::{StudyReport, StudySpec, run_study};
//! # use towed_tma::scenario::Scenario;
//! # use towed_tma::sensor::SensorModel::{Cable, Wake};
//! use towed_tma::regression::{PerStepTable, anees_within_interval, paired_better, rmse_against_golden};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! # let golden_csv = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/paper/per_step.csv");
//! let golden = PerStepTable::from_csv_path(golden_csv.as_ref())?;
//! // A study of another seed than the golden table's (towed_tma::montecarlo::run_study, or
//! // run_study_with for your own trackers) and its StudyReport `r`
//! let sc = Scenario::paper();
//! let e = Engagement::from_scenario(&sc)?;
//! let spec = StudySpec { seed: 7, runs: 0..2000, filters: vec!["ukf".into(), "gsckf".into()],
//!                        sensors: vec![Cable, Wake], plan: false };
//! let r = StudyReport::new(&e, &sc, &spec, run_study(&e, &spec, 0, &|_| {})?)?;
//! // pairs are named by tracker name and sensor model
//! let now = PerStepTable::from_report(&r);
//! let ukf = now.pair("ukf", Cable).ok_or("no ukf/cable rows")?;
//! rmse_against_golden("ukf/cable", ukf, golden.pair("ukf", Cable).ok_or("no golden rows")?, 4.0)?;
//! paired_better(&r, ("ukf", Cable), ("ukf", Wake), 1e-3, false)?;   // squared final error
//! let gsckf = now.pair("gsckf", Cable).ok_or("no gsckf/cable rows")?;
//! anees_within_interval("gsckf/cable", gsckf, 4, 0.99, gsckf.len() - 1)?;   // the last sample
//! # Ok(())
//! # }
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use crate::error::{Error, Result};
use crate::metrics::chi2_average_bounds;
use crate::montecarlo::{PairedComparison, StudyReport};
use crate::sensor::SensorModel;

/// A failed statistical check: what, where and by how much.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressionFailure {
    /// The message.
    pub message: String,
}

impl fmt::Display for RegressionFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for RegressionFailure {}

fn fail(message: String) -> RegressionFailure {
    RegressionFailure { message }
}

/// One sample of a per-step table: what the checks need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepStats {
    /// Sample index.
    pub step: usize,
    /// Time, s.
    pub t_s: f64,
    /// Runs that kept track.
    pub runs_kept: u64,
    /// Position RMSE, m.
    pub rmse_pos_m: f64,
    /// Standard deviation of the squared position error, m^2.
    pub sd_sq_pos_m2: f64,
    /// Average NEES.
    pub anees: f64,
}

impl StepStats {
    /// Monte Carlo standard error of the RMSE (delta method).
    pub fn se_rmse(&self) -> f64 {
        if self.runs_kept < 2 || self.rmse_pos_m <= 0.0 {
            return f64::INFINITY;
        }
        self.sd_sq_pos_m2 / (2.0 * (self.runs_kept as f64).sqrt() * self.rmse_pos_m)
    }
}

/// Per-step statistics of every tracker x sensor pair of a study.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PerStepTable {
    /// Keyed by (tracker, sensor) names.
    pub pairs: BTreeMap<(String, String), Vec<StepStats>>,
}

impl PerStepTable {
    /// From a study report.
    pub fn from_report(r: &StudyReport) -> PerStepTable {
        let mut pairs = BTreeMap::new();
        for p in &r.pairs {
            let rows = p
                .steps
                .iter()
                .map(|s| StepStats {
                    step: s.step,
                    t_s: s.t_s,
                    runs_kept: s.runs_kept,
                    rmse_pos_m: s.rmse_pos_m.unwrap_or(f64::NAN),
                    sd_sq_pos_m2: s.sd_sq_pos_m2.unwrap_or(f64::NAN),
                    anees: s.anees.unwrap_or(f64::NAN),
                })
                .collect();
            pairs.insert((p.filter.clone(), p.sensor.name().to_string()), rows);
        }
        PerStepTable { pairs }
    }

    /// Reads a `per_step.csv` (of `towed-tma mc`).
    pub fn from_csv_path(path: &Path) -> Result<PerStepTable> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))?;
        let mut rdr = csv::ReaderBuilder::new().from_reader(text.as_bytes());
        let headers = rdr
            .headers()
            .map_err(|e| Error::csv(&name, 1, "header", e.to_string()))?
            .clone();
        let col = |c: &str| {
            headers
                .iter()
                .position(|h| h == c)
                .ok_or_else(|| Error::csv(&name, 1, "header", format!("missing column '{c}'")))
        };
        let (fi, si) = (col("filter")?, col("sensor")?);
        let mut pairs: BTreeMap<(String, String), Vec<StepStats>> = BTreeMap::new();
        let (ki, ti, ri, mi, sdi, ai) = (
            col("step")?,
            col("t_s")?,
            col("runs_kept")?,
            col("rmse_pos_m")?,
            col("sd_sq_pos_m2")?,
            col("anees")?,
        );
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                Error::csv(
                    &name,
                    e.position().map_or(0, |p| p.line()),
                    "row",
                    e.to_string(),
                )
            })?;
            let line = rec.position().map_or(0, |p| p.line());
            let num = |i: usize, c: &str, allow_empty: bool| -> Result<f64> {
                let raw = rec.get(i).unwrap_or("");
                if raw.is_empty() && allow_empty {
                    return Ok(f64::NAN);
                }
                raw.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        Error::csv(&name, line, c, format!("not a finite number: '{raw}'"))
                    })
            };
            let key = (
                rec.get(fi).unwrap_or("").to_string(),
                rec.get(si).unwrap_or("").to_string(),
            );
            pairs.entry(key).or_default().push(StepStats {
                step: num(ki, "step", false)? as usize,
                t_s: num(ti, "t_s", false)?,
                runs_kept: num(ri, "runs_kept", false)? as u64,
                rmse_pos_m: num(mi, "rmse_pos_m", true)?,
                sd_sq_pos_m2: num(sdi, "sd_sq_pos_m2", true)?,
                anees: num(ai, "anees", true)?,
            });
        }
        if pairs.is_empty() {
            return Err(Error::csv(&name, 2, "row", "no data rows"));
        }
        Ok(PerStepTable { pairs })
    }

    /// The rows of one pair: the tracker's name (a built-in's, `"ukf"`, or a user's) and
    /// the sensor model.
    pub fn pair(&self, filter: &str, sensor: SensorModel) -> Option<&[StepStats]> {
        self.pairs
            .get(&(filter.to_string(), sensor.name().to_string()))
            .map(Vec::as_slice)
    }
}

/// Checks every sample's average NEES (`dof` degrees of freedom, e.g. 4) against its
/// two-sided chi-square interval at probability `prob`, from sample `from_step` on; the
/// failure names the first sample outside and by how much.
pub fn anees_within_interval(
    what: &str,
    rows: &[StepStats],
    dof: u32,
    prob: f64,
    from_step: usize,
) -> std::result::Result<(), RegressionFailure> {
    for r in rows.iter().filter(|r| r.step >= from_step) {
        let runs = u32::try_from(r.runs_kept).unwrap_or(u32::MAX).max(1);
        let (lo, hi) = chi2_average_bounds(dof, runs, prob).map_err(|e| fail(e.to_string()))?;
        if !(lo..=hi).contains(&r.anees) {
            return Err(fail(format!(
                "{what}: sample {} (t = {} s): ANEES {:.3} outside its {:.1} % chi-square \
                 interval [{lo:.3}, {hi:.3}] for {} runs and {dof} dof ({:+.3} beyond the \
                 nearest bound)",
                r.step,
                r.t_s,
                r.anees,
                100.0 * prob,
                r.runs_kept,
                if r.anees < lo {
                    r.anees - lo
                } else {
                    r.anees - hi
                }
            )));
        }
    }
    Ok(())
}

/// Checks every sample's RMSE against a golden table's within `k` combined standard errors
/// (`k = 4` keeps the family-wise false alarm over 30 samples near 0.2 % for independent
/// studies). The tables must have the same samples.
pub fn rmse_against_golden(
    what: &str,
    current: &[StepStats],
    golden: &[StepStats],
    k: f64,
) -> std::result::Result<(), RegressionFailure> {
    if current.len() != golden.len() {
        return Err(fail(format!(
            "{what}: {} samples against a golden table of {}",
            current.len(),
            golden.len()
        )));
    }
    for (c, g) in current.iter().zip(golden) {
        if (c.t_s - g.t_s).abs() > 1e-9 {
            return Err(fail(format!(
                "{what}: sample {} is at t = {} s, the golden table's at {} s",
                c.step, c.t_s, g.t_s
            )));
        }
        let se = (c.se_rmse().powi(2) + g.se_rmse().powi(2)).sqrt();
        let z = (c.rmse_pos_m - g.rmse_pos_m) / se;
        // NaN (no standard error) fails too.
        if z.is_nan() || z.abs() > k {
            return Err(fail(format!(
                "{what}: sample {} (t = {} s): RMSE {:.2} m against the golden {:.2} m, {:+.2} \
                 m = {z:+.2} combined standard errors ({se:.2} m), allowed {k}",
                c.step,
                c.t_s,
                c.rmse_pos_m,
                g.rmse_pos_m,
                c.rmse_pos_m - g.rmse_pos_m
            )));
        }
    }
    Ok(())
}

/// Checks that configuration `a` is better than `b` on the same runs: lower squared final
/// error at one-sided significance `alpha`, and, with `check_loss`, fewer lost tracks at the
/// same significance (McNemar). A configuration is a tracker's name and a sensor model.
pub fn paired_better(
    report: &StudyReport,
    a: (&str, SensorModel),
    b: (&str, SensorModel),
    alpha: f64,
    check_loss: bool,
) -> std::result::Result<PairedComparison, RegressionFailure> {
    let name = |p: (&str, SensorModel)| format!("{}/{}", p.0, p.1.name());
    let ia = report
        .pair_index(a.0, a.1)
        .ok_or_else(|| fail(format!("{} is not in the study", name(a))))?;
    let ib = report
        .pair_index(b.0, b.1)
        .ok_or_else(|| fail(format!("{} is not in the study", name(b))))?;
    let c = report
        .paired(ia, ib)
        .ok_or_else(|| fail("a paired comparison needs two pairs and two runs".to_string()))?;
    if c.p_error.is_nan() || c.p_error >= alpha {
        return Err(fail(format!(
            "{} is not better than {} in final error: mean of e_a^2 - e_b^2 = {:.0} m^2 +/- \
             {:.0} (one-sided p = {:.3e}, required < {alpha})",
            name(a),
            name(b),
            c.mean_d_m2,
            c.se_d_m2,
            c.p_error
        )));
    }
    if check_loss && (c.p_loss.is_nan() || c.p_loss >= alpha) {
        return Err(fail(format!(
            "{} does not lose fewer tracks than {}: {} runs lost only by the first, {} only by \
             the second (McNemar one-sided p = {:.3e}, required < {alpha})",
            name(a),
            name(b),
            c.a_only_lost,
            c.b_only_lost,
            c.p_loss
        )));
    }
    Ok(c)
}

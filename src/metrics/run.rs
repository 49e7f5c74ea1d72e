//! Per-run metrics: estimation errors, NEES, NIS and track loss.

use crate::error::{Error, Result};
use crate::tracking::{GaussianState, StateVector, TrackPoint};

use crate::tracking::spd_inverse;

/// The track-loss rule: a run is lost when its final position error exceeds the threshold
/// (the bearing-only literature's 1 km; Ristic et al. 2004, sec. 6.2.3). A run whose filter
/// failed (a [`crate::tracking::FilterFailure`]) is lost as well; that decision is the
/// caller's, since such a run has no final estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackLoss {
    /// Final position error above which the track is lost, m (default 1000 m).
    pub threshold_m: f64,
}

impl Default for TrackLoss {
    fn default() -> Self {
        TrackLoss {
            threshold_m: 1000.0,
        }
    }
}

impl TrackLoss {
    /// True if a final position error `final_pos_err_m` means a lost track (NaN counts as
    /// lost).
    pub fn is_lost(&self, final_pos_err_m: f64) -> bool {
        final_pos_err_m.is_nan() || final_pos_err_m > self.threshold_m
    }
}

/// The errors of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleMetrics {
    /// Time, s.
    pub t_s: f64,
    /// Position error `|p_est - p_true|`, m.
    pub pos_err_m: f64,
    /// Velocity error `|v_est - v_true|`, m/s.
    pub vel_err_mps: f64,
    /// Normalised estimation error squared, `e^T P^-1 e` with `e = x_est - x_true`
    /// (4 degrees of freedom).
    pub nees: f64,
    /// Normalised innovation squared of the update at this sample (1 degree of freedom for
    /// a bearing); `None` at the initial estimate.
    pub nis: Option<f64>,
}

/// The metrics of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetrics {
    /// One entry per sample.
    pub samples: Vec<SampleMetrics>,
    /// The track-loss verdict on the final position error.
    pub lost: bool,
}

impl RunMetrics {
    /// The final position error, m (NaN for an empty run).
    pub fn final_pos_err_m(&self) -> f64 {
        self.samples.last().map_or(f64::NAN, |s| s.pos_err_m)
    }
}

/// The normalised estimation error squared `(x - x_true)^T P^-1 (x - x_true)`
/// (Bar-Shalom et al. 2001, sec. 5.4.2): chi-square with 4 degrees of freedom for a
/// consistent filter.
pub fn nees(estimate: &GaussianState, truth: &StateVector) -> Result<f64> {
    let e = estimate.mean - truth;
    let inv = spd_inverse(&estimate.cov, "NEES: estimate covariance")?;
    Ok(e.dot(&(inv * e)))
}

/// The metrics of a run: `track[k]` is compared with `truth[k]` (same length).
pub fn evaluate_run<const M: usize>(
    track: &[TrackPoint<M>],
    truth: &[StateVector],
    loss: &TrackLoss,
) -> Result<RunMetrics> {
    if track.len() != truth.len() {
        return Err(Error::invalid(
            "evaluate_run",
            "truth",
            format!(
                "needs one truth state per track point (got {} and {})",
                truth.len(),
                track.len()
            ),
        ));
    }
    let mut samples = Vec::with_capacity(track.len());
    for (p, x) in track.iter().zip(truth) {
        let e = p.state.mean - x;
        samples.push(SampleMetrics {
            t_s: p.t_s,
            pos_err_m: e[0].hypot(e[1]),
            vel_err_mps: e[2].hypot(e[3]),
            nees: nees(&p.state, x)?,
            nis: p.innovation.map(|i| i.nis),
        });
    }
    let lost = samples.last().is_none_or(|s| loss.is_lost(s.pos_err_m));
    Ok(RunMetrics { samples, lost })
}

/// Two-sided acceptance interval for the average over `runs` independent runs of a
/// chi-square statistic with `dof` degrees of freedom (NEES: 4, bearing NIS: 1) at
/// probability `prob` (e.g. 0.95): `[chi2^-1((1 - prob)/2; N d) / N, chi2^-1((1 + prob)/2;
/// N d) / N]` (Bar-Shalom et al. 2001, sec. 5.4.2).
pub fn chi2_average_bounds(dof: u32, runs: u32, prob: f64) -> Result<(f64, f64)> {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    if dof == 0 || runs == 0 || !(prob > 0.0 && prob < 1.0) {
        return Err(Error::invalid(
            "chi2_average_bounds",
            "arguments",
            format!("need dof >= 1, runs >= 1 and 0 < prob < 1 (got {dof}, {runs}, {prob})"),
        ));
    }
    let n = f64::from(runs);
    let k = f64::from(dof) * n;
    let chi = ChiSquared::new(k).map_err(|e| {
        Error::invalid(
            "chi2_average_bounds",
            "dof",
            format!("chi-square({k}): {e}"),
        )
    })?;
    let lo = chi.inverse_cdf(0.5 * (1.0 - prob)) / n;
    let hi = chi.inverse_cdf(0.5 * (1.0 + prob)) / n;
    Ok((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loss_rule() {
        let l = TrackLoss::default();
        assert!(!l.is_lost(999.0));
        assert!(!l.is_lost(1000.0));
        assert!(l.is_lost(1000.1));
        assert!(l.is_lost(f64::NAN));
    }

    #[test]
    fn chi2_bounds_known_values() {
        // chi2(4) 2.5% and 97.5% quantiles: 0.484419, 11.143287.
        let (lo, hi) = chi2_average_bounds(4, 1, 0.95).unwrap();
        assert!((lo - 0.484_419).abs() < 1e-5, "{lo}");
        assert!((hi - 11.143_287).abs() < 1e-5, "{hi}");
        let (lo, hi) = chi2_average_bounds(1, 100, 0.95).unwrap();
        assert!(lo < 1.0 && hi > 1.0 && hi - lo < 0.6);
    }
}

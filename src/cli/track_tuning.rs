//! The tuning flags of `towed-tma track`: the bearing noise, the process noise, the prior's
//! means and standard deviations and the wake-following model's layback, each overriding
//! the scenario key it is named after (`--prior-range-sigma-m` is
//! `tracker.prior_range_sigma_m`, `--bearing-sigma-deg` is `sensor.bearing_sigma_deg`).

use clap::Args;

use towed_tma::recorded::{self, PriorPins};
use towed_tma::scenario::Scenario;

use super::common::{bad_flag, nonneg_f64, positive_f64};

/// Value parser: a bearing standard deviation in degrees, in (0, 90).
fn bearing_sd(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v < 90.0 => Ok(v),
        _ => Err(format!(
            "'{s}' is not a standard deviation in (0, 90) degrees"
        )),
    }
}

/// The tuning flags of `track` (every one defaults to the scenario's value).
#[derive(Args, Debug, Default)]
pub struct TuningArgs {
    /// Prior range mean, metres (default: the scenario's tracker.prior_range_m).
    #[arg(long, value_name = "R", value_parser = positive_f64)]
    pub prior_range_m: Option<f64>,
    /// Prior speed mean, knots (default: the scenario's tracker.prior_speed_kn).
    #[arg(long, value_name = "S", value_parser = positive_f64)]
    pub prior_speed_kn: Option<f64>,
    /// Prior range standard deviation, metres (default: tracker.prior_range_sigma_m).
    #[arg(long, value_name = "M", value_parser = positive_f64)]
    pub prior_range_sigma_m: Option<f64>,
    /// Prior speed standard deviation, knots (default: tracker.prior_speed_sigma_kn).
    #[arg(long, value_name = "KN", value_parser = positive_f64)]
    pub prior_speed_sigma_kn: Option<f64>,
    /// Prior course standard deviation, degrees (default: tracker.prior_course_sigma_deg).
    #[arg(long, value_name = "DEG", value_parser = positive_f64)]
    pub prior_course_sigma_deg: Option<f64>,
    /// Bearing noise standard deviation, degrees in (0, 90) (default: the scenario's
    /// sensor.bearing_sigma_deg; needed when the scenario has no [sensor] table).
    #[arg(long, value_name = "DEG", value_parser = bearing_sd)]
    pub bearing_sigma_deg: Option<f64>,
    /// The target's process noise, the spectral density of its white-noise acceleration,
    /// m^2/s^3, >= 0 (default: tracker.process_noise_m2_s3).
    #[arg(long, value_name = "Q", value_parser = nonneg_f64)]
    pub process_noise_m2_s3: Option<f64>,
    /// With --sensor wake: the array CG's layback behind the tow point along the ship's
    /// track, metres (default: the tracker cable model's tow cable plus the CG's place in
    /// the array; the tow cable is scoped to give this).
    #[arg(long, value_name = "M", value_parser = positive_f64)]
    pub layback_m: Option<f64>,
}

impl TuningArgs {
    /// The scenario with the flags' values in its `[tracker]` keys (and the tow cable scoped
    /// for `--layback-m`; `wake` says whether the sensor model is the wake-following one).
    pub fn apply(&self, sc: &Scenario, wake: bool) -> towed_tma::Result<Scenario> {
        let mut out = sc.clone();
        let tr = &mut out.tracker;
        for (flag, key) in [
            (self.prior_range_sigma_m, &mut tr.prior_range_sigma_m),
            (self.prior_speed_sigma_kn, &mut tr.prior_speed_sigma_kn),
            (self.prior_course_sigma_deg, &mut tr.prior_course_sigma_deg),
            (self.process_noise_m2_s3, &mut tr.process_noise_m2_s3),
        ] {
            if let Some(v) = flag {
                *key = v;
            }
        }
        out.validate()?;
        match self.layback_m {
            Some(_) if !wake => Err(bad_flag(
                "--layback-m",
                "is the wake-following model's layback: it needs --sensor wake",
            )),
            Some(l) => recorded::with_wake_layback(&out, l),
            None => Ok(out),
        }
    }

    /// The prior means and the bearing noise given on the command line.
    pub fn pins(&self) -> PriorPins {
        PriorPins {
            range_m: self.prior_range_m,
            speed_kn: self.prior_speed_kn,
            bearing_sigma_deg: self.bearing_sigma_deg,
        }
    }

    /// The flags given, as `--flag value` words (for the note on standard error).
    pub fn given(&self) -> Vec<String> {
        [
            ("--prior-range-m", self.prior_range_m),
            ("--prior-speed-kn", self.prior_speed_kn),
            ("--prior-range-sigma-m", self.prior_range_sigma_m),
            ("--prior-speed-sigma-kn", self.prior_speed_sigma_kn),
            ("--prior-course-sigma-deg", self.prior_course_sigma_deg),
            ("--bearing-sigma-deg", self.bearing_sigma_deg),
            ("--process-noise-m2-s3", self.process_noise_m2_s3),
            ("--layback-m", self.layback_m),
        ]
        .iter()
        .filter_map(|(f, v)| v.map(|v| format!("{f} {v}")))
        .collect()
    }
}

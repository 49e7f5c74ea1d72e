//! Unit plausibility checks on recorded bearings (`towed-tma track`; `--strict` makes each
//! finding an error): the common slips of a hand-made input file, each named with its likely
//! cause. The thresholds and why (docs/tracking.md, *Checks on recorded bearings*):
//!
//! - **radians in `bearing_deg`** ([`Check::Radians`]), before the run: at least
//!   [`RADIANS_MIN_BEARINGS`] bearings, every value within `+/-2 pi` and no step between
//!   consecutive bearings, read as radians, above [`RADIANS_MAX_STEP_RAD`] (so the sequence
//!   is a continuous track in radians). Degrees give this only for a target that stays
//!   within 6.3 deg of north for the whole record.
//! - **times in minutes** ([`Check::Minutes`]), before the run: with ship columns, the
//!   median ship speed between fixes above [`MAX_SHIP_SPEED_KN`] while the same fixes
//!   stamped in minutes give a plausible speed (at most that); without them, the median
//!   sample spacing times 60 within 1 % of the scenario's `sensor.interval_s`.
//! - **the normalised innovations** ([`Check::NisLow`], [`Check::NisHigh`],
//!   [`Check::MathDegrees`]), after the run, with at least [`NIS_MIN_UPDATES`] updates:
//!   a consistent filter's NIS is chi-square with 1 degree of freedom, mean 1; its mean
//!   over N >= 10 updates lies in [0.148, 2.96] with probability 0.998. The filters here run
//!   low (their NIS uses the mixture's or the sigma points' innovation covariance: measured
//!   on 100 runs of each shipped scenario, the GS-CKF's mean NIS is 0.24 to 1.47, the UKF's
//!   0.36 to 3.35), so the thresholds are outside both: [`NIS_LOW`] and [`NIS_HIGH`]. A mean
//!   above [`NIS_HIGH`] re-runs the tracker on the bearings read as mathematical degrees
//!   (counter-clockwise from east: nautical = 90 - value); when that reading fits (mean NIS
//!   at most [`NIS_HIGH`] and below a quarter of the given one) the finding names
//!   mathematical degrees. Without a manoeuvre of the ship, bearings alone cannot tell the
//!   two conventions apart (either is some target's track), so nothing can be said then.

use super::{PriorPins, RecordedBearings, RecordedTrack, SensorChoice, track_recorded};
use crate::error::Result;
use crate::scenario::Scenario;
use crate::tracking::Tracker;
use crate::units;

/// Fewest bearings the radians check looks at.
pub const RADIANS_MIN_BEARINGS: usize = 3;
/// Largest step between consecutive bearings read as radians for the sequence to count as
/// smooth, rad (57 deg).
pub const RADIANS_MAX_STEP_RAD: f64 = 1.0;
/// A towing ship's speed above which the fixes' times are suspect, knots.
pub const MAX_SHIP_SPEED_KN: f64 = 40.0;
/// Fewest updates the NIS checks need.
pub const NIS_MIN_UPDATES: usize = 10;
/// A mean NIS below this is far below 1.
pub const NIS_LOW: f64 = 0.1;
/// A mean NIS above this is far above 1.
pub const NIS_HIGH: f64 = 5.0;

/// Which check found something.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    /// Radians in `bearing_deg`.
    Radians,
    /// Times in minutes in `t_s`.
    Minutes,
    /// Mathematical degrees (counter-clockwise from east) in `bearing_deg`.
    MathDegrees,
    /// The mean NIS far below 1.
    NisLow,
    /// The mean NIS far above 1.
    NisHigh,
}

/// One finding: the check, the column it concerns and a message naming the likely mistake.
#[derive(Debug, Clone, PartialEq)]
pub struct Implausible {
    /// The check.
    pub check: Check,
    /// The input column concerned (`bearing_deg`, `t_s`).
    pub column: &'static str,
    /// What was found and what to do.
    pub message: String,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The checks that need no run: radians in `bearing_deg`, minutes in `t_s`.
pub fn input_checks(sc: &Scenario, input: &RecordedBearings) -> Vec<Implausible> {
    let mut out = Vec::new();
    let deg = &input.bearing_deg;
    let two_pi = std::f64::consts::TAU;
    if deg.len() >= RADIANS_MIN_BEARINGS && deg.iter().all(|d| d.abs() <= two_pi) {
        let step = deg
            .windows(2)
            .map(|w| units::wrap_pi(w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        if step <= RADIANS_MAX_STEP_RAD {
            out.push(Implausible {
                check: Check::Radians,
                column: "bearing_deg",
                message: format!(
                    "every bearing_deg value is within +/-2*pi and the sequence is smooth read \
                     as radians (largest step {step:.3} rad): radians in bearing_deg? It takes \
                     nautical degrees (clockwise from north): deg = rad * 180 / pi. (A target \
                     within 6.3 deg of north all the time gives this too.)"
                ),
            });
        }
    }
    let dts: Vec<f64> = input.t.windows(2).map(|w| w[1] - w[0]).collect();
    match &input.ship {
        Some(ship) => {
            let speeds: Vec<f64> = ship
                .windows(2)
                .zip(&dts)
                .map(|(p, dt)| (p[1] - p[0]).norm() / dt)
                .collect();
            if let Some(v) = median(speeds) {
                let kn = units::mps_to_knots(v);
                if kn > MAX_SHIP_SPEED_KN && kn / 60.0 <= MAX_SHIP_SPEED_KN {
                    out.push(Implausible {
                        check: Check::Minutes,
                        column: "t_s",
                        message: format!(
                            "the ship columns imply a median speed of {kn:.1} kn, {:.1} kn if \
                             t_s were minutes: t_s in minutes? It takes seconds",
                            kn / 60.0
                        ),
                    });
                }
            }
        }
        None => {
            if let (Some(dt), Some(s)) = (median(dts), &sc.sensor) {
                if (60.0 * dt - s.interval_s).abs() <= 0.01 * s.interval_s {
                    out.push(Implausible {
                        check: Check::Minutes,
                        column: "t_s",
                        message: format!(
                            "the bearings are {dt} apart and the scenario samples every {} s: \
                             t_s in minutes? It takes seconds",
                            s.interval_s
                        ),
                    });
                }
            }
        }
    }
    out
}

/// The mean NIS of a track's updates with a finite NIS, and their number.
pub fn mean_nis(track: &RecordedTrack) -> Option<(f64, usize)> {
    let nis: Vec<f64> = track
        .points
        .iter()
        .filter_map(|p| p.innovation.map(|i| i.nis))
        .filter(|v| v.is_finite())
        .collect();
    (!nis.is_empty()).then(|| (nis.iter().sum::<f64>() / nis.len() as f64, nis.len()))
}

/// The checks on a finished run `track` of `tracker` (the NIS; mathematical degrees by a
/// re-run on the other reading), with the arguments `track` was made with.
pub fn run_checks(
    sc: &Scenario,
    input: &RecordedBearings,
    tracker: &dyn Tracker,
    sensor: SensorChoice,
    pins: PriorPins,
    track: &RecordedTrack,
) -> Result<Vec<Implausible>> {
    let Some((nis, n)) = mean_nis(track) else {
        return Ok(Vec::new());
    };
    if n < NIS_MIN_UPDATES {
        return Ok(Vec::new());
    }
    let sd = super::bearing_sigma_deg(sc, pins)?;
    if nis < NIS_LOW {
        return Ok(vec![Implausible {
            check: Check::NisLow,
            column: "bearing_deg",
            message: format!(
                "the mean NIS over {n} updates is {nis:.3}, far below 1 (below {NIS_LOW}): the \
                 bearings vary far less than a bearing sd of {sd} deg allows; the sd is too \
                 large (--bearing-sigma-deg), or the bearings are in a smaller unit (radians?)"
            ),
        }]);
    }
    if nis <= NIS_HIGH {
        return Ok(Vec::new());
    }
    // Read as mathematical degrees m, the nautical bearing is 90 - m, whose mathematical
    // angle is m degrees.
    let mut other = input.clone();
    other.bearing = input
        .bearing_deg
        .iter()
        .map(|&m| units::deg_to_rad(m))
        .collect();
    other.bearing_deg = input.bearing_deg.iter().map(|&m| 90.0 - m).collect();
    let alt = track_recorded(sc, &other, tracker, sensor, pins)
        .ok()
        .as_ref()
        .and_then(mean_nis);
    Ok(vec![match alt {
        Some((a, _)) if a <= NIS_HIGH && a < nis / 4.0 => Implausible {
            check: Check::MathDegrees,
            column: "bearing_deg",
            message: format!(
                "the bearings fit as mathematical degrees (counter-clockwise from east): mean \
                 NIS {a:.3} read so against {nis:.3} as nautical degrees over {n} updates. \
                 bearing_deg takes nautical degrees (clockwise from north): nautical = 90 - \
                 mathematical"
            ),
        },
        _ => Implausible {
            check: Check::NisHigh,
            column: "bearing_deg",
            message: format!(
                "the mean NIS over {n} updates is {nis:.3}, far above 1 (above {NIS_HIGH}): the \
                 bearings disagree with the track; the bearing sd of {sd} deg may be too small \
                 (--bearing-sigma-deg), the bearings or times in other units, the sensor \
                 position wrong (--sensor), or the filter diverged"
            ),
        },
    }])
}

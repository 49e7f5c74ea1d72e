//! `[ship]` and `[[ship.legs]]`: the tow point's start, speed, course and legs, or a recorded
//! navigation track.
//!
//! The legs are checked here, at load time, by [`resolve_legs`]: the same function the
//! ship's closed-form schedule (`ship::Schedule::new`) is built from, so a bad leg fails
//! when the file is loaded with the message the schedule would give.

use std::path::PathBuf;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// The largest ship speed a scenario may give, knots (100 m/s).
pub const MAX_SHIP_SPEED_KN: f64 = 194.0;

use super::{FieldError, Table};
use crate::error::Result;
use crate::units;

/// Direction of a turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TurnDirection {
    /// To port: course decreasing (counter-clockwise seen from above).
    Port,
    /// To starboard: course increasing (clockwise seen from above).
    Starboard,
    /// Whichever is shorter (port on a tie of exactly 180 deg).
    Shortest,
}

/// One leg of a schedule (`ship::Schedule`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Leg {
    /// Hold the current course for `duration_s` seconds.
    Hold {
        /// Duration, s (> 0).
        duration_s: f64,
    },
    /// Turn at a constant rate until the course is `to_course_deg`.
    Turn {
        /// Final course, nautical degrees.
        to_course_deg: f64,
        /// Turn rate magnitude, degrees per minute (> 0).
        rate_deg_per_min: f64,
        /// Direction.
        direction: TurnDirection,
    },
}

/// A leg of the ship's schedule.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum LegSpec {
    /// Hold the current course.
    Hold {
        /// Duration, s.
        duration_s: f64,
    },
    /// Turn at a constant rate to a new course.
    Turn {
        /// Final course, nautical degrees.
        to_course_deg: f64,
        /// Turn rate, degrees per minute (> 0).
        rate_deg_per_min: f64,
        /// Turn direction (default shortest).
        #[serde(default = "default_direction")]
        direction: TurnDirection,
    },
}

impl LegSpec {
    /// The schedule leg this table describes.
    pub fn to_leg(&self) -> Leg {
        match *self {
            LegSpec::Hold { duration_s } => Leg::Hold { duration_s },
            LegSpec::Turn {
                to_course_deg,
                rate_deg_per_min,
                direction,
            } => Leg::Turn {
                to_course_deg,
                rate_deg_per_min,
                direction,
            },
        }
    }
}

fn default_direction() -> TurnDirection {
    TurnDirection::Shortest
}

/// The ship (tow point). Every key is optional (the defaults are those of `Default`), but
/// without `track_file` the speed and course are required.
///
/// The whole table is optional too: a scenario without `[ship]` (or with an empty one) loads,
/// for `track` on bearings that carry their own ship columns; a command that needs the
/// scenario's ship then fails naming the missing table ([`ShipSpec::is_absent`]).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShipSpec {
    /// Start position east, m (default 0).
    pub x_m: f64,
    /// Start position north, m (default 0).
    pub y_m: f64,
    /// Speed, knots.
    pub speed_kn: Option<f64>,
    /// Initial course, nautical degrees.
    pub course_deg: Option<f64>,
    /// Legs flown in order from t = 0; the last course is held afterwards.
    pub legs: Vec<LegSpec>,
    /// A recorded navigation track (CSV `t_s,x_m,y_m`) used instead of the legs; a relative
    /// path is relative to the scenario file.
    pub track_file: Option<PathBuf>,
    /// Standard deviation of the recorded fixes, m (default 0: interpolate).
    pub track_sigma_m: f64,
    /// Depth of the tow point below the surface, m (a 3-D key, >= 0; default
    /// [`DEFAULT_TOW_DEPTH_M`]). Absent from the resolved file when not given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tow_depth_m: Option<f64>,
    /// What to do when the recorded track (`track_file`) does not cover the times a command
    /// needs (the simulation's `0 ..= simulation.duration_s`; for `track`, `0` to the last
    /// bearing): `"refuse"` (default: an error saying what to add) or `"extend"` (straight
    /// lines along the first and last fixes' velocities, with a warning on standard error
    /// giving the extension's length). Only allowed with `track_file`.
    #[serde(skip_serializing_if = "BeyondTrack::is_refuse")]
    pub beyond_track: BeyondTrack,
}

/// `ship.beyond_track`: what a command does at times outside a recorded navigation track.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BeyondTrack {
    /// Refuse with an error naming the track's span and the span needed (the default).
    #[default]
    Refuse,
    /// Extend the track in straight lines (constant velocity of the first / last fix), and
    /// say so on standard error.
    Extend,
}

impl BeyondTrack {
    /// Whether this is the default, [`BeyondTrack::Refuse`].
    pub fn is_refuse(&self) -> bool {
        *self == BeyondTrack::Refuse
    }
}

/// Default tow-point depth of the 3-D chain, m: the MoorDyn reference runs' 5 m (a tow point
/// at a ship's stern, a few metres below the waterline).
pub const DEFAULT_TOW_DEPTH_M: f64 = 5.0;

impl ShipSpec {
    /// The inputs of the closed-form schedule: start position (m), speed (m/s; NaN when
    /// `speed_kn` is absent), initial nautical course (NaN when absent) and the legs.
    pub fn schedule_inputs(&self) -> (Vector2<f64>, f64, f64, Vec<Leg>) {
        (
            Vector2::new(self.x_m, self.y_m),
            units::knots_to_mps(self.speed_kn.unwrap_or(f64::NAN)),
            self.course_deg.unwrap_or(f64::NAN),
            self.legs.iter().map(LegSpec::to_leg).collect(),
        )
    }

    /// Whether the scenario gives no ship at all (no `[ship]` table, or an empty one): every
    /// key at its default.
    pub fn is_absent(&self) -> bool {
        *self == ShipSpec::default()
    }

    pub(super) fn validate(&self, t: &Table) -> Result<()> {
        if self.is_absent() {
            return Ok(());
        }
        t.finite("x_m", self.x_m, "m")?;
        t.finite("y_m", self.y_m, "m")?;
        for (k, v) in [("x_m", self.x_m), ("y_m", self.y_m)] {
            if v.abs() > super::MAX_POSITION_M {
                return Err(t.err(
                    k,
                    format!(
                        "must be within +-{} m (got {v}): positions beyond are not metres, \
                         and the array's position (the mean of its nodes) would overflow",
                        super::MAX_POSITION_M
                    ),
                ));
            }
        }
        t.finite_nonneg("track_sigma_m", self.track_sigma_m, "m")?;
        if let Some(d) = self.tow_depth_m {
            t.finite_nonneg("tow_depth_m", d, "m below the surface")?;
        }
        if self.track_file.is_some() {
            if !self.legs.is_empty() {
                return Err(t.err(
                    "legs",
                    "give either a recorded track (ship.track_file) or legs, not both",
                ));
            }
        } else {
            if !self.beyond_track.is_refuse() {
                return Err(t.err(
                    "beyond_track",
                    "applies to a recorded track only (ship.track_file): a schedule of legs \
                     is defined at every time",
                ));
            }
            match self.speed_kn {
                None => {
                    return Err(t.err("speed_kn", "missing: the ship's speed in knots (> 0)"));
                }
                Some(v) => {
                    t.positive("speed_kn", v, "knots")?;
                    // Beyond 100 m/s the cable integration behind the ship crawls through
                    // steps of nanoseconds: a unit slip (m/s or km/h are not knots either).
                    if v > MAX_SHIP_SPEED_KN {
                        return Err(t.err(
                            "speed_kn",
                            format!(
                                "must be at most {MAX_SHIP_SPEED_KN} knots (100 m/s) (got {v}): \
                                 is it in knots?"
                            ),
                        ));
                    }
                }
            }
            match self.course_deg {
                None => {
                    return Err(t.err(
                        "course_deg",
                        "missing: the initial course in nautical degrees",
                    ));
                }
                Some(c) => t.finite("course_deg", c, "degrees")?,
            }
            let (start, speed_mps, course_deg, legs) = self.schedule_inputs();
            resolve_legs(start, speed_mps, course_deg, &legs).map_err(|e| t.field_err(e))?;
        }
        Ok(())
    }
}

/// A leg with its course change worked out from the course it starts on (see
/// [`resolve_legs`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResolvedLeg {
    /// Hold the current course for `duration_s` seconds (> 0).
    Hold {
        /// Duration, s.
        duration_s: f64,
    },
    /// Turn at a constant rate through `change_deg` to `to_course_deg`.
    Turn {
        /// Final course, nautical degrees in [0, 360).
        to_course_deg: f64,
        /// Magnitude of the course change, degrees in (0, 360).
        change_deg: f64,
        /// Turn rate magnitude, degrees per minute (> 0).
        rate_deg_per_min: f64,
        /// True for a turn to port (course decreasing, counter-clockwise), false for one
        /// to starboard.
        port: bool,
    },
}

/// Checks a schedule's start (m), speed (m/s) and nautical course and works out its legs in
/// order: each turn's course change from the course it starts on, in the direction given
/// (`Shortest`: to starboard when the clockwise change is below 180 deg, else to port).
///
/// Errors name the offending field relative to the ship (`legs[2].rate_deg_per_min`, ...):
/// a non-finite start or course, a speed not > 0, a hold not > 0 s, a turn to a non-finite
/// course or to the course already held, a turn rate not > 0.
pub fn resolve_legs(
    start: Vector2<f64>,
    speed_mps: f64,
    course_deg: f64,
    legs: &[Leg],
) -> std::result::Result<Vec<ResolvedLeg>, FieldError> {
    if !(start.x.is_finite() && start.y.is_finite()) {
        return Err(FieldError::new("x_m/y_m", "start position must be finite"));
    }
    if !(speed_mps.is_finite() && speed_mps > 0.0) {
        return Err(FieldError::new(
            "speed_kn",
            format!("must be a finite speed > 0 knots (got {speed_mps} m/s)"),
        ));
    }
    if !course_deg.is_finite() {
        return Err(FieldError::new("course_deg", "must be finite (degrees)"));
    }
    let mut course = units::wrap_deg_360(course_deg);
    let mut resolved = Vec::with_capacity(legs.len());
    for (i, leg) in legs.iter().enumerate() {
        match *leg {
            Leg::Hold { duration_s } => {
                if !(duration_s.is_finite() && duration_s > 0.0) {
                    return Err(FieldError::new(
                        format!("legs[{i}].duration_s"),
                        format!("must be a finite duration > 0 s (got {duration_s})"),
                    ));
                }
                resolved.push(ResolvedLeg::Hold { duration_s });
            }
            Leg::Turn {
                to_course_deg,
                rate_deg_per_min,
                direction,
            } => {
                if !to_course_deg.is_finite() {
                    return Err(FieldError::new(
                        format!("legs[{i}].to_course_deg"),
                        "must be finite (nautical degrees)",
                    ));
                }
                let target = units::wrap_deg_360(to_course_deg);
                // Clockwise (starboard) change in [0, 360).
                let cw = units::wrap_deg_360(target - course);
                if cw == 0.0 {
                    return Err(FieldError::new(
                        format!("legs[{i}].to_course_deg"),
                        format!(
                            "a turn must change the course (already on {course} deg); use a \
                             hold leg instead"
                        ),
                    ));
                }
                if !(rate_deg_per_min.is_finite() && rate_deg_per_min > 0.0) {
                    return Err(FieldError::new(
                        format!("legs[{i}].rate_deg_per_min"),
                        format!(
                            "must be a finite turn rate > 0 deg/min for a course change of \
                             {cw:.3} deg to starboard / {:.3} deg to port (got \
                             {rate_deg_per_min})",
                            360.0 - cw
                        ),
                    ));
                }
                let (change_deg, port) = match direction {
                    TurnDirection::Starboard => (cw, false),
                    TurnDirection::Port => (360.0 - cw, true),
                    TurnDirection::Shortest if cw < 180.0 => (cw, false),
                    TurnDirection::Shortest => (360.0 - cw, true),
                };
                resolved.push(ResolvedLeg::Turn {
                    to_course_deg: target,
                    change_deg,
                    rate_deg_per_min,
                    port,
                });
                course = target;
            }
        }
    }
    Ok(resolved)
}

//! Ship (tow point) trajectories.
//!
//! Two kinds, both implementing [`Trajectory`]:
//!
//! - [`Schedule`]: constant speed, a list of legs (hold a course for a duration; turn at a
//!   constant rate to a new course). Closed form: on a hold leg `p(t) = p0 + V u(phi0) (t -
//!   t0)`; on a turn at signed mathematical rate `w` (counter-clockwise positive, i.e. a port
//!   turn) `phi(t) = phi0 + w (t - t0)`, `p(t) = p0 + (V / w) (sin phi - sin phi0,
//!   cos phi0 - cos phi)`, `v = V u(phi)`, `a = V w (-sin phi, cos phi)`. The acceleration
//!   jumps where a turn starts or ends: those instants are the trajectory's breakpoints, and
//!   integrators land their steps on them.
//! - [`NavTrack`]: a recorded navigation track (CSV `t_s,x_m,y_m`) through a cubic smoothing
//!   spline (Reinsch 1967; Green & Silverman 1994, ch. 2), so velocity and acceleration are
//!   the spline's derivatives, not finite differences of noisy fixes.
//!
//! Before the first time a trajectory extends backwards along its initial velocity, and after
//! the last time forwards along its final velocity: the ship's "past track" before t = 0 is
//! a straight line, which is what the wake-following model and the straight initial cable
//! state assume.
//!
//! The plain-data types a schedule is written in ([`Leg`], [`TurnDirection`]) and the
//! field-level error ([`FieldError`]) are the scenario's, re-exported here; the legs are
//! checked by [`crate::scenario::resolve_legs`], which [`Schedule::new`] is built on. The
//! scenario's builders [`Scenario::schedule`] and [`Scenario::trajectory`] are defined here.

mod navtrack;
mod schedule;

use nalgebra::Vector2;

use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::units;

pub use crate::scenario::{BeyondTrack, FieldError, Leg, TurnDirection};
pub use navtrack::NavTrack;
pub use schedule::Schedule;

/// Position, velocity and acceleration of the tow point at one instant (SI, x east, y north).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShipState {
    /// Time, s.
    pub t: f64,
    /// Position, m.
    pub pos: Vector2<f64>,
    /// Velocity, m/s.
    pub vel: Vector2<f64>,
    /// Acceleration, m/s^2.
    pub acc: Vector2<f64>,
}

impl ShipState {
    /// Course over ground as a mathematical angle (radians, counter-clockwise from east).
    pub fn course_math(&self) -> f64 {
        self.vel.y.atan2(self.vel.x)
    }

    /// Course over ground in nautical degrees, [0, 360).
    pub fn course_deg(&self) -> f64 {
        units::math_rad_to_nautical_deg(self.course_math())
    }
}

/// A tow point trajectory.
///
/// The time axis is split into pieces by [`Trajectory::breakpoints`] (piece `i` is
/// `[b_{i-1}, b_i]`, with `b_{-1} = -inf` and `b_n = +inf`). Inside a piece the kinematics are
/// smooth; [`Trajectory::state_in`] evaluates the formula of a given piece, even at its end
/// points, so that an integrator working on one piece sees one-sided limits.
pub trait Trajectory: Send + Sync {
    /// Kinematics at `t` using the formula of piece `piece`.
    fn state_in(&self, t: f64, piece: usize) -> ShipState;

    /// Sorted instants where the acceleration is discontinuous.
    fn breakpoints(&self) -> &[f64];

    /// Distance run along the track from t = 0 to `t` (negative before 0), m.
    fn distance_run(&self, t: f64) -> f64;

    /// The time at which the distance run equals `s` (inverse of [`Trajectory::distance_run`]).
    fn time_at_distance(&self, s: f64) -> f64;

    /// The piece containing `t` (right-continuous: a breakpoint belongs to the later piece).
    fn piece_at(&self, t: f64) -> usize {
        self.breakpoints().partition_point(|&b| b <= t)
    }

    /// Kinematics at `t` (right-continuous at breakpoints).
    fn state(&self, t: f64) -> ShipState {
        self.state_in(t, self.piece_at(t))
    }
}

impl Scenario {
    /// The legs as a closed-form schedule (when no recorded track is given).
    pub fn schedule(&self) -> Result<Schedule> {
        self.require_ship()?;
        let (start, speed_mps, course_deg, legs) = self.ship.schedule_inputs();
        Schedule::new(start, speed_mps, course_deg, &legs).map_err(|e| self.field_err("ship", e))
    }

    /// The ship trajectory: the recorded track when `ship.track_file` is set, else the legs.
    /// A recorded track must cover [`Scenario::ship_time_span`] unless
    /// `ship.beyond_track = "extend"` ([`Scenario::trajectory_over`]).
    pub fn trajectory(&self) -> Result<Box<dyn Trajectory>> {
        let (t0, t1) = self.ship_time_span();
        self.trajectory_over(t0, t1)
    }

    /// The times the simulating commands need the ship at: from 0 to the later of
    /// `simulation.duration_s` and the last sensor sample (when there is a `[sensor]`).
    pub fn ship_time_span(&self) -> (f64, f64) {
        let last_sample = self.sensor.as_ref().map_or(0.0, |s| {
            s.start_s + (s.samples.max(1) - 1) as f64 * s.interval_s
        });
        (0.0, self.simulation.duration_s.max(last_sample))
    }

    /// The ship trajectory for times `t0 ..= t1`: a recorded track that does not cover them
    /// is refused (an [`crate::Error::Invalid`] on `ship.beyond_track` naming the track's
    /// span, the span needed and what to add) unless `ship.beyond_track = "extend"`; then it
    /// is extended in straight lines, and [`Scenario::ship_track_extension`] says by how
    /// much (the binary prints that on standard error).
    pub fn trajectory_over(&self, t0: f64, t1: f64) -> Result<Box<dyn Trajectory>> {
        self.require_ship()?;
        match self.recorded_track()? {
            Some(track) => {
                let ext = TrackExtension::of(&track, self.track_file_name(), t0, t1);
                if let Some(ext) = ext
                    && self.ship.beyond_track == BeyondTrack::Refuse
                {
                    return Err(Error::invalid(
                        &self.source.name,
                        "ship.beyond_track",
                        format!(
                            "the recorded track {} covers t = {} to {} s but t = {} to {} s is \
                             needed: add beyond_track = \"extend\" to [ship] to extend it in \
                             straight lines ({}), or give a track that covers these times",
                            ext.file,
                            ext.first_fix_s,
                            ext.last_fix_s,
                            t0,
                            t1,
                            ext.lengths()
                        ),
                    ));
                }
                Ok(Box::new(track))
            }
            None => Ok(Box::new(self.schedule()?)),
        }
    }

    /// How far the recorded track (`ship.track_file`) must be extended to cover `t0 ..= t1`:
    /// `None` when it covers them or when the ship is a schedule of legs.
    pub fn ship_track_extension(&self, t0: f64, t1: f64) -> Result<Option<TrackExtension>> {
        Ok(self
            .recorded_track()?
            .and_then(|track| TrackExtension::of(&track, self.track_file_name(), t0, t1)))
    }

    /// An error naming the missing `[ship]` table when the scenario has none.
    pub fn require_ship(&self) -> Result<()> {
        if self.ship.is_absent() {
            return Err(Error::invalid(
                &self.source.name,
                "ship",
                "missing: this command needs the ship's track, a [ship] table with speed_kn, \
                 course_deg (and legs) or a recorded track_file",
            ));
        }
        Ok(())
    }

    fn track_file_name(&self) -> String {
        self.ship
            .track_file
            .as_ref()
            .map_or(String::new(), |f| f.display().to_string())
    }

    fn recorded_track(&self) -> Result<Option<NavTrack>> {
        match &self.ship.track_file {
            Some(file) => {
                let path = match &self.source.dir {
                    Some(dir) if file.is_relative() => dir.join(file),
                    _ => file.clone(),
                };
                Ok(Some(NavTrack::from_csv_path(
                    &path,
                    self.ship.track_sigma_m,
                )?))
            }
            None => Ok(None),
        }
    }
}

/// How far a recorded navigation track is extended in straight lines to cover the times a
/// command needs (`ship.beyond_track = "extend"`).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackExtension {
    /// The track file, as written in the scenario.
    pub file: String,
    /// The first fix's time, s.
    pub first_fix_s: f64,
    /// The last fix's time, s.
    pub last_fix_s: f64,
    /// Extension before the first fix, s (0 when none).
    pub before_s: f64,
    /// Extension after the last fix, s (0 when none).
    pub after_s: f64,
}

impl TrackExtension {
    fn of(track: &NavTrack, file: String, t0: f64, t1: f64) -> Option<TrackExtension> {
        let times = track.times();
        let (first, last) = (times[0], times[times.len() - 1]);
        let before_s = (first - t0).max(0.0);
        let after_s = (t1 - last).max(0.0);
        (before_s > 0.0 || after_s > 0.0).then_some(TrackExtension {
            file,
            first_fix_s: first,
            last_fix_s: last,
            before_s,
            after_s,
        })
    }

    /// The extension's lengths in words: `"1740 s after the last fix"`, ...
    pub fn lengths(&self) -> String {
        let mut parts = Vec::new();
        if self.before_s > 0.0 {
            parts.push(format!("{} s before the first fix", self.before_s));
        }
        if self.after_s > 0.0 {
            parts.push(format!("{} s after the last fix", self.after_s));
        }
        parts.join(" and ")
    }
}

impl std::fmt::Display for TrackExtension {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "warning: the recorded ship track {} (t = {} to {} s) is extended in straight \
             lines by {} (ship.beyond_track = \"extend\")",
            self.file,
            self.first_fix_s,
            self.last_fix_s,
            self.lengths()
        )
    }
}

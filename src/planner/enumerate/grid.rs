//! The planner of a scenario: its construction and settings, the grid of candidate
//! manoeuvres, and the ship schedules their legs give.

use nalgebra::Vector2;

use super::{Manoeuvre, Planner};
use crate::cable::ChainModel;
use crate::error::{Error, Result};
use crate::planner::constraints::SeaRoom;
use crate::planner::information::WeightModel;
use crate::scenario::{LegSpec, PlannerSpec, Scenario, SensorMount};
use crate::ship::{Schedule, TurnDirection};
use crate::units;

/// The legs of `legs` (from course `course0_deg` at t = 0) flown before `t_d`: a leg in
/// progress is cut at `t_d` (a turn then ends on the course reached, its direction made
/// explicit), and a hold is added when the legs end before `t_d`.
pub fn legs_before(course0_deg: f64, legs: &[LegSpec], t_d: f64) -> Vec<LegSpec> {
    const EPS: f64 = 1e-9;
    let mut out = Vec::new();
    let mut t = 0.0;
    let mut course = units::wrap_deg_360(course0_deg);
    for leg in legs {
        if t >= t_d - EPS {
            break;
        }
        match *leg {
            LegSpec::Hold { duration_s } => {
                let take = duration_s.min(t_d - t);
                if take > EPS {
                    out.push(LegSpec::Hold { duration_s: take });
                }
                t += take;
            }
            LegSpec::Turn {
                to_course_deg,
                rate_deg_per_min,
                direction,
            } => {
                let target = units::wrap_deg_360(to_course_deg);
                let cw = units::wrap_deg_360(target - course);
                let starboard = match direction {
                    TurnDirection::Starboard => true,
                    TurnDirection::Port => false,
                    TurnDirection::Shortest => cw < 180.0,
                };
                let change = if starboard { cw } else { 360.0 - cw };
                let dir = if starboard {
                    TurnDirection::Starboard
                } else {
                    TurnDirection::Port
                };
                let dur = change / rate_deg_per_min * 60.0;
                if t + dur <= t_d + EPS {
                    out.push(LegSpec::Turn {
                        to_course_deg: target,
                        rate_deg_per_min,
                        direction: dir,
                    });
                    course = target;
                    t += dur;
                } else {
                    let part = (t_d - t) * rate_deg_per_min / 60.0;
                    if part > EPS {
                        let c = units::wrap_deg_360(if starboard {
                            course + part
                        } else {
                            course - part
                        });
                        out.push(LegSpec::Turn {
                            to_course_deg: c,
                            rate_deg_per_min,
                            direction: dir,
                        });
                    }
                    t = t_d;
                }
            }
        }
    }
    if t < t_d - EPS {
        out.push(LegSpec::Hold {
            duration_s: t_d - t,
        });
    }
    out
}

impl Planner {
    /// The planner of `scenario` with its `[planner]` table (or the defaults).
    pub fn from_scenario(scenario: &Scenario) -> Result<Planner> {
        Planner::with_spec(scenario, scenario.planner_spec())
    }

    /// The planner of `scenario` with the settings `spec` (validated here).
    pub fn with_spec(scenario: &Scenario, spec: PlannerSpec) -> Result<Planner> {
        let mut sc = scenario.clone();
        sc.planner = Some(spec.clone());
        sc.validate()?;
        let source = sc.source.name.clone();
        if sc.ship.track_file.is_some() {
            return Err(Error::invalid(
                &source,
                "ship.track_file",
                "the planner needs the ship as a schedule of legs, not a recorded track",
            ));
        }
        let scenario_schedule = sc.schedule()?;
        let sensor = sc.sensor_spec()?.clone();
        let sample_times = sc.sample_times()?;
        let t_d = spec.decision_time_s;
        let t_end = *sample_times.last().expect("at least two samples");
        if t_d >= t_end {
            return Err(Error::invalid(
                &source,
                "planner.decision_time_s",
                format!(
                    "must be before the last sample time {t_end} s (got {t_d} s): nothing is \
                     left to plan"
                ),
            ));
        }
        let speed = scenario_schedule.speed();
        let course0_deg = sc.ship.course_deg.expect("validated");
        let start = Vector2::new(sc.ship.x_m, sc.ship.y_m);
        let prefix = legs_before(course0_deg, &sc.ship.legs, t_d);
        let prefix_schedule = Schedule::new(
            start,
            speed,
            course0_deg,
            &prefix.iter().map(LegSpec::to_leg).collect::<Vec<_>>(),
        )
        .map_err(|e| Error::invalid(&source, format!("ship.{}", e.field), e.message))?;
        // The planning cable model: the tracker's, at the planner's discretisation, planar
        // (the planner's own approximation, whatever the truth's and the tracker's
        // dimensions), integrated with the planar chain's settings.
        sc.tracker.cable.cable_links = Some(spec.cable_links);
        sc.tracker.cable.array_links = Some(spec.array_links);
        let chain = sc.tracker_chain_model();
        let sea_room = spec
            .sea_room_m
            .as_ref()
            .map(|v| {
                SeaRoom::new(
                    &v.iter()
                        .map(|a| Vector2::new(a[0], a[1]))
                        .collect::<Vec<_>>(),
                )
            })
            .transpose()
            .map_err(|m| Error::invalid(&source, "planner.sea_room_m", m))?;
        Ok(Planner {
            source,
            start,
            speed,
            course0_deg,
            scenario_schedule,
            scenario_legs: sc.ship.legs.clone(),
            prefix,
            prefix_schedule,
            integrator: sc.integrator_settings_for(2),
            mount: sensor.mount,
            sigma: units::deg_to_rad(sensor.bearing_sigma_deg),
            sample_times,
            simulation_end: sc.simulation.duration_s,
            chain,
            sea_room,
            spec,
            symmetry: true,
            geometry: Default::default(),
        })
    }

    /// Allows (default) or forbids the symmetry shortcut of [`crate::planner::poses`]; without it
    /// every candidate is integrated directly (slower; for checks).
    pub fn with_symmetry(mut self, allowed: bool) -> Planner {
        self.symmetry = allowed;
        self.geometry = Default::default();
        self
    }

    /// The settings.
    pub fn spec(&self) -> &PlannerSpec {
        &self.spec
    }

    /// The planning cable model.
    pub fn chain_model(&self) -> &ChainModel {
        &self.chain
    }

    /// The sea room, if any.
    pub fn sea_room(&self) -> Option<&SeaRoom> {
        self.sea_room.as_ref()
    }

    /// Decision time, s.
    pub fn decision_time(&self) -> f64 {
        self.spec.decision_time_s
    }

    /// End of the engagement (the last sample time), s.
    pub fn end_time(&self) -> f64 {
        *self.sample_times.last().expect("samples")
    }

    /// The sample times after the decision time (whose bearings are still to come), s.
    pub fn remaining_times(&self) -> Vec<f64> {
        let t_d = self.decision_time();
        self.sample_times
            .iter()
            .copied()
            .filter(|&t| t > t_d + 1e-9)
            .collect()
    }

    /// The ship's schedule before the decision time (the scenario's legs, cut there).
    pub fn prefix_schedule(&self) -> &Schedule {
        &self.prefix_schedule
    }

    /// The scenario's own schedule.
    pub fn scenario_schedule(&self) -> &Schedule {
        &self.scenario_schedule
    }

    /// Bearing noise at broadside, radians.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The weight model of the settings.
    pub fn weight_model(&self) -> WeightModel {
        WeightModel {
            bend_scale: units::deg_to_rad(self.spec.bend_spread0_deg),
            endfire_floor: self.spec.endfire_floor,
        }
    }

    /// The grid of course changes, deg: `step, 2 step, ...` up to the largest change.
    pub fn course_changes(&self) -> Vec<f64> {
        let s = &self.spec;
        let n = (s.max_course_change_deg / s.course_step_deg + 1e-9).floor() as usize;
        (1..=n).map(|k| k as f64 * s.course_step_deg).collect()
    }

    /// The grid of turn rates, deg/min: `max i / levels`, i = 1 ..= levels.
    pub fn turn_rates(&self) -> Vec<f64> {
        let s = &self.spec;
        (1..=s.rate_levels)
            .map(|i| s.max_turn_rate_deg_per_min * i as f64 / s.rate_levels as f64)
            .collect()
    }

    /// The grid of turn start times, s: `t_d, t_d + step, ...` up to `t_d + window` (and
    /// before the end of the engagement).
    pub fn start_times(&self) -> Vec<f64> {
        let s = &self.spec;
        let n = (s.start_window_s / s.start_step_s + 1e-9).floor() as usize;
        (0..=n)
            .map(|k| s.decision_time_s + k as f64 * s.start_step_s)
            .filter(|&t| t < self.end_time())
            .collect()
    }

    /// The whole schedule (from t = 0) of a manoeuvre, as scenario legs: the legs before
    /// the decision time, a hold to the turn start, the turn, a hold to the end of the
    /// simulation.
    pub fn legs_for(&self, m: &Manoeuvre) -> Vec<LegSpec> {
        let mut legs = self.prefix.clone();
        let hold = m.start_s - self.decision_time();
        if hold > 1e-9 {
            legs.push(LegSpec::Hold { duration_s: hold });
        }
        legs.push(LegSpec::Turn {
            to_course_deg: m.new_course_deg,
            rate_deg_per_min: m.rate_deg_per_min,
            direction: m.direction,
        });
        if let Ok(s) = self.schedule_of(&legs) {
            let rest = self.simulation_end - s.end_of_legs();
            if rest > 1e-9 {
                legs.push(LegSpec::Hold { duration_s: rest });
            }
        }
        legs
    }

    /// True for a towed array (false: hull-mounted sensor).
    pub fn is_towed(&self) -> bool {
        self.mount == SensorMount::Towed
    }

    /// Every sample time of the sensor, s.
    pub fn sample_times_all(&self) -> &[f64] {
        &self.sample_times
    }

    /// The ship's initial course, nautical degrees.
    pub fn initial_course_deg(&self) -> f64 {
        self.course0_deg
    }

    /// The scenario's own legs.
    pub fn scenario_legs(&self) -> &[LegSpec] {
        &self.scenario_legs
    }

    /// End of the scenario's simulation, s.
    pub fn simulation_end(&self) -> f64 {
        self.simulation_end
    }

    /// The ship's schedule of legs from t = 0 (the scenario's start, speed and course).
    pub fn schedule_from_legs(&self, legs: &[LegSpec]) -> Result<Schedule> {
        self.schedule_of(legs)
    }

    fn schedule_of(&self, legs: &[LegSpec]) -> Result<Schedule> {
        Schedule::new(
            self.start,
            self.speed,
            self.course0_deg,
            &legs.iter().map(LegSpec::to_leg).collect::<Vec<_>>(),
        )
        .map_err(|e| Error::invalid(&self.source, format!("ship.{}", e.field), e.message))
    }

    /// The ship's schedule of a manoeuvre.
    pub fn schedule_for(&self, m: &Manoeuvre) -> Result<Schedule> {
        self.schedule_of(&self.legs_for(m))
    }
}

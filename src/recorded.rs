//! Tracking recorded bearings, the way an analyst uses a TMA tool (`towed-tma track`), and
//! writing one simulated run's bearings in the same format (`towed-tma measure`).
//!
//! Input CSV: `t_s,bearing_deg` (nautical true bearing, degrees in [-360, 360]), optionally
//! `ship_x_m,ship_y_m` (a recorded navigation track; otherwise the scenario's ship) and
//! optionally `sensor_x_m,sensor_y_m` (a measured array position, which then is the sensor
//! position: [`SensorChoice::Recorded`]).

use nalgebra::Vector2;

pub mod plausibility;

use crate::csvio::{NumericTable, fmt_f64};
use crate::engagement::{Engagement, RunDraw};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::sensor::{SensorModel, model_poses};
use crate::ship::{NavTrack, Trajectory};
use crate::tracking::{BearingModel, RunStream, TrackContext, TrackPoint, Tracker};
use crate::units;

/// The largest position coordinate a recorded file may hold, m.
pub const MAX_POSITION_M: f64 = 1e8;

pub mod cones;

/// True when the CSV header (the first line that is not a `#` comment) has column `col`.
fn header_has(text: &str, col: &str) -> bool {
    text.lines()
        .find(|l| !l.trim_start().starts_with('#'))
        .is_some_and(|h| h.split(',').any(|c| c.trim() == col))
}

/// A recorded bearing sequence.
#[derive(Debug, Clone)]
pub struct RecordedBearings {
    /// File name, for messages.
    pub name: String,
    /// Times, s (strictly increasing).
    pub t: Vec<f64>,
    /// Bearings, mathematical radians (counter-clockwise from east), converted from
    /// [`RecordedBearings::bearing_deg`].
    pub bearing: Vec<f64>,
    /// The bearings as read from the `bearing_deg` column: nautical degrees (clockwise from
    /// north), in [-360, 360]; kept for the unit checks ([`plausibility`]).
    pub bearing_deg: Vec<f64>,
    /// Recorded ship positions, when given.
    pub ship: Option<Vec<Vector2<f64>>>,
    /// Recorded sensor positions, when given.
    pub sensor: Option<Vec<Vector2<f64>>>,
}

impl RecordedBearings {
    /// Parses CSV text; every error names the file, the line and the column.
    pub fn parse(text: &str, name: &str) -> Result<RecordedBearings> {
        if header_has(text, "cone_deg") && !header_has(text, "bearing_deg") {
            return Err(Error::csv(
                name,
                1,
                "header",
                "this is a line-array file (cone_deg, no bearing_deg): give it to --cones",
            ));
        }
        let t = NumericTable::parse(
            text,
            name,
            &["t_s", "bearing_deg"],
            &["ship_x_m", "ship_y_m", "sensor_x_m", "sensor_y_m"],
        )?;
        for (a, b) in [("ship_x_m", "ship_y_m"), ("sensor_x_m", "sensor_y_m")] {
            if t.has(a) != t.has(b) {
                let (have, missing) = if t.has(a) { (a, b) } else { (b, a) };
                return Err(Error::csv(
                    name,
                    1,
                    "header",
                    format!("column '{have}' needs its partner '{missing}'"),
                ));
            }
        }
        t.check_increasing("t_s")?;
        t.check_range("bearing_deg", -360.0, 360.0, "degrees")?;
        // Positions beyond 1e8 m (a quarter of the way to the Moon) are not metres; the
        // ranges computed from them would overflow.
        for c in ["ship_x_m", "ship_y_m", "sensor_x_m", "sensor_y_m"] {
            if t.has(c) {
                t.check_range(c, -MAX_POSITION_M, MAX_POSITION_M, "m")?;
            }
        }
        let pair = |a: &str, b: &str| {
            t.has(a).then(|| {
                (0..t.rows())
                    .map(|r| Vector2::new(t.get(r, a), t.get(r, b)))
                    .collect::<Vec<_>>()
            })
        };
        Ok(RecordedBearings {
            name: name.to_string(),
            t: t.column("t_s").to_vec(),
            bearing: t
                .column("bearing_deg")
                .iter()
                .map(|&d| units::nautical_deg_to_math_rad(d))
                .collect(),
            bearing_deg: t.column("bearing_deg").to_vec(),
            ship: pair("ship_x_m", "ship_y_m"),
            sensor: pair("sensor_x_m", "sensor_y_m"),
        })
    }

    /// Reads a file.
    pub fn from_path(path: &std::path::Path) -> Result<RecordedBearings> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))?;
        RecordedBearings::parse(&text, &path.display().to_string())
    }
}

/// Where `track` puts the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorChoice {
    /// A sensor-position model (ship, wake, cable) along the ship's track.
    Model(SensorModel),
    /// The recorded `sensor_x_m,sensor_y_m` columns.
    Recorded,
}

/// The prior means `track` starts from (the scenario's unless pinned), and the bearing noise
/// it assumes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PriorPins {
    /// Range, m.
    pub range_m: Option<f64>,
    /// Speed, knots.
    pub speed_kn: Option<f64>,
    /// Bearing noise standard deviation, degrees (default: the scenario's
    /// `sensor.bearing_sigma_deg`; needed when the scenario has no `[sensor]` table). It is
    /// the measurement noise of every bearing and the bearing sd of the prior.
    pub bearing_sigma_deg: Option<f64>,
}

/// The bearing noise standard deviation `track` assumes, degrees: `pins.bearing_sigma_deg`,
/// else the scenario's `sensor.bearing_sigma_deg`, else an error naming both.
pub fn bearing_sigma_deg(sc: &Scenario, pins: PriorPins) -> Result<f64> {
    match (pins.bearing_sigma_deg, &sc.sensor) {
        (Some(sd), _) => Ok(sd),
        (None, Some(s)) => Ok(s.bearing_sigma_deg),
        (None, None) => Err(Error::invalid(
            &sc.source.name,
            "sensor",
            "missing: tracking needs the bearing noise, a [sensor] table with \
             bearing_sigma_deg (or track --bearing-sigma-deg)",
        )),
    }
}

/// The scenario with its tow cable scoped so that the wake-following model puts the array CG
/// `layback_m` metres behind the tow point along the ship's track (`track --layback-m`).
///
/// The wake-following model lays the chain on the ship's past track, so the CG's layback is
/// its distance along the chain, `d_cg = T + a`: `T` the length of the sections ahead of the
/// array, `a` the CG's distance behind the array's head (the array's own geometry, kept).
/// Every section ahead of the array is scaled by `(layback_m - a) / T`; the error says the
/// least layback possible when `layback_m <= a`.
pub fn with_wake_layback(sc: &Scenario, layback_m: f64) -> Result<Scenario> {
    let d_cg = wake_layback_m(sc);
    let secs = &sc.cable.sections;
    let ahead = secs.iter().position(|s| s.array).unwrap_or(secs.len());
    let t: f64 = secs[..ahead].iter().map(|s| s.length_m).sum();
    let a = d_cg - t;
    if !(layback_m.is_finite() && layback_m > a && t > 0.0) {
        return Err(Error::invalid(
            "command line",
            "--layback-m",
            format!(
                "must exceed {a:.1} m, the array CG's distance behind the array's head (got \
                 {layback_m} m; the scenario's layback along the chain is {d_cg:.1} m)"
            ),
        ));
    }
    let f = (layback_m - a) / t;
    let mut out = sc.clone();
    for s in &mut out.cable.sections[..ahead] {
        s.length_m *= f;
    }
    out.validate()?;
    Ok(out)
}

/// The array CG's distance behind the tow point along the chain (the wake-following model's
/// layback), m, of the tracker's cable model.
pub fn wake_layback_m(sc: &Scenario) -> f64 {
    let model = sc.tracker_chain_model();
    let mut nodes = vec![Vector2::zeros()];
    let mut d = 0.0;
    for l in model.links() {
        d += l.length;
        nodes.push(Vector2::new(-d, 0.0));
    }
    -model.array_pose(&nodes).cg.x
}

/// The result of [`track_recorded`]: one estimate per bearing and the sensor positions used.
#[derive(Debug, Clone)]
pub struct RecordedTrack {
    /// Estimates; the first from the first bearing.
    pub points: Vec<TrackPoint<1>>,
    /// The sensor position assumed for each bearing.
    pub sensors: Vec<Vector2<f64>>,
}

/// Runs `tracker` (a built-in one, [`crate::engagement::registry::builtin_tracker`], or a
/// user's) on recorded bearings, from the scenario's prior (with `pins`) and the trackers'
/// motion model. Recorded bearings belong to no study: a tracker that draws random numbers
/// gets the stream `RunStream { seed: 0, run: 0 }` ([`track_recorded_with_stream`] chooses
/// another).
pub fn track_recorded(
    sc: &Scenario,
    input: &RecordedBearings,
    tracker: &dyn Tracker,
    sensor: SensorChoice,
    pins: PriorPins,
) -> Result<RecordedTrack> {
    track_recorded_with_stream(
        sc,
        input,
        tracker,
        sensor,
        pins,
        RunStream { seed: 0, run: 0 },
    )
}

/// [`track_recorded`] with the random stream a tracker that draws random numbers is given
/// ([`TrackContext::rng_for`](crate::tracking::TrackContext::rng_for) derives its numbers
/// from it and the tracker's name).
pub fn track_recorded_with_stream(
    sc: &Scenario,
    input: &RecordedBearings,
    tracker: &dyn Tracker,
    sensor: SensorChoice,
    pins: PriorPins,
    stream: RunStream,
) -> Result<RecordedTrack> {
    let sensors: Vec<Vector2<f64>> = match sensor {
        SensorChoice::Recorded => input.sensor.clone().ok_or_else(|| {
            Error::csv(
                &input.name,
                1,
                "header",
                "--sensor recorded needs the columns sensor_x_m,sensor_y_m",
            )
        })?,
        SensorChoice::Model(SensorModel::Ship) if input.ship.is_some() => {
            input.ship.clone().expect("checked")
        }
        SensorChoice::Model(model) => {
            let ship: Box<dyn Trajectory> = match &input.ship {
                Some(pos) => {
                    let fixes: Vec<(f64, f64, f64)> = input
                        .t
                        .iter()
                        .zip(pos)
                        .map(|(&t, p)| (t, p.x, p.y))
                        .collect();
                    Box::new(
                        NavTrack::new(&fixes, sc.ship.track_sigma_m)
                            .map_err(|e| Error::invalid(&input.name, e.field, e.message))?,
                    )
                }
                None if sc.ship.is_absent() => {
                    return Err(Error::csv(
                        &input.name,
                        1,
                        "header",
                        format!(
                            "no ship positions: the bearings have no ship_x_m,ship_y_m columns \
                             and the scenario {} has no [ship] table; add either",
                            sc.source.name
                        ),
                    ));
                }
                None if sc.ship.track_file.is_some() => {
                    let (t0, t1) = scenario_ship_span(input);
                    sc.trajectory_over(t0, t1)?
                }
                None => {
                    check_within_ship_span(sc, input)?;
                    sc.trajectory()?
                }
            };
            let mount = sc
                .sensor_spec()
                .map(|s| s.mount)
                .unwrap_or(crate::scenario::SensorMount::Towed);
            model_poses(
                model,
                mount,
                &sc.tracker_cable_model()?,
                ship.as_ref(),
                &input.t,
                &sc.tracker_integrator_settings(),
            )?
            .iter()
            .map(|p| p.position)
            .collect()
        }
    };
    let sd_deg = bearing_sigma_deg(sc, pins)?;
    let sd = units::deg_to_rad(sd_deg);
    let bearings = input
        .t
        .iter()
        .zip(&input.bearing)
        .zip(&sensors)
        .map(|((&t, &z), s)| Ok(BearingModel::new(*s, sd)?.measurement(t, z)))
        .collect::<Result<Vec<_>>>()?;
    let tr = &sc.tracker;
    let range = pins.range_m.unwrap_or(tr.prior_range_m);
    let speed = units::knots_to_mps(pins.speed_kn.unwrap_or(tr.prior_speed_kn));
    let engagement_prior =
        crate::engagement::tracker_prior(tr, sd_deg).with_range_speed(range, speed);
    let motion = crate::tracking::NearlyConstantVelocity::new(tr.process_noise_m2_s3)?;
    let ctx = TrackContext {
        prior: &engagement_prior,
        motion: &motion,
        stream,
    };
    let mut points = Vec::with_capacity(bearings.len());
    crate::tracking::run_tracker_into(tracker, ctx, &bearings, &mut points).map_err(Error::from)?;
    Ok(RecordedTrack { points, sensors })
}

/// The times `track` needs the scenario's recorded ship track (`ship.track_file`) at when
/// the bearings carry no ship columns: from 0 (or the first bearing, if earlier) to the last
/// bearing. Outside the track's fixes `ship.beyond_track` decides
/// ([`Scenario::trajectory_over`]).
pub fn scenario_ship_span(input: &RecordedBearings) -> (f64, f64) {
    let first = input.t.first().copied().unwrap_or(0.0);
    let last = input.t.last().copied().unwrap_or(0.0);
    (first.min(0.0), last)
}

/// Refuses bearing times outside the span of the scenario's ship schedule (its simulated
/// duration `[0, simulation.duration_s]`) when the bearings carry no ship positions of their
/// own: extrapolating the scenario's ship to times of day or to another recording gives a
/// track kilometres off without a word. The error names the first bearing outside, its
/// line, and what to add.
fn check_within_ship_span(sc: &Scenario, input: &RecordedBearings) -> Result<()> {
    let end = sc.simulation.duration_s;
    if let Some((i, &t)) = input
        .t
        .iter()
        .enumerate()
        .find(|&(_, &t)| !(0.0..=end).contains(&t))
    {
        return Err(Error::csv(
            &input.name,
            i as u64 + 2,
            "t_s",
            format!(
                "bearing time {t} s is outside the span of the scenario's ship track, 0 to \
                 {end} s (scenario {}): add the ship's positions as columns ship_x_m,ship_y_m, \
                 or give a scenario whose ship track covers these times",
                sc.name.as_deref().unwrap_or("(unnamed)")
            ),
        ));
    }
    Ok(())
}

/// The contract columns of `track`'s output, then extras.
pub const TRACK_COLUMNS: [&str; 11] = [
    "t_s",
    "x_m",
    "y_m",
    "vx_mps",
    "vy_mps",
    "sd_x_m",
    "sd_y_m",
    "range_m",
    "bearing_deg",
    "course_deg",
    "speed_kn",
];

/// Renders a track as CSV: the contract columns (target estimate, metres and m/s, x east,
/// y north; range and nautical bearing from the assumed sensor; nautical course and speed in
/// knots of the estimated velocity), then `sd_vx_mps,sd_vy_mps,sensor_x_m,sensor_y_m,nis`.
pub fn track_csv(track: &RecordedTrack) -> String {
    let mut out = TRACK_COLUMNS.join(",");
    out.push_str(",sd_vx_mps,sd_vy_mps,sensor_x_m,sensor_y_m,nis\n");
    for (p, s) in track.points.iter().zip(&track.sensors) {
        let c = &p.state.cov;
        let mut row: Vec<String> = contract_values(p.t_s, &p.state.mean, c, s)
            .iter()
            .chain(&[c[(2, 2)].sqrt(), c[(3, 3)].sqrt(), s.x, s.y])
            .map(|v| fmt_f64(*v))
            .collect();
        row.push(p.innovation.map_or(String::new(), |i| fmt_f64(i.nis)));
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// One run's bearings (and the truth) in `track`'s input format: `t_s,bearing_deg,ship_x_m,
/// ship_y_m`, then the truth `true_x_m,true_y_m,true_vx_mps,true_vy_mps,true_sensor_x_m,
/// true_sensor_y_m`, and with `with_sensor` the true sensor position again as
/// `sensor_x_m,sensor_y_m` (which `track` then uses by default).
pub fn measure_csv<R>(e: &Engagement, draw: &RunDraw<R>, with_sensor: bool) -> String {
    let mut out = String::from(
        "t_s,bearing_deg,ship_x_m,ship_y_m,true_x_m,true_y_m,true_vx_mps,true_vy_mps,\
         true_sensor_x_m,true_sensor_y_m",
    );
    if with_sensor {
        out.push_str(",sensor_x_m,sensor_y_m");
    }
    out.push('\n');
    let geometry = e.geometry_of(draw);
    let ship = geometry.poses(SensorModel::Ship);
    for (k, sp) in ship.iter().enumerate() {
        let x = &draw.truth[k];
        let s = geometry.truth[k].position;
        let mut vals = vec![
            e.times[k],
            units::math_rad_to_nautical_deg_180(draw.bearings[k]),
            sp.position.x,
            sp.position.y,
            x[0],
            x[1],
            x[2],
            x[3],
            s.x,
            s.y,
        ];
        if with_sensor {
            vals.extend([s.x, s.y]);
        }
        let row: Vec<String> = vals.iter().map(|v| fmt_f64(*v)).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// The conical angles of one run of a line-array scenario, as `measure` writes them:
/// `t_s,cone_deg` (degrees in `[0, 180]`), the ship position, the truth state, the true
/// array position and `true_array_heading_deg` (the true array's heading, nautical degrees
/// in (-180, 180]); with `with_sensor`, also `sensor_x_m,sensor_y_m,array_heading_deg` (the
/// true pose again, which `track --cones` then uses). A sample in an endfire blind sector
/// has no cone and no row.
pub fn measure_cones_csv<R>(
    e: &Engagement,
    draw: &RunDraw<R>,
    with_sensor: bool,
) -> crate::Result<String> {
    let cones = e.cones_of(draw)?;
    let mut out = String::from(
        "t_s,cone_deg,ship_x_m,ship_y_m,true_x_m,true_y_m,true_vx_mps,true_vy_mps,\
         true_sensor_x_m,true_sensor_y_m,true_array_heading_deg",
    );
    if with_sensor {
        out.push_str(",sensor_x_m,sensor_y_m,array_heading_deg");
    }
    out.push('\n');
    let ship = e.geometry.poses(SensorModel::Ship);
    for (k, sp) in ship.iter().enumerate() {
        let Some(cone) = cones[k] else { continue };
        let x = &draw.truth[k];
        let p = &e.geometry.truth[k];
        let heading = units::math_rad_to_nautical_deg_180(p.heading);
        let mut vals = vec![
            e.times[k],
            units::rad_to_deg(cone),
            sp.position.x,
            sp.position.y,
            x[0],
            x[1],
            x[2],
            x[3],
            p.position.x,
            p.position.y,
            heading,
        ];
        if with_sensor {
            vals.extend([p.position.x, p.position.y, heading]);
        }
        let row: Vec<String> = vals.iter().map(|v| fmt_f64(*v)).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    Ok(out)
}

/// The values of `track`'s contract columns ([`TRACK_COLUMNS`]) for an estimate with mean
/// `m` and covariance `c` at `t_s`, range and bearing (nautical degrees) taken from
/// `sensor`; course and speed in nautical degrees and knots.
pub(crate) fn contract_values(
    t_s: f64,
    m: &crate::tracking::StateVector,
    c: &crate::tracking::StateMatrix,
    sensor: &Vector2<f64>,
) -> [f64; 11] {
    let d = Vector2::new(m[0], m[1]) - sensor;
    [
        t_s,
        m[0],
        m[1],
        m[2],
        m[3],
        c[(0, 0)].sqrt(),
        c[(1, 1)].sqrt(),
        d.norm(),
        units::math_rad_to_nautical_deg(d.y.atan2(d.x)),
        units::math_rad_to_nautical_deg(m[3].atan2(m[2])),
        units::mps_to_knots(m[2].hypot(m[3])),
    ]
}

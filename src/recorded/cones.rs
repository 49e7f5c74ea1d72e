//! Tracking recorded conical angles of a line array (`towed-tma track --cones`).
//!
//! Input CSV: `t_s,cone_deg` (degrees in `[0, 180]`), optionally `array_heading_deg` (the
//! measured array heading, nautical degrees in `[-360, 360]`) and `sensor_x_m,sensor_y_m`
//! (the measured array position); what the file lacks comes from the scenario's array-pose
//! model along the scenario's ship track. Output: `track`'s contract columns for the merged
//! estimate, then `p_side` (the posterior probability of the starboard hypothesis) and the
//! mirror (less probable) hypothesis's `mirror_x_m,mirror_y_m,mirror_vx_mps,mirror_vy_mps`.

use nalgebra::Vector2;

use crate::csvio::{NumericTable, fmt_f64};
use crate::engagement::{Engagement, scenario_prior};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::sensor::{ArrayPoseModel, SensorPose, model_poses};
use crate::tracking::RunStream;
use crate::tracking::ambiguity::{ConeObservation, SidePoint};
use crate::units;

/// A recorded conical-angle sequence.
#[derive(Debug, Clone)]
pub struct RecordedCones {
    /// File name, for messages.
    pub name: String,
    /// Times, s (strictly increasing).
    pub t: Vec<f64>,
    /// Cones, rad in `[0, pi]`.
    pub cone: Vec<f64>,
    /// Measured array headings, mathematical radians, when given.
    pub heading: Option<Vec<f64>>,
    /// Measured array positions, when given.
    pub sensor: Option<Vec<Vector2<f64>>>,
}

impl RecordedCones {
    /// Parses CSV text; every error names the file, the line and the column. A bearings
    /// file (`bearing_deg` and no `cone_deg`) is refused with a pointer to `--bearings`.
    pub fn parse(text: &str, name: &str) -> Result<RecordedCones> {
        if super::header_has(text, "bearing_deg") && !super::header_has(text, "cone_deg") {
            return Err(Error::csv(
                name,
                1,
                "header",
                "this is a bearings file (bearing_deg, no cone_deg): give it to --bearings",
            ));
        }
        let t = NumericTable::parse(
            text,
            name,
            &["t_s", "cone_deg"],
            &["array_heading_deg", "sensor_x_m", "sensor_y_m"],
        )?;
        if t.has("sensor_x_m") != t.has("sensor_y_m") {
            let (have, missing) = if t.has("sensor_x_m") {
                ("sensor_x_m", "sensor_y_m")
            } else {
                ("sensor_y_m", "sensor_x_m")
            };
            return Err(Error::csv(
                name,
                1,
                "header",
                format!("column '{have}' needs its partner '{missing}'"),
            ));
        }
        t.check_increasing("t_s")?;
        t.check_range("cone_deg", 0.0, 180.0, "degrees")?;
        if t.has("array_heading_deg") {
            t.check_range("array_heading_deg", -360.0, 360.0, "degrees")?;
        }
        // As in the bearings file: positions beyond 1e8 m are not metres.
        for c in ["sensor_x_m", "sensor_y_m"] {
            if t.has(c) {
                t.check_range(c, -super::MAX_POSITION_M, super::MAX_POSITION_M, "m")?;
            }
        }
        Ok(RecordedCones {
            name: name.to_string(),
            t: t.column("t_s").to_vec(),
            cone: t
                .column("cone_deg")
                .iter()
                .map(|d| units::deg_to_rad(*d))
                .collect(),
            heading: t.has("array_heading_deg").then(|| {
                t.column("array_heading_deg")
                    .iter()
                    .map(|&d| units::nautical_deg_to_math_rad(d))
                    .collect()
            }),
            sensor: t.has("sensor_x_m").then(|| {
                (0..t.rows())
                    .map(|r| Vector2::new(t.get(r, "sensor_x_m"), t.get(r, "sensor_y_m")))
                    .collect()
            }),
        })
    }

    /// Reads a file.
    pub fn from_path(path: &std::path::Path) -> Result<RecordedCones> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))?;
        RecordedCones::parse(&text, &path.display().to_string())
    }
}

/// The poses `track --cones` uses: the recorded position and heading columns where the
/// file has them, the scenario's `model` along its ship track for the rest (`compass` is
/// `cable` here: a recorded heading is the compass).
pub fn cone_poses(
    sc: &Scenario,
    input: &RecordedCones,
    model: ArrayPoseModel,
) -> Result<Vec<SensorPose>> {
    let need_model = input.sensor.is_none() || input.heading.is_none();
    let base = if need_model {
        let ship = sc.trajectory()?;
        model_poses(
            model.position_model(),
            sc.sensor_spec()?.mount,
            &sc.tracker_cable_model()?,
            ship.as_ref(),
            &input.t,
            &sc.tracker_integrator_settings(),
        )?
    } else {
        Vec::new()
    };
    Ok((0..input.t.len())
        .map(|k| SensorPose {
            t: input.t[k],
            position: input
                .sensor
                .as_ref()
                .map_or_else(|| base[k].position, |s| s[k]),
            heading: input
                .heading
                .as_ref()
                .map_or_else(|| base[k].heading, |h| h[k]),
            depth: base.get(k).map_or(0.0, |p| p.depth),
            pitch: base.get(k).map_or(0.0, |p| p.pitch),
        })
        .collect())
}

/// Runs the line-array tracker `filter` (one of
/// [`CONE_FILTERS`](crate::engagement::line_array::CONE_FILTERS)) on recorded cones from the
/// scenario's prior; the poses from [`cone_poses`]. The particle filter draws from the
/// stream of seed 0, run 0 ([`track_cones_with_stream`] to choose).
pub fn track_cones(
    sc: &Scenario,
    input: &RecordedCones,
    filter: &str,
    model: ArrayPoseModel,
) -> Result<Vec<SidePoint>> {
    track_cones_with_stream(sc, input, filter, model, RunStream { seed: 0, run: 0 })
}

/// [`track_cones`] with the random stream `stream` (as `mc --seed S` gives run `R`).
pub fn track_cones_with_stream(
    sc: &Scenario,
    input: &RecordedCones,
    filter: &str,
    model: ArrayPoseModel,
    stream: RunStream,
) -> Result<Vec<SidePoint>> {
    let e = Engagement::from_scenario(sc)?;
    let la = e.line_array_setup()?;
    let poses = cone_poses(sc, input, model)?;
    let obs: Vec<ConeObservation> = poses
        .iter()
        .zip(&input.cone)
        .map(|(p, c)| ConeObservation {
            t_s: p.t,
            pose: *p,
            target_depth_m: la.target_depth_m,
            cone: Some(*c),
        })
        .collect();
    let prior = scenario_prior(sc)?;
    let mut out = Vec::new();
    let r = e.run_cone_filter(filter, "--filter", &prior, &obs, stream, &mut out)?;
    r.map_err(Error::from)?;
    Ok(out)
}

/// Renders a two-hypothesis track: `track`'s contract columns for the merged estimate
/// (range and bearing from the array position used), then `sensor_x_m,sensor_y_m,
/// array_heading_deg,nis,p_side,mirror_x_m,mirror_y_m,mirror_vx_mps,mirror_vy_mps` (the
/// mirror is the less probable hypothesis).
pub fn track_cones_csv(points: &[SidePoint], poses: &[SensorPose]) -> String {
    let mut out = super::TRACK_COLUMNS.join(",");
    out.push_str(",sensor_x_m,sensor_y_m,array_heading_deg,nis,p_side,mirror_x_m,mirror_y_m,mirror_vx_mps,mirror_vy_mps\n");
    for (p, s) in points.iter().zip(poses) {
        let m = &p.merged.mean;
        let c = &p.merged.cov;
        let ghost = if p.p_starboard > 0.5 {
            p.port()
        } else {
            p.starboard()
        };
        let contract = super::contract_values(p.t_s, m, c, &s.position);
        let mut row: Vec<String> = contract
            .iter()
            .chain(&[
                s.position.x,
                s.position.y,
                units::math_rad_to_nautical_deg_180(s.heading),
            ])
            .map(|v| fmt_f64(*v))
            .collect();
        row.push(p.innovation.map_or(String::new(), |i| fmt_f64(i.nis)));
        for v in [
            p.p_starboard,
            ghost.mean[0],
            ghost.mean[1],
            ghost.mean[2],
            ghost.mean[3],
        ] {
            row.push(fmt_f64(v));
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

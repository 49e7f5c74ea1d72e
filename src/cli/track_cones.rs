//! `towed-tma track --cones FILE`: the two-hypothesis line-array tracker on recorded
//! conical angles (docs/tracking.md, *Towed line arrays*), in a file of its own beside
//! `track`'s bearing path.

use std::path::Path;

use towed_tma::recorded::cones::{
    RecordedCones, cone_poses, track_cones_csv, track_cones_with_stream,
};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::{ArrayPoseModel, SensorModel};
use towed_tma::tracking::RunStream;

use super::common::{CsvOutArg, LargeArg};

/// Runs `track --cones`: the file's recorded columns where it has them, else `model` (a
/// bearing `--sensor`; default cable) along the scenario's ship. Without `--filter` (`None`) the
/// two-hypothesis RP-UKF runs (the bearing default, `gsckf`, is only used when asked for),
/// said on standard error. `stream` is `--seed`/`--run`'s (for `pf`). The cable integration
/// over the file's times is checked against its limit first, as `track --bearings` does.
pub fn run(
    sc: &Scenario,
    path: &Path,
    filter: Option<&str>,
    model: Option<SensorModel>,
    stream: RunStream,
    out: &CsvOutArg,
    large: &LargeArg,
) -> anyhow::Result<()> {
    let size = towed_tma::limits::input_file(path, "track --cones");
    large.check("track", size.as_slice())?;
    let input = RecordedCones::from_path(path)?;
    let filter = filter.unwrap_or("rpukf");
    let mut work =
        towed_tma::engagement::registry::tracker_work(sc, &[filter], input.t.len() as f64);
    work.extend(sc.recorded_work(&input.t));
    large.check("track", &work)?;
    let model = match model.unwrap_or(SensorModel::Cable) {
        SensorModel::Ship => ArrayPoseModel::Ship,
        SensorModel::Wake => ArrayPoseModel::Wake,
        SensorModel::Cable => ArrayPoseModel::Cable,
    };
    let points = track_cones_with_stream(sc, &input, filter, model, stream)?;
    let poses = cone_poses(sc, &input, model)?;
    out.write(&track_cones_csv(&points, &poses))?;
    let pos = if input.sensor.is_some() {
        "the recorded sensor_x_m,sensor_y_m columns".to_string()
    } else {
        format!("the {} model", model.name())
    };
    let head = if input.heading.is_some() {
        "the recorded array_heading_deg column".to_string()
    } else {
        format!("the {} model", model.name())
    };
    eprintln!(
        "track: two-hypothesis {filter} on conical angles; array position from {pos}, heading \
         from {head}; p_side is the probability of the starboard hypothesis"
    );
    Ok(())
}

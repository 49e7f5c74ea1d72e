//! `towed-tma track`: one tracker on recorded bearings, one estimate per bearing as a CSV.

use std::path::PathBuf;

use clap::Args;

use towed_tma::engagement::registry;
use towed_tma::recorded::{self, PriorPins, RecordedBearings, SensorChoice};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::SensorModel;

use super::common::{CsvOutArg, ScenarioArg, SensorArg, positive_f64, tracker_name};

/// The flags of `track`.
#[derive(Args, Debug)]
pub struct TrackArgs {
    /// Bearings CSV.
    #[arg(
        long,
        value_name = "FILE",
        required_unless_present = "cones",
        conflicts_with = "cones"
    )]
    bearings: Option<PathBuf>,
    /// Conical angles of a line array (t_s,cone_deg; optional array_heading_deg,
    /// sensor_x_m,sensor_y_m): the two-hypothesis tracker, with p_side and the mirror estimate.
    #[arg(long, value_name = "FILE")]
    cones: Option<PathBuf>,
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Filter.
    #[arg(long, value_parser = tracker_name(), default_value = "gsckf")]
    filter: String,
    /// Where the sensor is (default: recorded when the file has sensor columns, else cable).
    #[arg(long, value_enum)]
    sensor: Option<SensorArg>,
    /// Prior range mean, metres (default: the scenario's tracker.prior_range_m).
    #[arg(long, value_name = "R", value_parser = positive_f64)]
    prior_range_m: Option<f64>,
    /// Prior speed mean, knots (default: the scenario's tracker.prior_speed_kn).
    #[arg(long, value_name = "S", value_parser = positive_f64)]
    prior_speed_kn: Option<f64>,
    #[command(flatten)]
    out: CsvOutArg,
}

/// Runs `track`: reads --bearings, runs the filter and writes the estimates to --out.
pub fn run(a: &TrackArgs) -> anyhow::Result<()> {
    let sc = a.scenario.load()?;
    if let Some(c) = &a.cones {
        let given = a.filter != "gsckf";
        let model = a.sensor.and_then(SensorArg::model);
        return super::track_cones::run(&sc, c, &a.filter, given, model, &a.out);
    }
    let Some(bearings) = &a.bearings else {
        return Err(
            super::common::bad_flag("--bearings", "give --bearings FILE or --cones FILE").into(),
        );
    };
    let input = RecordedBearings::from_path(bearings)?;
    let sensor = match a.sensor.map(SensorArg::model) {
        Some(Some(m)) => SensorChoice::Model(m),
        Some(None) => SensorChoice::Recorded,
        None if input.sensor.is_some() => SensorChoice::Recorded,
        None => SensorChoice::Model(SensorModel::Cable),
    };
    let pins = PriorPins {
        range_m: a.prior_range_m,
        speed_kn: a.prior_speed_kn,
    };
    let tracker = registry::builtin_tracker(&a.filter, &sc)?;
    let t = recorded::track_recorded(&sc, &input, tracker.as_ref(), sensor, pins)?;
    a.out.write(&recorded::track_csv(&t))?;
    eprintln!("{}", assumptions(&sc, &input, &a.filter, sensor, pins));
    Ok(())
}

/// What `track` assumed for the user, said on standard error: the tracker, where it was
/// told the sensor is, whose ship track that came from, and the prior.
fn assumptions(
    sc: &Scenario,
    input: &RecordedBearings,
    filter: &str,
    sensor: SensorChoice,
    pins: PriorPins,
) -> String {
    let scenario = format!("scenario {}", sc.name.as_deref().unwrap_or("(unnamed)"));
    let sensor = match sensor {
        SensorChoice::Recorded => "the recorded sensor_x_m,sensor_y_m columns".to_string(),
        SensorChoice::Model(m) => {
            let ship = if input.ship.is_some() {
                "the file's ship_x_m,ship_y_m columns".to_string()
            } else {
                format!("the ship track of {scenario}")
            };
            format!("the {} model along {ship}", m.name())
        }
    };
    let tr = &sc.tracker;
    format!(
        "track: {filter} told the sensor position by {sensor}; prior range {} m (sd {} m), \
         speed {} kn (sd {} kn), course sd {:.1} deg, process noise {} m^2/s^3 ({scenario}{})",
        pins.range_m.unwrap_or(tr.prior_range_m),
        tr.prior_range_sigma_m,
        pins.speed_kn.unwrap_or(tr.prior_speed_kn),
        tr.prior_speed_sigma_kn,
        tr.prior_course_sigma_deg,
        tr.process_noise_m2_s3,
        if pins.range_m.is_some() || pins.speed_kn.is_some() {
            ", means from the command line"
        } else {
            ""
        }
    )
}

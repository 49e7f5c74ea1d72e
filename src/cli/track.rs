//! `towed-tma track`: one tracker on recorded bearings, one estimate per bearing as a CSV.

use std::path::PathBuf;

use clap::Args;

use towed_tma::engagement::registry;
use towed_tma::limits;
use towed_tma::recorded::{self, RecordedBearings, SensorChoice, plausibility};
use towed_tma::scenario::Scenario;
use towed_tma::sensor::SensorModel;

use towed_tma::tracking::RunStream;

use super::common::{
    CsvOutArg, DEFAULT_FILTER, LargeArg, ParticlesArg, QuietArg, ScenarioArg, SensorArg, Stages,
    tracker_name,
};
use super::track_checks;
use super::track_tuning::TuningArgs;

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
    // Optional so that `track --cones` can tell `--filter gsckf` from no `--filter` (its
    // default is rpukf); the help keeps the bearing default's line.
    /// Filter
    ///
    /// [default: gsckf]
    #[arg(long, value_parser = tracker_name())]
    filter: Option<String>,
    /// Where the sensor is (default: recorded when the file has sensor columns, else cable).
    #[arg(long, value_enum)]
    sensor: Option<SensorArg>,
    #[command(flatten)]
    tuning: TuningArgs,
    /// Turn the unit plausibility warnings (radians or mathematical degrees in bearing_deg,
    /// minutes in t_s, a mean NIS far from 1) into errors: exit 2, nothing written.
    #[arg(long)]
    strict: bool,
    /// Seed of the random stream a tracker that draws random numbers (pf) is given, as in
    /// `mc --seed` (default 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Run index of that stream, as a run of `mc` (default 0): `--seed 1 --run 7` gives pf
    /// the numbers it draws in run 7 of `mc --seed 1`.
    #[arg(long)]
    run: Option<u64>,
    #[command(flatten)]
    particles: ParticlesArg,
    #[command(flatten)]
    out: CsvOutArg,
    #[command(flatten)]
    large: LargeArg,
    #[command(flatten)]
    quiet: QuietArg,
}

/// Runs `track`: reads --bearings, runs the filter and writes the estimates to --out.
pub fn run(a: &TrackArgs) -> anyhow::Result<()> {
    let mut scenario = a.scenario.load()?;
    if let Some(c) = &a.cones {
        let filter = a.filter.as_deref().unwrap_or("rpukf");
        let model = a.sensor.and_then(SensorArg::model);
        a.particles.apply("track", &mut scenario, [filter]);
        let stream = RunStream {
            seed: a.seed.unwrap_or(0),
            run: a.run.unwrap_or(0),
        };
        return super::track_cones::run(
            &scenario,
            c,
            a.filter.as_deref(),
            model,
            stream,
            &a.out,
            &a.large,
        );
    }
    let Some(bearings) = &a.bearings else {
        return Err(
            super::common::bad_flag("--bearings", "give --bearings FILE or --cones FILE").into(),
        );
    };
    let filter = a.filter.as_deref().unwrap_or(DEFAULT_FILTER);
    a.particles.apply("track", &mut scenario, [filter]);
    let size = limits::input_file(bearings, "track --bearings");
    a.large.check("track", size.as_slice())?;
    let input = RecordedBearings::from_path(bearings)?;
    let sensor = match a.sensor.map(SensorArg::model) {
        Some(Some(m)) => SensorChoice::Model(m),
        Some(None) => SensorChoice::Recorded,
        None if input.sensor.is_some() => SensorChoice::Recorded,
        None => SensorChoice::Model(SensorModel::Cable),
    };
    let wake = sensor == SensorChoice::Model(SensorModel::Wake);
    let sc = a.tuning.apply(&scenario, wake)?;
    let pins = a.tuning.pins();
    if input.ship.is_none() && matches!(sensor, SensorChoice::Model(_)) {
        let (t0, t1) = recorded::scenario_ship_span(&input);
        super::common::warn_track_extension(&sc, t0, t1)?;
    }
    let mut work = registry::tracker_work(&sc, &[filter], input.t.len() as f64);
    work.extend(sc.recorded_work(&input.t));
    let large = a.large.check("track", &work)?;
    let stages = Stages::new(
        "track",
        a.quiet.quiet,
        large,
        &work,
        &[
            "the tracker on the recorded bearings (cable integration)",
            "the plausibility checks",
        ],
    );
    let tracker = registry::builtin_tracker(filter, &sc)?;
    let mut findings = plausibility::input_checks(&sc, &input);
    track_checks::refuse_if_strict(&findings, a.strict, &input.name)?;
    let stream = RunStream {
        seed: a.seed.unwrap_or(0),
        run: a.run.unwrap_or(0),
    };
    let random = registry::builtin(filter).is_some_and(|b| b.random);
    let t =
        recorded::track_recorded_with_stream(&sc, &input, tracker.as_ref(), sensor, pins, stream)?;
    stages.start(1);
    findings.extend(plausibility::run_checks(
        &sc,
        &input,
        tracker.as_ref(),
        sensor,
        pins,
        &t,
    )?);
    stages.finish();
    track_checks::refuse_if_strict(&findings, a.strict, &input.name)?;
    a.out.write(&recorded::track_csv(&t))?;
    eprintln!("{}", assumptions(&sc, &input, filter, sensor, &a.tuning)?);
    if random {
        eprintln!(
            "track: {} drew its random numbers from the stream of seed {}, run {}{}",
            filter,
            stream.seed,
            stream.run,
            if a.seed.is_none() && a.run.is_none() {
                " (the default; choose with --seed and --run)"
            } else {
                ""
            }
        );
    } else if a.seed.is_some() || a.run.is_some() {
        eprintln!(
            "track: --seed and --run have no effect: {} draws no random numbers",
            filter
        );
    }
    track_checks::warn(&findings, &input.name);
    Ok(())
}

/// What `track` assumed for the user, said on standard error: the tracker, where it was
/// told the sensor is, whose ship track that came from, the bearing noise, the prior and the
/// process noise, and which of them came from the command line.
fn assumptions(
    sc: &Scenario,
    input: &RecordedBearings,
    filter: &str,
    sensor: SensorChoice,
    tuning: &TuningArgs,
) -> towed_tma::Result<String> {
    let pins = tuning.pins();
    let scenario = format!("scenario {}", sc.name.as_deref().unwrap_or("(unnamed)"));
    let sensor = match sensor {
        SensorChoice::Recorded => "the recorded sensor_x_m,sensor_y_m columns".to_string(),
        SensorChoice::Model(m) => {
            let ship = if input.ship.is_some() {
                "the file's ship_x_m,ship_y_m columns".to_string()
            } else if let Some(file) = &sc.ship.track_file {
                format!("the recorded ship track {} of {scenario}", file.display())
            } else {
                format!("the ship track of {scenario}")
            };
            let layback = if m == SensorModel::Wake {
                format!(" (layback {:.1} m)", recorded::wake_layback_m(sc))
            } else {
                String::new()
            };
            format!("the {} model{layback} along {ship}", m.name())
        }
    };
    let tr = &sc.tracker;
    let given = tuning.given();
    Ok(format!(
        "track: {filter} told the sensor position by {sensor}; bearing sd {} deg; prior range \
         {} m (sd {} m), speed {} kn (sd {} kn), course sd {:.1} deg, process noise {} \
         m^2/s^3 ({scenario}{})",
        recorded::bearing_sigma_deg(sc, pins)?,
        pins.range_m.unwrap_or(tr.prior_range_m),
        tr.prior_range_sigma_m,
        pins.speed_kn.unwrap_or(tr.prior_speed_kn),
        tr.prior_speed_sigma_kn,
        tr.prior_course_sigma_deg,
        tr.process_noise_m2_s3,
        if given.is_empty() {
            String::new()
        } else {
            format!("; from the command line: {}", given.join(", "))
        }
    ))
}

//! `towed-tma measure`: one simulated run's noisy bearings and truth, as a CSV in `track`'s
//! input format.

use clap::Args;

use towed_tma::engagement::Engagement;
use towed_tma::recorded;

use super::common::{CsvOutArg, LargeArg, QuietArg, ScenarioArg, Stages};

/// The flags of `measure`.
#[derive(Args, Debug)]
pub struct MeasureArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Study seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run index within the study (its random stream).
    #[arg(long, default_value_t = 0)]
    run: u64,
    /// Also write the true sensor position as sensor_x_m,sensor_y_m (then `track` uses it).
    #[arg(long)]
    with_sensor: bool,
    #[command(flatten)]
    out: CsvOutArg,
    #[command(flatten)]
    large: LargeArg,
    #[command(flatten)]
    quiet: QuietArg,
}

/// Runs `measure`: draws run `--run` of seed `--seed` and writes its CSV to --out.
pub fn run(a: &MeasureArgs) -> anyhow::Result<()> {
    let sc = a.scenario.load()?;
    super::common::warn_simulation_track_extension(&sc)?;
    let work = sc.engagement_work();
    let large = a.large.check("measure", &work)?;
    let stages = Stages::new(
        "measure",
        a.quiet.quiet,
        large,
        &work,
        &["the engagement (cable integration)", "the run", "the CSV"],
    );
    let e = Engagement::from_scenario(&sc)?;
    stages.start(1);
    let draw = e.draw_run(a.seed, a.run)?;
    stages.start(2);
    let csv = if e.line_array.is_some() {
        // A line array measures conical angles (docs/tracking.md, *Towed line arrays*).
        recorded::measure_cones_csv(&e, &draw, a.with_sensor)?
    } else {
        recorded::measure_csv(&e, &draw, a.with_sensor)
    };
    stages.finish();
    a.out.write(&csv)
}

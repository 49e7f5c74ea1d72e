//! `towed-tma measure`: one simulated run's noisy bearings and truth, as a CSV in `track`'s
//! input format.

use clap::Args;

use towed_tma::engagement::Engagement;
use towed_tma::recorded;

use super::common::{CsvOutArg, ScenarioArg};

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
}

/// Runs `measure`: draws run `--run` of seed `--seed` and writes its CSV to --out.
pub fn run(a: &MeasureArgs) -> anyhow::Result<()> {
    let sc = a.scenario.load()?;
    super::common::warn_simulation_track_extension(&sc)?;
    let e = Engagement::from_scenario(&sc)?;
    let draw = e.draw_run(a.seed, a.run)?;
    a.out
        .write(&recorded::measure_csv(&e, &draw, a.with_sensor))
}
